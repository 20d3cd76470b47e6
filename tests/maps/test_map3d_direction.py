"""Spinning 3-D map cells record the direction of the passage of theta through +-pi/2 that
decided them (issue 23.5), checked against this file's own scipy integration of the tether's
unit vector in the Hill frame (Hill's equations with the constraint force along the
tether, rtol 1e-11), written from those equations and the laws' definitions.

Reference direction: that of the last passage (e_x = 0) of the reel-in, or the hold's first
passage when the reel-in has none (theta' at the crossing: +1 prograde).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tetherdyn as td
from tetherdyn.maps.spatial_engine import compute_grid, law_rows

C, RATIO, RAMP, HOLD = 0.15, 10.0, 2.0, 20 * math.pi
#: The issue's cell: the map said retrograde where simulate said prograde (theta' +2.91 at
#: the reel's end); its one passage of the reel-in, and every one of the hold, is retrograde.
ISSUE_CELL = (0.2333333333333333, 0.1)


def _law(c, ratio, ramp):
    """L~'/L~ of the exponential law with a smooth stop of duration ramp (docs/guide/model.md)."""
    tau_r = math.log(ratio) / c
    t1 = tau_r - ramp / 2

    def k(t):
        if t < t1:
            return -c
        if ramp > 0 and t < t1 + ramp:
            return -c * (1 + math.cos(math.pi * (t - t1) / ramp)) / 2
        return 0.0

    return k, t1, t1 + ramp


def _rhs(k):
    # Hill: x'' - 2y' - 3x, y'' + 2x', z'' + z; rho = L e, e'' = a - lambda e (|e| = 1)
    def f(t, y):
        e, w = y[:3], y[3:]
        kk = k(t)
        a = np.array([3 * e[0] + 2 * w[1] + 2 * kk * e[1], -2 * w[0] - 2 * kk * e[0],
                      -e[2]]) - 2 * kk * w
        return np.concatenate([w, a - (e @ a + w @ w) * e])

    return f


def reference_state(theta0, phi0):
    """0 oscillating, 1 prograde, 2 retrograde, 3 undetermined (the map's codes)."""
    k, t1, t_end = _law(C, RATIO, RAMP)
    f = _rhs(k)
    cp, sp, ct, st = math.cos(phi0), math.sin(phi0), math.cos(theta0), math.sin(theta0)
    y = np.array([cp * ct, cp * st, sp, 0.0, 0.0, 0.0])
    dirs = []

    def horizontal(t, y):
        return y[0]

    def direction(ye):
        return 1 if ye[0] * ye[4] - ye[1] * ye[3] > 0 else -1

    for a, b in ((0.0, t1), (t1, t_end)):
        sol = solve_ivp(f, (a, b), y, method="DOP853", rtol=1e-11, atol=1e-13,
                        events=[horizontal])
        dirs += [direction(ye) for ye in sol.y_events[0]]
        y = sol.y[:, -1]
    e, w = y[:3], y[3:]
    energy = 0.5 * (w @ w) + 0.5 * e[2] ** 2 + 1.5 * (1 - e[0] ** 2)
    if energy < 1.5:
        return 0
    if not dirs:
        horizontal.terminal = True
        sol = solve_ivp(f, (t_end, t_end + HOLD), y, method="DOP853", rtol=1e-11,
                        atol=1e-13, events=[horizontal])
        dirs = [direction(ye) for ye in sol.y_events[0]]
        if not dirs:
            return 3
    return 1 if dirs[-1] > 0 else 2


def _map(theta0, phi0):
    code, lawp = law_rows(np.full(np.size(phi0), C), RATIO, "exponential", RAMP)
    g = compute_grid(np.asarray(theta0, float), np.asarray(phi0, float), lawp, code, 0.0,
                     0.0, hold=HOLD, step=0.2, margin=1e-2, shortening=True)
    return g["state"]


def test_the_issue_cell_is_retrograde_in_the_map_simulate_and_the_reference():
    th, ph = ISSUE_CELL
    assert reference_state(th, ph) == 2
    assert int(_map([th], [ph])[0, 0]) == 2
    r = td.simulate(C, RATIO, th, phi0=ph, stop_ramp=RAMP)
    # theta' at the reel's end is +2.91, yet the spin passes +-pi/2 retrograde
    assert r.omega_end > 2.9 and r.state == "spinning" and r.direction == -1


def test_a_few_cells_match_the_reference():
    # a fast spin whose first passage is retrograde and the next 41 prograde (1.3, 0.4),
    # fast prograde spins (-0.1, -0.7), a slow one and a libration
    th = np.array([-0.7, -0.1, 0.3, 1.3])
    ph = np.array([0.4])
    got = _map(th, ph)[0]
    assert [reference_state(t, 0.4) for t in th] == got.tolist()


@pytest.mark.slow  # ~30 s; the fast sibling above takes its hardest cells
def test_forty_two_cells_match_the_reference():
    th = np.linspace(-1.3, 1.3, 14)
    ph = np.array([0.1, 0.4, 0.8])
    got = _map(th, ph)
    ref = [[reference_state(t, p) for t in th] for p in ph]
    assert got.tolist() == ref
