"""Multi-parameter sweeps: the local engine against an independent scipy reference, and
real Dask clusters (LocalCluster on loopback, real worker processes and real signals)."""

import json
import math
import os
import signal
import threading
import time

import numpy as np
import pytest
from conftest import chunks_done, records_written
from reference import reference_energy

import tetherdyn as td
from tetherdyn.maps.cluster import dask_client
from tetherdyn.maps.engines import SECONDS_PER_COST, plan_tasks
from tetherdyn.maps.inputs import make_sweep
from tetherdyn.maps.schema import VARIABLES

TH = np.linspace(-np.pi / 2, np.pi / 2, 36)
C = np.linspace(0.05, 0.75, 10)
RATIOS = [2.0, 10.0]
OMEGAS = [-0.1, 0.0, 0.2]


def same(a, b):
    for k in VARIABLES:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)


@pytest.fixture(scope="module")
def local():
    return td.sweep(TH, C, RATIOS, OMEGAS, chunks=(4, 16))


def test_sweep_dims_and_slices_against_reference(local):
    """Each (R, omega0) slice holds the map of that R and omega0: cells next to a class
    change (where a mix-up of slices shows) and random ones agree with scipy's DOP853."""
    assert local["state"].dims == ("ratio", "omega0", "c", "theta0")
    assert list(local["ratio"].values) == RATIOS
    assert list(local["omega0"].values) == OMEGAS
    rng = np.random.default_rng(3)
    checked = 0
    for i, r in enumerate(RATIOS):
        for j, w in enumerate(OMEGAS):
            sl = local.isel(ratio=i, omega0=j)
            state = sl["state"].values
            # rows with c~ >= 0.2 keep the reference short (tau_r = ln R / c~ <= 11.5)
            rows = np.nonzero(C >= 0.2)[0]
            edge = np.argwhere(state[rows, 1:] != state[rows, :-1])
            cells = [(rows[a], b) for a, b in edge[rng.permutation(len(edge))[:5]]]
            cells += [(int(rng.choice(rows)), int(rng.integers(TH.size))) for _ in range(3)]
            for ci, tj in cells:
                e, s, stopped = reference_energy(float(C[ci]), r, float(TH[tj]), w)
                if abs(e - 1.5) > 1e-9:  # the class is resolvable (maps' uncertain_tol)
                    assert state[ci, tj] == s, (r, w, C[ci], TH[tj], e)
                    checked += 1
                if not stopped and sl["energy"].values[ci, tj] < 2.05:
                    # the fast pass at step 0.05 is good to ~1e-4 (order 4), see test_maps
                    assert abs(sl["energy"].values[ci, tj] - e) < 1e-3
    assert checked >= 40
    scalar = td.sweep(TH, C, 5.0, [0.0, 0.1])
    assert scalar["state"].dims == ("omega0", "c", "theta0") and scalar.attrs["ratio"] == 5.0
    assert "omega0" not in scalar.attrs
    plain = td.retrieval_map(TH[:4], C[:2], 5.0)  # a map: the sweep with no leading dims
    assert plain["state"].dims == ("c", "theta0") and plain.attrs["omega0"] == 0.0


def test_tasks_group_chunks_by_cost():
    cs = np.linspace(0.00075, 0.75, 200)
    sw = make_sweep(TH, cs, [10.0], [0.0], chunks=(2, 18))
    items = list(sw.items())
    tasks = plan_tasks(sw, items, 0.3)

    def cost(item):  # estimated work, written out: cells x ln R / c~ (sweeps' docstring)
        _, _, _, rows, cols = item
        return len(TH[cols]) * float(np.sum(math.log(10.0) / cs[rows]))

    assert len(tasks) < len(items)  # never one task per chunk, let alone cell
    assert sorted(it[1:3] for t in tasks for it in t) == sorted(it[1:3] for it in items)
    loads = [sum(cost(it) for it in t) for t in tasks]
    assert loads == sorted(loads, reverse=True)
    for t, load in zip(tasks, loads, strict=True):
        # about task_seconds of work, unless a single chunk is heavier on its own
        assert len(t) == 1 or load * SECONDS_PER_COST <= 0.3 * (1 + 1e-12)
        assert len({it[2] for it in t}) == 1  # one column block per task


def test_a_small_job_gets_several_tasks_per_worker_thread():
    """Three maps of about 0.2 s each on two workers: tasks of TASK_SECONDS would be three,
    and the second worker would wait for the third (75 % at best). Smaller tasks, down to
    MIN_TASK_SECONDS, give each worker thread several; the chunks stay each in one task."""
    from tetherdyn.maps.engines import MIN_TASK_SECONDS, TASK_SECONDS, TASKS_PER_SLOT

    th = np.linspace(-1.5, 1.5, 300)
    sw = make_sweep(th, np.linspace(0.00075, 0.75, 300), [5.0, 10.0, 20.0], [0.0])
    items = list(sw.items())

    def load(task):
        return sum(sw.cost(it) for it in task) * SECONDS_PER_COST

    total = sum(load([it]) for it in items)
    assert 0.5 < total < 3 * TASK_SECONDS  # the case: fewer than four 0.3 s tasks
    one, two = plan_tasks(sw, items, slots=1), plan_tasks(sw, items, slots=2)
    assert len(two) > len(one) >= 3
    target = max(MIN_TASK_SECONDS, total / (TASKS_PER_SLOT * 2))
    assert all(len(t) == 1 or load(t) <= target * (1 + 1e-12) for t in two)
    assert sorted(it.key for t in two for it in t) == sorted(it.key for it in items)
    # a big job keeps TASK_SECONDS: its tasks are no smaller for more slots
    big = make_sweep(th, np.linspace(0.00075, 0.75, 300), list(np.linspace(2, 20, 12)),
                     [0.0])
    bitems = list(big.items())
    assert plan_tasks(big, bitems, slots=2) == plan_tasks(big, bitems, slots=1)


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0") as lc:  # any free port: no clash with 8787
        yield lc


@pytest.mark.slow  # 2-5 s; CI runs it in the slow suite (default suite <= 90 s)
def test_dask_equals_local_value_for_value(local, cluster, tmp_path):
    mem = td.sweep(TH, C, [2.0, 10.0], [-0.1, 0.0, 0.2], chunks=(4, 16),
                   scheduler=cluster.scheduler_address)
    same(mem, local)
    stored = td.sweep(TH, C, [2.0, 10.0], [-0.1, 0.0, 0.2], chunks=(4, 16),
                      scheduler=cluster.scheduler_address, out=tmp_path / "s.zarr")
    same(stored, local)
    assert stored.attrs["rechecked"] == local.attrs["rechecked"]


def test_a_map_on_dask_writes_its_netcdf_file(cluster, tmp_path, run_cli):
    """``map --scheduler ... --out map.nc``: the file is the local run's. An outside audit
    found it raised (xarray took a cluster-wide lock named by its in-memory target)."""
    import xarray as xr

    args = ("map", "--ratio", "5", "--c-points", "12", "--theta0-points", "10")
    run_cli(*args, "--out", tmp_path / "local.nc", check_rc=0)
    p = run_cli(*args, "--scheduler", cluster.scheduler_address, "--out", tmp_path / "d.nc")
    assert p.exit_code == 0, (p.stderr, p.exception)
    with xr.open_dataset(tmp_path / "local.nc") as a, xr.open_dataset(tmp_path / "d.nc") as b:
        for name in ("state", "energy", "amplitude"):
            np.testing.assert_array_equal(a[name].values, b[name].values)


#: 2 x 16 x 128 cells at small c~ in 128 chunks: long enough on two workers for a kill to
#: land mid-sweep (each chunk's Zarr writes take ~10 ms)
SLOW_GRID = dict(theta0=np.linspace(-np.pi / 2, np.pi / 2, 128),
                 c=np.linspace(0.002, 0.03, 16), ratio=[5.0, 10.0], omega0=0.0,
                 chunks=(1, 32))
N_CHUNKS = 2 * 16 * 4


@pytest.mark.slow  # 2-5 s; CI runs it in the slow suite (default suite <= 90 s)
def test_killed_worker_sweep_completes_identically(cluster, tmp_path):
    from distributed import Client

    ref = td.sweep(**SLOW_GRID)
    path = tmp_path / "k.zarr"
    with Client(cluster.scheduler_address) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def killer():
        deadline = time.time() + 120
        while records_written(path) < 4 and time.time() < deadline:
            time.sleep(0.02)
        os.kill(pids[0], signal.SIGKILL)
        killed.append(chunks_done(path))

    t = threading.Thread(target=killer)
    t.start()
    out = td.sweep(**SLOW_GRID, scheduler=cluster.scheduler_address, out=path)
    t.join()
    assert killed and killed[0] < N_CHUNKS  # killed mid-sweep
    same(out, ref)


@pytest.mark.slow  # ~8 s (a second process with its own LocalCluster); fast sibling below
def test_client_interrupt_then_resume(tmp_path, cluster, run_cli, popen_cli):
    """Ctrl-C of a real client process running its own LocalCluster (one worker process:
    the shutdown path is the same for any number): exit 130, whole chunks; resumed on Dask,
    the store equals the uninterrupted sweep."""
    args = ["--ratio", "5,10", "--c-range", "0.002", "0.03", "--c-points", "16",
            "--theta0-points", "128", "--chunks", "1", "64", "--quiet"]
    ref = tmp_path / "ref.nc"  # the uninterrupted sweep, in memory and written once
    run_cli("sweep", *args, "--out", ref, check_rc=0)
    path = tmp_path / "cut.zarr"
    proc = popen_cli("sweep", *args, "--workers", "1", "--out", path)
    deadline = time.time() + 120
    while records_written(path) < 4 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert 0 < chunks_done(path) < 2 * 16 * 2
    p = run_cli("sweep", *args, "--scheduler", cluster.scheduler_address, "--out", path,
                "--resume", "--json", check_rc=0)
    assert json.loads(p.stdout)["dims"] == ["ratio", "c", "theta0"]
    same(td.open_map(path), td.open_map(ref))


def test_unreachable_scheduler_fails_fast():
    t0 = time.time()  # a 0.1 s timeout: the same refusal as 0.5 s, the wait is all it costs
    with pytest.raises(ValueError, match=r"cannot reach .* within 0\.1 s"):
        with dask_client("tcp://127.0.0.1:1", timeout=0.1):
            pass
    assert time.time() - t0 < 10


@pytest.mark.slow
def test_unreachable_scheduler_cli(tmp_path, run_cli):
    """The command's own 5 s timeout (the fast check above uses 0.1 s)."""
    out = tmp_path / "x.zarr"
    t0 = time.time()
    p = run_cli("sweep", "--c-points", "4", "--theta0-points", "4", "--scheduler",
                "tcp://127.0.0.1:1", "--out", out, "--quiet")
    assert p.exit_code == 2 and p.stderr.startswith("error:") and "cannot reach" in p.stderr
    assert time.time() - t0 < 30 and not out.exists()


@pytest.mark.slow  # ~2 s: a second LocalCluster run (the Dask map to NetCDF stays fast)
def test_interrupted_store_resumes_on_dask_identically(cluster, tmp_path):
    """The fast sibling of test_client_interrupt_then_resume (slow): a sweep to Zarr stopped
    by KeyboardInterrupt (Ctrl-C's exception, raised here from the progress callback after 5
    chunks) leaves whole chunks; resumed on the Dask cluster it equals the uninterrupted
    local sweep value for value."""
    grid = dict(theta0=TH[::3], c=C[3:], ratio=RATIOS, omega0=0.1, chunks=(2, 4))
    ref = td.sweep(**grid)  # 2 x 4 x 3 = 24 chunks
    path = tmp_path / "cut.zarr"

    def stop_after_five(done, total):
        if done >= 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        td.sweep(**grid, threads=1, out=path, progress=stop_after_five)
    assert 0 < chunks_done(path) < 24
    with pytest.raises(ValueError, match="incomplete"):
        td.open_map(path)
    resumed = td.sweep(**grid, out=path, resume=True, scheduler=cluster.scheduler_address)
    same(resumed, ref)
    same(td.open_map(path), ref)
