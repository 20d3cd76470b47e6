"""The note's sign-change criterion out of the orbital plane: ``map --phi0`` and ``sweep
--phi0`` with ``--criterion sign-change`` (issue 24).

A cell oscillates when theta' changes sign during the hold after the reel-in (every cell
is held, for the planar criterion's hold, 40 by default), else it spins the way theta' goes
at the reel's end. Independent references: scipy's ``solve_ivp`` DOP853 on the Hill-frame
unit-vector equations of ``tests/reference.py`` (a formulation the package does not use),
with the turn of theta' found by an event on e_x e_y' - e_y e_x' (theta' times the in-plane
projection's rho^2 = e_x^2 + e_y^2 > 0) and by a scan of the dense output at 40 points a
step (a dip below 0 and back within one step has no sign change at its ends); and, in the
plane, the planar sign-change map, bit for bit.
"""

import math

import numpy as np
import pytest
from click.testing import CliRunner
from reference import hill_rhs_3d
from scipy.integrate import solve_ivp

import tetherdyn as td
from tetherdyn.cli import cli
from tetherdyn.maps.boundary import boundaries
from tetherdyn.maps.spatial_sweep import sweep

RATIO, PHI0, HOLD = 10.0, 0.05, 40.0
#: Rows where out-of-plane retrograde spins turn in the hold (found on a 31 x 8 map at
#: R = 10, phi0 = 0.05: there the two criteria disagree, at theta0 = 0 and -0.2), and
#: theta0 near the lower equilibrium (scipy takes ~0.5 s a cell on average here; the slow
#: grid adds a third row, the theta0 between and the fast spins, E3 up to ~6,500, ~1.6 s a
#: cell).
CS = np.array([0.1 + 0.6 / 7, 0.1 + 1.2 / 7])
TH = np.array([-0.2, 0.0, 0.3])
SLOW_GRID = (np.array([0.1 + 0.6 / 7, 0.1 + 1.2 / 7, 0.5]), np.linspace(-0.4, 0.4, 9))
#: scipy's tolerances on unit-size components.
RTOL, ATOL = 1e-11, 1e-13
#: A turn within this of the reel's end is theta' ~ 0 there: a verdict not resolvable.
AT_START = 1e-9
#: Points of scipy's dense output scanned for a turn in each of its steps.
SCAN = 40
#: Cells whose theta' dips below 0 for ~0.04 time units (by ~3e-3) while the tether swings
#: through the plane, with no other kind next to them: the outside audit's (c~, theta0,
#: phi0, R), each a 1 x 1 map (the fast pass's step ends read the dip at ~0.07).
DIPS = [(0.05 + 0.55 * 18 / 39, -1.5 + 3.0 * 30 / 39, math.radians(30.0), 3.0),
        (0.05 + 0.55 * 35 / 39, -1.5 + 3.0 * 26 / 39, math.radians(30.0), 3.0),
        (0.05 + 0.55 * 23 / 39, -1.5 + 3.0 * 26 / 39, math.radians(60.0), 3.0),
        (0.05 + 0.55 * 37 / 39, -1.5 + 3.0 * 31 / 39, math.radians(60.0), 3.0)]


def scipy_kinds(c, theta0, phi0=PHI0, hold=HOLD, ratio=RATIO):
    """(sign-change state, energy verdict oscillating?, E3) of one cell by scipy: the
    reel-in, then the hold ended at the first turn of theta' (0 oscillating, 1 / 2 spinning
    prograde / retrograde by theta' at the reel's end)."""
    ct, st, cp, sp = math.cos(theta0), math.sin(theta0), math.cos(phi0), math.sin(phi0)
    y0 = np.array([cp * ct, cp * st, sp, 0.0, 0.0, 0.0])
    tau_r = math.log(ratio) / c
    y = solve_ivp(hill_rhs_3d(-c), (0.0, tau_r), y0, method="DOP853", rtol=RTOL,
                  atol=ATOL).y[:, -1]
    e3 = 0.5 * y[3:] @ y[3:] + 0.5 * y[2] ** 2 + 1.5 * (1.0 - y[0] ** 2)
    rate = y[0] * y[4] - y[1] * y[3]  # theta' rho^2

    def turn(t, y):
        return y[0] * y[4] - y[1] * y[3]

    sol = solve_ivp(hill_rhs_3d(0.0), (tau_r, tau_r + hold), y, method="DOP853", rtol=RTOL,
                    atol=ATOL, events=turn, dense_output=True)
    t = np.concatenate([np.linspace(a, b, SCAN, endpoint=False)
                        for a, b in zip(sol.t[:-1], sol.t[1:], strict=True)])
    t = t[t > tau_r + AT_START]
    z = sol.sol(t)
    turned = (np.any(sol.t_events[0] > tau_r + AT_START)
              or bool(np.any((z[0] * z[4] - z[1] * z[3]) * rate < 0.0)))
    return (0 if turned else 1 if rate > 0 else 2), e3 < 1.5, e3


def _maps(cs, th):
    """The 3-D map by each criterion at PHI0, in small chunks."""
    turns = sweep(th, cs, RATIO, phi0=PHI0, criterion="sign-change", chunks=(1, 4),
                  threads=2)
    energy = sweep(th, cs, RATIO, phi0=PHI0, chunks=(1, 4), threads=2)
    return turns, energy


@pytest.fixture(scope="module")
def maps():
    return _maps(CS, TH)


@pytest.mark.slow  # ~5 s of scipy; fast: the dips below, each cell against scipy
@pytest.mark.parametrize("grid", ["default", "wide"])
def test_the_3d_sign_change_map_against_scipy(maps, grid):
    """Every cell's sign-change state is scipy's (and E3 where it is below 3, to the fast
    pass's error; fast spins' E3 is off by up to ~0.3 %), where the two criteria disagree too (a
    retrograde spin out of the plane whose theta' turns in the hold: the energy criterion
    says spinning, the note's test oscillating), which this grid has."""
    cs, ths = (CS, TH) if grid == "default" else SLOW_GRID
    turns, energy = maps if grid == "default" else _maps(cs, ths)
    assert turns.attrs["hold"] == HOLD and turns.attrs["criterion"].startswith("sign-change")
    disagree = 0
    for i, c in enumerate(cs):
        for j, th in enumerate(ths):
            state, osc_by_energy, e3 = scipy_kinds(float(c), float(th))
            assert int(turns.state.values[i, j]) == state, (c, th, e3)
            if e3 < 3.0:  # the fast pass's E3, fourth order at step 0.2 (numerics.spatial)
                assert float(turns.energy.values[i, j]) == pytest.approx(e3, abs=2e-4)
            disagree += (state == 0) != osc_by_energy
            if (state == 0) != osc_by_energy:  # the energy map says what E3 says
                assert (int(energy.state.values[i, j]) == 0) == osc_by_energy
    assert disagree >= 2
    assert int(np.sum((turns.state.values == 0) != (energy.state.values == 0))) == disagree
    assert not np.any(turns.state.values == 3)  # every cell decided


@pytest.mark.parametrize("cell", [*DIPS[:2], *(pytest.param(d, marks=pytest.mark.slow)
                                               for d in DIPS[2:])])
def test_a_dip_of_theta_below_zero_between_step_ends_is_a_turn(cell):
    """A cell alone (no neighbour of another kind) whose theta' turns only for ~0.04 time
    units: the fast pass's doubt (|q| below TURN_DOUBT at a hold step's end) sends it to the
    halvings and, while still in doubt, the reference, which checks theta' inside its steps
    too; scipy agrees."""
    c, th, phi0, ratio = cell
    state, _, e3 = scipy_kinds(c, th, phi0=phi0, ratio=ratio)
    got = sweep([th], [c], ratio, phi0=phi0, criterion="sign-change", threads=1)
    assert state == 0 and int(got.state.values.ravel()[0]) == 0, e3
    assert got.attrs["refined"] == 1  # by the halvings, or on to the reference


def test_chunks_and_the_plane(maps):
    """The chunking changes nothing; the phi0 = 0 slice of a sign-change sweep is the
    planar sign-change map, bit for bit (the planar kernels, the same hold)."""
    turns, _ = maps
    whole = sweep(TH, CS, RATIO, phi0=[0.0, PHI0], criterion="sign-change",
                  chunks=(3, 9), threads=1)
    for k in ("state", "energy", "phi_end", "tumbled", "uncertain"):
        assert np.array_equal(whole[k].sel(phi0=PHI0).values, turns[k].values), k
    planar = td.sweep(TH, CS, RATIO, criterion="sign-change")
    assert planar.attrs["hold"] == HOLD
    for k in ("state", "energy"):
        assert np.array_equal(whole[k].sel(phi0=0.0).values, planar[k].values), k


def test_a_stored_map_keeps_its_criterion(maps):
    """What boundaries and resume rebuild from a 3-D map's attrs is a sign-change spec with
    its hold (the criterion attr is in words: CRITERIA_3D)."""
    from tetherdyn.maps.boundary import spec_from_dataset

    spec = spec_from_dataset(maps[0])
    assert (spec.criterion, spec.hold, spec.model) == ("sign-change", HOLD, "spatial")
    assert spec_from_dataset(maps[1]).criterion == "energy"


@pytest.mark.slow  # ~2-4 s of bisection and scipy
def test_boundaries_bisect_the_sign_change_states(maps):
    """The criterion's classes are not smooth in theta0: the 3-D boundaries are bisected
    with the reference, and scipy gives the named state at each end of the final bracket
    (the ends themselves: out of the plane the states can change again within 1e-4 rad of
    a boundary, e.g. prograde, retrograde, oscillating at c~ = 0.186 near theta0 = -3.4e-3)."""
    turns, _ = maps
    t = boundaries(turns, tol=1e-6, workers=1)
    assert len(t) > 0 and set(t.method) == {"reference"}
    for row in t.itertuples():
        assert row.bracket <= 1e-6
        for x, code in ((row.theta0_boundary - 0.5 * row.bracket, row.state_below),
                        (row.theta0_boundary + 0.5 * row.bracket, row.state_above)):
            state, _, _ = scipy_kinds(row.c, x)
            assert state == code, (row, x)


def test_cli_map_and_sweep_take_it(tmp_path):
    """``map --phi0 ... --criterion sign-change`` and ``sweep --phi0`` run, say the
    criterion in the file and the JSON, with the planar criterion's default hold."""
    import json

    import xarray as xr

    out = tmp_path / "m.nc"
    r = CliRunner().invoke(cli, ["map", "--phi0", "3deg", "--criterion", "sign-change",
                                 "--c-points", "3", "--theta0-points", "5", "--out",
                                 str(out), "--json", "--quiet"])
    assert r.exit_code == 0, r.output
    got = json.loads(r.stdout)
    assert got["criterion"] == "sign-change" and got["hold"] == HOLD
    with xr.open_dataset(out) as ds:
        assert ds.attrs["criterion"].startswith("sign-change") and ds.attrs["hold"] == HOLD
    r = CliRunner().invoke(cli, ["sweep", "--phi0", "0,3deg", "--criterion", "sign-change",
                                 "--c-points", "3", "--theta0-points", "5", "--out",
                                 str(tmp_path / "s.zarr"), "--quiet"])
    assert r.exit_code == 0, r.output
