"""Speed and accuracy of the retrieval-map engine (issue: fast theta0-c~ maps).

Prints its figures; every ratio is against a baseline measured in the same run.

    python benchmarks/map_speed.py            # speed, baseline, accuracy (~15-30 min)
    python benchmarks/map_speed.py --quick    # speed and baseline only
    python benchmarks/map_speed.py --big      # also the 10,000 x 10,000 Zarr map, peak RSS

The work: R = 10, c~ = linspace(0.00075, 0.75, 1000), theta0 = linspace(-pi/2, pi/2, 1000),
omega0 = 0.

- compile: the kernels compiled from scratch (NUMBA_CACHE_DIR pointed at an empty folder);
- wall time of the map (best and median of 3);
- baseline: scipy solve_ivp RK45 (rtol 1e-8, atol 1e-10, full reel-in per cell, as a user
  would write it) on 100 cells drawn at random from the grid; throughput ratio;
- trajectories/s, right-hand-side evaluations/s and the share of the floating-point peak;
- accuracy: verdicts against scipy DOP853 (rtol 1e-12, atol 1e-13) on 2000 random cells and
  on every cell next to a class boundary, ignoring cells whose reference E is within 1e-9
  of 3/2.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from multiprocessing import Pool

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

R = 10.0
C = np.linspace(0.00075, 0.75, 1000)
TH = np.linspace(-math.pi / 2, math.pi / 2, 1000)
#: floating-point operations per right-hand-side evaluation of the fast kernel: polynomial
#: sine (reduction 4, sign 4, Horner 10 FMA = 20, products 2) plus drift and kick (6)
FLOPS_PER_EVAL = 36


def rk45_cell(args: tuple[float, float]) -> float:
    from scipy.integrate import solve_ivp

    c, th = args
    tau_r = math.log(R) / c

    def f(t, y):
        return [y[1], 2.0 * c * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    t0 = time.perf_counter()
    solve_ivp(f, (0.0, tau_r), [th, 0.0], method="RK45", rtol=1e-8, atol=1e-10)
    return time.perf_counter() - t0


def dop853_state(args: tuple[float, float]) -> tuple[float, int]:
    from reference import reference_energy

    c, th = args
    e, s, _ = reference_energy(c, R, th)
    return e, s


def peak_flops() -> tuple[float, str]:
    mhz = 0.0
    with open("/proc/cpuinfo") as fh:
        for line in fh:
            if line.startswith("cpu MHz"):
                mhz = max(mhz, float(line.split(":")[1]))
    flags = open("/proc/cpuinfo").read()
    lanes = 8 if "avx512f" in flags else 4
    cores = os.cpu_count() or 1
    # two FMA ports, each lanes x 2 flops per cycle
    peak = cores * mhz * 1e6 * 2 * lanes * 2
    return peak, f"{cores} cores x {mhz:.0f} MHz x 2 FMA ports x {lanes} lanes x 2 flops"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the accuracy check")
    ap.add_argument("--big", action="store_true", help="also the 10,000^2 streamed map")
    ap.add_argument("--random", type=int, default=2000, help="random cells for accuracy")
    args = ap.parse_args()

    cache = tempfile.mkdtemp(prefix="numba-cold-")
    os.environ["NUMBA_CACHE_DIR"] = cache
    t0 = time.perf_counter()
    from tetherdyn import maps

    compile_s = maps.warm_up()
    print(f"import + compile from scratch : {time.perf_counter() - t0:.2f} s "
          f"(kernels {compile_s:.2f} s)")

    walls = []
    for _ in range(3):
        t = time.perf_counter()
        ds = maps.retrieval_map(TH, C, R)
        walls.append(time.perf_counter() - t)
    wall = min(walls)
    cells = ds["state"].size
    evals = int(ds.attrs["evaluations"])
    print(f"1000 x 1000 map, R = 10        : best {wall:.2f} s, median "
          f"{sorted(walls)[1]:.2f} s (target <= 3 s)")
    print(f"  oscillating fraction         : {float((ds['state'] == 0).mean()):.4f}")
    print(f"  refined / rechecked / changed: {ds.attrs['refined']} / "
          f"{ds.attrs['rechecked']} / {ds.attrs['changed']}; uncertain "
          f"{int(ds['uncertain'].sum())}")
    print(f"  trajectories/s               : {cells / wall:,.0f}")
    print(f"  rhs evaluations/s            : {evals / wall:,.3g} ({evals:.3g} in all)")
    peak, how = peak_flops()
    print(f"  floating-point rate          : {evals * FLOPS_PER_EVAL / wall:.3g} flop/s = "
          f"{100 * evals * FLOPS_PER_EVAL / wall / peak:.1f} % of peak {peak:.3g} ({how})")

    rng = np.random.default_rng(2024)
    sample = [(float(C[rng.integers(C.size)]), float(TH[rng.integers(TH.size)]))
              for _ in range(100)]
    t = time.perf_counter()
    times = [rk45_cell(s) for s in sample]
    base = len(times) / sum(times)
    print(f"scipy RK45 loop, 100 cells     : {sum(times):.1f} s, {base:.3g} cells/s "
          f"(one core, {time.perf_counter() - t:.1f} s)")
    print(f"throughput ratio               : {cells / wall / base:,.0f} x (target >= 10,000)")

    if not args.quick:
        state = ds["state"].values
        near = np.zeros(state.shape, bool)
        d = state[:, 1:] != state[:, :-1]
        near[:, 1:] |= d
        near[:, :-1] |= d
        d = state[1:, :] != state[:-1, :]
        near[1:, :] |= d
        near[:-1, :] |= d
        idx = set(zip(*np.nonzero(near), strict=True))
        flat = rng.choice(state.size, size=args.random, replace=False)
        idx |= {(int(k // state.shape[1]), int(k % state.shape[1])) for k in flat}
        idx_l = sorted(idx, key=lambda ij: C[ij[0]])
        print(f"accuracy: {len(idx_l)} cells ({args.random} random + every cell next to a "
              "class boundary) against scipy DOP853 rtol 1e-12 ...", flush=True)
        t = time.perf_counter()
        with Pool(os.cpu_count()) as pool:
            ref = pool.map(dop853_state, [(float(C[i]), float(TH[j])) for i, j in idx_l],
                           chunksize=8)
        wrong = excluded = 0
        for (i, j), (e, s) in zip(idx_l, ref, strict=True):
            if abs(e - 1.5) <= 1e-9:
                excluded += 1
            elif s != state[i, j]:
                wrong += 1
                print(f"  differs: c={C[i]:.6g} theta0={TH[j]:.12g} ref E={e:.12g} "
                      f"map state {state[i, j]} ref {s}")
        print(f"  cells whose verdict differs  : {wrong} (target 0); excluded within 1e-9 "
              f"of 3/2: {excluded}; {time.perf_counter() - t:.0f} s")

    if args.big:
        out = os.path.join(tempfile.mkdtemp(prefix="bigmap-"), "big.zarr")
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "tetherdyn", "map", "--ratio", "10",
                        "--c-points", "10000", "--theta0-points", "10000", "--quiet",
                        "--out", out], check=True)
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 2**20
        print(f"10,000 x 10,000 map to Zarr    : {time.perf_counter() - t:.0f} s, peak RSS "
              f"{rss:.2f} GiB (target < 2 GiB)")


if __name__ == "__main__":
    main()
