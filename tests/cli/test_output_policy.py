"""One output policy, under real faults (issue 30): an existing output is replaced only
with ``--force`` and only if tetherdyn made it; an output path that is a symbolic link is
refused for every kind; a store keeps no user file to delete; a figure's name taken by a
folder is refused before any work; a lock path that is not a tetherdyn lock is never moved.

The faults are real: real symlinks, real user files and folders, a second real process.
"""

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import pytest
from conftest import DESIGN_FLAGS, VALIDATE_FLAGS, assert_one_error_line, invoke_cli

from tetherdyn.files import atomic as io
from tetherdyn.files import locks

#: the smallest planar map
MAP = ("map", "--c-points", "4", "--theta0-points", "4", "--quiet")
#: the smallest 3-D map
MAP3D = (*MAP, "--phi0", "1deg")


def _tree(folder):
    """Every path under ``folder`` with its bytes (files) or None (folders, links' text)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = os.path.join(root, name)
            rel = os.path.relpath(p, folder)
            if os.path.islink(p):
                out[rel] = ("link", os.readlink(p))
            elif os.path.isdir(p):
                out[rel] = None
            else:
                with open(p, "rb") as fh:
                    out[rel] = fh.read()
    return out


# ------------------------------------------------------------------- 1. validate --plot

def test_validate_plot_refuses_an_existing_file_without_force(tmp_path):
    mine = tmp_path / "o.png"
    mine.write_bytes(b"my own picture")
    r = invoke_cli("validate", *VALIDATE_FLAGS, "--plot", mine)
    assert_one_error_line(r, "pass --force")
    assert mine.read_bytes() == b"my own picture"
    assert sorted(os.listdir(tmp_path)) == ["o.png"]


def test_validate_plot_force_replaces_its_own_plot(tmp_path):
    out = tmp_path / "o.png"
    invoke_cli("validate", *VALIDATE_FLAGS, "--plot", out, check_rc=0)
    first = out.read_bytes()
    assert b"tetherdyn" in first  # the Creator marks it as tetherdyn's
    os.utime(out, (0, 0))
    invoke_cli("validate", *VALIDATE_FLAGS, "--plot", out, "--force", check_rc=0)
    assert out.stat().st_mtime > 0 and sorted(os.listdir(tmp_path)) == ["o.png"]


# ------------------------------------------------------------ 5, 7: one lock, kernel-held

#: a second process that holds ``argv[1]``'s lock, marks ``argv[2]`` and waits
HOLDER = """
import sys, time
from tetherdyn.files import atomic as io
from tetherdyn.files import locks
with locks.exclusive(sys.argv[1]):
    open(sys.argv[2], "w").close()
    time.sleep(120)
"""


def _start_holder(out, ready, prefix=()):
    proc = subprocess.Popen([*prefix, sys.executable, "-c", HOLDER, str(out), str(ready)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.time() + 60
    while not ready.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    assert ready.exists(), proc.communicate(timeout=10)
    return proc


def _kill(proc):
    """SIGKILL the holder and everything it started (unshare's child among them)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)


def _gone_pid():
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    return gone.pid


@pytest.mark.parametrize("make", ["folder", "file", "link"])
def test_a_lock_path_that_is_not_a_tetherdyn_lock_is_refused_never_moved(tmp_path, make):
    out = tmp_path / "m.zarr"
    lock = locks.lock_path(out)
    if make == "folder":
        lock.mkdir()
        (lock / "mine.txt").write_text("kept")
    elif make == "file":
        lock.write_text("my shopping list\n")
    else:
        (tmp_path / "target").write_text("kept")
        lock.symlink_to(tmp_path / "target")
    before = _tree(tmp_path)
    r = invoke_cli(*MAP, "--out", out)
    assert_one_error_line(r, "is not a tetherdyn lock file")
    with pytest.raises(ValueError, match="never moves or deletes it"):
        with locks.exclusive(out):
            pass
    assert _tree(tmp_path) == before  # nothing moved, hidden or added


@pytest.mark.parametrize("pid", [2**31, 2**63, 10**400, 0, -1])
def test_a_lock_naming_no_possible_process_is_stale(tmp_path, pid):
    out = tmp_path / "m.nc"
    locks.lock_path(out).write_text(json.dumps({"pid": pid, "host": socket.gethostname()}))
    notes = []
    with locks.exclusive(out, notes.append):
        assert json.loads(locks.lock_path(out).read_text())["pid"] == os.getpid()
    assert "took over the stale lock" in notes[0] and os.listdir(tmp_path) == []


def test_lock_fields_are_printed_as_one_plain_line(tmp_path):
    out = tmp_path / "m.nc"
    locks.lock_path(out).write_text(json.dumps(
        {"pid": 1, "host": "evil\nerror: forged\x1b[31m", "since": "x"}))
    r = invoke_cli(*MAP, "--out", out)
    assert_one_error_line(r, "in use by pid 1 on evil\\nerror: forged\\x1b[31m")


def test_a_live_writer_is_detected_whatever_its_lock_file_says(tmp_path):
    """A second real process holds the lock; its file then names a pid that is dead here
    (what a writer in another PID namespace looks like): the kernel lock still tells it is
    alive, and nothing takes it over."""
    out = tmp_path / "m.nc"
    proc = _start_holder(out, tmp_path / "ready")
    try:
        lock = locks.lock_path(out)
        info = json.loads(lock.read_text())
        assert info["pid"] == proc.pid and info["flock"] is True
        info.update(pid=_gone_pid(), start=1)
        lock.write_text(json.dumps(info))  # the same file: its kernel lock stays held
        with pytest.raises(locks.StoreInUse, match="in use by pid"):
            locks.check_free(out)
        with pytest.raises(locks.StoreInUse):
            with locks.exclusive(out):
                pass
        r = invoke_cli(*MAP, "--out", out)
        assert_one_error_line(r, "in use by pid")
        assert json.loads(lock.read_text()) == info and not out.exists()
    finally:
        _kill(proc)
    # once the holder is dead (kill -9), its kernel lock is gone: a proved takeover
    notes = []
    with locks.exclusive(out, notes.append):
        pass
    assert "took over the stale lock" in notes[0] and os.listdir(tmp_path) == ["ready"]


def _unshare_works():
    if shutil.which("unshare") is None:
        return False
    r = subprocess.run(["unshare", "--pid", "--fork", "--mount-proc", "true"],
                       capture_output=True, timeout=30)
    return r.returncode == 0


@pytest.mark.slow
def test_a_writer_in_another_pid_namespace_with_the_same_host_name_is_never_taken_over(
        tmp_path):
    if not _unshare_works():
        pytest.skip("unshare --pid --fork --mount-proc does not work here (needs root)")
    out = tmp_path / "m.nc"
    proc = _start_holder(out, tmp_path / "ready",
                         prefix=("unshare", "--pid", "--fork", "--kill-child", "--mount-proc"))
    try:
        info = json.loads(locks.lock_path(out).read_text())
        assert info["pid"] != proc.pid and info["host"] == socket.gethostname()
        r = invoke_cli(*MAP, "--out", out)
        assert_one_error_line(r, f"in use by pid {info['pid']}")
        r = invoke_cli(*MAP, "--out", out, "--force")
        assert_one_error_line(r, f"in use by pid {info['pid']}")
        assert not out.exists() and json.loads(locks.lock_path(out).read_text()) == info
    finally:
        _kill(proc)


# ------------------------------------------- 2. --force: only tetherdyn's, never a link

SIM = ("simulate", "--c", "0.3", "--ratio", "2", "--theta0", "0.1")
#: every output kind: (command, suffix)
KINDS = {"map.nc": (MAP, ".nc"), "map3d.nc": (MAP3D, ".nc"), "simulate.csv": (SIM, ".csv"),
         "simulate.nc": (SIM, ".nc"), "map.zarr": (MAP, ".zarr"),
         "map3d.zarr": (MAP3D, ".zarr")}


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_an_output_that_is_a_symlink_is_refused_target_and_link_kept(tmp_path, kind):
    """The issue's case: ``echo "my thesis" > user/thesis.nc; ln -s ... link.nc``."""
    args, suffix = KINDS[kind]
    user = tmp_path / "user"
    user.mkdir()
    thesis = user / f"thesis{suffix}"
    if suffix == ".zarr":
        thesis.mkdir()
        (thesis / "chapter1.tex").write_text("my thesis")
    else:
        thesis.write_text("my thesis")
    link = tmp_path / f"link{suffix}"
    link.symlink_to(thesis)
    dangling = tmp_path / f"dangling{suffix}"
    dangling.symlink_to(tmp_path / f"nowhere{suffix}")
    before = _tree(tmp_path)
    for out in (link, dangling):
        for force in ((), ("--force",)):
            r = invoke_cli(*args, "--out", out, *force)
            assert_one_error_line(r, "is a symbolic link")
    assert _tree(tmp_path) == before


def _foreign_netcdf(path):
    import xarray as xr

    xr.Dataset({"x": ("i", [1.0, 2.0])}, attrs={"title": "my own map"}).to_netcdf(
        path, engine="h5netcdf")


@pytest.mark.parametrize("kind", ["map.nc", "map3d.nc", "simulate.csv", "simulate.nc"])
def test_force_replaces_only_a_file_tetherdyn_made(tmp_path, kind):
    args, suffix = KINDS[kind]
    theirs = tmp_path / f"theirs{suffix}"
    if suffix == ".nc":
        _foreign_netcdf(theirs)  # a real NetCDF file, not tetherdyn's
    else:
        theirs.write_text("t,theta\n0,1\n")
    text = tmp_path / f"text{suffix}"
    text.write_text("my thesis")
    before = _tree(tmp_path)
    for out in (theirs, text):
        r = invoke_cli(*args, "--out", out, "--force")
        assert_one_error_line(r, "is a file tetherdyn did not make")
    assert _tree(tmp_path) == before
    mine = tmp_path / f"mine{suffix}"
    invoke_cli(*args, "--out", mine, check_rc=0)
    os.utime(mine, (0, 0))
    invoke_cli(*args, "--out", mine, "--force", check_rc=0)  # its own output: replaced
    assert mine.stat().st_mtime > 0


def test_validate_plot_force_refuses_a_picture_tetherdyn_did_not_make(tmp_path):
    mine = tmp_path / "o.png"
    mine.write_bytes(b"\x89PNG\r\n\x1a\nmy own picture")
    r = invoke_cli("validate", *VALIDATE_FLAGS, "--plot", mine, "--force")
    assert_one_error_line(r, "is a file tetherdyn did not make")
    assert mine.read_bytes() == b"\x89PNG\r\n\x1a\nmy own picture"


# --------------------------------------------- 3. a user's file inside a store is kept

@pytest.mark.parametrize("kind", ["map.zarr", "map3d.zarr"])
@pytest.mark.parametrize("where", ["NOTES.txt", "state/NOTES.txt", "mine"])
def test_force_never_deletes_a_users_file_inside_a_store(tmp_path, kind, where):
    args, _ = KINDS[kind]
    st = tmp_path / "st.zarr"
    invoke_cli(*args, "--out", st, check_rc=0)
    note = st / where
    if where == "mine":
        note.mkdir()
        note = note / "a.txt"
    note.write_text("my notes")
    before = _tree(tmp_path)
    r = invoke_cli(*args, "--out", st, "--force")
    assert_one_error_line(r, f"holds {where!r}, which tetherdyn did not make")
    assert _tree(tmp_path) == before
    note.unlink()
    if where == "mine":
        note.parent.rmdir()
    invoke_cli(*args, "--out", st, "--force", check_rc=0)  # its own store: replaced


def test_resume_refuses_a_store_holding_a_users_file(tmp_path):
    st = tmp_path / "st.zarr"
    invoke_cli(*MAP, "--out", st, check_rc=0)
    (st / "NOTES.txt").write_text("my notes")
    before = _tree(tmp_path)
    assert_one_error_line(invoke_cli(*MAP, "--out", st, "--resume"), "'NOTES.txt'")
    assert _tree(tmp_path) == before


# -------------------------------------- 4. figures: a figure's name taken by a folder

FIGS = ("figures", "--grid", "16", "--dpi", "50", "--force")


@pytest.mark.parametrize("make", ["folder", "link"])
def test_figures_force_refuses_a_folder_with_a_figures_name_before_any_work(tmp_path, make):
    out = tmp_path / "figs"
    out.mkdir()
    (out / "index.html").write_text("old index")
    (out / "fig1_model.png").write_text("old figure")
    blocker = out / "fig5_reel_in.png"
    if make == "folder":
        blocker.mkdir()
        (blocker / "mine.txt").write_text("kept")
    else:
        blocker.symlink_to(tmp_path / "elsewhere.png")
    before = _tree(tmp_path)
    t0 = time.perf_counter()
    r = invoke_cli(*FIGS, "--out", out)
    assert_one_error_line(r, "named 'fig5_reel_in.png', where tetherdyn writes a file")
    assert time.perf_counter() - t0 < 2.0  # refused before any figure is computed
    assert "tetherdyn-" not in r.stderr  # no temporary path in the message
    assert _tree(tmp_path) == before  # nothing half-written, no staging folder left


def test_figures_and_report_refuse_an_output_folder_that_is_a_link(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "figs"
    link.symlink_to(real)
    before = _tree(tmp_path)
    assert_one_error_line(invoke_cli(*FIGS, "--out", link), "is a symbolic link")
    assert_one_error_line(invoke_cli("design", *DESIGN_FLAGS, "--report", link, "--force"),
                          "is a symbolic link")
    assert _tree(tmp_path) == before


def test_staging_refuses_a_folder_at_a_files_name_with_nothing_moved(tmp_path):
    out = tmp_path / "site"
    out.mkdir()
    (out / "index.html").write_text("old")
    (out / "a.png").mkdir()
    before = _tree(tmp_path)
    with pytest.raises(ValueError, match=r"site/a.png' is a folder where tetherdyn writes"):
        with io.staging_dir(out) as stage:
            (stage / "b.png").write_text("new")
            (stage / "a.png").write_text("new")
            (stage / "index.html").write_text("new")
    assert _tree(tmp_path) == before


#: a run that fills a staging folder beside ``argv[1]``, marks ``argv[2]`` and waits there
STAGER = """
import sys, time
from tetherdyn.files import atomic as io
with io.staging_dir(sys.argv[1]) as stage:
    (stage / "fig1.png").write_text("half")
    open(sys.argv[2], "w").close()
    time.sleep(120)
"""


def test_a_killed_runs_staging_folder_is_cleaned_a_live_ones_kept(tmp_path):
    out = tmp_path / "figs"
    runs = []
    for k in range(2):
        ready = tmp_path / f"ready{k}"
        proc = subprocess.Popen([sys.executable, "-c", STAGER, str(out), str(ready)],
                                start_new_session=True)
        deadline = time.time() + 60
        while not ready.exists() and time.time() < deadline:
            time.sleep(0.02)
        runs.append(proc)
    dead, live = runs
    try:
        staged = {q.name for q in tmp_path.iterdir() if ".figs.tetherdyn-dir-" in q.name}
        assert len(staged) == 2
        dead.kill()  # kill -9 in the middle of its run
        dead.wait(timeout=60)
        (tmp_path / ".figs.notes").mkdir()  # a user's, not a name tetherdyn gives
        removed = io.clean_staging(out)
        assert [q.name for q in removed] == [n for n in staged if f"-{dead.pid}-" in n]
        left = {q.name for q in tmp_path.iterdir() if ".figs.tetherdyn-dir-" in q.name}
        assert left == {n for n in staged if f"-{live.pid}-" in n}  # a live run's: kept
        assert (tmp_path / ".figs.notes").is_dir()
        with io.staging_dir(out) as stage:  # the next run cleans too
            (stage / "index.html").write_text("new")
        assert (out / "index.html").read_text() == "new"
    finally:
        _kill(live)
