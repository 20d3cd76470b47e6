"""The exact tension minimum and slack intervals (issue 10, item 5), against an independent
integration evaluated on a very fine grid.

The reference is written here from model notes section 2 and shares no code with the
package: its own right-hand side and length laws, scipy DOP853 at rtol 1e-12, and its own
tension formula T = L (x2^2 + 2 x2 + 3 cos^2 x1) - L'' on a grid 1e-4 apart in tau.
"""

import functools
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

import tetherdyn as td
from tetherdyn.cli import cli
from tetherdyn.core.laws import LengthLaw
from tetherdyn.core.slack import scan, slack_intervals

#: Spacing of the reference's fine grid in tau.
FINE = 1e-4
#: Agreement of the reported minimum with the fine-grid minimum: the grid misses the true
#: minimum by at most max|T''| FINE^2 / 8 < 1e-8 (|T''| < 10 here), and the package's
#: rtol 1e-10 trajectory differs from the reference's 1e-12 by ~1e-8 in T over these runs
#: (measured <= 1e-8 for |T| <= 1, 1.2e-7 at |T| = 286, so the tolerance scales with
#: max(1, max|T|)); 1e-7 leaves a margin and is far below the sampled minimum's error that
#: the issue reports (up to 1.4e-2, 8.8e-4 in the example).

TOL_T = 1e-7
#: Agreement in tau of the minimum's location: the fine grid's half spacing plus the shift a
#: 1e-8 change in T gives a minimum of curvature ~0.1-10 (sqrt(2e-8/0.1) < 5e-4).
TOL_TAU = 1e-3

THE_CASE = dict(c=0.1002, ratio=5.0, theta0=-0.3894528847, omega0=0.0, law="uniform")


class CosineLaw(LengthLaw):
    """A user law without ``jerk``: L = 1 - (1 - 1/R)(1 - cos(pi tau / tau_r)) / 2."""

    name = "cosine"

    def _k(self):
        return (1.0 - 1.0 / self.ratio) / 2.0, math.pi / self.duration

    def length(self, tau):
        a, w = self._k()
        return 1.0 - a * (1.0 - np.cos(w * np.asarray(tau, float)))

    def rate(self, tau):
        a, w = self._k()
        return -a * w * np.sin(w * np.asarray(tau, float))

    def accel(self, tau):
        a, w = self._k()
        return -a * w * w * np.cos(w * np.asarray(tau, float))


def _ref_law(law, c, ratio):
    """(L, L', L'') of the reel as plain functions, written from their definitions."""
    tau_r = math.log(ratio) / c
    if law == "exponential":
        return tau_r, (lambda t: math.exp(-c * t), lambda t: -c * math.exp(-c * t),
                       lambda t: c * c * math.exp(-c * t))
    if law == "uniform":
        k = (1.0 / ratio - 1.0) / tau_r
        return tau_r, (lambda t: 1.0 + k * t, lambda t: k, lambda t: 0.0)
    a, w = (1.0 - 1.0 / ratio) / 2.0, math.pi / tau_r  # the cosine law
    return tau_r, (lambda t: 1.0 - a * (1.0 - math.cos(w * t)),
                   lambda t: -a * w * math.sin(w * t),
                   lambda t: -a * w * w * math.cos(w * t))


def _ramped(tau_r, d, fns):
    """A smooth stop of duration d (laws docstring): f run in the warped time p(tau) with
    p' = (1 + cos(pi sigma))/2 from tau_1 = tau_r - d/2, so L = f(p), L' = f'(p) p',
    L'' = f''(p) p'^2 + f'(p) p''; the reel then ends at tau_r + d/2."""
    f, f1, f2 = fns
    t1 = tau_r - d / 2

    def warp(t):
        if t <= t1:
            return t, 1.0, 0.0
        s = (t - t1) / d
        return (t1 + d * (s / 2 + math.sin(math.pi * s) / (2 * math.pi)),
                (1 + math.cos(math.pi * s)) / 2, -math.pi / 2 * math.sin(math.pi * s) / d)

    def ell(t):
        return f(warp(t)[0])

    def rate(t):
        p, p1, _ = warp(t)
        return f1(p) * p1

    def acc(t):
        p, p1, p2 = warp(t)
        return f2(p) * p1 * p1 + f1(p) * p2

    return tau_r + d / 2, (ell, rate, acc)


def reference_tension(c, ratio, theta0, omega0, law, hold=0.0, states=False, ramp=0.0):
    """Fine-grid tension of an independent run: (tau grid, T on it[, x1, x2])."""
    tau_r, (ell, rate, acc) = _ref_law(law, c, ratio)
    if ramp:
        tau_r, (ell, rate, acc) = _ramped(tau_r, ramp, (ell, rate, acc))
    lf = 1.0 / ratio
    taus, tens, xs = [], [], []
    y0 = [theta0, omega0]
    for a, b, reel in ((0.0, tau_r, True), (tau_r, tau_r + hold, False)):
        if b <= a:
            continue

        def f(t, y, reel=reel):
            lr = rate(t) / ell(t) if reel else 0.0
            return [y[1], -2.0 * lr * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

        sol = solve_ivp(f, (a, b), y0, method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)
        t = np.linspace(a, b, math.ceil((b - a) / FINE) + 1)
        x1, x2 = sol.sol(t)
        if reel:
            big_l, big_ldd = np.vectorize(ell)(t), np.vectorize(acc)(t)
        else:
            big_l, big_ldd = np.full_like(t, lf), np.zeros_like(t)
        taus.append(t)
        xs.append((x1, x2))
        tens.append(big_l * (x2 * x2 + 2.0 * x2 + 3.0 * np.cos(x1) ** 2) - big_ldd)
        y0 = list(sol.y[:, -1])
    out = np.concatenate(taus), np.concatenate(tens)
    if states:
        out += (np.concatenate([x[0] for x in xs]), np.concatenate([x[1] for x in xs]))
    return out


@functools.cache
def the_case_reference():
    """:func:`reference_tension` of ``THE_CASE``, computed once for the tests that use it
    (read-only arrays, so no test can change another's reference)."""
    t, v = reference_tension(**THE_CASE)
    t.flags.writeable = v.flags.writeable = False
    return t, v


def _fine_crossings(t, v):
    """Where the fine-grid tension changes sign (to FINE)."""
    s = v <= 0.0
    return t[1:][s[1:] != s[:-1]]


def test_the_issue_case_is_slack_with_the_true_minimum():
    # the dip (0.039 wide in tau) lies inside one DOP853 step (12.454 .. 12.599 at rtol
    # 1e-10): both zero crossings in one step, which the integrator's events cannot see
    r = td.simulate(**THE_CASE)

    t, v = the_case_reference()
    i = int(np.argmin(v))
    assert v[i] == pytest.approx(-5.99e-4, abs=1e-6)  # the audit's figure
    assert abs(r.tension_min - v[i]) < TOL_T
    assert abs(r.tension_min_tau - t[i]) < TOL_TAU
    assert r.slack and len(r.slack_intervals) == 1
    # the two zero crossings of the reference, to its grid spacing plus TOL_TAU
    a, b = _fine_crossings(t, v)
    assert r.slack_intervals[0] == pytest.approx((a, b), abs=TOL_TAU)
    # sampled at 0.05 the minimum is positive: what the old code reported
    assert float(np.min(r.tension)) > 0.0


def test_the_issue_case_through_the_cli():
    args = ["simulate", "--c", "0.1002", "--ratio", "5", "--theta0", "-0.3894528847",
            "--law", "uniform", "--json"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    t, v = the_case_reference()
    assert out["slack"] is True
    assert abs(out["tension_min"] - float(np.min(v))) < TOL_T
    assert abs(out["tension_min_tau"] - float(t[np.argmin(v)])) < TOL_TAU
    assert out["slack_intervals"] and out["slack_intervals"][0][0] < out["tension_min_tau"]


_RNG = np.random.default_rng(20261214)
CASES = [
    (float(_RNG.uniform(0.05, 0.6)), float(_RNG.choice([2.0, 5.0, 10.0])),
     float(_RNG.uniform(-1.2, 1.2)), float(_RNG.uniform(-0.5, 0.5)), law,
     float(_RNG.choice([0.0, 6.0])))
    for law in ("exponential", "uniform", "cosine") for _ in range(3)
]
# with a smooth stop (stop_ramp D): L~''' jumps at the ramp's ends, a kink in T
CASES = [(*case, 0.0) for case in CASES] + [
    (0.3, 4.0, 0.4, -0.2, "exponential", 3.0, 2.0), (0.1002, 5.0, -0.3894528847, 0.0,
                                                     "uniform", 0.0, 4.0),
    (0.5, 2.0, -0.9, 0.3, "uniform", 2.0, 1.0),
]


@pytest.mark.parametrize(("c", "ratio", "theta0", "omega0", "law", "hold", "ramp"), CASES)
def test_reported_minimum_is_the_fine_grid_minimum(c, ratio, theta0, omega0, law, hold,
                                                   ramp):
    the_law = CosineLaw(c, ratio) if law == "cosine" else law
    r = td.simulate(c, ratio, theta0, omega0, hold=hold, law=the_law, stop_ramp=ramp)
    t, v = reference_tension(c, ratio, theta0, omega0, law, hold, ramp=ramp)

    fine_min = float(np.min(v))
    # never above the fine grid's minimum (the grid can only miss it upward), never below it
    # by more than the grid and integration errors
    tol = TOL_T * max(1.0, float(np.max(np.abs(v))))  # relative for a fast spin (T ~ 300)
    assert fine_min - tol <= r.tension_min <= fine_min + tol
    assert abs(r.tension_min_tau - float(t[np.argmin(v)])) < TOL_TAU

    assert r.tension_max == pytest.approx(float(np.max(v)), abs=tol)

    assert r.tension_slack == (fine_min <= 0.0)
    assert bool(r.slack_intervals) == r.tension_slack
    # the one verdict counts the stop: an abrupt stop of a reel still moving needs a push
    # (model notes section 8); the cosine law's rate ends at 0 (round-off is no push)
    tau_r, (_, rate, _) = _ref_law(law, c, ratio)
    push = ramp == 0.0 and rate(tau_r) < -1e-9
    assert r.stop_slack == push
    assert r.slack == (fine_min <= 0.0 or push)


def test_a_dip_far_narrower_than_a_step_is_found():
    # f = cos t + 1 - eps dips below 0 for 2 sqrt(2 eps) = 2.8e-3 around pi: 1/700 of the
    # "steps" given (2.0) and 1/90 of the sub-sample spacing
    eps = 1e-6
    half = math.acos(-(1.0 - eps)) - math.pi  # exact: cos(pi + x) = -(1 - eps)
    steps = np.linspace(0.0, 8.0, 5)
    for deriv in (lambda t: -np.sin(t), None):
        s = scan(lambda t: np.cos(t) + 1.0 - eps, steps, deriv=deriv)
        assert s.minimum == pytest.approx(-eps, abs=1e-15)
        assert s.minimum_t == pytest.approx(math.pi, abs=1e-6)
        assert s.slack and len(s.intervals) == 1
        assert s.intervals[0] == pytest.approx((math.pi - abs(half), math.pi + abs(half)),
                                               abs=1e-12)
        assert s.maximum == pytest.approx(2.0 - eps, abs=1e-15)


def test_a_tangency_is_slack_with_a_zero_length_interval():
    # cos(t) + 1 touches 0 at pi and nowhere else on [0, 6]
    s = scan(lambda t: np.cos(t) + 1.0, np.linspace(0.0, 6.0, 4), deriv=lambda t: -np.sin(t))
    assert s.minimum == 0.0 and s.slack
    assert len(s.intervals) == 1
    a, b = s.intervals[0]
    assert a == b == pytest.approx(math.pi, abs=1e-12)


def test_slack_intervals_from_crossings():
    assert slack_intervals(0.0, 5.0, [1.0, 2.0], False) == [(1.0, 2.0)]
    assert slack_intervals(0.0, 5.0, [1.0, 2.0], True) == [(0.0, 1.0), (2.0, 5.0)]
    assert slack_intervals(0.0, 5.0, [3.0, 3.0], False) == [(3.0, 3.0)]
    assert slack_intervals(0.0, 5.0, [], False) == []


def test_tension_rate_is_the_derivative_of_the_tension_along_a_run():
    # central differences of the reference tension against the closed form dT/dtau
    from tetherdyn.core.model import tension_rate

    c, ratio, theta0, omega0 = 0.3, 4.0, 0.4, -0.2
    t, v, x1, x2 = reference_tension(c, ratio, theta0, omega0, "exponential", states=True)
    k = np.arange(100, t.size - 100, 997)
    fd = (v[k + 1] - v[k - 1]) / (t[k + 1] - t[k - 1])  # error O(FINE^2 T''') ~ 1e-8

    ell = np.exp(-c * t[k])
    exact = tension_rate(x1[k], x2[k], ell, -c * ell, c * c * ell, -c**3 * ell)
    assert np.max(np.abs(exact - fd)) < 1e-6


def test_fast_dense_evaluation_is_scipys_dense_output():
    from tetherdyn.core.slack import Dense

    sol = solve_ivp(lambda t, y: [y[1], -math.sin(y[0])], (0.0, 30.0), [1.0, 0.0],
                    method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True)
    t = np.random.default_rng(1).uniform(0.0, 30.0, 500)
    t = np.concatenate([t, sol.t])  # including the step ends
    assert Dense(sol.sol)._fast
    assert np.allclose(Dense(sol.sol)(t), sol.sol(t), rtol=0, atol=1e-14)
    # another method falls back to scipy's own evaluation
    rk = solve_ivp(lambda t, y: [y[1], -math.sin(y[0])], (0.0, 30.0), [1.0, 0.0],
                   method="RK45", dense_output=True)
    assert not Dense(rk.sol)._fast
    assert np.array_equal(Dense(rk.sol)(t), rk.sol(t))


# --- the same exact minimum in design (newtons) and in the higher-fidelity models ---------

MU, R_E = 3.986004418e14, 6378.137e3  # model notes section 6


def test_design_reports_the_exact_minimum_in_newtons():
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission

    alt, ma, mb, li = 300e3, 1e5, 500.0, 20e3
    omega = math.sqrt(MU / (R_E + alt) ** 3)
    d = design(Mission(altitude=alt, mass_a=ma, mass_b=mb, length_initial=li,
                       length_final=li / 5.0, rate=0.1002 * omega, theta0=-0.3894528847,
                       hold=0.0, law="uniform", stop_ramp=0.0))
    t, v = the_case_reference()
    scale = ma * mb / (ma + mb) * omega**2 * li  # m_bar Omega^2 L_i, N
    assert abs(d.tension_min - float(np.min(v)) * scale) < TOL_T * scale
    assert d.tension_min < 0 and d.slack and not d.checks["no_slack"]
    assert not d.checks["tension_above_limit"]
    a, b = _fine_crossings(t, v)
    assert len(d.slack_intervals) == 1
    assert d.slack_intervals[0] == pytest.approx((a / omega, b / omega), abs=TOL_TAU / omega)


def test_inertial_model_finds_the_shallow_slack_of_a_short_tether():
    # a 200 m tether (L/r = 3e-5): the inertial rigid model is the dumbbell to ~1e-4 in
    # T / (m_bar Omega^2 L_i), finer than the -6e-4 dip, which lasts 0.04 in tau
    from tetherdyn.fidelity import Manoeuvre, simulate_inertial

    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=200.0,
                  ratio=5.0, c=0.1002, theta0=-0.3894528847, law="uniform", hold=0.0)
    tr = simulate_inertial(m)
    t, v = the_case_reference()
    scale = m.m_bar * m.orbit_rate**2 * m.length_initial
    assert tr.tension_min / scale == pytest.approx(float(np.min(v)), abs=1e-4)
    assert tr.tension_min_tau == pytest.approx(float(t[np.argmin(v)]), abs=1e-2)
    a, b = _fine_crossings(t, v)
    assert len(tr.slack_intervals) == 1
    assert tr.slack_intervals[0] == pytest.approx((a, b), abs=1e-2)
    assert float(np.min(tr.tension)) > 0.0  # its samples, 0.05 apart, miss it


def test_elastic_slack_intervals_hold_the_sampled_slack_and_nothing_else():
    # the rigid model is slack from the start here (T(0) < 0); a soft tether (EA 1e5 N)
    # keeps the run short. Every sample with l <= L0 must lie in a reported interval and
    # every sample outside the intervals must be taut: the intervals come from bisection
    # on the dense output, the samples from scipy's own interpolation.
    from tetherdyn.fidelity import Manoeuvre, simulate_elastic

    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
                  ratio=2.0, c=0.5, theta0=1.4, omega0=-1.0, hold=0.0)
    el = simulate_elastic(m, 1e5, samples_per_unit=2000.0)  # samples 5e-4 apart
    assert el.slack_intervals and el.slack_intervals[0][0] == 0.0
    law_l = np.where(el.tau < el.tau_reel, np.exp(-0.5 * el.tau), 0.5) * 20e3
    slack = el.extra["stretch"] <= law_l
    inside = np.zeros(el.tau.size, bool)
    for a, b in el.slack_intervals:
        inside |= (el.tau >= a) & (el.tau <= b)
    near = np.zeros(el.tau.size, bool)  # within 1e-9 of an end: either answer is right
    for a, b in el.slack_intervals:
        near |= (np.abs(el.tau - a) < 1e-9) | (np.abs(el.tau - b) < 1e-9)
    assert np.all((slack == inside) | near)
    assert el.tension_min == 0.0 and el.tension_max >= float(np.max(el.tension))


@pytest.mark.parametrize("law", ["exponential", "uniform"])
@pytest.mark.parametrize("ramp", [0.0, 3.0])
def test_law_jerk_is_the_derivative_of_accel(law, ramp):
    from tetherdyn.core.laws import make_law

    the_law = make_law(law, 0.3, 4.0, ramp)
    h = 1e-5
    t = np.linspace(0.01, the_law.duration - 0.01, 1001)
    t = t[np.abs(t - the_law.ramp_start) > 2 * h]  # L''' jumps at the ramp's start
    fd = (the_law.accel(t + h) - the_law.accel(t - h)) / (2 * h)  # error ~h^2 L'''' + 1e-11
    assert np.max(np.abs(the_law.jerk(t) - fd)) < 1e-8


def test_fastest_screen_does_not_miss_a_shallow_slack():
    # design --fastest and the designed stop test the tension with samples 0.05 apart, each
    # local minimum refined by a parabola (tetherdyn.numerics.planar.reference_reel_tension);
    # the example's shallow slack (least tension -6e-4, the samples alone: +8.8e-4) must not
    # hide between two samples.
    from tetherdyn.maps import lawcodes
    from tetherdyn.mission.start_stop import TENSION_ATOL, TENSION_RTOL, TENSION_SAMPLE
    from tetherdyn.numerics import planar, primitives

    code = lawcodes.LAW_CODES[THE_CASE["law"]]
    lawp = primitives.law_params(code, THE_CASE["c"], THE_CASE["ratio"], 0.0)
    t_min, *_, ok = planar.reference_reel_tension(
        THE_CASE["theta0"], 0.0, code, lawp, TENSION_SAMPLE, planar.RAMP_TENSION_SAMPLES,
        TENSION_RTOL, TENSION_ATOL)
    _, v = the_case_reference()
    assert ok and t_min < 0.0  # slack, as the reference says
    # the parabola through samples 0.05 apart: error ~ h^3 max|d3T/dtau3| / 72, under 1e-6
    assert abs(t_min - float(np.min(v))) < 1e-6
