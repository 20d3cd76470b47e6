"""One writer per 3-D output, and the planar output rules for the 3-D writers (issue 14).

Every map writer goes through :func:`tetherdyn.maps.outputs.claim`: the 3-D map
(``map --phi0``), the (theta0, phi0) map (``map --axes theta0,phi0``) and the 3-D sweep
(``sweep --phi0``) as the planar map. Checked here:

- a second real process writing the same 3-D output while the first computes it is refused
  (exit 2, one ``error:`` line naming the first's pid) and the first's file ends complete;
  the first is held at a gate (a file the test creates) once it holds the lock, so the
  second always meets a live writer: no race, whatever the machine's load;
- an existing output is kept without --force (bytes and mtime), replaced with it, and a
  folder tetherdyn did not write is never replaced;
- what a killed run leaves beside the output (a stale lock, a temporary store or file, a
  store moved aside by a swap cut short) neither blocks the next run nor is taken for the
  output, and that run cleans it up.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from conftest import SUBPROCESS_TIMEOUT, assert_one_error_line

from tetherdyn.files import atomic as io
from tetherdyn.files import locks
from tetherdyn.maps.schema import VARIABLES_3D
from tetherdyn.maps.spatial_sweep import sweep

#: the variables of every 3-D map file
VARIABLES = set(VARIABLES_3D)
#: a 3-D map at phi0 = 1 deg (c x theta0 = 4 x 5) and a (theta0, phi0) map at c~ = 0.3
#: (phi0 x theta0 = 3 x 5): small, since the gate, not the size, keeps the writer running
MAP3D = ["map", "--ratio", "10", "--phi0", "1deg", "--c-points", "4", "--theta0-points", "5",
         "--quiet"]
PHIMAP = ["map", "--axes", "theta0,phi0", "--c", "0.3", "--ratio", "10", "--phi0-range",
          "0", "10deg", "--phi0-points", "3", "--theta0-points", "5", "--quiet"]
SWEEP3D = ["sweep", "--ratio", "10", "--phi0", "0,1deg", "--c-points", "2",
           "--theta0-points", "5", "--quiet"]
#: seconds the test waits for a child to reach its gate (its start-up takes ~2 s, more on
#: a loaded machine)
GATE_TIMEOUT = 120.0

#: A child that runs the CLI with a gate: "gate" holds the map's computation (its lock
#: taken, its kernels loaded) until the file GO exists, creating READY there; "swap"
#: creates READY and SIGKILLs itself when its finished temporary store is about to be
#: moved into place.
CHILD = r"""
import os, signal, sys, time
from tetherdyn.cli import cli
from tetherdyn.files import atomic
from tetherdyn.maps import spatial, spatial_engine
mode, ready, go, args = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
def gated(compute):
    def held(*a, **k):
        open(ready, "w").close()
        deadline = time.time() + 120
        while not os.path.exists(go) and time.time() < deadline:
            time.sleep(0.01)
        return compute(*a, **k)
    return held
if mode == "gate":
    spatial.compute_grid = gated(spatial.compute_grid)
    spatial_engine.compute_block = gated(spatial_engine.compute_block)
if mode == "swap":
    def replace_dir(new, dest):
        open(ready, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    atomic.replace_dir = replace_dir
cli(args)
"""


def start_child(mode: str, args: list[str], tmp: Path) -> tuple[subprocess.Popen, Path, Path]:
    """The child (:data:`CHILD`) running ``tetherdyn ARGS``; its READY and GO files."""
    ready, go = tmp / f"ready-{mode}", tmp / f"go-{mode}"
    proc = subprocess.Popen([sys.executable, "-c", CHILD, mode, str(ready), str(go), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, ready, go


def wait_for(proc: subprocess.Popen, path: Path, ready: Path) -> None:
    """Until ``path`` exists; fails at once if the child reaches its gate (READY) or ends
    without it."""
    deadline = time.time() + GATE_TIMEOUT
    while not path.exists() and not ready.exists() and proc.poll() is None \
            and time.time() < deadline:
        time.sleep(0.02)
    if not path.exists():
        proc.kill()
        raise AssertionError(f"no {path.name} while the child runs: {proc.communicate()}")


def leftovers(out: Path) -> list[str]:
    """Everything beside ``out`` but ``out`` itself."""
    return sorted(q.name for q in out.parent.iterdir() if q.name != out.name)


def open_any(out: Path) -> xr.Dataset:
    if out.suffix == ".nc":
        with xr.open_dataset(out, engine=io.NETCDF_ENGINE) as ds:
            return ds.load()
    with xr.open_zarr(out) as ds:
        return ds.load()


def stamp(out: Path) -> dict[str, tuple[bytes, int]]:
    """Every file of ``out`` (a file or a store) -> (bytes, mtime in ns)."""
    files = [out] if out.is_file() else sorted(q for q in out.rglob("*") if q.is_file())
    return {str(q): (q.read_bytes(), q.stat().st_mtime_ns) for q in files}


# ----------------------------------------------------------------------- one writer


#: (command, output, shape of its state): the two 3-D maps, one in each format
WRITERS = [(MAP3D, "a.nc", (4, 5)), (PHIMAP, "p.zarr", (3, 5))]


#: the 3-D map (NetCDF) and the (theta0, phi0) map (Zarr), in the slow suite (~5 s each, and
#: a cold compile of the 3-D kernels in the child): the same lock (outputs.claim) for another
#: writer is refused fast in-process in test_3d_sweep_store_has_one_writer, and by a second
#: real process for a planar store in
#: test_store_safety.py::test_second_writer_is_refused_and_a_killed_writer_resumes_identically
@pytest.mark.slow
@pytest.mark.parametrize("writers", [[WRITERS[0]], [WRITERS[1]]], ids=["map3d", "phimap"])
def test_second_process_is_refused_while_the_first_writes(tmp_path, writers):
    """For each 3-D map given (several would run side by side): once a first real process
    holds the output's lock, a second ``python -m tetherdyn`` with the same output (and --force) is
    refused with one line (the first cannot finish before: it waits at its gate for the
    second to end), and the first then writes its map whole."""
    firsts = []
    try:
        for n, (args, name, _) in enumerate(writers):
            out = tmp_path / f"out{n}" / name
            out.parent.mkdir()
            firsts.append((out, *start_child("gate", [*args, "--out", str(out)],
                                             out.parent)))
        for out, first, ready, _ in firsts:
            wait_for(first, locks.lock_path(out), ready)  # its kernels load meanwhile
        seconds = [subprocess.Popen([sys.executable, "-m", "tetherdyn", *args, "--out",
                                     str(out), "--force"], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
                   for (args, _, _), (out, *_) in zip(writers, firsts, strict=True)]
        for second, (out, first, _, go) in zip(seconds, firsts, strict=True):
            stdout, stderr = second.communicate(timeout=SUBPROCESS_TIMEOUT)
            assert second.returncode == 2, stderr
            lines = stderr.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("error:"), stderr
            assert f"is in use by pid {first.pid} on {socket.gethostname()}" in lines[0]
            assert "one writer per output" in lines[0] and stdout == ""
            assert not out.exists()  # the second wrote nothing, the first nothing yet
            go.touch()
        for (out, first, ready, go), (_, _, shape) in zip(firsts, writers, strict=True):
            _, err = first.communicate(timeout=SUBPROCESS_TIMEOUT)
            assert first.returncode == 0, err
            ds = open_any(out)
            assert set(ds.data_vars) == VARIABLES and ds["state"].shape == shape
            assert set(np.unique(ds["state"].values)) <= {0, 1, 2, 3}  # every cell computed
            ready.unlink()
            go.unlink()
            assert leftovers(out) == []  # the lock released, nothing else left
    finally:
        for _, first, _, _ in firsts:
            if first.poll() is None:
                first.kill()
                first.communicate(timeout=60)


def test_3d_sweep_store_has_one_writer(tmp_path, run_cli):
    """In-process: a second sweep into the store while the first writes it (called from
    the first's progress, between two slices) is refused, the first ends complete; and
    the CLI refuses it with one line while another holder has the lock."""
    out = tmp_path / "s.zarr"
    th, cs = np.linspace(-1.2, 1.2, 5), np.array([0.3, 0.5])
    refused = []

    def second_writer(done, total):
        if done == 1:
            for kw in ({}, {"force": True}, {"resume": True}):
                with pytest.raises(locks.StoreInUse, match=f"in use by pid {os.getpid()}"):
                    sweep(th, cs, 10.0, phi0=[0.0, 0.02], out=out, **kw)
                refused.append(kw)

    ds = sweep(th, cs, 10.0, phi0=[0.0, 0.02], out=out, progress=second_writer)
    assert len(refused) == 3 and ds.attrs["complete"] is True
    assert ds["state"].shape == (2, 2, 5) and set(ds.data_vars) == VARIABLES
    assert leftovers(out) == []
    with locks.exclusive(tmp_path / "t.zarr"):  # a live holder (this process)
        r = run_cli(*SWEEP3D, "--out", tmp_path / "t.zarr")
    assert_one_error_line(r, "is in use by pid")
    assert not (tmp_path / "t.zarr").exists()


# ----------------------------------------------------------------------- --force


@pytest.mark.parametrize("args, name", [(MAP3D, "m.nc"), (MAP3D, "m.zarr"),
                                        (PHIMAP, "p.zarr"), (SWEEP3D, "s.zarr")])
def test_existing_output_is_kept_without_force_and_replaced_with_it(tmp_path, run_cli, args,
                                                                    name):
    out = tmp_path / name
    run_cli(*args, "--out", out, check_rc=0)
    before = stamp(out)
    ratio5 = [a if a != "10" else "5" for a in args]  # another map, to tell them apart
    assert_one_error_line(run_cli(*ratio5, "--out", out), "exists; pass --force")
    assert stamp(out) == before
    run_cli(*ratio5, "--out", out, "--force", check_rc=0)
    assert open_any(out).attrs["ratio"] == 5.0 and leftovers(out) == []


@pytest.mark.parametrize("args", [MAP3D, PHIMAP, SWEEP3D], ids=["map3d", "phimap", "sweep3d"])
def test_a_folder_tetherdyn_did_not_write_is_never_replaced(tmp_path, run_cli, args):
    """A Zarr store of someone else's (a zarr.json, no tetherdyn metadata) and a folder
    named like a NetCDF file stay as they are, even with --force."""
    foreign = tmp_path / "theirs.zarr"
    xr.Dataset({"x": ("i", [1.0, 2.0])}, attrs={"title": "not tetherdyn's"}).to_zarr(
        foreign, consolidated=False)
    (foreign / "notes.txt").write_text("keep me")
    folder = tmp_path / "dir.nc"
    folder.mkdir()
    (folder / "f").write_text("keep me too")
    before = {**stamp(foreign), **stamp(folder)}
    for out, why in ((foreign, "tetherdyn did not make"), (folder, "is a folder")):
        assert_one_error_line(run_cli(*args, "--out", out, "--force"), why)
    assert {**stamp(foreign), **stamp(folder)} == before
    assert sorted(q.name for q in tmp_path.iterdir()) == ["dir.nc", "theirs.zarr"]


# ----------------------------------------------------------------------- killed runs


@pytest.mark.slow  # a real child killed; the planar store's are test_store_safety.py's
def test_a_run_killed_before_its_swap_leaves_nothing_that_blocks_the_next(tmp_path, run_cli):
    """kill -9 of a real (theta0, phi0) map run just before its finished temporary store
    moves into place: the stale lock and the temporary store are left, no output; the next
    run takes over the lock, removes the temporary (it is no output) and writes the map."""
    out = tmp_path / "p.zarr"
    proc, ready, _ = start_child("swap", [*PHIMAP, "--out", str(out)], tmp_path)
    proc.communicate(timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == -signal.SIGKILL and ready.exists()
    left = leftovers(out)
    ready.unlink()
    assert not out.exists() and "p.zarr.lock" in left
    assert any(n.startswith(".p.zarr.tetherdyn-new-") for n in left), left
    r = run_cli(*PHIMAP, "--out", out, "--json")  # no --force: the temporary is no output
    assert r.exit_code == 0, r.stderr
    assert f"took over the stale lock {str(locks.lock_path(out))!r}" in r.stderr
    assert "left beside" in r.stderr and leftovers(out) == []
    assert json.loads(r.stdout)["cells"] == 15 and open_any(out)["state"].shape == (3, 5)


@pytest.mark.parametrize("args, name", [
    (MAP3D, "m.nc"),
    # ~2 s each of a killed child; the NetCDF file's case stays in the default suite
    pytest.param(MAP3D, "m.zarr", marks=pytest.mark.slow),
    pytest.param(SWEEP3D, "s.zarr", marks=pytest.mark.slow)])
def test_leftover_temporaries_are_cleaned_not_taken_for_output(tmp_path, run_cli, args,
                                                                name):
    """The temporaries the writers name (a NetCDF file's ``file`` temporary, a store's
    ``new`` and ``build`` ones), left by a run that is gone with its stale lock."""
    out = tmp_path / "out" / name
    ref = tmp_path / name
    out.parent.mkdir()
    run_cli(*args, "--out", ref, check_rc=0)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    locks.lock_path(out).write_text(json.dumps({"pid": gone.pid,
                                                "host": socket.gethostname()}))
    if name.endswith(".nc"):  # as atomic_path names it
        fd, _ = tempfile.mkstemp(prefix=f".{name}.{io.TEMP_TOKEN}file-{gone.pid}-",
                                 suffix=".tmp", dir=out.parent)
        os.write(fd, b"half a NetCDF file")
        os.close(fd)
    else:  # a store's temporaries, as temp_sibling names them
        for tag in ("new", "build"):
            shutil.copytree(ref, io.temp_sibling(out, tag))
    assert len(leftovers(out)) >= 2
    r = run_cli(*args, "--out", out)  # no --force: nothing there is an output
    assert r.exit_code == 0, r.stderr
    assert "took over the stale lock" in r.stderr and leftovers(out) == []
    assert set(open_any(out).data_vars) == VARIABLES


def test_a_store_a_killed_swap_moved_aside_is_put_back_and_kept(tmp_path, run_cli):
    """A --force swap cut between its two renames leaves the old store aside as
    ``.NAME.tetherdyn-old-...``: the next run puts it back under the lock, and then, seeing
    an output there, refuses to overwrite it without --force (the checks made again under
    the lock)."""
    out = tmp_path / "m.zarr"
    run_cli(*MAP3D, "--out", out, check_rc=0)
    before = stamp(out)
    aside = io.temp_sibling(out, "old")
    os.rename(out, aside)
    r = run_cli(*MAP3D, "--out", out)
    assert r.exit_code == 2 and r.stdout == "", r.stderr
    note, error = r.stderr.strip().splitlines()
    assert note.startswith(f"note: put back {str(out)!r}") and aside.name in note
    assert error.startswith("error:") and "exists; pass --force" in error
    assert stamp(out) == before and leftovers(out) == []
