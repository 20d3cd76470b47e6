"""The planar dispersion's tension through short and long stop ramps, against an
independent reference written here.

The reference: scipy's DOP853 at rtol 1e-11 of this file's own planar model,
x1' = x2, x2' = 2 c~ p'(tau) (1 + x2) - (3/2) sin 2 x1 for L~ = exp(-c~ p(tau)), with the
smooth stop's warped time p (docs/guide/model.md, "The stop of the reel": p = tau before
tau_1 = tau_r - D/2, then tau_1 + D (sigma/2 + sin(pi sigma)/(2 pi))), integrated in two
pieces (full rate, then the ramp: the tension has a kink at tau_1), all samples in one
vector in a per-sample rescaled time; the tension T = L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~''
with L~'' = c~^2 L~ p'^2 - c~ L~ p'' on 8001 points of each piece's dense output, refined
by bounded scalar minimisation of the dense output around the least point.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from tetherdyn.core import scaling
from tetherdyn.mission.config import preset
from tetherdyn.mission.dispersion import dispersion
from tetherdyn.mission.dispersion_planar import (
    RAMP_STEPS_MIN,
    RAMP_SUBSTEPS,
    TENSION_TOL,
    planar_engine,
)
from tetherdyn.mission.dispersion_result import wilson
from tetherdyn.mission.dispersion_sampling import Sigmas, draws, samples_of
from tetherdyn.mission.spec import Mission, check_mission

TSS = check_mission(Mission(**{k: v for k, v in preset("tss-1r").items() if k != "source"},
                            stop_ramp=85.16))
OMEGA = scaling.orbital_rate_at_altitude(TSS.altitude)
SIGMAS = Sigmas(theta=math.radians(1.0), c=0.02)


def _progress(tau, t1, d):
    sig = np.clip((tau - t1) / d, 0.0, 1.0)
    ramp = tau > t1
    p = np.where(ramp, t1 + d * (sig / 2 + np.sin(np.pi * sig) / (2 * np.pi)), tau)
    p1 = np.where(ramp, (1 + np.cos(np.pi * sig)) / 2, 1.0)
    p2 = np.where(ramp, -np.pi / 2 * np.sin(np.pi * sig) / d, 0.0)
    return p, p1, p2


def reference(theta0, omega0, ct, ratio, d):
    """Least reel-in tension (the stop ramp included), least over the ramp, and E at the
    end, per sample (nondimensional), from this file's own equations; the largest reel-in
    tension is left in ``reference.largest``."""
    n = theta0.size
    tau_r = np.log(ratio) / ct
    t1 = tau_r - d / 2

    def tension(tau, a, b):  # (n, k) arrays
        p, p1, p2 = _progress(tau, t1[:, None], d)
        c = ct[:, None]
        ell = np.exp(-c * p)
        return ell * (b * b + 2 * b + 3 * np.cos(a) ** 2) - (c * c * ell * p1 * p1
                                                              - c * ell * p2)

    def piece(y0, start, length):
        def f(s, y):
            a, b = y[:n], y[n:]
            _, p1, _ = _progress(start + s * length, t1, d)
            return np.concatenate([b * length, (2 * ct * p1 * (1 + b) - 1.5 * np.sin(2 * a))
                                   * length])

        sol = solve_ivp(f, (0.0, 1.0), y0, method="DOP853", rtol=1e-11, atol=1e-13,
                        dense_output=True)
        assert sol.success
        s = np.linspace(0.0, 1.0, 8001)
        ys = sol.sol(s)
        tau = start[:, None] + s[None, :] * length[:, None]
        vals = tension(tau, ys[:n], ys[n:])
        best, top = np.empty(n), np.empty(n)
        for i in range(n):
            top[i] = extreme(sol, s, vals[i], i, -1.0, start, length)
            best[i] = extreme(sol, s, vals[i], i, 1.0, start, length)
        return sol.y[:, -1], best, top

    def extreme(sol, s, vals, i, sign, start, length):
        """sign * least of sign * T on sample i's piece: the grid's, refined."""
        k = int(np.argmin(sign * vals))
        lo, hi = s[max(k - 1, 0)], s[min(k + 1, s.size - 1)]

        def t_of(x):
            y = sol.sol(x)
            p, p1, p2 = _progress(np.array(start[i] + x * length[i]), t1[i], d)
            ell = math.exp(-ct[i] * float(p))
            a, b = y[i], y[n + i]
            return sign * (ell * (b * b + 2 * b + 3 * math.cos(a) ** 2) - (
                ct[i] ** 2 * ell * float(p1) ** 2 - ct[i] * ell * float(p2)))

        r = minimize_scalar(t_of, bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12})
        return sign * min(sign * vals[k], r.fun)

    y1, t_main, top_main = piece(np.concatenate([theta0, omega0]), np.zeros(n), t1)
    y2, t_ramp, top_ramp = piece(y1, t1, np.full(n, d))
    a, b = y2[:n], y2[n:]
    reference.largest = np.maximum(top_main, top_ramp)
    return np.minimum(t_main, t_ramp), t_ramp, 0.5 * b * b + 1.5 * np.sin(a) ** 2


def samples(n, seed, sig=SIGMAS, ramp_s=85.16):
    from dataclasses import replace

    m = replace(TSS, stop_ramp=ramp_s)
    return samples_of(m, sig, draws(n, seed), n)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
@pytest.mark.parametrize("ramp_s", [1.0, 10.0, 60.0, 85.16, 300.0])
def test_least_tension_through_the_ramp_sample_by_sample(ramp_s):
    s = samples(24, 3, ramp_s=ramp_s)
    d = ramp_s * OMEGA
    o = planar_engine(s, "exponential", d, 1.5, 0.0, False)
    t_ref, t_ramp_ref, e_ref = reference(s.theta0, s.omega0, s.c_tilde, s.ratio, d)
    scale3 = 3.0 / s.ratio
    err = np.abs(o.tension_min - t_ref)
    # the stated bound: TENSION_TOL of 3/R (a sample whose own bound is above it is redone),
    # and within the sample's own bound (twice: the bound is an estimate) plus 1e-4 of 3/R
    # for the Hermite-interpolated state between step points and the integrator's error
    # (measured at most 4e-5 here)
    assert np.all(err <= TENSION_TOL * scale3), (ramp_s, (err / scale3).max())
    assert np.all(err <= 2.0 * o.tension_error + 1e-4 * scale3), ramp_s
    np.testing.assert_allclose(o.tension_stop_min, t_ramp_ref, rtol=0,
                               atol=TENSION_TOL * scale3.max())
    # the largest tension (the reel-in, no hold): the same bound
    np.testing.assert_allclose(o.tension_max / scale3, reference.largest / scale3, rtol=0,
                               atol=TENSION_TOL)
    assert np.all(np.abs(o.energy - e_ref) < 1e-4)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_a_short_ramp_is_no_longer_hidden():
    # issue 23.1: 85 s at TSS-1R, 1 deg and 2 %: about 44 % slack (the dip inside the ramp)
    s = samples(200, 4)
    d = 85.16 * OMEGA
    o = planar_engine(s, "exponential", d, 1.5, 0.0, False)
    t_ref, _, _ = reference(s.theta0, s.omega0, s.c_tilde, s.ratio, d)
    slack, slack_ref = o.tension_min <= 0.0, t_ref <= 0.0
    near = np.abs(t_ref) < TENSION_TOL * 3.0 / s.ratio
    assert np.all((slack == slack_ref) | near)
    assert 0.25 < slack_ref.mean() < 0.65
    assert RAMP_STEPS_MIN * RAMP_SUBSTEPS >= 16


def _fails_by_reference(m, sig, z):
    """Per sample: fails (spin, amplitude beyond the limit, tension at or below the limit
    over the reel-in and its stop; the mission holds nothing), and the samples that pass
    but for the stop (the ramp is what they need), from this file's reference."""
    omega = scaling.orbital_rate_at_altitude(m.altitude)
    n = z.shape[1]
    s = samples_of(m, sig, z, n)
    d = m.stop_ramp * omega
    t_all, t_ramp, e = reference(s.theta0, s.omega0, s.c_tilde, s.ratio, d)
    scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b), omega,
                                  m.length_initial)
    e_lim = 1.5 * math.sin(m.amplitude_limit) ** 2
    bad_angle = (e >= 1.5) | (e > e_lim)
    slack = t_all * scale <= m.tension_limit
    return bad_angle | slack, bad_angle, t_ramp * scale


def test_reel_speed_and_acceleration_against_finite_differences():
    from tetherdyn.mission.start_stop import reel_extremes

    ct, ratio = np.array([0.184, 0.3, 0.05]), np.array([10.0, 4.0, 20.0])
    for law in ("exponential", "uniform"):
        for d in (0.05, 1.0, 3.0):
            v, a = reel_extremes(law, ct, ratio, d)
            for i in range(ct.size):
                tau_r = math.log(ratio[i]) / ct[i]
                t1 = tau_r - d / 2
                tau = np.linspace(0.0, tau_r + d / 2, 400001)
                p, _, _ = _progress(tau, t1, d)
                ell = (np.exp(-ct[i] * p) if law == "exponential"
                       else 1.0 - (1.0 - 1.0 / ratio[i]) / tau_r * p)
                dt = tau[1] - tau[0]
                d1 = np.abs(np.diff(ell)) / dt
                d2 = np.abs(np.diff(ell, 2)) / dt**2
                # central differences at this spacing: 1e-5 relative or better
                assert v[i] == pytest.approx(d1.max(), rel=1e-4), (law, d, i)
                assert a[i] == pytest.approx(d2.max(), rel=1e-4), (law, d, i)
    # the abrupt stop: infinite deceleration
    assert np.isinf(reel_extremes("exponential", ct, ratio, 0.0)[1]).all()


@pytest.mark.slow  # the 3-D dispersion's batch kernel (~3-7 s of a core to compile cold)
def test_planar_and_3d_engines_agree_in_the_plane():
    # the same draws, phi sigma 1e-9 rad: the 3-D engine (unit-vector DOP853, Hermite
    # substeps) against the planar one, through the 85 s ramp of issue 23.1; tolerance
    # 2e-4 of 3/R (the 3-D engine's stated tension error, 1e-4 of 3/R, plus the planar's)
    m = replace_ramp(TSS, 85.16)
    z = draws(40, 8)
    plane = dispersion(m, 40, SIGMAS, z=z)
    space = dispersion(m, 40, Sigmas(theta=SIGMAS.theta, c=SIGMAS.c, phi=1e-9), z=z)
    assert plane.engine == "planar" and space.engine == "spatial"
    np.testing.assert_array_equal(plane.outcomes.spin, space.outcomes.spin)
    s = plane.data
    np.testing.assert_allclose(plane.outcomes.tension_min / (3.0 / s.ratio),
                               space.outcomes.tension_min / (3.0 / s.ratio), rtol=0,
                               atol=2e-4)
    assert plane.p_slack == space.p_slack and 0.1 < plane.p_slack < 0.9


def replace_ramp(m, ramp_s):
    from dataclasses import replace

    return replace(m, stop_ramp=ramp_s)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_the_stop_ramp_sized_for_a_dispersion():
    # issue 23.3: with stop_ramp "auto" each rate's ramp keeps every sample that would
    # otherwise pass taut through the stop; checked with the reference: none is slack on
    # the ramp flown, and 2 % below the unmargined ramp some is
    from tetherdyn.mission.dispersion import sized_stop_ramp
    from tetherdyn.mission.spec import AUTO_RAMP_MARGIN

    m = replace_ramp(check_mission(Mission(**{k: v for k, v in preset("tss-1r").items()
                                              if k != "source"}, hold=0.0,
                                           amplitude_limit=math.radians(60.0))), 0.0)
    z = draws(120, 5)
    ramp = sized_stop_ramp(m, SIGMAS, z)
    assert ramp is not None
    _, bad, t_ramp = _fails_by_reference(replace_ramp(m, ramp), SIGMAS, z)
    assert np.all(t_ramp[~bad] > m.tension_limit)
    _, bad2, t_ramp2 = _fails_by_reference(replace_ramp(m, 0.98 * ramp / AUTO_RAMP_MARGIN),
                                           SIGMAS, z)
    assert np.any(t_ramp2[~bad2] <= m.tension_limit)


@pytest.mark.slow  # ~15 s: 1000 reference samples and the issue's 20,000-sample run
def test_issue_23_1_repro_against_an_independent_monte_carlo():
    from dataclasses import replace

    from scipy.stats import binomtest

    # sample by sample, no hold (the reference is the reel-in and its stop): every slack
    # verdict equal but within 1e-3 of 3/R of the limit, and the percentiles of the least
    # tension within the stated TENSION_TOL of 3/R (order statistics of values each
    # within it)
    m = replace(TSS, hold=0.0)
    z = draws(1000, 4)
    r = dispersion(m, 1000, SIGMAS, seed=4, z=z)
    s = r.data
    t_ref, _, _ = reference(s.theta0, s.omega0, s.c_tilde, s.ratio, 85.16 * OMEGA)
    slack_ref = t_ref <= 0.0
    near = np.abs(t_ref) < 1e-3 * 3.0 / s.ratio
    assert np.all(((r.outcomes.tension_min <= 0.0) == slack_ref) | near)
    assert r.p_slack == pytest.approx(slack_ref.mean(), abs=near.sum() / 1000 + 1e-12)
    tol = TENSION_TOL * 3.0 / s.ratio.min() * r.tension_scale
    for q, v in r.percentiles["tension_min"].items():
        ref = float(np.percentile(t_ref * r.tension_scale, int(q), method="inverted_cdf"))
        assert v == pytest.approx(ref, abs=tol), q
    # the issue's run (one orbit's hold, 20,000 samples, seed 4): P(slack) 0.444
    # [0.426, 0.462] by the audit, 0 before the fix; the reference's 1000 agree with it
    big = dispersion(TSS, 20000, SIGMAS, seed=4)
    assert binomtest(int(slack_ref.sum()), 1000, big.p_slack).pvalue > 1e-3
    assert big.p_slack_ci[0] < 0.462 and big.p_slack_ci[1] > 0.426
    p = big.percentiles["tension_min"]
    assert p["5"] < -0.5 and abs(p["50"]) < 0.3 and 0.8 < p["95"] < 1.4


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_success_needs_every_check_and_the_reel_limits_count_per_sample():
    from dataclasses import replace

    from tetherdyn.mission.start_stop import reel_extremes

    c = math.log(TSS.length_initial / TSS.length_final) / TSS.duration
    speed_lim = c * TSS.length_initial  # the nominal's: about half the samples exceed it
    # limits inside the samples' spread (largest tension 41.3-42.0 N, 5-95 %; largest
    # acceleration 2.27e-3-2.42e-3 m/s^2, at the 5 min ramp's middle)
    m = replace(TSS, stop_ramp=300.0, reel_speed_max=speed_lim, reel_accel_max=2.4e-3,
                tension_max=41.9, amplitude_limit=math.radians(30.0))
    z = draws(400, 2)
    r = dispersion(m, 400, SIGMAS, z=z)
    # the speed from the draws alone: |L'| is largest at the start, c_i L_i
    over_v = c * (1.0 + SIGMAS.c * z[2]) * TSS.length_initial > speed_lim
    assert r.p_reel_speed == over_v.mean() and 0.3 < r.p_reel_speed < 0.7
    s, o = r.data, r.outcomes
    accel = reel_extremes("exponential", s.c_tilde, s.ratio, 300.0 * OMEGA)[1] \
        * OMEGA**2 * TSS.length_initial
    over_a = accel > 2.4e-3
    over_t = o.tension_max * r.tension_scale > 41.9
    assert r.p_reel_accel == over_a.mean() and r.p_tension_max == over_t.mean()
    e_lim = 1.5 * math.sin(m.amplitude_limit) ** 2
    slack = o.tension_min * r.tension_scale <= m.tension_limit
    fail = o.spin | (o.energy > e_lim) | slack | over_v | over_a | over_t
    assert 0.0 < fail.mean() < 1.0 and over_t.any() and over_a.any()
    assert r.p_fail == fail.mean() and r.p_success == 1.0 - fail.mean()
    np.testing.assert_array_equal(r.success, ~fail)
    assert r.p_fail_ci == pytest.approx(wilson(int(fail.sum()), 400))
    # JSON: the units of the new keys
    from tetherdyn.mission.envelope import DISPERSION_UNITS

    for key in ("p_success", "p_fail", "p_tension_max", "p_reel_speed", "p_reel_accel",
                "stop_ramp", "percentiles.tension_max.*", "percentiles.reel_speed_max.*",
                "percentiles.reel_accel_max.*"):
        assert key in DISPERSION_UNITS
