"""Speed and accuracy of the whole map path: engine, CLI to .zarr and .nc, boundaries.

Prints its figures; every ratio is against a baseline measured in the same run.

    python benchmarks/map_speed.py            # everything but --big (~10-20 min)
    python benchmarks/map_speed.py --quick    # no accuracy check
    python benchmarks/map_speed.py --big      # also the 10,000 x 10,000 Zarr map, peak RSS

The work: R = 10, c~ = linspace(0.00075, 0.75, 1000), theta0 = linspace(-pi/2, pi/2, 1000),
omega0 = 0.

- compile: the kernels compiled from scratch (NUMBA_CACHE_DIR pointed at an empty folder);
- the in-memory map (best and median of 3);
- what users run: ``tetherdyn map ... --out map.zarr`` and ``--out map.nc`` in a fresh
  process (the ``seconds`` it reports, and the process's wall time), each against the
  in-memory map;
- ``boundaries`` of that map to 1e-10 rad, against the map's own time;
- baseline: scipy solve_ivp RK45 (rtol 1e-8, atol 1e-10, as a user would write it): its
  cost per unit tau on a stratified sample (3 cells at random on each of 40 c~ rows), scaled
  by the grid's total reel-in time, for 3 seeds (mean and spread); the throughput ratio of
  the in-memory map and of the CLI to Zarr;
- trajectories/s, right-hand-side evaluations/s and the share of the floating-point peak;
- accuracy: verdicts against scipy DOP853 (rtol 1e-12, atol 1e-13) on 2000 random cells and
  on every cell next to a class boundary, ignoring cells whose reference E is within 1e-9
  of 3/2.
"""

from __future__ import annotations

import argparse
import json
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
#: Targets of the CLI against the in-memory map (issue 11).
TARGET = {"zarr": 1.2, "nc": 1.4}


#: Stratified baseline: rows of the grid sampled, cells per row, seeds.
BASE_ROWS, BASE_PER_ROW, BASE_SEEDS = 40, 3, (1, 2, 3)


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


def main() -> None:  # noqa: PLR0915 (a benchmark: its measurements in print order)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the accuracy check")
    ap.add_argument("--big", action="store_true", help="also the 10,000^2 streamed map")
    ap.add_argument("--random", type=int, default=2000, help="random cells for accuracy")
    args = ap.parse_args()

    cache = tempfile.mkdtemp(prefix="numba-cold-")
    os.environ["NUMBA_CACHE_DIR"] = cache
    t0 = time.perf_counter()
    from tetherdyn.maps import api as maps
    from tetherdyn.maps.block import warm_up

    compile_s = warm_up()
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

    tmp = tempfile.mkdtemp(prefix="mapspeed-")
    grid = ["--ratio", "10", "--c-range", str(C[0]), str(C[-1]), "--c-points", str(C.size),
            "--theta0-points", str(TH.size), "--quiet", "--json"]
    cli = {}
    for suffix in ("zarr", "nc"):
        runs = []
        for k in range(2):
            out = os.path.join(tmp, f"map{k}.{suffix}")
            t = time.perf_counter()
            res = subprocess.run([sys.executable, "-m", "tetherdyn", "map", *grid, "--out",
                                  out], check=True, capture_output=True, text=True)
            runs.append((json.loads(res.stdout)["seconds"], time.perf_counter() - t))
        best = min(runs)
        cli[suffix] = best[0]
        print(f"tetherdyn map --out map.{suffix:<5}: {best[0]:.2f} s reported "
              f"({best[0] / wall:.2f} x in-memory; target {TARGET[suffix]} x), process "
              f"{best[1]:.2f} s with start-up")

    from tetherdyn.maps.boundary import boundaries

    t = time.perf_counter()
    table = boundaries(ds, tol=1e-10)
    tb = time.perf_counter() - t
    over = int((table["error"] > 1e-10).sum())
    print(f"boundaries to 1e-10 rad        : {len(table)} crossings in {tb:.2f} s "
          f"({tb / wall:.1f} x the map; target 2 x); by method "
          f"{dict(table['method'].value_counts())}; error estimate > 1e-10 for {over} "
          f"(largest {table['error'].max():.1e} rad)")

    total_tau = TH.size * float(np.sum(np.log(R) / C))
    ratios, ratios_cli = [], []
    t = time.perf_counter()
    for seed in BASE_SEEDS:
        rng = np.random.default_rng(seed)
        rows = np.linspace(0, C.size - 1, BASE_ROWS).round().astype(int)
        sample = [(float(C[i]), float(TH[rng.integers(TH.size)]))
                  for i in rows for _ in range(BASE_PER_ROW)]
        cost = sum(rk45_cell(x) for x in sample)
        per_tau = cost / sum(math.log(R) / c for c, _ in sample)
        ratios.append(total_tau * per_tau / wall)
        ratios_cli.append(total_tau * per_tau / cli["zarr"])
    r, rc = np.array(ratios), np.array(ratios_cli)
    print(f"scipy RK45 baseline (stratified: {BASE_ROWS} rows x {BASE_PER_ROW} cells, "
          f"{len(BASE_SEEDS)} seeds, {time.perf_counter() - t:.0f} s):")
    print(f"  the grid would take          : {total_tau * per_tau / 3600:.1f} h on one core")
    print(f"  in-memory map                : {r.mean():,.0f} x (seeds {r.min():,.0f} .. "
          f"{r.max():,.0f})")
    print(f"  CLI map to Zarr              : {rc.mean():,.0f} x (seeds {rc.min():,.0f} .. "
          f"{rc.max():,.0f}; target >= 50,000 x)")
    rng = np.random.default_rng(2024)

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
        res = subprocess.run([sys.executable, "-m", "tetherdyn", "map", "--ratio", "10",
                              "--c-points", "10000", "--theta0-points", "10000", "--quiet",
                              "--json", "--out", out], check=True, capture_output=True,
                             text=True)
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 2**20
        sec = json.loads(res.stdout)["seconds"]
        rate = 1e8 / sec
        print(f"10,000 x 10,000 map to Zarr    : {sec:.0f} s reported, "
              f"{time.perf_counter() - t:.0f} s process, {rate:,.0f} cells/s "
              f"(in-memory 10^6 map: {cells / wall:,.0f} cells/s), peak RSS {rss:.2f} GiB "
              "(target < 1 GiB)")


if __name__ == "__main__":
    main()
