"""The planar dispersion's tension through short and long stop ramps, against an
independent reference written here.

The reference: scipy's DOP853 at rtol 1e-11 of this file's own planar model,
x1' = x2, x2' = 2 c~ p'(tau) (1 + x2) - (3/2) sin 2 x1 for L~ = exp(-c~ p(tau)), with the
smooth stop's warped time p (README, "The stop of the reel": p = tau before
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
from tetherdyn.mission.dispersion import Sigmas, draws
from tetherdyn.mission.dispersion_planar import RAMP_STEPS_MIN, TENSION_TOL, planar_engine
from tetherdyn.mission.dispersion_sampling import samples_of
from tetherdyn.mission.presets import preset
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
    end, per sample (nondimensional), from this file's own equations."""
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
        best = np.empty(n)
        for i in range(n):
            k = int(np.argmin(vals[i]))
            lo, hi = s[max(k - 1, 0)], s[min(k + 1, s.size - 1)]

            def t_of(x, i=i):
                y = sol.sol(x)
                ti = start[i] + x * length[i]
                p, p1, p2 = _progress(np.array(ti), t1[i], d)
                ell = math.exp(-ct[i] * float(p))
                a, b = y[i], y[n + i]
                return ell * (b * b + 2 * b + 3 * math.cos(a) ** 2) - (
                    ct[i] ** 2 * ell * float(p1) ** 2 - ct[i] * ell * float(p2))

            r = minimize_scalar(t_of, bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-12})
            best[i] = min(vals[i, k], r.fun)
        return sol.y[:, -1], best

    y1, t_main = piece(np.concatenate([theta0, omega0]), np.zeros(n), t1)
    y2, t_ramp = piece(y1, t1, np.full(n, d))
    a, b = y2[:n], y2[n:]
    return np.minimum(t_main, t_ramp), t_ramp, 0.5 * b * b + 1.5 * np.sin(a) ** 2


def samples(n, seed, sig=SIGMAS, ramp_s=85.16):
    from dataclasses import replace

    m = replace(TSS, stop_ramp=ramp_s)
    return samples_of(m, sig, draws(n, seed), n)


@pytest.mark.parametrize("ramp_s", [1.0, 10.0, 60.0, 85.16, 300.0])
def test_least_tension_through_the_ramp_sample_by_sample(ramp_s):
    s = samples(24, 3, ramp_s=ramp_s)
    d = ramp_s * OMEGA
    o = planar_engine(s, "exponential", d, 1.5, 0.0, False)
    t_ref, t_ramp_ref, e_ref = reference(s.theta0, s.omega0, s.c_tilde, s.ratio, d)
    scale3 = 3.0 / s.ratio
    err = np.abs(o.tension_min - t_ref)
    # the stated bound: TENSION_TOL of 3/R once refined (every sample here either has its
    # own bound below it or is redone), and within the sample's own error bound
    assert np.all(err <= TENSION_TOL * scale3), (ramp_s, (err / scale3).max())
    assert np.all(err <= 2.0 * o.tension_error + 1e-6 * scale3), ramp_s
    np.testing.assert_allclose(o.tension_stop_min, t_ramp_ref, rtol=0,
                               atol=TENSION_TOL * scale3.max())
    assert np.all(np.abs(o.energy - e_ref) < 1e-4)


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
    assert RAMP_STEPS_MIN >= 16
