"""The 3-D run counts every turn of a fast spin (an audit found theta_end = 101.2 for 201.8
when theta was unwrapped on the 20-per-unit output series alone)."""

import math

import numpy as np
from scipy.integrate import solve_ivp

from tetherdyn.dynamics.spatial import simulate_spatial


def _planar_theta_end(c, ratio, theta0, omega0):
    # The note's corrected planar equation, written here: theta'' = -2 (L~'/L~)(theta' + 1)
    # - (3/2) sin 2 theta, with L~'/L~ = -c~ until L~ = 1/R; theta itself is integrated, so
    # no unwrapping is involved.
    tau_r = math.log(ratio) / c

    def f(t, y):
        return [y[1], 2.0 * c * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(f, (0.0, tau_r), [theta0, omega0], method="DOP853", rtol=1e-12,
                    atol=1e-12)
    return float(sol.y[0, -1]), float(sol.y[1, -1])


def test_fast_spin_turns_are_all_counted():
    # phi0 = 1e-7 rad runs the 3-D integrator while staying within ~1e-10 of the plane.
    c, ratio, theta0, omega0 = 0.2238, 20.0, -0.0087, 0.0082
    ref, rate = _planar_theta_end(c, ratio, theta0, omega0)
    assert abs(rate) > 10.0  # a fast spin: 7 rad per output sample at 2 samples per unit
    r = simulate_spatial(c, ratio, theta0, omega0, 1e-7, 0.0)
    # rtol 1e-10 over ~60 turns: theta_end within 1e-5 rad; a lost turn is 2 pi off.
    assert abs(r.theta_end - ref) < 1e-5, (r.theta_end, ref)
    coarse = simulate_spatial(c, ratio, theta0, omega0, 1e-7, 0.0, samples_per_unit=2.0)
    assert abs(coarse.theta_end - ref) < 1e-5
    # The series is continuous and ends where theta_end does.
    i = int(np.searchsorted(r.tau, r.tau_reel, side="right")) - 1
    assert abs(r.theta[i] - r.theta_end) < 1e-6
