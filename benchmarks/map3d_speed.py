"""Speed of the fast 3-D map against the adaptive path it replaces, measured in one run.

    python benchmarks/map3d_speed.py              # ~30-60 s here
    python benchmarks/map3d_speed.py --phi0 0.1

The work: R = 10, c~ = linspace(0.00075, 0.75, 1000), theta0 = linspace(-pi/2, pi/2, 1000),
phi0 = 1 deg (issue 28's case; ``--phi0``), from rest, the default hold (20 pi, ended at
the first passage).

- fast: ``spatial_map(..., method="fast")`` on the whole 10^6-cell grid (fast pass and
  accuracy pass), best of ``--repeat`` after one warm-up on a tiny map, each run followed by
  one of the old path (interleaved: the machine is shared, its load drifts);
- old: the path before the fast pass (``method="dop853"``: the compiled adaptive DOP853 of
  :func:`tetherdyn.numerics.spatial.cell` on every cell, rtol 1e-10, in parallel) on ``--sample``
  cells drawn uniformly from the grid (seeded), whose cells/s estimates the whole grid's
  (cell costs vary 1000-fold with c~, so a sample of rows would be biased); the ratio is
  fast cells/s over old cells/s;
- agreement: on the sampled cells, the verdict kinds (oscillating / spinning /
  undetermined) of the two paths, and the largest E3 difference of the oscillating cells;
- engine: the fast map runs on the shared map engine (chunks on the local engine's threads,
  :mod:`tetherdyn.maps.models`); its baseline in the same run, interleaved, is the
  whole-grid driver it replaced (``compute_spatial_map``: every row in one parallel numba
  call), with the CPU seconds of both and whether their maps are identical;
- the (theta0, phi0) map at c~ = 0.3 (1000 x 1000, phi0 in [0, 89 deg]: +-pi/2 at rest is
  the orbit normal, refused).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from tetherdyn.maps.spatial import compute_spatial_map, phi_map, spatial_map
from tetherdyn.maps.spatial_inputs import check_spatial_map

R = 10.0
C = np.linspace(0.00075, 0.75, 1000)
TH = np.linspace(-math.pi / 2, math.pi / 2, 1000)
KIND = np.array([0, 1, 1, 3])


#: Issue 28's target for the 10^6-cell map at phi0 = 1 deg (s, 2 quiet cores).
TARGET_SECONDS = 3.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phi0", default="1deg", help="rad, or e.g. 1deg (issue 28: 1 deg)")
    ap.add_argument("--sample", type=int, default=10000, help="old path: cells sampled")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    phi0 = (math.radians(float(a.phi0[:-3])) if a.phi0.endswith("deg") else float(a.phi0))
    spatial_map([0.1, 0.2], [0.3], R, phi0)  # load the compiled kernels
    spatial_map([0.1, 0.2], [0.3], R, phi0, method="dop853")
    phi_map([0.1, 0.2], [0.0, 0.1], 0.3, R)
    from tetherdyn.maps.spatial_engine import (
        DOP_ATOL,
        DOP_RTOL,
        RunSettings,
        _reference,
        law_rows,
    )

    pick = np.random.default_rng(1).choice(C.size * TH.size, a.sample, replace=False)
    i, j = np.divmod(pick, TH.size)
    code, lawp = law_rows(C[i], R, "exponential", 0.0)
    walls, old_walls, grid_walls, cpu, grid_cpu = [], [], [], [], []
    inp = check_spatial_map(TH, C, R, phi0)
    for _ in range(a.repeat):  # interleaved, so that both see the same load
        t0, c0 = time.perf_counter(), time.process_time()
        ds = spatial_map(TH, C, R, phi0)
        walls.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        t0, c0 = time.perf_counter(), time.process_time()
        whole = compute_spatial_map(inp)
        grid_walls.append(time.perf_counter() - t0)
        grid_cpu.append(time.process_time() - c0)
        t0 = time.perf_counter()
        old = _reference(TH[j], np.full(a.sample, phi0), np.arange(a.sample), lawp,
                         RunSettings(code, 0.0, 0.0, ds.attrs["hold"]), DOP_RTOL, DOP_ATOL)
        old_walls.append(time.perf_counter() - t0)
    fast_rate = TH.size * C.size / min(walls)
    counts = np.bincount(ds.state.values.ravel(), minlength=4)
    print(f"fast 3-D map, {C.size} x {TH.size} cells, R = {R:g}, phi0 = {phi0:.4g} rad:")
    print(f"  wall {min(walls):.2f} s (best of {a.repeat}; all: "
          f"{', '.join(f'{w:.2f}' for w in walls)}), {fast_rate:,.0f} cells/s; "
          f"issue 28's target at 1 deg: <= {TARGET_SECONDS:g} s "
          f"({'met' if min(walls) <= TARGET_SECONDS else 'not met'}; load average "
          f"{os.getloadavg()[0]:.2f})")
    print(f"  states (osc, pro, retro, undetermined): {counts.tolist()}; undetermined "
          f"{100 * counts[3] / counts.sum():.2f} %")
    print(f"  accuracy pass: refined {ds.attrs['refined']}, reference {ds.attrs['rechecked']}, "
          f"changed {ds.attrs['changed']}, uncertain {int(ds.uncertain.sum())}; "
          f"{ds.attrs['evaluations'] / ds.state.size:.0f} evaluations per cell")
    same = all(np.array_equal(ds[k].values, whole[k].values, equal_nan=True)
               for k in ("energy", "state", "amplitude", "tumbled", "uncertain", "phi_end"))
    print(f"  engine vs the whole-grid driver (same run, interleaved): wall {min(walls):.2f} "
          f"vs {min(grid_walls):.2f} s (ratio {min(walls) / min(grid_walls):.2f}), CPU "
          f"{min(cpu):.2f} vs {min(grid_cpu):.2f} s; maps identical: {same}")
    old_rate = a.sample / min(old_walls)
    print(f"old path (adaptive DOP853, rtol 1e-10) on {a.sample} random cells: "
          f"{min(old_walls):.2f} s (best of {a.repeat}; all: "
          f"{', '.join(f'{w:.2f}' for w in old_walls)}), {old_rate:,.0f} cells/s "
          f"(10^6 cells: ~{1e6 / old_rate:.0f} s)")
    pairs = [TH.size * C.size / w / (a.sample / o) for w, o in zip(walls, old_walls,
                                                                   strict=True)]
    print(f"  ratio fast / old: {fast_rate / old_rate:.1f} (best over best; run by run: "
          f"{', '.join(f'{r:.1f}' for r in pairs)})")
    kf, ko = KIND[ds.state.values[i, j]], KIND[old["state"]]
    osc = (kf == 0) & (ko == 0)
    de = np.abs(ds.energy.values[i, j] - old["energy"])[osc]
    print(f"  agreement on those cells: {int(np.sum(kf != ko))} of {kf.size} verdict kinds "
          f"differ; {int(osc.sum())} oscillating cells' E3 differ by at most "
          f"{de.max() if de.size else float('nan'):.2e}")

    t0 = time.perf_counter()
    pm = phi_map(TH, np.linspace(0.0, math.radians(89.0), 1000), 0.3, R)  # short of the normal
    w = time.perf_counter() - t0
    pc = np.bincount(pm.state.values.ravel(), minlength=4)
    print(f"(theta0, phi0) map at c~ = 0.3, 1000 x 1000: {w:.2f} s, {1e6 / w:,.0f} cells/s; "
          f"states {pc.tolist()}, undetermined {100 * pc[3] / pc.sum():.3f} %")


if __name__ == "__main__":
    main()
