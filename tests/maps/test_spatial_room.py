"""The 3-D writers refuse, before any work, a grid too big for the memory or the disk.

A 3-D map (``map --phi0``, ``map --axes theta0,phi0``) is computed and written whole in
either format, so both formats need it in memory
(:data:`tetherdyn.maps.spatial.BYTES_PER_CELL_3D` a cell, :data:`MEMORY_SHARE` of the
memory available) and its file's size in free space; a 3-D sweep to NetCDF is held whole,
one to Zarr a slice at a time. The probes are replaced in-process: ``psutil``'s available
memory and the free space that :func:`tetherdyn.files.checks.check_space` reads. The
estimate of the file's size is checked against real files.
"""

from __future__ import annotations

import math
import os
from collections import namedtuple
from pathlib import Path

import numpy as np
import psutil
import pytest
from conftest import assert_one_error_line

from tetherdyn.files import checks
from tetherdyn.maps import spatial, spatial_engine
from tetherdyn.maps.inputs import MEMORY_SHARE
from tetherdyn.maps.outputs import grid_bytes
from tetherdyn.maps.spatial import BYTES_PER_CELL_3D, STORED_BYTES_PER_CELL_3D
from tetherdyn.maps.spatial_sweep import sweep

#: a 3-D map of c x theta0 = 2 x 3 cells, a theta0-phi0 map of 2 x 3, a sweep of
#: phi0 x c x theta0 = 2 x 2 x 3 (slices of 6 cells)
MAP3D = ["map", "--ratio", "10", "--phi0", "1deg", "--c-points", "2", "--theta0-points",
         "3", "--quiet"]
PHIMAP = ["map", "--axes", "theta0,phi0", "--c", "0.3", "--ratio", "10", "--phi0-points",
          "2", "--theta0-points", "3", "--quiet"]
SWEEP3D = ["sweep", "--ratio", "10", "--phi0", "0.01,0.02", "--c-points", "2",
           "--theta0-points", "3", "--quiet"]
Usage = namedtuple("Usage", "total used free")
REAL_MEMORY = psutil.virtual_memory


def memory_for(monkeypatch, cells: int) -> None:
    """psutil reports just the memory in which ``cells`` 3-D cells fit (and no more)."""
    need = math.ceil(cells * BYTES_PER_CELL_3D / MEMORY_SHARE)
    real = REAL_MEMORY()  # the rest as it is (others read the total)
    monkeypatch.setattr(psutil, "virtual_memory", lambda: real._replace(available=need))


def free_space(monkeypatch, free: int) -> None:
    """The file system of every output reports ``free`` bytes free."""
    monkeypatch.setattr(checks.shutil, "disk_usage", lambda _: Usage(free, 0, free))


@pytest.fixture
def no_compute(monkeypatch):
    """A refusal must come before any computation: the engines fail if called."""
    def never(*a, **k):
        raise AssertionError("computed although refused")
    monkeypatch.setattr(spatial, "compute_grid", never)  # both 3-D grids' (theta0-c~, theta0-phi0)
    monkeypatch.setattr(spatial_engine, "compute_block", never)


def untouched(folder: Path) -> bool:
    return os.listdir(folder) == []


#: the maps held in memory whole: the (theta0, phi0) map in both formats, the 3-D map's
#: NetCDF (its .zarr is streamed chunk by chunk, as the planar store: issue 24)
WHOLE = [pytest.param(MAP3D, "m.nc", id="map3d-m.nc"),
         pytest.param(PHIMAP, "m.nc", id="phimap-m.nc"),
         pytest.param(PHIMAP, "m.zarr", id="phimap-m.zarr")]


@pytest.mark.parametrize(("args", "name"), WHOLE)
def test_a_3d_map_too_big_for_memory_is_refused_up_front(tmp_path, run_cli, monkeypatch,
                                                        no_compute, args, name):
    memory_for(monkeypatch, 5)  # one cell short of the 6
    r = run_cli(*args, "--out", tmp_path / name)
    assert_one_error_line(r, "6 cells does not fit in memory (at most 5 here)")
    assert ("smaller grid" in r.stderr or ".zarr store" in r.stderr) and untouched(tmp_path)


@pytest.mark.parametrize("args", [MAP3D, PHIMAP], ids=["map3d", "phimap"])
@pytest.mark.parametrize("name", ["m.nc", "m.zarr"])
def test_a_3d_map_that_just_fits_is_written(tmp_path, run_cli, monkeypatch, args, name):
    memory_for(monkeypatch, 6)
    r = run_cli(*args, "--out", tmp_path / name, "--json")
    assert r.exit_code == 0, r.stderr
    assert os.listdir(tmp_path) == [name]


@pytest.mark.parametrize(("args", "name"), WHOLE)
def test_a_3d_map_too_big_for_the_disk_is_refused_up_front(tmp_path, run_cli, monkeypatch,
                                                          no_compute, args, name):
    need = grid_bytes((2, 3), STORED_BYTES_PER_CELL_3D) + checks.SPACE_RESERVE
    free_space(monkeypatch, need - 1)
    r = run_cli(*args, "--out", tmp_path / name)
    assert_one_error_line(r, "MB are free")
    assert str(tmp_path / name) in r.stderr and untouched(tmp_path)


def test_the_3d_sweep_checks_memory_and_disk_up_front(tmp_path, run_cli, monkeypatch,
                                                      no_compute):
    """NetCDF: the whole sweep (12 cells) in memory and on disk; Zarr: streamed chunk by
    chunk (resumable, as the planar store: no memory or space check of the whole)."""
    memory_for(monkeypatch, 11)
    assert_one_error_line(run_cli(*SWEEP3D, "--out", tmp_path / "s.nc"),
                          "12 cells does not fit in memory")
    memory_for(monkeypatch, 12)
    free_space(monkeypatch, grid_bytes((2, 2, 3), STORED_BYTES_PER_CELL_3D)
               + checks.SPACE_RESERVE - 1)
    assert_one_error_line(run_cli(*SWEEP3D, "--out", tmp_path / "s.nc"), "MB are free")
    assert untouched(tmp_path)
    with pytest.raises(ValueError, match="does not fit in memory"):
        memory_for(monkeypatch, 11)
        sweep([0.2, 1.2, 1.4], [0.3, 0.5], 10.0, phi0=[0.01, 0.02])  # in memory


def disk_bytes(p: Path) -> int:
    files = [p] if p.is_file() else [q for q in p.rglob("*") if q.is_file()]
    return sum(q.stat().st_size for q in files)


@pytest.mark.parametrize("name", ["m.nc", "m.zarr"])
def test_the_size_estimate_bounds_the_real_file(tmp_path, name):
    """The estimate (uncompressed variables and coordinates, plus the NetCDF overhead) is
    at least what the writer puts on disk, and for NetCDF (uncompressed) within the
    overhead of it: so the check neither lets through a map that cannot fit nor asks for
    far more than a NetCDF map needs."""
    th, cc = np.linspace(-1.4, 1.4, 60), np.linspace(0.3, 0.7, 40)
    out = tmp_path / name
    spatial.write_spatial_map(str(out), th, cc, 10.0, 0.05)
    estimate, real = grid_bytes((40, 60), STORED_BYTES_PER_CELL_3D), disk_bytes(out)
    assert real <= estimate
    if name.endswith(".nc"):
        assert real >= 40 * 60 * STORED_BYTES_PER_CELL_3D  # the variables, uncompressed
