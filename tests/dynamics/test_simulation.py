"""Single-trajectory simulation against analytic results, a conserved quantity and a direct
integration of the dimensional equations (model notes sections 1, 2, 4, 5)."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import tetherdyn as td
from tetherdyn.core import scaling


def test_energy_conserved_during_hold():
    r = td.simulate(0.2, 2.0, 0.3, 0.1, hold=300.0)  # ~80 libration periods held
    assert r.state == "oscillating"
    held = r.phase == 1
    e = td.energy(r.theta[held], r.omega[held])
    # DOP853 at rtol 1e-10: the first integral drifts by ~1e-11; 1e-9 leaves a 100x margin
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-9
    assert e[0] == pytest.approx(r.energy, rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(st.floats(-1.5, 1.5).filter(lambda x: x == 0 or abs(x) > 1e-100),
       st.floats(-1.5, 1.5).filter(lambda x: x == 0 or abs(x) > 1e-100))
@example(1.40625, 0.453125)  # the start that broke the default tolerance
def test_hold_symmetry_and_energy(theta0, omega0):
    """At fixed length (theta, theta') -> (-theta, -theta') maps solutions to solutions, and
    the pendulum energy is a first integral."""
    # rtol 1e-12: at the default 1e-10 a start just above the separatrix (theta0 = 1.40625,
    # omega0 = 0.453125, E = 1.5624) drifts 3.5e-9 in 12 time units, over the 1e-9 bound;
    # at 1e-12 the drift is 6e-12 there
    a = td.simulate(0.0, 1.0, theta0, omega0, hold=12.0, rtol=1e-12, atol=1e-14)
    b = td.simulate(0.0, 1.0, -theta0, -omega0, hold=12.0, rtol=1e-12, atol=1e-14)
    assert np.allclose(a.theta, -b.theta, atol=1e-9, rtol=1e-9)
    e = td.energy(a.theta, a.omega)
    assert np.max(np.abs(e - e[0])) <= 1e-9 * max(1.0, e[0])


def test_small_amplitude_libration_frequency_is_sqrt3():
    a = 1e-3
    r = td.simulate(0.0, 1.0, a, hold=60.0, samples_per_unit=200)  # no reel-in: a pure hold
    t, x = r.tau, r.theta
    i = np.nonzero(np.sign(x[:-1]) != np.sign(x[1:]))[0]
    zeros = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    half_period = np.mean(np.diff(zeros))
    # linearised x1'' = -3 x1: frequency sqrt(3); the pendulum's first amplitude correction
    # in the variable 2 x1 is -(2a)^2/16 = -a^2/4 (2.5e-7 here). Zero crossings found by
    # linear interpolation between samples 1/200 apart are good to ~1e-9.
    assert math.pi / half_period == pytest.approx(math.sqrt(3.0) * (1 - a * a / 4), rel=2e-9)


@pytest.mark.parametrize("c", [0.05, 0.3, 0.6])
def test_start_at_lower_equilibrium_stays_and_librates_with_its_angle(c):
    x_star = 0.5 * math.asin(4 * c / 3)
    r = td.simulate(c, 10.0, x_star, hold=10.0)
    reel = r.phase == 0
    # an unstable focus amplifies round-off by ~R = 10 over the reel-in (notes section 5)
    assert np.max(np.abs(r.theta[reel] - x_star)) < 1e-8
    assert np.max(np.abs(r.omega[reel])) < 1e-8
    assert r.state == "oscillating" and r.state_sign_change == "oscillating"
    assert r.amplitude == pytest.approx(x_star, abs=1e-8)
    assert not r.tumbled and not r.tension_slack
    # the abrupt stop still needs a push, -c~/R (model notes section 8): slack from the stop
    assert r.stop_impulse == pytest.approx(-c / 10.0, rel=1e-12)
    assert r.slack and r.slack_source == "stop"


@pytest.mark.parametrize("law", ["exponential", "uniform"])
def test_dimensional_run_agrees_with_nondimensional(law):
    """Integrate eqs. (1)-(2) in SI directly and compare with the nondimensional run."""
    omega = scaling.orbital_rate_at_altitude(300e3)
    li, ratio, ct = 20e3, 10.0, 0.2
    lf = li / ratio
    m_bar = scaling.reduced_mass(1e5, 500.0)
    t_r = math.log(ratio) / (ct * omega)
    c = ct * omega
    if law == "exponential":
        L = lambda t: li * math.exp(-c * t)  # noqa: E731
        Ld = lambda t: -c * li * math.exp(-c * t)  # noqa: E731
        Ldd = lambda t: c * c * li * math.exp(-c * t)  # noqa: E731
    else:
        L = lambda t: li - (li - lf) * t / t_r  # noqa: E731
        Ld = lambda t: -(li - lf) / t_r  # noqa: E731
        Ldd = lambda t: 0.0  # noqa: E731

    def f(t, y):
        th, thd = y
        return [thd, -2 * Ld(t) / L(t) * (omega + thd) - 1.5 * omega**2 * math.sin(2 * th)]

    th0, thd0 = 0.35, 0.05 * omega
    r = td.simulate(ct, ratio, th0, thd0 / omega, law=law)
    t = r.tau / omega
    sol = solve_ivp(f, (0, t_r), [th0, thd0], method="DOP853", rtol=1e-12, atol=1e-15,
                    t_eval=np.clip(t, 0, t_r))
    # both runs hold rtol <= 1e-10 locally; the trajectory (a spin, theta' up to ~9) amplifies
    # that by ~100 at most over the reel-in, hence 1e-8 relative
    assert np.allclose(sol.y[0], r.theta, rtol=1e-8, atol=1e-8)
    assert np.allclose(sol.y[1] / omega, r.omega, rtol=1e-8, atol=1e-8)
    # eq. (1) corrected: T = m_bar (L (thd^2 + 2 Omega thd + 3 Omega^2 cos^2) - L'')
    T = m_bar * (np.array([L(x) for x in sol.t]) * (sol.y[1] ** 2 + 2 * omega * sol.y[1]
                 + 3 * omega**2 * np.cos(sol.y[0]) ** 2) - np.array([Ldd(x) for x in sol.t]))
    scale = scaling.tension_scale(m_bar, omega, li)
    assert np.allclose(r.tension * scale, T, rtol=1e-7)


@pytest.mark.slow  # ~20-45 s; the fast version is in test_criteria.py
def test_energy_and_sign_change_verdicts_agree_away_from_separatrix():
    rng = np.random.default_rng(7)
    compared = 0
    for _ in range(25):
        c = rng.uniform(0.1, 0.75)
        th = rng.uniform(-math.pi / 2, math.pi / 2)
        r = td.simulate(c, 10.0, th, hold=60.0)
        if abs(r.margin) > 0.05:  # away from the separatrix E = 3/2
            compared += 1
            assert r.state == r.state_sign_change, (c, th, r.energy)
    assert compared >= 15


def test_slack_and_tumble_detection():
    # T(0) = 1 - 2 + 3 cos^2(1.4) - 0.25 < 0 (notes section 2): slack from the start
    r = td.simulate(0.5, 2.0, 1.4, -1.0)
    assert r.slack and r.tension_min < 0 and r.slack_intervals[0][0] == 0.0
    assert float(td.tension(1.4, -1.0, 1.0, 0.25)) == pytest.approx(r.tension[0], abs=1e-12)
    spin = td.simulate(0.5, 10.0, 1.5)
    assert spin.tumbled and spin.state == "spinning" and spin.amplitude is None
    assert spin.direction == 1


def test_user_defined_law_without_touching_the_integrator():
    class Constant:
        """A duck-typed law: length held at 1 for 10 time units (no reel-in)."""

        name, duration = "constant", 10.0

        def length(self, t):
            return np.ones_like(np.asarray(t, float))

        def rate(self, t):
            return np.zeros_like(np.asarray(t, float))

        def accel(self, t):
            return np.zeros_like(np.asarray(t, float))

    r = td.simulate(1.0, math.e**10, 0.5, law=Constant())  # ratio ignored by the law object
    assert r.law == "constant" and r.tau_reel == 10.0
    e = td.energy(r.theta, r.omega)
    assert np.max(np.abs(e - e[0])) < 1e-9


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(c=0.2, ratio=0.0, theta0=0.1), "ratio"),
        (dict(c=0.2, ratio=-3.0, theta0=0.1), "ratio"),
        (dict(c=0.0, ratio=10.0, theta0=0.1), "c~ = 0"),
        (dict(c=-0.2, ratio=10.0, theta0=0.1), "sign of c~"),
        (dict(c=0.2, ratio=10.0, theta0=float("nan")), "theta0"),
        (dict(c=0.2, ratio=10.0, theta0=0.1, hold=-1.0), "hold"),
        (dict(c=0.2, ratio=10.0, theta0=0.1, law="cubic"), "law"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        td.simulate(**kwargs)


# --------------------------------------------------------------------------- result types


OUT_OF_PLANE = ("phi0", "phi_rate0", "phi_end", "phi_rate_end", "phi_max",
                "out_of_plane_amplitude", "out_of_plane_method", "passages", "phi", "phi_rate")


def test_a_planar_run_returns_a_planar_result_without_out_of_plane_fields():
    """Issue 29: ``simulate`` in the plane returns the planar type (no phi fields), out of
    the plane the 3-D type; the old attributes read 0 for one release, with a warning that
    says what to use, and the JSON / file keys stay."""
    from dataclasses import fields

    from tetherdyn.dynamics.spatial import SpatialSimulationResult

    planar = td.simulate(0.3, 10.0, 0.2, hold=2.0)
    spatial = td.simulate(0.3, 10.0, 0.2, phi0=0.01, hold=2.0)
    assert type(planar) is td.SimulationResult and isinstance(spatial, SpatialSimulationResult)
    names = {f.name for f in fields(planar)}
    assert not names & set(OUT_OF_PLANE) and "out_of_plane" not in repr(planar)
    assert set(OUT_OF_PLANE) <= {f.name for f in fields(spatial)}
    assert "out_of_plane_amplitude=" in repr(spatial)
    assert list(planar.series_fields()) == ["theta", "omega", "length", "tension", "phase"]
    assert list(spatial.series_fields())[-2:] == ["phi", "phi_rate"]
    for name in OUT_OF_PLANE:
        with pytest.warns(DeprecationWarning, match=r"simulate\(\.\.\., phi0=\.\.\.\)"):
            value = getattr(planar, name)
        assert (not np.any(value)) if name in ("phi", "phi_rate") else value in (0, "planar")
    with pytest.warns(DeprecationWarning):
        assert planar.phi.shape == planar.theta.shape
    with pytest.raises(AttributeError, match="no_such"):
        planar.no_such  # noqa: B018
    s = planar.summary()  # the JSON of tetherdyn simulate keeps its keys for one release
    assert {k: s[k] for k in OUT_OF_PLANE[:8]} == {
        "phi0": 0.0, "phi_rate0": 0.0, "phi_end": 0.0, "phi_rate_end": 0.0, "phi_max": 0.0,
        "out_of_plane_amplitude": 0.0, "out_of_plane_method": "planar", "passages": 0}
    assert spatial.summary()["phi0"] == 0.01
    from tetherdyn.files.series import series_dataset  # the file says which keys go

    assert "deprecated" in series_dataset(planar)["phi_max"].attrs["comment"]
    assert "comment" not in series_dataset(spatial)["phi_max"].attrs


def test_a_planar_result_pickles_and_copies():
    """``__getattr__`` for the old names must not break copy/pickle (they probe attributes
    before the fields exist)."""
    import copy
    import pickle

    r = td.simulate(0.3, 10.0, 0.2)
    for other in (pickle.loads(pickle.dumps(r)), copy.deepcopy(r), copy.copy(r)):
        assert other.summary() == r.summary()
