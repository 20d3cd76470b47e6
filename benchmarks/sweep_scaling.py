"""Scaling of sweeps on Dask distributed (issue: sweeps beyond one machine).

    python benchmarks/sweep_scaling.py [--points 400]

Prints, all measured in this run:

- per-task overhead: many near-empty tasks through a 2-worker LocalCluster, seconds per task;
- throughput of the same sweep (R = 5, 10, 20; c~ = linspace(0.00075, 0.75, N);
  theta0 = linspace(-pi/2, pi/2, N); written to Zarr by the workers) on 1 and 2 worker
  processes, and the efficiency per added worker (T1 / T2 / 2; target >= 85 %);
- the local engine (2 threads) on the same sweep, for reference.

Cluster start-up and kernel warm-up are excluded: each client first runs a small sweep.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=400)
    args = ap.parse_args()

    from tetherdyn.maps import api
    from tetherdyn.maps.cluster import dask_client
    from tetherdyn.maps.engines import DaskEngine, plan_tasks
    from tetherdyn.maps.inputs import make_sweep
    from tetherdyn.maps.sinks import MemorySink

    n = args.points
    th = np.linspace(-math.pi / 2, math.pi / 2, n)
    c = np.linspace(0.75 / 1000, 0.75, n)
    sw = make_sweep(th, c, [5.0, 10.0, 20.0], 0.0)
    small = make_sweep(th[:16], c[-8:], [5.0], 0.0)
    tmp = tempfile.mkdtemp(prefix="sweep-bench-")
    cells = int(np.prod(sw.shape))
    tasks = plan_tasks(sw, list(sw.items()), slots=2)
    print(f"sweep: {sw.shape} = {cells:,} cells, {len(list(sw.items()))} chunks in "
          f"{len(tasks)} tasks")

    api.write_map(small, os.path.join(tmp, "warm0.zarr"), threads=2)  # kernels loaded
    t = time.perf_counter()
    api.write_map(sw, os.path.join(tmp, "local.zarr"), threads=2)
    local = time.perf_counter() - t
    print(f"local engine, 2 threads       : {local:.2f} s ({cells / local:,.0f} cells/s)")

    times = {}
    for workers in (1, 2):
        with dask_client(workers=workers) as client:
            api.write_map(small, os.path.join(tmp, f"warm{workers}.zarr"), client=client)
            t = time.perf_counter()
            api.write_map(sw, os.path.join(tmp, f"dask{workers}.zarr"), client=client)
            times[workers] = time.perf_counter() - t
            print(f"dask, {workers} worker process(es)  : {times[workers]:.2f} s "
                  f"({cells / times[workers]:,.0f} cells/s)")
            if workers == 2:
                tiny = make_sweep(th[:2], c[-1:], list(np.linspace(2, 20, 200)), 0.0,
                                  chunks=(1, 2))
                todo = list(tiny.items())
                t = time.perf_counter()
                sink = MemorySink()
                sink.open(tiny)
                DaskEngine(client, task_seconds=0.0).run(tiny, todo, sink)
                per_task = (time.perf_counter() - t) / len(todo)
                print(f"per-task overhead (2 workers) : {1e3 * per_task:.2f} ms per task "
                      f"({len(todo)} near-empty tasks)")
    eff = times[1] / times[2] / 2
    print(f"speed-up 1 -> 2 workers       : {times[1] / times[2]:.2f} x, efficiency per "
          f"added worker {100 * eff:.0f} % (target >= 85 %)")
    a = api.open_map(os.path.join(tmp, "local.zarr"))
    b = api.open_map(os.path.join(tmp, "dask2.zarr"))
    same = all(np.array_equal(a[k].values, b[k].values, equal_nan=True)
               for k in ("energy", "state", "amplitude", "tumbled", "uncertain"))
    print(f"dask result equals local      : {same}")


if __name__ == "__main__":
    main()
