"""Issue 30's last crash-list cases and item 13's printing, each with a real fault: a
store whose metadata holds a forged line and terminal escapes, an external Dask scheduler
whose workers die, a full tmpfs under a 3-D sweep, ``--resume``'s ``seconds``, the planar
warm-up's hold."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_one_error_line
from test_store_safety import fill, small_disk  # noqa: F401 (small_disk: a real tmpfs)

import tetherdyn

#: The folder of the tetherdyn this process tests (site-packages after the README's
#: install): real processes started from it share its numba cache, where a path into
#: the checkout would compile every kernel a second time into a cache of its own.
SRC = str(Path(tetherdyn.__file__).resolve().parents[1])


def test_text_read_from_a_store_is_printed_as_one_line_without_escapes(run_cli, tmp_path):
    """A store's layout attribute holding a newline and ANSI escapes: ``--resume`` names
    it in one ``error:`` line, the control characters written as escapes."""
    store = tmp_path / "m.zarr"
    args = ("map", "--c-points", "6", "--theta0-points", "5", "--quiet", "--out", store)
    run_cli(*args, check_rc=0)
    meta = json.loads((store / "zarr.json").read_text())
    meta["attributes"]["tetherdyn_store"] = "7\nerror: forged\x1b[2J\x1b[31m"
    (store / "zarr.json").write_text(json.dumps(meta))
    r = run_cli(*args, "--resume")
    assert_one_error_line(r, "store layout 7\\nerror: forged\\x1b[2J\\x1b[31m")
    assert "\x1b" not in r.stderr


def test_the_kernel_warm_up_does_not_run_the_users_hold(monkeypatch):
    """Issue 30.17: ``map --criterion sign-change --hold 1e7`` spent 82 s in the warm-up
    (before the lock, deaf to Ctrl-C), which ran a two-cell map with the user's hold. Now it
    runs the same kernels (the user's law, criterion and stop) on two cells with a hold of
    WARM_UP_HOLD: every map and reference cell it flies is recorded here (each still flown)."""
    from tetherdyn.maps import block
    from tetherdyn.maps.inputs import make_spec

    flown = []

    def recorded(name):
        real = getattr(block, name)

        def run(spec, *args):
            flown.append((name, spec))
            return real(spec, *args)
        return run

    for name in ("compute_block", "reference"):
        monkeypatch.setattr(block, name, recorded(name))
    user = make_spec(np.linspace(0.1, 0.4, 7), [0.3, 0.5], 10.0, law="uniform",
                     criterion="sign-change", hold=1e7, stop_ramp=0.4)
    block.load_kernels(user)
    assert [name for name, _ in flown] == ["compute_block", "reference"]
    for _, spec in flown:
        assert spec.hold == block.WARM_UP_HOLD < user.hold
        assert spec.theta0.size * spec.c.size == 2
        assert (spec.law, spec.criterion, spec.stop_ramp) == (user.law, user.criterion, 0.4)


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow  # a real scheduler and workers, one killed (~40 s)
def test_an_external_cluster_whose_workers_die_is_one_line_and_keeps_its_chunks(tmp_path):
    """Crash list: an external scheduler whose workers all die gave FutureCancelledError.
    Now: one ``error:`` line, exit 2, the finished chunks kept; ``--resume`` with a new
    worker completes the store, equal to the sweep computed here."""
    from conftest import chunks_done, records_written

    import tetherdyn as td

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    started: list[subprocess.Popen] = []

    def start(*argv) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, *argv], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        started.append(proc)
        return proc

    def worker() -> subprocess.Popen:  # one process, one thread, no nanny to restart it
        return start("-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                     "--no-nanny", "--no-dashboard")

    store = tmp_path / "s.zarr"
    grid = ("--ratio", "2:40:20", "--c-points", "100", "--theta0-points", "200")
    run = [sys.executable, "-m", "tetherdyn", "sweep", "--scheduler", address, *grid,
           "--quiet", "--out", str(store)]
    try:
        start("-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port",
              str(port), "--no-dashboard")
        first = worker()
        sweep = subprocess.Popen(run, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True)
        started.append(sweep)
        deadline = time.monotonic() + 120
        while records_written(store) < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert records_written(store) >= 1, "no chunk finished"
        first.send_signal(signal.SIGKILL)  # the cluster's only worker dies
        _, err = sweep.communicate(timeout=300)
        lines = err.strip().splitlines()
        assert sweep.returncode == 2 and len(lines) == 1, err
        assert lines[0].startswith("error: the Dask cluster lost the work after"), err
        kept = chunks_done(store)
        assert kept >= 1
        worker()
        again = subprocess.run([*run, "--resume"], env=env, capture_output=True, text=True,
                               timeout=300)
        assert again.returncode == 0, again.stderr
    finally:
        for proc in started:
            if proc.poll() is None:
                proc.kill()
                proc.wait(30)
    got = td.open_map(store)
    want = td.sweep(got["theta0"].values, got["c"].values, got["ratio"].values)
    assert np.array_equal(got["state"].values, want["state"].values)
    assert np.array_equal(got["energy"].values, want["energy"].values)


@pytest.mark.parametrize("command", [
    ("map", "--c-points", "40", "--theta0-points", "30"),
    ("sweep", "--phi0", "1deg", "--ratio", "4,10", "--c-points", "6", "--theta0-points", "5"),
])
def test_resume_keeps_the_seconds_of_computing(run_cli, tmp_path, command):
    """Crash list: after ``--resume`` the ``seconds`` attribute held the verification time.
    A complete store resumed keeps the seconds its computing took (planar and 3-D)."""
    import tetherdyn as td

    store = tmp_path / "s.zarr"
    run_cli(*command, "--quiet", "--out", store, check_rc=0)
    seconds = td.open_map(store).attrs["seconds"]
    assert seconds > 0
    run_cli(*command, "--quiet", "--out", store, "--resume", check_rc=0)
    # (the checks of the resumed run, the old value, took ~0.1 of it)
    assert td.open_map(store).attrs["seconds"] == pytest.approx(seconds, abs=0.01 * seconds)


@pytest.mark.slow  # five 3-D sweeps (~10 s)
def test_a_full_disk_under_a_3d_sweep_names_the_store(run_cli, small_disk):  # noqa: F811
    """Crash list: a full disk during a 3-D sweep gave ``No space left on device`` with no
    path. Now the line names the store and what is left: nothing (the template did not
    fit), or the store kept for ``--resume`` (a slice did not), which then completes it
    equal to a sweep computed elsewhere."""
    import tetherdyn as td

    store = small_disk / "s3.zarr"
    args = ("sweep", "--phi0", "1deg", "--c-points", "8", "--theta0-points", "8",
            "--ratio", "2:20:20", "--quiet")
    fill(small_disk, 60 * 1024)
    r = run_cli(*args, "--out", store)
    assert_one_error_line(r, f"No space left on device while creating {str(store)!r}; "
                             "nothing was written")
    assert sorted(os.listdir(small_disk)) == ["fill"]
    (small_disk / "fill").unlink()
    fill(small_disk, 200 * 1024)
    r = run_cli(*args, "--out", store)
    assert_one_error_line(r, f"No space left on device while writing {str(store)!r}; the "
                             "store is kept")
    (small_disk / "fill").unlink()
    run_cli(*args, "--out", store, "--resume", check_rc=0)
    run_cli(*args, "--out", small_disk.parent / "whole.zarr", check_rc=0)
    got, want = td.open_map(store), td.open_map(small_disk.parent / "whole.zarr")
    for name in ("state", "energy", "phi_end"):
        assert np.array_equal(got[name].values, want[name].values), name
