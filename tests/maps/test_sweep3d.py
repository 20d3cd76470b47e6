"""The 3-D sweep over R, omega0 and phi0 (maps.spatial_sweep, ``sweep --phi0``).

Consistency: a slice in the plane equals the planar sweep's slice exactly (the planar
engine computes it), a slice out of the plane equals the 3-D map at its phi0.

Independent check: scipy solve_ivp (DOP853, rtol 1e-11) on a right-hand side written here,
the tether's unit vector e in the Hill frame (x radial, y along-track, z the orbit
normal; tau = Omega t). From r = L e in Hill's equations r'' + 2 z x r' = G r - (T/m) e,
G = diag(3, 0, -1), with k = L~'/L~:

    e'' = G e - 2 k e' - 2 z x (k e + e') - lam e,
    lam = e.G e - 2 e.(z x e') + |e'|^2          (keeps |e| = 1),
    E3 = |e'|^2 / 2 + e_z^2 / 2 + (3/2)(1 - e_x^2).

A cell is oscillating if E3 < 3/2 at the end of the reel-in, spinning if e_x changed sign
(theta passed +-pi/2) during it or during the hold (ended at the first passage), else
undetermined. The production code integrates a splitting on the sphere in other
variables, so agreement checks both.
"""

import json
import math
import shutil

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from scipy.integrate import solve_ivp

import tetherdyn
from tetherdyn.cli import cli
from tetherdyn.maps.schema import VARIABLES_3D
from tetherdyn.maps.spatial import spatial_map
from tetherdyn.maps.spatial_inputs import parse_angles
from tetherdyn.maps.spatial_sweep import sweep

#: scipy's tolerances: rtol 1e-11 (the brief), atol 1e-13 on unit-size components.
RTOL, ATOL = 1e-11, 1e-13
#: Reference cells this close to E3 = 3/2 have no class resolvable at rtol 1e-11 (the
#: reference's own error over a reel-in is ~1e-9): they are left out of verdicts.
UNRESOLVED = 1e-7
#: Fast pass's E3 error at the default step: measured worst 1.4e-4 near 3/2 at R = 10
#: (maps.spatial_engine); 1e-3 leaves a margin and still fails on a wrong model (a wrong
#: omega0 or phi0 changes E3 by > 1e-2 here).
E3_TOL = 1e-3
#: Fast pass's phi at the end of the reel-in: the same order-4 error, on an O(0.1) angle.
PHI_TOL = 1e-3
#: Short hold (2 pi, as tests/maps/test_map3d_fast.py) so that scipy's hold stays quick.
HOLD = 2 * math.pi
KIND = np.array([0, 1, 1, 3])  # spinning either way is one kind

TH = np.linspace(-1.4, 1.4, 15)
CS = np.array([0.2, 0.35, 0.6])


def _z_cross(v):
    return np.array([-v[1], v[0], 0.0])


def _rhs(k):
    g = np.array([3.0, 0.0, -1.0])

    def f(t, y):
        e, w = y[:3], y[3:]
        kk = k
        acc = g * e - 2 * kk * w - 2 * _z_cross(kk * e + w)
        lam = e @ (g * e) - 2 * e @ _z_cross(w) + w @ w
        return np.concatenate([w, acc - lam * e])
    return f


def _start(theta0, phi0, omega0, phi_rate0=0.0):
    ct, st, cp, sp = math.cos(theta0), math.sin(theta0), math.cos(phi0), math.sin(phi0)
    e = np.array([cp * ct, cp * st, sp])
    d_theta = np.array([-cp * st, cp * ct, 0.0])
    d_phi = np.array([-sp * ct, -sp * st, cp])
    return np.concatenate([e, d_theta * omega0 + d_phi * phi_rate0])


def _e3(y):
    return 0.5 * y[3:] @ y[3:] + 0.5 * y[2] ** 2 + 1.5 * (1.0 - y[0] ** 2)


def _reference(c, ratio, theta0, phi0, omega0, hold):
    """(kind 0/1/3, E3 and phi at the end of the reel-in) by scipy, exponential law."""
    tau_r = math.log(ratio) / c

    def cross(t, y):
        return y[0]

    sol = solve_ivp(_rhs(-c), (0.0, tau_r), _start(theta0, phi0, omega0), method="DOP853",
                    rtol=RTOL, atol=ATOL, events=cross)
    y = sol.y[:, -1]
    energy, phi = float(_e3(y)), math.asin(max(-1.0, min(1.0, y[2])))
    if energy < 1.5:
        return 0, energy, phi
    if np.any(sol.t_events[0] > 1e-9):
        return 1, energy, phi
    cross.terminal = True
    sol = solve_ivp(_rhs(0.0), (tau_r, tau_r + hold), y, method="DOP853", rtol=RTOL,
                    atol=ATOL, events=cross)
    return (1 if sol.status == 1 else 3), energy, phi


@pytest.fixture(scope="module")
def small():
    """R in {5, 10}, omega0 in {0, 0.05}, phi0 in {0, 0.05}: 8 slices of 3 x 15 cells."""
    return sweep(TH, CS, [5.0, 10.0], [0.0, 0.05], phi0=[0.0, 0.05], hold=HOLD)


def test_dims_coords_and_cf_attrs(small):
    """The planar sweep's dims with phi0 added, its coordinates' CF attrs, phi0 in rad and
    phi0_deg in degrees, the 3-D state codes, and the planar sweep's global attrs."""
    ds = small
    assert ds.state.dims == ("ratio", "omega0", "phi0", "c", "theta0")
    assert set(ds.data_vars) == set(VARIABLES_3D)
    assert ds.phi0.attrs["units"] == "rad" and "long_name" in ds.phi0.attrs
    assert ds.phi0_deg.attrs["units"] == "degree"
    assert np.allclose(ds.phi0_deg.values, np.degrees(ds.phi0.values), rtol=0, atol=1e-12)
    assert list(ds.state.attrs["flag_values"]) == [0, 1, 2, 3]
    planar = tetherdyn.sweep(TH[:2], CS[:1], [5.0, 10.0], [0.0, 0.1])
    assert ds.ratio.attrs == planar.ratio.attrs and ds.omega0.attrs == planar.omega0.attrs
    assert ds.ratio.attrs["units"] == "1" and "long_name" in ds.omega0.attrs
    for key in ("Conventions", "institution", "references", "tetherdyn_version"):
        assert ds.attrs[key] == planar.attrs[key]
    assert ds.attrs["hold"] == HOLD and ds.attrs["planar_slices"] == 4
    assert ds.attrs["undetermined_fraction"] == pytest.approx(float(np.mean(ds.state == 3)))


def test_planar_slice_equals_planar_sweep_exactly(small):
    """Every phi0 = 0 slice equals the planar sweep's slice at its (R, omega0), value for
    value, in every variable; phi_end is 0 there."""
    planar = tetherdyn.sweep(TH, CS, [5.0, 10.0], [0.0, 0.05])
    flat = small.sel(phi0=0.0)
    assert set(planar.data_vars) | {"phi_end"} == set(flat.data_vars)
    for name in planar.data_vars:
        assert np.array_equal(flat[name].values, planar[name].values, equal_nan=True), name
    assert np.all(flat.phi_end.values == 0.0)
    assert 0 in flat.state.values and 1 in flat.state.values  # not a trivial slice


def test_phi_slice_equals_spatial_map(small):
    """A phi0 != 0 slice equals the 3-D map at that phi0 (the same engine): cheap
    consistency of the loop's indexing (R, omega0, phi0 to the right slice)."""
    for r in (5.0, 10.0):
        for w in (0.0, 0.05):
            ref = spatial_map(TH, CS, r, 0.05, 0.0, w, hold=HOLD)
            got = small.sel(ratio=r, omega0=w, phi0=0.05)
            for name in VARIABLES_3D:
                assert np.array_equal(got[name].values, ref[name].values, equal_nan=True), (
                    r, w, name)


def test_cells_against_scipy(small):
    """Cells of the slice R = 5, omega0 = 0.05, phi0 = 0.05 against scipy on the unit-vector
    RHS above: every resolvable verdict equal; E3 and phi at the end of the reel-in within
    E3_TOL and PHI_TOL on oscillating cells (never stopped early)."""
    got = small.sel(ratio=5.0, omega0=0.05, phi0=0.05)
    n = 0
    kinds = set()
    for i, c in enumerate(CS):
        for j in range(1, 14, 3):
            kind, energy, phi = _reference(float(c), 5.0, float(TH[j]), 0.05, 0.05, HOLD)
            if abs(energy - 1.5) < UNRESOLVED:
                continue
            state = int(got.state.values[i, j])
            assert KIND[state] == kind, (c, TH[j], state, kind, energy)
            if kind == 0:
                assert got.energy.values[i, j] == pytest.approx(energy, abs=E3_TOL)
                assert got.phi_end.values[i, j] == pytest.approx(phi, abs=PHI_TOL)
            kinds.add(kind)
            n += 1
    assert n >= 12 and {0, 1} <= kinds


def _grid():
    return np.linspace(-1.2, 1.2, 7), np.array([0.3, 0.5])


def test_zarr_written_slice_by_slice_keeps_finished_slices_and_resumes(tmp_path):
    """Interrupted after two slices (one chunk each), the store holds those two (equal to the
    in-memory sweep's) and fill values elsewhere, marked incomplete; resume computes the rest
    and the whole equals the in-memory sweep; resuming with other parameters is refused."""
    th, cs = _grid()
    phis = [0.0, 0.04, -0.04]
    want = sweep(th, cs, 10.0, phi0=phis)
    out = tmp_path / "s.zarr"

    def stop_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(th, cs, 10.0, phi0=phis, out=out, progress=stop_after_two, chunks=(2, 7),
              threads=1)  # one thread: the chunks finish in order
    part = xr.open_zarr(out, consolidated=False).load()
    assert part.attrs["complete"] is False
    for k in VARIABLES_3D:
        assert np.array_equal(part[k].values[:2], want[k].values[:2], equal_nan=True), k
    assert np.all(part.state.values[2] == -1) and np.all(np.isnan(part.energy.values[2]))
    with pytest.raises(ValueError, match="different ratio"):
        sweep(th, cs, 5.0, phi0=phis, out=out, resume=True, chunks=(2, 7))
    seen = []
    ds = sweep(th, cs, 10.0, phi0=phis, out=out, resume=True, chunks=(2, 7),
               progress=lambda d, t: seen.append((d, t)))
    assert seen[0] == (0, 1) and seen[-1] == (1, 1)  # only the missing slice ran
    assert ds.attrs["complete"] is True and ds.attrs["resumed"] is True
    for k in VARIABLES_3D:
        assert np.array_equal(ds[k].values, want[k].values, equal_nan=True), k
    assert ds.attrs["refined"] == want.attrs["refined"]
    with pytest.raises(ValueError, match="exists"):
        sweep(th, cs, 10.0, phi0=phis, out=out)


def _cli_sweep(out, *extra):
    args = ["sweep", "--phi0", "0,0.05,0.1", "--c-points", "6", "--theta0-points", "9",
            "--hold", "6.3", "--quiet", "--json", "--out", str(out), *extra]
    return CliRunner().invoke(cli, args)


def _same_stores(a, b):
    with xr.open_zarr(a) as x, xr.open_zarr(b) as y:
        return all(np.array_equal(x[v].values, y[v].values, equal_nan=True)
                   for v in VARIABLES_3D)


def test_resume_recomputes_a_deleted_or_corrupted_slice(tmp_path):
    """A deleted chunk file of ``state`` reads as -1 (not computed, never oscillating); a
    chunk overwritten with other bytes, or with another slice's valid chunk, fails its
    checksum. ``--resume`` recomputes exactly those chunks (a ``note:`` line,
    ``recomputed_chunks``) and the store equals an uninterrupted one, summary included."""
    whole = tmp_path / "whole.zarr"
    r = _cli_sweep(whole)
    assert r.exit_code == 0, r.output
    want = json.loads(r.stdout)
    assert want["recomputed_chunks"] == 0
    for case in ("deleted", "garbage", "swapped"):
        st = tmp_path / f"{case}.zarr"
        shutil.copytree(whole, st)
        chunk = st / "state" / "c" / "1" / "0" / "0"  # slice phi0 = 0.05 (one chunk)
        if case == "deleted":
            chunk.unlink()
            with xr.open_zarr(st) as ds:  # an unfinished slice: state -1, not oscillating
                assert np.all(ds.state.values[1] == -1)
        elif case == "garbage":
            with open(st / "energy" / "c" / "2" / "0" / "0", "r+b") as fh:
                fh.seek(5)
                fh.write(b"\x00garbage\xff" * 3)
        else:
            # another slice's valid chunk (its energies differ: the states may not)
            shutil.copyfile(st / "energy" / "c" / "0" / "0" / "0",
                            st / "energy" / "c" / "1" / "0" / "0")
        r = _cli_sweep(st, "--resume")
        assert r.exit_code == 0, (case, r.output)
        got = json.loads(r.stdout)
        assert got["recomputed_chunks"] == 1, case
        assert "note: 1 of 3 chunk(s) marked done" in r.stderr, r.stderr
        for k, v in want.items():
            if k not in ("out", "seconds", "recomputed_chunks", "inputs"):
                assert got[k] == v, (case, k)
        assert _same_stores(whole, st), case
        with xr.open_zarr(st) as ds:
            assert ds.attrs["complete"] is True and ds.attrs["resumed"] is True


def test_damaged_or_old_store_is_one_line(tmp_path):
    """A store missing an array, with unreadable records or root metadata, or written
    before the 3-D chunk records, is refused on --resume with one ``error:`` line naming it
    (exit 2, the store unchanged)."""
    whole = tmp_path / "whole.zarr"
    assert _cli_sweep(whole).exit_code == 0

    def spoil_old(st):
        meta = json.loads((st / "zarr.json").read_text())
        del meta["attributes"]["tetherdyn_store"]
        meta.pop("consolidated_metadata", None)
        (st / "zarr.json").write_text(json.dumps(meta))

    for spoil, why in ((lambda st: shutil.rmtree(st / "state"), "state"),
                       (lambda st: (st / "tetherdyn" / "chunk_stats" / "zarr.json").write_text(
                           "{bad"), "chunk_stats"),
                       (lambda st: (st / "zarr.json").write_text("{bad"), "zarr.json"),
                       (spoil_old, "older tetherdyn")):
        st = tmp_path / "st.zarr"
        shutil.rmtree(st, ignore_errors=True)
        shutil.copytree(whole, st)
        spoil(st)
        before = sorted(str(q) for q in st.rglob("*"))
        r = _cli_sweep(st, "--resume")
        lines = r.stderr.strip().splitlines()
        assert r.exit_code == 2 and len(lines) == 1, (why, r.output)
        assert lines[0].startswith("error: cannot resume") and why in lines[0], lines
        assert sorted(str(q) for q in st.rglob("*")) == before


def test_netcdf_and_scalar_phi0(tmp_path):
    """A scalar phi0 is an attr, not a dimension; the .nc file holds the same Dataset."""
    th, cs = _grid()
    out = tmp_path / "s.nc"
    ds = sweep(th, cs, [5.0, 10.0], phi0=0.04, out=out)
    assert ds.state.dims == ("ratio", "c", "theta0") and ds.attrs["phi0"] == 0.04
    with xr.open_dataset(out) as back:
        assert np.array_equal(back.state.values, ds.state.values)
    ref = spatial_map(th, cs, 10.0, 0.04)
    assert np.array_equal(ds.state.values[1], ref.state.values)


def test_parse_angles_and_bad_input():
    assert parse_angles("--phi0", "0:2deg:3") == pytest.approx(np.radians([0, 1, 2]))
    assert parse_angles("--phi0", "1e-3deg") == pytest.approx(math.radians(1e-3))
    for bad in ("0:1:0", "0:1:x", "0:1", "a,b", "nan", ""):
        with pytest.raises(ValueError, match="--phi0"):
            parse_angles("--phi0", bad)
    th, cs = _grid()
    for phi0, msg in (([0.0, 2.0], "phi0 must be in"), ([0.1, 0.1], "distinct"),
                      (-1.6, "phi0 must be in")):
        with pytest.raises(ValueError, match=msg):
            sweep(th, cs, 10.0, phi0=phi0)


def test_cli_sweep_phi0(tmp_path):
    """``sweep --phi0 A:B:N`` with deg writes the sweep (phi0 in rad); bad phi0 or N < 1 is
    one ``error:`` line, exit 2 and no file."""
    out = tmp_path / "s.nc"
    args = ["sweep", "--ratio", "5,10", "--c-points", "2", "--theta0-points", "5",
            "--quiet", "--json"]
    r = CliRunner().invoke(cli, [*args, "--phi0", "0:2deg:3", "--out", str(out)])
    assert r.exit_code == 0, r.output
    s = json.loads(r.stdout)
    assert s["dims"] == ["ratio", "phi0", "c", "theta0"] and s["cells"] == 2 * 3 * 2 * 5
    with xr.open_dataset(out) as ds:
        assert ds.phi0.values == pytest.approx(np.radians([0.0, 1.0, 2.0]), abs=1e-15)
    for phi, why in (("0:100deg:3", "phi0 must be in"), ("-2", "phi0 must be in"),
                     ("0:1deg:0", "N in")):
        bad = tmp_path / "bad.nc"
        r = CliRunner().invoke(cli, [*args, "--phi0", phi, "--out", str(bad)])
        assert r.exit_code == 2, (phi, r.output)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error:") and why in lines[0], lines
        assert not bad.exists()


@pytest.mark.slow
def test_many_cells_against_scipy():
    """A 6 x 25 slice at R = 10, phi0 = 3 deg, omega0 = -0.02 against scipy: every
    resolvable verdict equal."""
    th = np.linspace(-1.5, 1.5, 25)
    cs = np.linspace(0.1, 0.7, 6)
    ds = sweep(th, cs, 10.0, [-0.02, 0.0], phi0=[0.0, math.radians(3.0)], hold=HOLD)
    got = ds.sel(omega0=-0.02).isel(phi0=1)
    for i, c in enumerate(cs):
        for j, t in enumerate(th):
            kind, energy, _ = _reference(float(c), 10.0, float(t), math.radians(3.0), -0.02,
                                         HOLD)
            if abs(energy - 1.5) >= UNRESOLVED:
                assert KIND[int(got.state.values[i, j])] == kind, (c, t)
