"""Outputs under real faults: --force that loses nothing, one writer per store, verified
resume, damaged stores, a full disk, and folders of figures.

The faults are real where they can be made here: a second process that holds a store's lock
(then ``kill -9``), a process killed with SIGKILL during a store's creation or a --force
build, files of a store deleted or truncated, and a small tmpfs that fills up. The reference
for every resumed or repaired store is an uninterrupted run of the same spec, compared value
for value (every chunk is computed the same way whatever ran before it, so equality is
exact).
"""

import hashlib
import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import tetherdyn as td
from tetherdyn.cli import cli
from tetherdyn.files import atomic as io
from tetherdyn.files import locks
from tetherdyn.maps import api, store
from tetherdyn.maps.inputs import build_grid, make_sweep
from tetherdyn.maps.schema import VARIABLES

#: a 16 x 32 map in 4 x 4 = 16 chunks of 4 x 8: a store of ~100 small files
GRID = ["--ratio", "10", "--c-points", "16", "--theta0-points", "32", "--chunks", "4", "8",
        "--threads", "2", "--quiet"]
#: the same map at R = 20, to tell a replacement from the original
GRID20 = [x if x != "10" else "20" for x in GRID]

#: a child that runs the CLI with a fault planted in one of store's steps: "kill" SIGKILLs
#: itself after the Nth chunk is written, "hang" marks a file and sleeps there, "create"
#: SIGKILLs itself in the middle of a store's creation
CHILD = r"""
import os, signal, sys, time
from tetherdyn.maps import store
from tetherdyn.cli import cli
mode, n, args = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
put, count = store.put_block, [0]
def put_block(arrays, it, block):
    put(arrays, it, block)
    count[0] += 1
    if count[0] == n and mode == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    if count[0] == n and mode == "hang":
        open(os.environ["READY"], "w").close()
        time.sleep(120)
store.put_block = put_block
if mode == "create":  # the variables exist, the coordinates and attrs not yet
    def coords(sw):
        os.kill(os.getpid(), signal.SIGKILL)
    store.coords = coords
cli(args)
"""


def spawn(mode, n, *args, env=None):
    return subprocess.Popen([sys.executable, "-c", CHILD, mode, str(n), "map", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})})


def invoke(*args):
    return CliRunner().invoke(cli, ["map", *args])


def spec_of(ratio=10.0):
    th, c = build_grid(ratio, None, 16, (-math.pi / 2, math.pi / 2), 32)
    return make_sweep(th, c, ratio, 0.0, chunks=(4, 8))


@pytest.fixture(scope="module")
def ref_store(tmp_path_factory):
    """The uninterrupted R = 10 map's store, written once by ``write_map``."""
    path = tmp_path_factory.mktemp("ref") / "ref.zarr"
    api.write_map(spec_of(), path, threads=2)
    return path


@pytest.fixture(scope="module")
def reference(ref_store):
    """The uninterrupted R = 10 map, as stored."""
    return td.open_map(ref_store)


@pytest.fixture
def stored(ref_store):
    """``stored(path)``: a copy of the reference store at ``path``, the store
    ``api.write_map(spec_of(), path)`` writes (the map is the same whatever the threads, as
    the resume tests here check), without computing it again for every test."""
    def copy(path):
        shutil.copytree(ref_store, path)
        return path
    return copy


def assert_same(a, b):
    for k in VARIABLES:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    for k in ("c", "theta0"):
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    for k in ("ratio", "omega0", "refined", "rechecked", "changed", "evaluations"):
        assert a.attrs[k] == b.attrs[k], k


def digest(path):
    """Every file under ``path`` (or the file) -> its SHA-256."""
    p = Path(path)
    files = [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file())
    return {str(q.relative_to(p)): hashlib.sha256(q.read_bytes()).hexdigest() for q in files}


def siblings(path):
    return [q.name for q in Path(path).parent.iterdir() if q.name.startswith(".")]


def one_error_line(result, needle):
    err = result.stderr.strip().splitlines()
    assert result.exit_code == 2, result.output
    assert err and err[-1].startswith("error:") and needle in err[-1], result.stderr
    assert "Traceback" not in result.output


# ----------------------------------------------------------------------- 1: --force


def test_force_validates_every_option_before_touching_the_store(tmp_path, reference):
    keep = tmp_path / "keep.zarr"
    assert invoke(*GRID, "--out", str(keep)).exit_code == 0
    before = digest(keep)
    r = invoke(*GRID20, "--out", str(keep), "--force", "--boundaries",
               str(tmp_path / "kb.csv"), "--tol", "0")
    one_error_line(r, "tol")
    assert digest(keep) == before and not (tmp_path / "kb.csv").exists()
    assert not siblings(keep)


#: Ctrl-C's exception by default; the two others take the same path (any BaseException
#: out of a chunk) and run in the slow suite, their fast sibling being [KeyboardInterrupt]
@pytest.mark.parametrize("fault", [pytest.param(MemoryError, marks=pytest.mark.slow),
                                   KeyboardInterrupt,
                                   pytest.param(OSError, marks=pytest.mark.slow)])
def test_force_interrupted_by_an_exception_leaves_the_old_store(tmp_path, monkeypatch, fault,
                                                               reference, stored):
    keep = tmp_path / "keep.zarr"
    stored(keep)
    before = digest(keep)
    put, calls = store.put_block, []

    def failing(arrays, it, block):
        calls.append(it)
        if len(calls) == 3:
            raise fault(28, "No space left on device") if fault is OSError else fault()
        put(arrays, it, block)

    monkeypatch.setattr(store, "put_block", failing)
    with pytest.raises(fault):
        api.write_map(spec_of(20.0), keep, force=True, threads=1)
    assert len(calls) == 3 and digest(keep) == before
    assert not siblings(keep)  # the half-built store and the lock are gone
    assert_same(td.open_map(keep), reference)


@pytest.mark.slow  # ~3 s; fast: the old store kept through in-process faults (above), the
# stale lock taken over after kill -9 and kill -9 then resume (test_second_writer_...)
def test_force_killed_mid_build_leaves_old_store_and_a_later_run_cleans_up(tmp_path,
                                                                           reference, stored):
    keep = tmp_path / "keep.zarr"
    stored(keep)
    before = digest(keep)
    proc = spawn("kill", 3, *GRID20, "--threads", "1", "--out", str(keep), "--force")
    proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGKILL
    assert digest(keep) == before  # not a byte of the old store changed
    left = siblings(keep)
    assert any(".tetherdyn-build-" in n for n in left) and "keep.zarr.lock" in os.listdir(
        tmp_path)
    assert_same(td.open_map(keep), reference)
    # the next run takes over the stale lock, removes the half-built store, and works
    r = invoke(*GRID20, "--out", str(keep), "--force", "--json")
    assert r.exit_code == 0, r.output
    assert "took over the stale lock" in r.stderr and "left beside" in r.stderr
    assert not siblings(keep) and not (tmp_path / "keep.zarr.lock").exists()
    assert td.open_map(keep).attrs["ratio"] == 20.0


def test_swap_cut_between_renames_is_put_back(tmp_path, reference, stored):
    """Where the OS cannot exchange two folders, a swap is two renames; a run killed
    between them leaves the old store aside, and the next run puts it back."""
    keep = tmp_path / "keep.zarr"
    stored(keep)
    before = digest(keep)
    aside = io.temp_sibling(keep, "old")
    os.rename(keep, aside)
    notes = []
    summary = api.write_map(spec_of(), keep, resume=True, notify=notes.append)
    assert any("put back" in n for n in notes), notes
    assert summary["recomputed_chunks"] == 0 and digest(keep).keys() == before.keys()
    assert_same(td.open_map(keep), reference)


def test_replace_dir_without_exchange(tmp_path, monkeypatch):
    monkeypatch.setattr(io, "_exchange", lambda a, b: False)
    old, new = tmp_path / "s", tmp_path / "n"
    old.mkdir()
    (old / "a").write_text("old")
    new.mkdir()
    (new / "a").write_text("new")
    io.replace_dir(new, old)
    assert (old / "a").read_text() == "new" and sorted(os.listdir(tmp_path)) == ["s"]


# ----------------------------------------------------------------------- 2: never a user's


def test_force_never_deletes_a_folder_tetherdyn_did_not_make(tmp_path):
    for name in ("dir.nc", "mine.zarr"):
        d = tmp_path / name
        d.mkdir()
        (d / "thesis.tex").write_text("years of work")
        r = invoke(*GRID, "--out", str(d), "--force")
        one_error_line(r, "remove or rename it yourself")
        assert (d / "thesis.tex").read_text() == "years of work"
    r = CliRunner().invoke(cli, ["simulate", "--c", "0.3", "--ratio", "2", "--theta0", "0.1",
                                 "--out", str(tmp_path / "dir.nc"), "--force"])
    one_error_line(r, "is a directory")
    with pytest.raises(ValueError, match="never replaces a folder with a file"):
        io.check_output(tmp_path / "dir.nc", (".nc",), force=True)
    assert (tmp_path / "dir.nc" / "thesis.tex").exists()
    assert sorted(os.listdir(tmp_path)) == ["dir.nc", "mine.zarr"]


def test_file_in_place_of_a_store_or_folder_is_named(tmp_path):
    f = tmp_path / "file.zarr"
    f.write_text("not a store")
    one_error_line(invoke(*GRID, "--out", str(f), "--force"), "is a file, not a Zarr store")
    one_error_line(invoke(*GRID, "--out", str(f / "m.nc")),
                   f"{str(f)!r} is a file, not a folder")
    one_error_line(invoke(*GRID, "--out", str(f / "sub" / "m.zarr")), "is a file")
    assert f.read_text() == "not a store"


# ----------------------------------------------------------------------- 3: folders


def test_staging_dir_replaces_only_its_files_and_the_index_last(tmp_path):
    out = tmp_path / "figs"
    out.mkdir()
    for name, text in (("index.html", "old index"), ("fig1.png", "old"), ("notes.txt", "u")):
        (out / name).write_text(text)
    with pytest.raises(RuntimeError), io.staging_dir(out) as tmp:
        (tmp / "fig1.png").write_text("new")
        raise RuntimeError("a figure failed")
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "index.html": "old index", "fig1.png": "old", "notes.txt": "u"}
    assert not siblings(out)
    with io.staging_dir(out) as tmp:
        (tmp / "fig1.png").write_text("new")
        (tmp / "index.html").write_text("new index")
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "index.html": "new index", "fig1.png": "new", "notes.txt": "u"}
    fresh = tmp_path / "a" / "b"
    with io.staging_dir(fresh) as tmp:
        (tmp / "x").write_text("1")
    assert (fresh / "x").read_text() == "1" and not siblings(fresh)


def test_figures_refuse_a_full_folder_and_fail_before_writing(tmp_path, monkeypatch):
    from tetherdyn import plots
    from tetherdyn.reports.figures import make_figures

    out = tmp_path / "figs"
    out.mkdir()
    (out / "index.html").write_text("captions of the old run")
    r = CliRunner().invoke(cli, ["figures", "--out", str(out), "--quiet", "--grid", "16"])
    one_error_line(r, "pass --force")
    r = CliRunner().invoke(cli, ["figures", "--out", str(out), "--quiet", "--ratio", "1e10",
                                 "--force"])
    one_error_line(r, "ratio")
    # a failure after the first figure was drawn and saved: nothing reaches the folder
    # (failing at the second figure, not later: the same staging path, 1/5 of the work)
    monkeypatch.setattr(plots, "plot_bifurcation", lambda br: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        make_figures(out, grid=16, dpi=50, force=True)
    assert os.listdir(out) == ["index.html"] and not siblings(out)
    assert (out / "index.html").read_text() == "captions of the old run"
    assert not (tmp_path / "new").exists()
    with pytest.raises(ZeroDivisionError):
        make_figures(tmp_path / "new" / "figs", grid=16, dpi=50)
    assert sorted(os.listdir(tmp_path)) == ["figs"]  # not even the parent folder is left


def test_design_report_refuses_a_full_folder(tmp_path):
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "index.html").write_text("old report")
    r = CliRunner().invoke(cli, ["design", "--altitude", "300km", "--mass-a", "1e5kg",
                                 "--mass-b", "500kg", "--length-initial", "20km",
                                 "--length-final", "2km", "--duration", "3h",
                                 "--report", str(rep)])
    one_error_line(r, "pass --force")
    assert (rep / "index.html").read_text() == "old report"


# ----------------------------------------------------------------------- 4: one writer


def test_second_writer_is_refused_and_a_killed_writer_resumes_identically(tmp_path,
                                                                           reference):
    path = tmp_path / "m.zarr"
    ready = tmp_path / "ready"
    proc = spawn("hang", 3, *GRID, "--out", str(path), env={"READY": str(ready)})
    try:
        deadline = time.time() + 120
        while not ready.exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.02)
        assert ready.exists(), proc.stderr.read() if proc.poll() is not None else "timeout"
        for extra in (["--force"], ["--resume"]):
            r = invoke(*GRID20, "--out", str(path), *extra)
            one_error_line(r, f"in use by pid {proc.pid} on {socket.gethostname()}")
    finally:
        proc.kill()
        proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    group = __import__("zarr").open_group(str(path), mode="r")
    records = np.asarray(group["tetherdyn/chunk_stats"])
    assert 0 < records[..., 0].sum() < 16
    r = invoke(*GRID, "--out", str(path), "--resume", "--json")
    assert r.exit_code == 0, r.output
    assert "took over the stale lock" in r.stderr and json.loads(r.stdout)["cells"] == 512
    assert json.loads(r.stdout)["recomputed_chunks"] == 0  # the kill tore no recorded chunk
    assert_same(td.open_map(path), reference)
    assert not (tmp_path / "m.zarr.lock").exists()


def test_each_chunk_has_its_own_stats_record(tmp_path, stored):
    import zarr

    path = tmp_path / "m.zarr"
    stored(path)
    stats = zarr.open_group(str(path), mode="r")["tetherdyn/chunk_stats"]
    assert stats.shape == (4, 4, len(store.STATS)) and stats.chunks == (1, 1, len(store.STATS))
    book = path / "tetherdyn" / "chunk_stats"
    records = sorted(str(q.relative_to(path)) for q in book.rglob("*")
                     if q.is_file() and q.name != "zarr.json")
    assert records == [f"tetherdyn/chunk_stats/c/{i}/{j}/0" for i in range(4) for j in range(4)]


def test_stale_and_foreign_locks(tmp_path):
    target = tmp_path / "m.zarr"
    lock = locks.lock_path(target)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    lock.write_text(json.dumps({"pid": gone.pid, "host": socket.gethostname()}))
    notes = []
    with locks.exclusive(target, notes.append):
        assert json.loads(lock.read_text())["pid"] == os.getpid()
    assert not lock.exists() and f"pid {gone.pid}" in notes[0]
    lock.write_text(json.dumps({"pid": 1, "host": "elsewhere.example"}))
    with pytest.raises(locks.StoreInUse, match=r"in use by pid 1 on elsewhere\.example"):
        with locks.exclusive(target):
            pass
    assert json.loads(lock.read_text())["host"] == "elsewhere.example"  # left alone
    lock.write_text("")  # a crash between creating the lock and writing it
    with pytest.raises(locks.StoreInUse):
        locks.check_free(target)
    os.utime(lock, (time.time() - 60, time.time() - 60))
    with locks.exclusive(target, notes.append):
        pass
    assert "unreadable" in notes[-1]


# ----------------------------------------------------------------------- 5, 10, 14: resume


def test_resume_verifies_and_recomputes_exactly_the_damaged_chunks(tmp_path, reference,
                                                                   stored):
    path = tmp_path / "m.zarr"
    stored(path)
    (path / "state" / "c" / "1" / "2").unlink()  # a chunk file deleted
    energy = path / "energy" / "c" / "2" / "3"
    energy.write_bytes(energy.read_bytes()[:20])  # another truncated
    before = {str(q.relative_to(path)): q.stat().st_mtime_ns for q in path.rglob("*")
              if q.is_file()}
    time.sleep(0.01)
    r = invoke(*GRID, "--out", str(path), "--resume", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["recomputed_chunks"] == 2
    assert "2 of 16 chunk(s) marked done" in r.stderr
    assert_same(td.open_map(path), reference)
    after = {str(q.relative_to(path)): q.stat().st_mtime_ns for q in path.rglob("*")
             if q.is_file()}
    changed = {k for k in after if before.get(k) != after[k]} - {"zarr.json"}
    # exactly the two chunks were rewritten (Zarr stores no file for a chunk that is all
    # fill value, e.g. no uncertain cell, so not every variable has one)
    damaged = {f"{v}/c/{i}/{j}" for v in VARIABLES for i, j in ((1, 2), (2, 3))}
    records = {"tetherdyn/chunk_stats/c/1/2/0", "tetherdyn/chunk_stats/c/2/3/0"}
    assert records | {"state/c/1/2", "energy/c/2/3"} <= changed <= damaged | records


#: a variable's zarr.json runs in the slow suite: the same check of one metadata file as the
#: group's zarr.json (fast), one level down
@pytest.mark.parametrize(("damage", "needle"), [
    ("zarr.json", "zarr.json is damaged or missing"),
    pytest.param("state/zarr.json", "state/zarr.json is damaged or missing",
                 marks=pytest.mark.slow),
    ("c/c/0", "coordinate array"),
])
def test_damaged_store_names_the_file_and_force_replaces_it(tmp_path, reference, stored,
                                                            damage, needle):
    path = tmp_path / "m.zarr"
    stored(path)
    target = path / damage
    if damage == "c/c/0":
        target.write_bytes(target.read_bytes()[:10])
    else:
        target.unlink()
    r = invoke(*GRID, "--out", str(path), "--resume")
    one_error_line(r, needle)
    assert "--force" in r.stderr
    r = invoke(*GRID, "--out", str(path), "--force")
    assert r.exit_code == 0, r.output
    assert_same(td.open_map(path), reference)


@pytest.mark.slow  # ~2 s: kill -9 of a real process; the killed writer's resume stays
def test_kill_during_creation_leaves_no_store_and_the_next_run_succeeds(tmp_path, reference):
    path = tmp_path / "m.zarr"
    proc = spawn("create", 0, *GRID, "--out", str(path))
    proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGKILL
    assert not path.exists()  # absent, not a store that --resume rejects
    assert any(".tetherdyn-new-" in n for n in siblings(path))
    r = invoke(*GRID, "--out", str(path), "--resume")
    assert r.exit_code == 0, r.output
    assert "left beside" in r.stderr and not siblings(path)
    assert_same(td.open_map(path), reference)


@pytest.mark.slow  # ~1.2 s, a real process; fast: kill -9 mid-map then --resume equal to the
# uninterrupted map is test_second_writer_is_refused_and_a_killed_writer_resumes_identically
def test_kill_mid_computation_then_resume_is_identical(tmp_path, reference):
    path = tmp_path / "m.zarr"
    proc = spawn("kill", 5, *GRID, "--threads", "1", "--out", str(path))
    proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGKILL
    with pytest.raises(ValueError, match="incomplete"):
        td.open_map(path)
    r = invoke(*GRID, "--out", str(path), "--resume", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["recomputed_chunks"] == 0
    assert_same(td.open_map(path), reference)


# ----------------------------------------------------------------------- 9: a full disk


@pytest.fixture
def small_disk(tmp_path):
    """A real 2 MiB tmpfs (skipped where mounting is not permitted)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({p.stderr.strip() or p.returncode})")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def fill(disk, leave):
    """Fill ``disk`` until about ``leave`` bytes are free."""
    free = os.statvfs(disk).f_bavail * os.statvfs(disk).f_frsize
    (disk / "fill").write_bytes(b"\0" * max(0, free - leave))


def test_netcdf_on_a_full_disk(small_disk, monkeypatch):
    old = small_disk / "m.nc"
    assert invoke(*GRID, "--out", str(old)).exit_code == 0
    before = digest(old)
    fill(small_disk, 8 * 1024)
    r = invoke(*GRID, "--out", str(old), "--force")
    one_error_line(r, "MB are free")  # refused up front: needed vs free
    # past the up-front check (as if something else filled the disk meanwhile): the write
    # fails, the temporary is removed, the old file stays, one line
    monkeypatch.setattr(io, "check_space", lambda *a: None)
    r = invoke(*GRID, "--out", str(old), "--force")
    one_error_line(r, "No space left on device")
    assert digest(old) == before and sorted(os.listdir(small_disk)) == ["fill", "m.nc"]


def test_zarr_on_a_full_disk_is_kept_resumable(small_disk, reference):
    path = small_disk / "m.zarr"
    fill(small_disk, 160 * 1024)
    r = invoke(*GRID, "--out", str(path))
    one_error_line(r, "--resume")
    assert "No space left on device" in r.stderr
    (small_disk / "fill").unlink()
    r = invoke(*GRID, "--out", str(path), "--resume")
    assert r.exit_code == 0, r.output
    assert_same(td.open_map(path), reference)
    assert sorted(os.listdir(small_disk)) == ["m.zarr"]


# ----------------------------------------------------------------------- slow


@pytest.mark.slow
def test_dask_client_holds_the_lock(tmp_path):
    path = tmp_path / "s.zarr"
    args = ["sweep", "--ratio", "5,10", "--c-range", "0.002", "0.03", "--c-points", "48",
            "--theta0-points", "256", "--chunks", "1", "64", "--workers", "1", "--quiet",
            "--out", str(path)]
    proc = subprocess.Popen([sys.executable, "-m", "tetherdyn", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not locks.lock_path(path).exists() and time.time() < deadline:
            time.sleep(0.05)
        r = CliRunner().invoke(cli, [*args[:-2], "--out", str(path), "--resume"])
        one_error_line(r, f"in use by pid {proc.pid}")
    finally:
        proc.kill()
        proc.communicate(timeout=60)


@pytest.mark.slow
def test_figures_force_replaces_figures_and_index(tmp_path):
    from tetherdyn.reports.figures import make_figures

    out = tmp_path / "figs"
    out.mkdir()
    (out / "index.html").write_text("old")
    (out / "mine.txt").write_text("kept")
    written = make_figures(out, grid=16, dpi=50, ratio=5.0, force=True)
    index = (out / "index.html").read_text()
    assert '<td>R</td><td class="num">5</td>' in index  # the ratio given, in the table
    assert all((out / w.file).exists() for w in written)
    assert (out / "mine.txt").read_text() == "kept" and not siblings(out)


def test_force_through_a_symlink_is_refused_and_the_real_store_kept(tmp_path, stored):
    """One rule for every output (issue 30.2): an output path that is a symbolic link is
    refused, even to a store tetherdyn made; neither the link nor its target changes."""
    real = tmp_path / "real.zarr"
    stored(real)
    link = tmp_path / "link.zarr"
    link.symlink_to(real)
    before = sorted(str(q) for q in real.rglob("*"))
    r = invoke(*GRID20, "--out", str(link), "--force")
    one_error_line(r, "is a symbolic link")
    assert link.is_symlink() and td.open_map(real).attrs["ratio"] == 10.0
    assert sorted(str(q) for q in real.rglob("*")) == before
    assert sorted(os.listdir(tmp_path)) == ["link.zarr", "real.zarr"]
