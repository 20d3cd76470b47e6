"""The stop of the reel: its impulse, and the smooth stop ramp (issue 10, item 4).

References are independent of the production laws: the ramp's progress p(tau) is integrated
here by quadrature of the documented rate profile s(sigma) = (1 + cos(pi sigma))/2, and
trajectories come from scipy's DOP853 on this file's own right-hand side.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import quad, solve_ivp

import tetherdyn as td
from tetherdyn.cli import cli


class OwnRamp:
    """L~(tau) of a ramped law, written from docs/guide/model.md's definition, not from laws.py."""

    def __init__(self, law, c, ratio, d):
        self.law, self.c, self.ratio, self.d = law, c, ratio, d
        self.tau_r = math.log(ratio) / c
        self.t1 = self.tau_r - d / 2
        self.end = self.tau_r + d / 2

    def s(self, t):
        if t <= self.t1:
            return 1.0
        sig = min((t - self.t1) / self.d, 1.0)
        return 0.5 * (1 + math.cos(math.pi * sig))

    def p(self, t):
        if t <= self.t1:
            return t
        return self.t1 + quad(self.s, self.t1, min(t, self.end), epsabs=1e-14)[0]

    def length(self, t):
        p = self.p(t)
        if self.law == "exponential":
            return math.exp(-self.c * p)
        return 1 - (1 - 1 / self.ratio) * p / self.tau_r

    def derivs(self, t, h=1e-4):
        """L', L'' by central differences of L (step h: error ~h^2 L''' ~ 1e-8)."""
        f = [self.length(t + k * h) for k in (-1, 0, 1)]
        return (f[2] - f[0]) / (2 * h), (f[2] - 2 * f[1] + f[0]) / h**2


def test_impulses_of_the_abrupt_and_the_smooth_stop():
    c, ratio = 0.3, 10.0
    tau_r = math.log(ratio) / c
    exp = td.simulate(c, ratio, 0.2)
    uni = td.simulate(c, ratio, 0.2, law="uniform")
    # Model notes section 8: L~'(tau_r-) in units of m_bar Omega L_i.
    assert exp.stop_impulse == pytest.approx(-c / ratio, rel=1e-12)
    assert uni.stop_impulse == pytest.approx(-(1 - 1 / ratio) / tau_r, rel=1e-12)
    assert exp.start_impulse == pytest.approx(c, rel=1e-12)
    assert uni.start_impulse == pytest.approx((1 - 1 / ratio) / tau_r, rel=1e-12)
    assert exp.stop_slack and uni.stop_slack and not exp.start_slack
    # one slack verdict (issue 22.4): the push makes the run slack, from the stop on, though
    # the continuous tension stays positive
    for r in (exp, uni):
        assert r.slack and not r.tension_slack and r.tension_min > 0
        assert r.slack_intervals == [] and r.slack_source == "stop"
    smooth = td.simulate(c, ratio, 0.2, stop_ramp=1.0)
    assert smooth.stop_impulse == 0.0 and not smooth.stop_slack
    assert not smooth.slack and smooth.slack_source == "none"
    # Deployment: the start is the push, the stop a pull.
    dep = td.simulate(-0.3, 0.1, 0.2)
    assert dep.start_slack and not dep.stop_slack and dep.stop_impulse > 0
    assert dep.slack and "start" in dep.slack_source


@pytest.mark.parametrize("law", ["exponential", "uniform"])
def test_ramped_law_ends_at_final_length_with_zero_rate(law):
    own = OwnRamp(law, 0.25, 8.0, 3.0)
    got = td.make_law(law, 0.25, 8.0, stop_ramp=3.0)
    assert got.duration == pytest.approx(own.end, rel=1e-14)
    assert float(got.length(got.duration)) == pytest.approx(1 / 8.0, rel=1e-13)
    assert float(got.rate(got.duration)) == 0.0
    for t in np.linspace(own.t1 - 0.5, own.end - 1e-3, 11):
        d1, d2 = own.derivs(float(t))
        assert float(got.length(t)) == pytest.approx(own.length(float(t)), rel=1e-12)
        assert float(got.rate(t)) == pytest.approx(d1, rel=1e-6, abs=1e-9)
        assert float(got.accel(t)) == pytest.approx(d2, rel=1e-4, abs=1e-6)


@pytest.mark.parametrize("law", ["exponential", "uniform"])
def test_rigid_tension_through_the_ramp_against_own_integration(law):
    c, ratio, d, th0, w0 = 0.3, 10.0, 1.5, 0.25, 0.05
    own = OwnRamp(law, c, ratio, d)

    def f(t, y):
        ell = own.length(t)
        rate = own.derivs(t)[0]
        return [y[1], -2 * rate / ell * (1 + y[1]) - 1.5 * math.sin(2 * y[0])]

    sol = solve_ivp(f, (0, own.end), [th0, w0], method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    r = td.simulate(c, ratio, th0, w0, law=law, stop_ramp=d)
    assert r.tau_reel == pytest.approx(own.end, rel=1e-14)
    sel = (r.tau >= own.t1 - 0.5) & (r.phase == 0)
    for t, tension in zip(r.tau[sel][::3], r.tension[sel][::3], strict=True):
        x1, x2 = sol.sol(t)
        ell = own.length(t)
        want = ell * (x2**2 + 2 * x2 + 3 * math.cos(x1) ** 2) - own.derivs(t)[1]
        # finite-difference L'' (~1e-6) and the two integrators' tolerances
        assert tension == pytest.approx(want, abs=2e-5)
    assert r.theta_end == pytest.approx(sol.y[0, -1], abs=1e-6)


def test_elastic_tether_goes_slack_after_an_abrupt_stop_but_not_with_a_ramp():
    from tetherdyn.fidelity import Manoeuvre
    from tetherdyn.fidelity.elastic import simulate_elastic

    def run(ramp):
        m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500, length_initial=20e3,
                      ratio=4.0, c=0.6, theta0=0.3, stop_ramp=ramp, hold=0.5)
        # EA = 1e4 N, a softer tether: the abrupt stop's snap and the ramp's cure as at
        # 1e5 N, at a third of the steps
        return simulate_elastic(m, 1e4, damping=50.0), m

    abrupt, m = run(0.0)
    tau_r = m.length_law().duration
    after_stop = [iv for iv in abrupt.slack_intervals if iv[0] >= tau_r - 1e-6]
    assert after_stop, "the abrupt stop should slacken the elastic tether"
    smooth, _ = run(1.0)
    assert smooth.slack_intervals == []
    assert smooth.tension_max < abrupt.tension_max  # no snap load


@pytest.mark.parametrize("ratio, c", [(10.0, np.linspace(0.2, 0.75, 4)),
                                      (0.2, np.linspace(-0.75, -0.2, 4))])
def test_map_with_a_stop_ramp_matches_own_reference(ratio, c):
    d = 1.0
    theta0 = np.linspace(-1.4, 1.4, 9)
    n = theta0.size
    ds = td.retrieval_map(theta0, c, ratio, stop_ramp=d)
    wrong = 0
    for i, ci in enumerate(c):
        own = OwnRamp("exponential", float(ci), ratio, d)

        def f(t, y, own=own, ci=ci):  # the row's cells stacked: [theta of each, theta' of each]
            x1, x2 = y[:n], y[n:]
            return np.concatenate([x2, 2 * ci * own.s(t) * (1 + x2) - 1.5 * np.sin(2 * x1)])

        # one solve a row (its cells share the law); scipy's error norm is the RMS over the
        # components, so rtol / sqrt(n) keeps each cell within the per-cell rtol 1e-11
        sol = solve_ivp(f, (0, own.end), np.concatenate([theta0, np.zeros(n)]),
                        method="DOP853", rtol=1e-11 / math.sqrt(n), atol=1e-13 / math.sqrt(n))
        for j, (x1, x2) in enumerate(zip(sol.y[:n, -1], sol.y[n:, -1], strict=True)):
            e = 0.5 * x2**2 + 1.5 * math.sin(x1) ** 2
            if abs(e - 1.5) < 1e-6:
                continue
            want = 0 if e < 1.5 else (1 if x2 > 0 else 2)
            wrong += int(ds["state"].values[i, j] != want)
            if want == 0:
                assert ds["energy"].values[i, j] == pytest.approx(e, abs=1e-6)
    assert wrong == 0


def test_design_recommends_the_shortest_ramp_that_keeps_the_tether_taut():
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission

    m = Mission(altitude=300e3, mass_a=1e5, mass_b=500, length_initial=20e3,
                length_final=2e3, duration=3 * 3600, amplitude_limit=math.radians(10),
                stop_ramp=0.0)  # the abrupt stop, as flown before the ramp is designed
    d = design(m)
    assert d.stop_slack and not d.checks["no_stop_slack"] and not d.go
    assert d.stop_impulse < 0  # N s, a push
    ramp = d.recommended_stop_ramp
    assert ramp is not None and ramp > 0
    # Independent check of the recommendation: own integration of the ramped law, tension
    # on a fine grid through the ramp. It must stay > 0 at the recommended ramp, and dip
    # below 0 at a ramp 20 % shorter.
    omega, ct = d.orbit_rate, d.c_tilde

    def min_tension(ramp_s):
        own = OwnRamp("exponential", ct, d.ratio, ramp_s * omega)

        def f(t, y):
            return [y[1], 2 * ct * own.s(t) * (1 + y[1]) - 1.5 * math.sin(2 * y[0])]

        sol = solve_ivp(f, (0, own.end), [d.theta0, 0.0], method="DOP853", rtol=1e-10,
                        atol=1e-12, dense_output=True)
        ts = np.linspace(own.t1, own.end, 401)
        out = []
        for t in ts:
            x1, x2 = sol.sol(t)
            out.append(own.length(t) * (x2**2 + 2 * x2 + 3 * math.cos(x1) ** 2)
                       - own.derivs(t, h=1e-5)[1])
        return min(out)

    assert min_tension(ramp) > 0
    assert min_tension(0.8 * ramp) < 0
    flown = design(Mission(**{**m.__dict__, "stop_ramp": ramp}))
    assert flown.checks["no_stop_slack"] and flown.stop_impulse == 0.0


def test_cli_stop_ramp_keys_units_and_errors():
    runner = CliRunner()
    r = runner.invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2",
                            "--json"])
    assert r.exit_code == 0
    out = json.loads(r.stdout)
    assert out["stop_impulse"] == pytest.approx(-0.03, rel=1e-12) and out["stop_slack"] is True
    assert out["slack"] is True and out["tension_slack"] is False  # slack from the stop
    assert out["slack_source"] == "stop" and out["slack_intervals"] == []
    assert out["start_impulse"] == pytest.approx(0.3, rel=1e-12)
    text = runner.invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2"])
    assert "yes, from the stop" in text.stdout
    r = runner.invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2",
                            "--stop-ramp", "1", "--json"])
    assert json.loads(r.stdout)["stop_slack"] is False
    assert json.loads(r.stdout)["slack"] is False
    r = runner.invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2",
                            "--stop-ramp", "100"])
    assert r.exit_code == 2 and "stop ramp" in r.stderr
    r = runner.invoke(cli, ["design", "--preset", "tss-1r", "--stop-ramp", "5min", "--json"])
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["stop_ramp"] == pytest.approx(300.0) and out["stop_slack"] is False


def test_a_ramp_too_short_to_resolve_is_refused_everywhere():
    """A ramp below MIN_STOP_RAMP tau_r is an abrupt stop no step resolves: the kernels
    would skip its piece (shorter than their least step) and report the abrupt stop's
    figures without its push, scipy finds the push (~1e12). Refused at the boundary of the
    runs, the maps and the design, with 0 offered; the shortest allowed one flies."""
    from tetherdyn.core.laws import MIN_STOP_RAMP
    from tetherdyn.maps.api import retrieval_map
    from tetherdyn.maps.control import fly_controlled

    tau_r = math.log(10.0) / 0.3
    tiny = 0.5 * MIN_STOP_RAMP * tau_r
    calls = [lambda: td.simulate(0.3, 10.0, 0.2, stop_ramp=tiny),
             lambda: fly_controlled(0.3, 10.0, 0.2, "rate-damping", {"k": 0.6},
                                    stop_ramp=tiny),
             lambda: retrieval_map([0.1, 0.2], [0.3], 10.0, stop_ramp=tiny)]
    for call in calls:
        with pytest.raises(ValueError, match=r"must be 0 \(the abrupt stop"):
            call()
    r = CliRunner().invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2",
                                 "--stop-ramp", "5e-14"])
    assert r.exit_code == 2 and "must be 0 (the abrupt stop" in r.stderr
    shortest = td.simulate(0.3, 10.0, 0.2, stop_ramp=MIN_STOP_RAMP * tau_r)
    assert shortest.tension_min < -1e6  # the stop's push, resolved: a huge negative tension
