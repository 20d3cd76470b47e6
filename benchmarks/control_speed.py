"""Speed of controlled maps (issue 25): a rate-damping and a Rupp map, per cell, next to
the open-loop map of the same grid (the baseline, measured in the same run).

    python benchmarks/control_speed.py            # 200 x 200 cells, best of 3
    python benchmarks/control_speed.py --points 400

The issue's target: a controlled map within 5x the open-loop map's time per cell. The
open-loop engine (fixed-step splitting, lock-step over a row's cells, with an accuracy pass)
and the controlled one (adaptive DOP853 on four states at rtol 1e-6, cell by cell, with a
tight pass near E = 3/2 or a grazed stop) differ in method, so the ratio says what closing
the loop costs here. Kernels are compiled (or loaded from numba's cache) by a first,
unmeasured, call. Quote ``uptime`` with the figures: on 2 shared cores they move 2x with
the load.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from tetherdyn.maps.api import retrieval_map
from tetherdyn.maps.control import control_map

#: The issue's target ratio (controlled / open-loop time per cell).
TARGET_RATIO = 5.0


def best(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--runs", type=int, default=3)
    n = ap.parse_args().points
    runs = ap.parse_args().runs
    th = np.linspace(-1.5, 1.5, n)
    c = np.linspace(0.02, 0.74, n)
    cases = {
        "open loop (retrieval_map)": lambda: retrieval_map(th, c, 10.0),
        "rate-damping k=0.6": lambda: control_map(th, c, 10.0, "rate-damping", {"k": 0.6}),
        "rupp a=4 b=1": lambda: control_map(th, c, 10.0, "rupp", {"a": 4, "b": 1}),
    }
    # compile (or load) the kernels
    retrieval_map(th[:4], c[:2], 10.0)
    control_map(th[:4], c[:2], 10.0, "rate-damping")
    control_map(th[:4], c[:2], 10.0, "rupp")
    cells = n * n
    base = None
    print(f"{n} x {n} = {cells:,} cells, R = 10, best of {runs}")
    for name, fn in cases.items():
        t = best(fn, runs)
        per = t / cells * 1e6
        base = base or per
        print(f"  {name:28s} {t:8.3f} s  {per:8.2f} us/cell  {per / base:6.1f}x open loop"
              + ("" if per == base else f"  (target <= {TARGET_RATIO:g}x)"))


if __name__ == "__main__":
    main()
