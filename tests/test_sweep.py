"""Multi-parameter sweeps: the local engine against the 2-D maps, and real Dask clusters
(LocalCluster on loopback, real worker processes and real signals)."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import zarr

import tetherdyn as td
from tetherdyn import maps
from tetherdyn.sweeps import make_sweep, plan_tasks

TH = np.linspace(-np.pi / 2, np.pi / 2, 36)
C = np.linspace(0.05, 0.75, 10)


def same(a, b):
    for k in maps.VARIABLES:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)


@pytest.fixture(scope="module")
def local():
    return td.sweep(TH, C, [2.0, 10.0], [-0.1, 0.0, 0.2], chunks=(4, 16))


def test_sweep_dims_and_2d_special_case(local):
    assert local["state"].dims == ("ratio", "omega0", "c", "theta0")
    assert list(local["ratio"].values) == [2.0, 10.0]
    for i, r in enumerate([2.0, 10.0]):
        for j, w in enumerate([-0.1, 0.0, 0.2]):
            same(local.isel(ratio=i, omega0=j), td.retrieval_map(TH, C, r, w))
    scalar = td.sweep(TH, C, 5.0, [0.0, 0.1])
    assert scalar["state"].dims == ("omega0", "c", "theta0") and scalar.attrs["ratio"] == 5.0
    assert "omega0" not in scalar.attrs


def test_tasks_group_chunks_by_cost():
    sw = make_sweep(TH, np.linspace(0.00075, 0.75, 200), [10.0], [0.0], chunks=(2, 18))
    tasks = plan_tasks(sw, list(sw.items()), 0.3)
    assert len(tasks) < len(list(sw.items()))  # never one task per chunk, let alone cell
    assert sum(len(t) for t in tasks) == len(list(sw.items()))
    costs = [sum(sw.cost(it) for it in t) for t in tasks]
    assert costs == sorted(costs, reverse=True)


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as lc:
        yield lc


def test_dask_equals_local_value_for_value(local, cluster, tmp_path):
    mem = td.sweep(TH, C, [2.0, 10.0], [-0.1, 0.0, 0.2], chunks=(4, 16),
                   scheduler=cluster.scheduler_address)
    same(mem, local)
    stored = td.sweep(TH, C, [2.0, 10.0], [-0.1, 0.0, 0.2], chunks=(4, 16),
                      scheduler=cluster.scheduler_address, out=tmp_path / "s.zarr")
    same(stored, local)
    assert stored.attrs["rechecked"] == local.attrs["rechecked"]


SLOW_GRID = dict(theta0=np.linspace(-np.pi / 2, np.pi / 2, 256),
                 c=np.linspace(0.002, 0.03, 40), ratio=[5.0, 10.0], omega0=0.0,
                 chunks=(1, 64))


def _done(path):
    try:
        return int(zarr.open_group(str(path), mode="r")["chunk_stats"][..., 0].sum())
    except Exception:
        return 0


def test_killed_worker_sweep_completes_identically(cluster, tmp_path):
    from distributed import Client

    ref = td.sweep(**SLOW_GRID)
    path = tmp_path / "k.zarr"
    with Client(cluster.scheduler_address) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def killer():
        deadline = time.time() + 120
        while _done(path) < 4 and time.time() < deadline:
            time.sleep(0.02)
        os.kill(pids[0], signal.SIGKILL)
        killed.append(_done(path))

    t = threading.Thread(target=killer)
    t.start()
    out = td.sweep(**SLOW_GRID, scheduler=cluster.scheduler_address, out=path)
    t.join()
    assert killed and killed[0] < 2 * 40 * 4  # killed mid-sweep
    same(out, ref)


def test_client_interrupt_then_resume(tmp_path):
    args = ["--ratio", "5,10", "--c-range", "0.002", "0.03", "--c-points", "40",
            "--theta0-points", "256", "--chunks", "1", "64", "--quiet"]
    ref = tmp_path / "ref.zarr"
    p = subprocess.run([sys.executable, "-m", "tetherdyn", "sweep", *args, "--out", str(ref)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    path = tmp_path / "cut.zarr"
    proc = subprocess.Popen([sys.executable, "-m", "tetherdyn", "sweep", *args, "--workers",
                             "2", "--out", str(path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while _done(path) < 4 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert 0 < _done(path) < 2 * 40 * 4
    p = subprocess.run([sys.executable, "-m", "tetherdyn", "sweep", *args, "--workers", "2",
                        "--out", str(path), "--resume", "--json"], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["dims"] == ["ratio", "c", "theta0"]
    same(td.open_map(path), td.open_map(ref))


@pytest.mark.parametrize(("address", "needle"), [("tcp://127.0.0.1:1", "cannot reach"),
                                                 ("nonsense::", "malformed"),
                                                 ("tcp://127.0.0.1:port", "malformed")])
def test_bad_scheduler(tmp_path, address, needle):
    out = tmp_path / "x.zarr"
    t0 = time.time()
    p = subprocess.run([sys.executable, "-m", "tetherdyn", "sweep", "--c-points", "4",
                        "--theta0-points", "4", "--scheduler", address, "--out", str(out),
                        "--quiet"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stderr.startswith("error:") and needle in p.stderr, p.stderr
    assert time.time() - t0 < 30 and not out.exists()


@pytest.mark.parametrize(("args", "needle"), [
    (["--ratio", "1:2"], "A:B:N"), (["--ratio", "2,x"], "not a number"),
    (["--omega0", "0:1:0"], "points"), (["--ratio", "2,2"], "distinct"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "not both")])
def test_sweep_cli_errors(tmp_path, args, needle):
    p = subprocess.run([sys.executable, "-m", "tetherdyn", "sweep", "--c-points", "4",
                        "--theta0-points", "4", *args, "--out", str(tmp_path / "x.zarr"),
                        "--quiet"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and needle in p.stderr, p.stderr
    assert list(tmp_path.iterdir()) == []
