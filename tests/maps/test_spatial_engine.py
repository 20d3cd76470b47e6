"""The 3-D model on the shared map engine: chunking, a checksummed store resumed after a real
``kill -9``, Dask, boundaries and the criterion option of ``map --phi0`` / ``sweep --phi0``.

Independent references: the planar map (``tetherdyn.sweep``) at phi0 = 0, bit for bit; and a
scipy ``solve_ivp`` DOP853 integration of the 3-D equations written here (the unit vector e
in the Hill frame, a third formulation: the package integrates the angles' splitting on the
sphere and its own compiled DOP853), for the classes on either side of every refined 3-D
boundary.
"""

import json
import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from reference import hill_rhs_3d
from scipy.integrate import solve_ivp

import tetherdyn as td
from tetherdyn.cli import cli
from tetherdyn.maps.boundary import boundaries
from tetherdyn.maps.inputs import build_grid
from tetherdyn.maps.models import MODELS
from tetherdyn.maps.schema import SPATIAL_SCHEMA, VARIABLES, VARIABLES_3D, checksum
from tetherdyn.maps.spatial_sweep import sweep

#: A short hold (2 pi) keeps the 3-D cells and scipy's hold quick.
HOLD = 2 * math.pi
PHI0 = 0.05
TH = np.linspace(-1.4, 1.4, 13)
CS = np.array([0.25, 0.4, 0.6])
#: The CLI's grid: 4 c~ rows x 12 theta0, chunks of 1 x 6: 8 chunks.
CELLS = ["--c-points", "4", "--theta0-points", "12", "--hold", "6.3", "--chunks", "1", "6",
         "--quiet"]
GRID = ["--ratio", "10", *CELLS, "--threads", "1"]
#: scipy's tolerances: rtol 1e-11, atol 1e-13 on unit-size components.
RTOL, ATOL = 1e-11, 1e-13
#: States on either side of a boundary are checked this far beyond the root (rad): far
#: above the bisection's bracket (tol 1e-7) and scipy's error on theta0 (E3's error ~1e-9
#: over slopes of order 1).
BESIDE = 2e-5
KIND = np.array([0, 1, 1, 3])  # spinning either way is one kind


def same(a, b, names=VARIABLES_3D):
    for k in names:
        assert np.array_equal(a[k].values, b[k].values, equal_nan=True), k


# --------------------------------------------------------------- the independent reference

def _kind(c, ratio, theta0, phi0, hold):
    """0 oscillating (E3 < 3/2 at the end of the reel-in), 1 spinning (theta passed +-pi/2
    during the reel-in, or in the hold), 3 undetermined; and E3 at the end."""
    ct, st, cp, sp = math.cos(theta0), math.sin(theta0), math.cos(phi0), math.sin(phi0)
    y0 = np.array([cp * ct, cp * st, sp, 0.0, 0.0, 0.0])
    tau_r = math.log(ratio) / c

    def cross(t, y):
        return y[0]

    sol = solve_ivp(hill_rhs_3d(-c), (0.0, tau_r), y0, method="DOP853", rtol=RTOL, atol=ATOL,
                    events=cross)
    y = sol.y[:, -1]
    e3 = 0.5 * y[3:] @ y[3:] + 0.5 * y[2] ** 2 + 1.5 * (1.0 - y[0] ** 2)
    if e3 < 1.5:
        return 0, e3
    if np.any(sol.t_events[0] > 1e-9):
        return 1, e3
    cross.terminal = True
    sol = solve_ivp(hill_rhs_3d(0.0), (tau_r, tau_r + hold), y, method="DOP853", rtol=RTOL,
                    atol=ATOL, events=cross)
    return (1 if sol.status == 1 else 3), e3


# ------------------------------------------------------------------------------ the engine

@pytest.fixture(scope="module")
def whole():
    """The 3-D map at PHI0 in one chunk, and the sweep over phi0 = 0, PHI0 in small chunks."""
    one = sweep(TH, CS, 10.0, phi0=PHI0, hold=HOLD, chunks=(3, 13), threads=1)
    parts = sweep(TH, CS, 10.0, phi0=[0.0, PHI0], hold=HOLD, chunks=(2, 4), threads=2)
    return one, parts


def test_chunking_changes_nothing_and_the_plane_is_the_planar_map(whole):
    """Chunks of 2 x 4 (halo columns across their edges) give the one-chunk map value for
    value; the phi0 = 0 slice is the planar map bit for bit (phi_end 0); the checksum covers
    phi_end."""
    one, parts = whole
    same(parts.isel(phi0=1), one)
    assert one.attrs["refined"] == parts.attrs["refined"] - td.sweep(
        TH, CS, 10.0, chunks=(2, 4)).attrs["refined"]
    planar = td.sweep(TH, CS, 10.0)
    plane = parts.isel(phi0=0)
    same(plane, planar, names=VARIABLES)
    assert np.all(plane.phi_end.values == 0.0)
    assert set(np.unique(one.state.values)) <= {0, 1, 2, 3}
    data = {k: one[k].values for k in VARIABLES_3D}
    moved = {**data, "phi_end": data["phi_end"] + 1e-15}
    assert checksum(data, SPATIAL_SCHEMA) != checksum(moved, SPATIAL_SCHEMA)


#: A child that runs ``map --phi0`` and SIGKILLs itself after the Nth chunk is written.
CHILD = r"""
import os, signal, sys
from tetherdyn.maps import store
from tetherdyn.cli import cli
n, args = int(sys.argv[1]), sys.argv[2:]
put, count = store.put_block, [0]
def put_block(arrays, it, block):
    put(arrays, it, block)
    count[0] += 1
    if count[0] == n:
        os.kill(os.getpid(), signal.SIGKILL)
store.put_block = put_block
cli(args)
"""


@pytest.mark.slow  # ~5 s: a second process loads the kernels; the fast sibling (Ctrl-C in
# process, then resume) is tests/maps/test_sweep3d.py::test_zarr_written_slice_by_slice_...
def test_kill_9_then_resume_is_identical_and_every_checksum_verifies(tmp_path):
    """A real process writing a 3-D store is SIGKILLed after 3 of 8 chunks; the store is
    incomplete, ``--resume`` computes the rest (recomputing none: the kill tore no recorded
    chunk) and equals the uninterrupted in-memory map; every chunk's record holds the
    checksum of its stored data, recomputed here."""
    import zarr

    path = tmp_path / "m.zarr"
    args = ["map", "--phi0", "3deg", *GRID, "--out", str(path)]
    proc = subprocess.run([sys.executable, "-c", CHILD, "3", *args], capture_output=True,
                          text=True, timeout=300, env={**os.environ})
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    with pytest.raises(ValueError, match="incomplete"):
        td.open_map(path)
    r = CliRunner().invoke(cli, [*args, "--resume", "--json"])
    assert r.exit_code == 0, r.output
    got = json.loads(r.stdout)
    assert got["recomputed_chunks"] == 0 and got["cells"] == 48
    th, c = build_grid(10.0, None, 4, (-math.pi / 2, math.pi / 2), 12)
    want = sweep(th, c, 10.0, phi0=math.radians(3.0), hold=6.3)
    stored = td.open_map(path)
    same(stored, want)
    assert stored.attrs["complete"] and stored.attrs["resumed"]
    # and the independent reference on cells of chunks written before and after the kill
    checked = 0
    for i, j in ((0, 3), (2, 7), (3, 11)):
        kind, e3 = _kind(float(c[i]), 10.0, float(th[j]), math.radians(3.0), 6.3)
        if abs(e3 - 1.5) >= 1e-7:
            assert KIND[int(stored.state.values[i, j])] == kind, (i, j)
            checked += 1
    assert checked >= 2
    assert stored.attrs["evaluations"] >= want.attrs["evaluations"]  # halo columns count
    group = zarr.open_group(str(path), mode="r")
    records = np.asarray(group["tetherdyn/chunk_stats"])
    assert records.shape == (4, 2, 10) and np.all(records[..., 0] == 1)
    for i in range(4):
        for j in range(2):
            region = (slice(i, i + 1), slice(6 * j, 6 * j + 6))
            data = {k: np.asarray(group[k][region]).astype(SPATIAL_SCHEMA.dtype[k])
                    for k in VARIABLES_3D}
            assert checksum(data, SPATIAL_SCHEMA) == records[i, j, -1]


def test_resume_refuses_other_parameters_and_a_planar_store(tmp_path):
    """A 3-D store resumed with another phi0 or as a planar map (and the reverse) is one
    ``error:`` line, exit 2."""
    path = tmp_path / "m.zarr"
    args = ["map", *GRID, "--out", str(path)]
    assert CliRunner().invoke(cli, [*args, "--phi0", "3deg"]).exit_code == 0
    for extra, why in ((["--phi0", "2deg"], "different phi0"),
                       ([], "holds a 3-D map or sweep, not a planar one")):
        r = CliRunner().invoke(cli, [*args, *extra, "--resume"])
        assert r.exit_code == 2 and why in r.stderr, r.output
        assert len(r.stderr.strip().splitlines()) == 1


def test_criterion_is_the_models_capability(tmp_path):
    """The 3-D model takes both criteria (its declared capabilities); the theta0,phi0 map,
    on its own engine yet, refuses sign-change naming what it takes; nothing is written."""
    out = tmp_path / "m.nc"
    r = CliRunner().invoke(cli, ["map", "--axes", "theta0,phi0", "--c", "0.3", "--phi0-range",
                                 "0.01", "0.02", "--phi0-points", "2", "--theta0-points", "3",
                                 "--criterion", "sign-change", "--out", str(out)])
    assert r.exit_code == 2 and "does not take --criterion sign-change" in r.stderr
    assert not out.exists()
    assert MODELS["spatial"].capabilities.criteria == ("energy", "sign-change")


# ------------------------------------------------------------------------------ boundaries

@pytest.fixture(scope="module")
def table(whole):
    _, parts = whole
    return parts, boundaries(parts, tol=1e-7, workers=2)


def test_boundaries_in_the_plane_are_the_planar_maps(table):
    """The phi0 = 0 slice's boundaries (root-found by the planar path) equal the planar
    map's, value for value."""
    _, t = table
    planar = boundaries(td.sweep(TH, CS, 10.0), tol=1e-7, workers=1)
    plane = t[t.phi0 == 0.0].drop(columns="phi0").reset_index(drop=True)
    assert len(plane) == len(planar) > 0
    for k in planar.columns:
        assert plane[k].tolist() == planar[k].tolist(), k


def test_boundaries_out_of_the_plane_against_scipy(table):
    """At phi0 = PHI0 every boundary separates the classes it names: scipy's 3-D kinds at
    BESIDE below and above it are those of state_below and state_above (spinning either
    way one kind), wherever E3 there is resolvable (1e-7 from 3/2)."""
    _, t = table
    out = t[t.phi0 == PHI0]
    assert len(out) > 0 and set(out.method) == {"reference"}
    assert (out.bracket <= 1e-7).all()
    checked = 0
    for row in out.itertuples():
        for x, state in ((row.theta0_boundary - BESIDE, row.state_below),
                         (row.theta0_boundary + BESIDE, row.state_above)):
            kind, e3 = _kind(row.c, 10.0, x, PHI0, HOLD)
            if abs(e3 - 1.5) >= 1e-7:
                assert kind == KIND[state], (row, x)
                checked += 1
    assert checked >= len(out)


def test_map_phi0_boundaries_csv(tmp_path):
    """``map --phi0 --boundaries`` writes the 3-D table as CSV, the states by name (the 3-D
    ones among them) and phi0 echoed in the header."""
    import pandas as pd

    csv = tmp_path / "b.csv"
    r = CliRunner().invoke(cli, ["map", "--phi0", "3deg", *GRID, "--out",
                                 str(tmp_path / "m.nc"), "--boundaries", str(csv),
                                 "--tol", "1e-6", "--json"])
    assert r.exit_code == 0, r.output
    got = pd.read_csv(csv, comment="#")
    assert json.loads(r.stdout)["boundaries"] == len(got) > 0
    head = [x for x in csv.read_text().splitlines() if x.startswith("#")]
    assert any("undetermined (3)" in x for x in head)
    assert any("phi0=0.0523599" in x for x in head)
    assert set(got.state_below) | set(got.state_above) <= set(SPATIAL_SCHEMA.state_names)


# ------------------------------------------------------------------------------------ Dask

@pytest.mark.slow  # ~10 s: a LocalCluster of two worker processes (real, on loopback)
def test_workers_and_scheduler_equal_the_local_engine(tmp_path):
    """``map --phi0 --workers 2`` (a LocalCluster) and ``sweep --phi0 --scheduler`` (a
    running scheduler on loopback) write the local engine's stores value for value."""
    from distributed import LocalCluster

    local, dask = tmp_path / "local.zarr", tmp_path / "dask.zarr"
    args = ["map", "--phi0", "3deg", *GRID]
    assert CliRunner().invoke(cli, [*args, "--out", str(local)]).exit_code == 0
    r = CliRunner().invoke(cli, ["map", "--phi0", "3deg", "--ratio", "10", *CELLS,
                                 "--workers", "2", "--out", str(dask)])
    assert r.exit_code == 0, r.output
    same(td.open_map(local), td.open_map(dask))
    sw_args = ["sweep", "--phi0", "0,3deg", "--ratio", "5,10", *CELLS]
    local, dask = tmp_path / "slocal.zarr", tmp_path / "sdask.zarr"
    assert CliRunner().invoke(cli, [*sw_args, "--out", str(local)]).exit_code == 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        r = CliRunner().invoke(cli, [*sw_args, "--scheduler", cluster.scheduler_address,
                                     "--out", str(dask)])
    assert r.exit_code == 0, r.output
    a, b = td.open_map(local), td.open_map(dask)
    same(a, b)
    assert a.state.dims == ("ratio", "phi0", "c", "theta0")
    th, c = build_grid(5.0, None, 4, (-math.pi / 2, math.pi / 2), 12)
    same(b.isel(phi0=0), td.sweep(th, c, [5.0, 10.0]), names=VARIABLES)
    with xr.open_zarr(dask) as ds:
        assert ds.attrs["complete"] is True
