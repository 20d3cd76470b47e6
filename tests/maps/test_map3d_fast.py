"""The fast 3-D maps (maps.spatial.spatial_map, maps.spatial_phi.phi_map, map --axes).

Reference: scipy solve_ivp (DOP853, rtol 1e-12) on a right-hand side written here: the
tether's unit vector e in the Hill frame with the constraint force from |e| = 1,

    e'' = G e - 2 k e' - 2 z x (k e + e') - lambda e,   lambda = e.(G e - 2 z x (k e + e'))
          + |e'|^2,   G = diag(3, 0, -1),   k = L~'/L~,

classified as the issue states: oscillating if E3 < 3/2 at the end of the reel-in, else
spinning if e_x changed sign during the reel-in or a hold (ended at the first passage),
else undetermined. The production code integrates a different form (a splitting in the
inertial frame, Blanes-Moan SRKN on the sphere), so agreement checks both.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn.cli import cli
from tetherdyn.maps.api import retrieval_map
from tetherdyn.maps.spatial import phi_map, spatial_map
from tetherdyn.maps.spatial_engine import compute_grid, law_rows

RTOL, ATOL = 1e-12, 1e-13
#: Cells whose reference E3 is this close to 3/2 have no resolvable class (the reference's
#: own error over a reel-in is ~1e-10): they are left out of verdict comparisons.
UNRESOLVED = 1e-8


def _rate(c: float, ratio: float, law: str):
    tau_r = math.log(ratio) / c
    if law == "exponential":
        return tau_r, lambda t: -c
    s = (1.0 / ratio - 1.0) / tau_r
    return tau_r, lambda t: s / (1.0 + s * t)


def _f(k):
    def f(t, y):
        ex, ey, ez, wx, wy, wz = y
        kk = k(t)
        ux, uy = kk * ex + wx, kk * ey + wy
        ax, ay, az = 3 * ex - 2 * kk * wx + 2 * uy, -2 * kk * wy - 2 * ux, -ez - 2 * kk * wz
        lam = ex * ax + ey * ay + ez * az + wx * wx + wy * wy + wz * wz
        return [wx, wy, wz, ax - lam * ex, ay - lam * ey, az - lam * ez]
    return f


def _start(theta0, phi0, omega0=0.0, phi_rate0=0.0):
    cp, sp, ct, st = math.cos(phi0), math.sin(phi0), math.cos(theta0), math.sin(theta0)
    return [cp * ct, cp * st, sp, -sp * ct * phi_rate0 - cp * st * omega0,
            -sp * st * phi_rate0 + cp * ct * omega0, cp * phi_rate0]


def e3(y):
    y = np.asarray(y, float)
    return (0.5 * (y[3] ** 2 + y[4] ** 2 + y[5] ** 2) + 0.5 * y[2] ** 2
            + 1.5 * (1.0 - y[0] ** 2))


def reference(c, ratio, theta0, phi0, hold, law="exponential", omega0=0.0, phi_rate0=0.0):
    """(kind 0/1/3, E3 at the end of the reel-in, theta' there) by scipy."""
    tau_r, k = _rate(c, ratio, law)

    def cross(t, y):
        return y[0]

    sol = solve_ivp(_f(k), (0.0, tau_r), _start(theta0, phi0, omega0, phi_rate0),
                    method="DOP853", rtol=RTOL, atol=ATOL, events=cross)
    y = sol.y[:, -1]
    energy = float(e3(y))
    rate = (y[0] * y[4] - y[1] * y[3]) / (y[0] ** 2 + y[1] ** 2)
    if energy < 1.5:
        return 0, energy, rate
    if np.any(sol.t_events[0] > 1e-9):
        return 1, energy, rate
    cross.terminal = True
    sol = solve_ivp(_f(lambda t: 0.0), (tau_r, tau_r + hold), y, method="DOP853",
                    rtol=RTOL, atol=ATOL, events=cross)
    return (1 if sol.status == 1 else 3), energy, rate


KIND = np.array([0, 1, 1, 3])


# --------------------------------------------------------------------------- fast checks


def test_fast_pass_is_fourth_order_against_scipy():
    """E3 at the end of the reel-in from the fast pass alone (no accuracy pass: margin tiny,
    no hold) at steps 0.2, 0.1, 0.05 against scipy: error at 0.2 below 1e-4 on these
    librating cells (the module's measured worst near 3/2 is 1.4e-4), and halving the step
    divides it by ~16 (order 4; accepted 9 to 25, rounding and the error's sign aside)."""
    th = np.array([0.15, 0.25, 0.35])
    c, ratio, phi0 = 0.3, 5.0, 0.05
    ref = np.array([reference(c, ratio, t, phi0, 0.0)[1] for t in th])
    code, lawp = law_rows(np.array([c]), ratio, "exponential", 0.0)
    errs = []
    for step in (0.2, 0.1, 0.05):
        g = compute_grid(th, np.array([phi0]), lawp, code, 0.0, 0.0, hold=0.0, step=step,
                         margin=1e-300, shortening=True)
        assert np.all(g["state"] == 0)
        errs.append(np.max(np.abs(g["energy"][0] - ref)))
    assert errs[0] < 1e-4
    assert 9.0 < errs[0] / errs[1] < 25.0 and 9.0 < errs[1] / errs[2] < 25.0


def _compare(ds, cs, th, phi0, hold, law="exponential", ratio=10.0):
    n = 0
    for i, c in enumerate(cs):
        for j, t in enumerate(th):
            kind, energy, _ = reference(float(c), ratio, float(t), phi0, hold, law)
            if abs(energy - 1.5) < UNRESOLVED:
                continue
            got = int(ds.state.values[i, j])
            assert KIND[got] == kind, (c, t, got, kind, energy)
            if kind == 0:  # never stopped early: E3 is the end of the reel-in's
                assert ds.energy.values[i, j] == pytest.approx(energy, abs=1e-3)
            n += 1
    return n


def test_map_verdicts_against_scipy_small():
    """A 4 x 9 map at R = 10, phi0 = 0.03, hold 2 pi (short, to keep scipy quick), across
    the oscillating finger (all three kinds occur): every verdict equal to scipy's."""
    th = np.linspace(0.05, 0.45, 9)
    cs = np.array([0.2, 0.3, 0.45, 0.6])
    ds = spatial_map(th, cs, 10.0, 0.03, hold=2 * math.pi)
    assert set(np.unique(KIND[ds.state.values])) == {0, 1, 3}
    assert _compare(ds, cs, th, 0.03, 2 * math.pi) >= 30


def test_planar_row_equals_planar_map_exactly():
    """The phi0 = 0 row of the theta0-phi0 map at c~ is the planar map's row at that c~,
    cell for cell and bit for bit (the planar engine computes it)."""
    th = np.linspace(-math.pi / 2, math.pi / 2, 61)
    cs = np.array([0.2, 0.35, 0.5])
    planar = retrieval_map(th, cs, 10.0)
    ds = phi_map(th, [0.0, math.radians(5.0)], 0.35, 10.0)
    row = ds.sel(phi0=0.0)
    assert np.array_equal(row.state.values, planar.state.values[1])
    assert np.array_equal(row.energy.values, planar.energy.values[1])
    assert np.array_equal(row.tumbled.values, planar.tumbled.values[1])
    assert ds.attrs["planar_rows"] == 1


def test_splitting_in_the_plane_is_the_planar_method():
    """Through the 3-D fast pass (not the planar dispatch) a start in the plane stays in it
    and gives the planar map's verdicts and energies: the splitting on the sphere reduces
    to the planar SRKN, so the two differ only by rounding (1e-9 over these reel-ins)."""
    th = np.linspace(-1.4, 1.4, 29)
    planar = retrieval_map(th, [0.3], 5.0)
    code, lawp = law_rows(np.array([0.3]), 5.0, "exponential", 0.0)
    g = compute_grid(th, np.array([0.0]), lawp, code, 0.0, 0.0, hold=math.pi, step=0.2,
                     margin=1e-2, shortening=True)
    assert np.array_equal(KIND[g["state"][0]], KIND[planar.state.values[0]])
    osc = planar.state.values[0] == 0
    assert np.allclose(g["energy"][0][osc], planar.energy.values[0][osc], atol=1e-9)
    assert np.all(g["phi_end"] == 0.0)


def test_exit_rule_bound_along_scipy_trajectories():
    """The early exit's bound: while the tether shortens, E3 falls by at most
    (1/2) ln(L~(tau1) / L~(tau2)) from tau1 to tau2 (so by at most (1/2) ln(L~ / L~_f) over
    the rest of the reel-in). Checked on scipy trajectories (both laws) between every pair
    of 400 sampled times, to the integration's error. E3 falls where theta' is in (-1, 0)
    (retrograde starts slower than the orbit)."""
    drops = []
    for c, ratio, th0, om0, ph0, law in [(0.7, 3.0, 0.5, -0.3, 0.0, "exponential"),
                                         (0.7, 3.0, 0.5, -0.5, 0.2, "exponential"),
                                         (0.3, 3.0, 0.0, -0.3, 0.3, "exponential"),
                                         (0.7, 3.0, 0.5, -0.3, 0.2, "uniform")]:
        tau_r, k = _rate(c, ratio, law)
        t = np.linspace(0.0, tau_r, 400)
        sol = solve_ivp(_f(k), (0.0, tau_r), _start(th0, ph0, om0), method="DOP853",
                        rtol=RTOL, atol=ATOL, t_eval=t)
        e = e3(sol.y)
        length = np.exp(-c * t) if law == "exponential" else 1 + (1 / ratio - 1) * t / tau_r
        drop = np.triu(e[:, None] - e[None, :])  # E3(tau1) - E3(tau2), tau1 <= tau2
        assert np.all(drop <= np.triu(0.5 * np.log(length[:, None] / length[None, :])) + 1e-9)
        drops.append(np.max(drop))
    assert min(drops) > 0.01  # E3 does fall in every run: the bound is exercised


def test_undetermined_code_and_dataset():
    """A hold of 0 leaves every unpassed cell with E3 >= 3/2 undetermined (code 3); the
    Dataset carries the CF attributes and the counts."""
    ds = spatial_map(np.linspace(0.05, 0.45, 9), [0.3], 10.0, 0.03, hold=0.0)
    e, s = ds.energy.values, ds.state.values
    assert np.all((s == 3) == ((e >= 1.5) & ~ds.tumbled.values))
    assert 3 in s and "undetermined" in ds.state.attrs["flag_meanings"]
    assert ds.attrs["undetermined_fraction"] == pytest.approx(np.mean(s == 3))
    with pytest.raises(ValueError, match="phi0"):
        phi_map([0.1], [2.0], 0.3, 10.0)
    with pytest.raises(ValueError, match="c~"):
        phi_map([0.1], [0.1], 0.0, 10.0)


def test_cli_theta0_phi0_map(tmp_path):
    base = ["map", "--axes", "theta0,phi0", "--c", "0.3", "--ratio", "10",
            "--theta0-points", "5", "--phi0-range", "0", "10deg", "--phi0-points", "3"]
    for name in ("m.nc", "m.zarr"):
        out = tmp_path / name
        res = CliRunner().invoke(cli, [*base, "--out", str(out), "--json"])
        assert res.exit_code == 0, res.output
        summary = json.loads(res.stdout)  # progress and notes go to stderr
        assert summary["cells"] == 15 and summary["c"] == 0.3
        opened = (xr.open_dataset(out) if name.endswith(".nc")
                  else xr.open_zarr(out))
        with opened as ds:
            assert ds.state.dims == ("phi0", "theta0")
            assert ds.phi0.attrs["units"] == "rad" and ds.phi0_deg.attrs["units"] == "degree"
            assert ds.phi0_deg.values[-1] == pytest.approx(10.0)
            assert ds.attrs["c"] == 0.3 and ds.attrs["planar_rows"] == 1
            direct = phi_map(ds.theta0.values, ds.phi0.values, 0.3, 10.0)
            assert np.array_equal(ds.state.values, direct.state.values)
    bad = [[], ["--c-range", "0.1", "0.2"], ["--phi0", "1deg"], ["--resume"]]
    for extra in bad:
        args = [*base, *extra, "--out", str(tmp_path / "x.nc")]
        if not extra:
            args = [a for a in args if a not in ("--c", "0.3")]
        res = CliRunner().invoke(cli, args)
        assert res.exit_code == 2, extra
        assert res.output.strip().splitlines()[-1].startswith("error:")
        assert not (tmp_path / "x.nc").exists()
    res = CliRunner().invoke(cli, ["map", "--c", "0.3", "--out", str(tmp_path / "y.nc"),
                                   "--phi0", "1deg"])
    assert res.exit_code == 2 and "--axes" in res.output


def spin_state(c, ratio, theta0, phi0, hold=20 * math.pi):
    """(state 0/1/2/3, E3 at the end of the reel-in) by scipy, with the direction of a spin
    by the kernels' documented rule: that of the reel-in's last passage of theta through
    +-pi/2, else the hold's first (+1 prograde: theta' > 0 there; at e_x = 0 theta' is
    -e'_x / e_y, read off the event's state, not from a difference across a step)."""
    tau_r, k = _rate(c, ratio, "exponential")

    def cross(t, y):
        return y[0]

    def way(y):
        return 1 if -y[3] / y[1] > 0.0 else 2

    sol = solve_ivp(_f(k), (0.0, tau_r), _start(theta0, phi0), method="DOP853", rtol=RTOL,
                    atol=ATOL, events=cross)
    energy = float(e3(sol.y[:, -1]))
    if energy < 1.5:
        return 0, energy
    ys = [y for t, y in zip(sol.t_events[0], sol.y_events[0], strict=True) if t > 1e-9]
    if ys:
        return way(ys[-1]), energy
    cross.terminal = True
    sol = solve_ivp(_f(lambda t: 0.0), (tau_r, tau_r + hold), sol.y[:, -1], method="DOP853",
                    rtol=RTOL, atol=ATOL, events=cross)
    return (way(sol.y_events[0][0]) if sol.status == 1 else 3), energy


#: Fast spins the fast pass called retrograde (the audit's reproducer first): (R, c~,
#: theta0) at phi0 = 0.05, every passage prograde, E3 740, 11306 and 233 at the end.
FAST_SPINS = [(5.0, 0.5625, -1.074755381491245),
              (10.0, 0.025 + 21 * 0.025, -math.pi / 2 + 3 * math.pi / 39),
              (10.0, 0.025 + 28 * 0.025, -math.pi / 2 + 32 * math.pi / 39)]


#: Slow spins that start retrograde and turn prograde after an early exit could retire
#: them (R, c~, theta0 at phi0 = 0.05; passages --+ and ---+ x 18, E3 2.2 and 38 at the
#: end): the map called them retrograde.
REVERSING_SPINS = [(5.0, 0.15, -math.pi / 2 + 13 * math.pi / 39),
                   (5.0, 0.05, -math.pi / 2 + 37 * math.pi / 39)]


def test_retrograde_spins_that_reverse_against_scipy():
    """A retrograde spin loses energy while the tether shortens and out of the plane can
    turn prograde above the early exit's energy: no retrograde spin is retired early, so
    these cells' state is the reel-in's last passage, as scipy's (rtol 1e-12)."""
    for ratio, c, th in REVERSING_SPINS:
        want, energy = spin_state(c, ratio, th, 0.05)
        assert want == 1 and energy > 1.6
        for method in ("fast", "dop853"):
            ds = spatial_map([th], [c], ratio, 0.05, method=method)
            assert int(ds.state.values[0, 0]) == want, (ratio, c, th, method)


def test_fast_spins_direction_against_scipy():
    """A fast spin turns by more than pi/2 between the splitting's kicks (theta' ~ 40 at
    E3 ~ 700): its passages' direction is theta' at the kick that sees them, not where the
    tether then lies (read that way, these prograde spins were labelled retrograde). The
    map's state of each cell equals scipy's (rtol 1e-12; the E3 are far from 3/2)."""
    for ratio, c, th in FAST_SPINS:
        want, energy = spin_state(c, ratio, th, 0.05)
        assert want == 1 and energy > 200.0
        ds = spatial_map([th], [c], ratio, 0.05)
        assert int(ds.state.values[0, 0]) == want, (ratio, c, th)


# --------------------------------------------------------------------------- slow


@pytest.mark.slow
def test_map_verdicts_against_scipy_hundreds():
    """Several hundred cells with the default hold (20 pi) against scipy: a random sample of
    a 60 x 60 map at R = 10, phi0 = 0.1, plus every cell next to a cell of another kind
    (up to 200; 128 here), and a uniform-law map: every resolvable verdict equal (measured:
    all 282 + 36, 47 of them undetermined, 190 s here)."""
    th = np.linspace(-math.pi / 2, math.pi / 2, 60)
    cs = np.linspace(0.75 / 60, 0.75, 60)
    ds = spatial_map(th, cs, 10.0, 0.1)
    kind = KIND[ds.state.values]
    edge = np.zeros(kind.shape, bool)
    edge[:, 1:] |= kind[:, 1:] != kind[:, :-1]
    edge[:, :-1] |= kind[:, 1:] != kind[:, :-1]
    rng = np.random.default_rng(7)
    picks = set(map(tuple, np.argwhere(edge)[rng.permutation(int(edge.sum()))[:200]]))
    picks |= {divmod(int(k), 60) for k in rng.choice(3600, 160, replace=False)}
    n = 0
    for i, j in sorted(picks):
        sub = ds.isel(c=[i], theta0=[j])
        n += _compare(sub, cs[[i]], th[[j]], 0.1, ds.attrs["hold"])
    assert n >= 250
    th2 = np.linspace(0.0, 0.8, 12)
    cs2 = np.array([0.15, 0.3, 0.5])
    ds2 = spatial_map(th2, cs2, 5.0, 0.2, law="uniform")
    assert _compare(ds2, cs2, th2, 0.2, ds2.attrs["hold"], "uniform", 5.0) >= 30


def test_phi_map_figure_shows_the_map():
    """fig13's plot: the image is the map's kinds (0 oscillating, 1 spinning, 2
    undetermined), the axes span the grid in radians (one convention with every figure),
    the star sits at (x1*, 0)."""
    from tetherdyn.plots.spatial import plot_phi_map

    th = np.linspace(0.0, 0.5, 11)
    ds = phi_map(th, np.radians([0.0, 2.0, 4.0, 6.0]), 0.3, 10.0)
    x1 = 0.5 * math.asin(0.4)
    ax = plot_phi_map(ds, x1).axes[0]
    shown = np.asarray(ax.images[0].get_array())
    assert np.array_equal(shown, np.array([0, 1, 1, 2])[ds.state.values])
    assert ax.get_xlim()[0] < 0.0 < 0.5 < ax.get_xlim()[1]
    assert ax.get_ylim()[0] < 0.0 and ax.get_ylim()[1] > math.radians(6.0)
    (star,) = ax.lines
    assert star.get_xdata()[0] == pytest.approx(x1) and star.get_ydata()[0] == 0
    assert 0 in ds.state.values and "oscillate" in ax.get_title()


def test_drift_sincos_against_numpy():
    """The fast pass's polynomial sin/cos against numpy's, |a| <= 50 (the drift's angles are
    |e'| q, a few radians): within 4e-15, the rounding of pi's split at |a| ~ 50."""
    from tetherdyn.numerics.primitives import fast_sincos as _sincos

    a = np.concatenate([np.linspace(-50.0, 50.0, 20001), [0.0, math.pi / 4, -math.pi / 2]])
    got = np.array([_sincos(float(x)) for x in a])
    assert np.max(np.abs(got[:, 0] - np.sin(a))) < 4e-15
    assert np.max(np.abs(got[:, 1] - np.cos(a))) < 4e-15


@pytest.mark.slow
def test_spin_directions_on_grids_against_scipy():
    """Every spin of a 40 x 30 map at R = 5 (1025 cells) and every one with E3 > 50 at
    R = 10 (357), phi0 = 0.05: the direction equals scipy's (:func:`spin_state`). Before
    the fixes 4 and 7 fast spins (E3 > 200) were retrograde where scipy, every passage and
    the DOP853 path say prograde, and 8 slow ones at R = 5 were retired retrograde before
    they turned prograde (measured: 2162 of 2162 spins of both maps agree; this test
    96 s here at load 1-2)."""
    th = np.linspace(-math.pi / 2, math.pi / 2, 40)
    cs = np.linspace(0.025, 0.75, 30)
    n = 0
    for ratio, least in ((5.0, 1.5), (10.0, 50.0)):
        ds = spatial_map(th, cs, ratio, 0.05)
        for i, j in np.argwhere((ds.energy.values > least) & (KIND[ds.state.values] == 1)):
            want, _ = spin_state(float(cs[i]), ratio, float(th[j]), 0.05)
            assert int(ds.state.values[i, j]) == want, (ratio, cs[i], th[j])
            n += 1
    assert n >= 1300
