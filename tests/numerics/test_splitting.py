"""The fast pass's splitting integrator (planar.fast_row): its order, which the maps'
Richardson error estimate assumes, and its bounded energy error over a long hold.

References: scipy's DOP853 at rtol 1e-13 on the reel-in equations written here (model notes
section 2), the pendulum energy E = x2^2/2 + (3/2) sin^2 x1 (a first integral at fixed
length, notes section 4) and the pendulum's period from the complete elliptic integral K.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from tetherdyn.maps import lawcodes
from tetherdyn.numerics import planar, primitives

#: Reference tolerances: the global error they leave (~1e-12) is under 1e-2 of the smallest
#: fast-pass error measured below (1e-10 at h/4), so it moves a measured slope by < 0.02.
#: (The cases below are in the asymptotic range both for Suzuki's composition and for Blanes
#: & Moan's SRKN_6^b: cells whose errors cancel or are of order 1 say nothing of the order.)
REF_RTOL, REF_ATOL = 1e-13, 1e-14
#: The order the Richardson estimate of maps.compute_block assumes (err ~ |E_h - E_h/2| / 15).
ORDER = 4
SLOPE_TOL = 0.3


def energy(x1, x2):
    return 0.5 * np.asarray(x2) ** 2 + 1.5 * np.sin(x1) ** 2


def scipy_end(theta0, c, ratio, law):
    """State at the end of the reel-in by DOP853 on the test's own right-hand side."""
    tau_r = math.log(ratio) / c
    slope = -(1.0 - 1.0 / ratio) / tau_r  # uniform law: L~ = 1 + slope tau

    def log_rate(t):  # L~'/L~
        return -c if law == "exponential" else slope / (1.0 + slope * t)

    def f(t, y):
        return [y[1], -2.0 * log_rate(t) * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(f, (0.0, tau_r), [theta0, 0.0], method="DOP853", rtol=REF_RTOL,
                    atol=REF_ATOL)
    assert sol.success
    return sol.y[:, -1]


def fast_end(theta0, c, ratio, law, n_steps):
    """The fast pass over the reel-in (abrupt stop) in n_steps equal steps, never stopping
    early (spin_energy = inf)."""
    code = lawcodes.LAW_CODES[law]
    th = np.array([theta0], float)
    e, x1, x2 = np.empty(1), np.empty(1), np.empty(1)
    tumbled, stopped, signs = np.zeros(1, bool), np.zeros(1, bool), np.zeros(1, np.int64)
    planar.fast_row(th, 0.0, code, primitives.law_params(code, c, ratio), (n_steps, 0, 0, 0.0),
                     math.inf, (planar.DRIFT, planar.KICK), (e, x1, x2, tumbled, stopped, signs))
    return x1[0], x2[0], e[0]


@pytest.mark.parametrize(("law", "c", "ratio", "theta0"), [
    ("exponential", 0.3, 10.0, 0.2),    # librates after the reel-in
    ("exponential", 0.3, 10.0, 1.2),    # spins (E = 4.9)
    ("exponential", 0.05, 10.0, 0.05),  # a long reel-in, tau_r = 46
    ("exponential", 0.5, 5.0, 0.3),
    ("uniform", 0.1, 5.0, 0.2),
    ("uniform", 0.15, 10.0, 0.1),       # E = 1.41, near the separatrix
    ("uniform", 0.5, 10.0, -0.2),       # spins (E = 2.4)
])
def test_order_four_against_scipy(law, c, ratio, theta0):
    """Errors at steps h, h/2, h/4 (h ~ 0.1, the default step 0.05 in between) fall as h^4,
    in the state and in E; and the Richardson estimate |E_h - E_h/2| / 15 of the maps is the
    true error of E_h/2 to within 25 %."""
    ref = scipy_end(theta0, c, ratio, law)
    e_ref = float(energy(*ref))
    n0 = math.ceil(math.log(ratio) / c / 0.1)
    runs = [fast_end(theta0, c, ratio, law, n0 * k) for k in (1, 2, 4)]
    err_state = [math.hypot(x1 - ref[0], x2 - ref[1]) for x1, x2, _ in runs]
    err_e = [abs(e - e_ref) for _, _, e in runs]
    for errs in (err_state, err_e):
        slopes = [math.log2(errs[k] / errs[k + 1]) for k in range(2)]
        assert slopes == pytest.approx([ORDER, ORDER], abs=SLOPE_TOL), (errs, slopes)
    estimate = abs(runs[0][2] - runs[1][2]) / (2**ORDER - 1)
    assert estimate == pytest.approx(err_e[1], rel=0.25)


def test_energy_error_bounded_over_a_long_hold():
    """1000 units of tau held (c~ = 0) at step 0.05, 20000 steps: the energy error stays
    below 2e-6 (O(h^4) with h^4 = 6e-6; measured up to 6.1e-7), and is no larger in the last
    tenth than in the first (a Runge-Kutta method's error grows linearly: ten times). The
    motion is real: x2 changes sign as often as the pendulum's exact period says."""
    h, n = 0.05, 20000
    x = np.array([0.1, 0.5, 1.0, 1.4, 0.0])  # amplitudes up to 0.97 of the separatrix
    omega0 = np.array([0.0, 0.0, 0.0, 0.0, 1.7])
    e0 = energy(x, omega0)
    u = 1.0 + omega0
    g, q = np.empty(planar.DRIFT.size), np.empty(planar.DRIFT.size)
    lawp = primitives.law_params(primitives.LAW_EXPONENTIAL, 0.3, 10.0)  # not used by the hold
    planar.step_factors(primitives.LAW_HOLD, lawp, 0.0, h, False, planar.DRIFT, g, q)
    tumbled = np.zeros(x.size, bool)
    err = np.empty((n, x.size))
    signs = np.zeros(x.size, int)
    prev = u - 1.0
    for k in range(n):
        planar.advance(x, u, tumbled, x.size, h, planar.DRIFT, planar.KICK, g, q)
        v = u - 1.0
        err[k] = energy(x, v) - e0
        signs += v * prev < 0
        prev = v
    worst = np.abs(err)
    assert worst.max() < 2e-6
    first, last = worst[: n // 10].max(axis=0), worst[-n // 10 :].max(axis=0)
    # round-off over 20000 steps adds ~1e-14 at most
    assert np.all(last <= 1.05 * first + 1e-12), (first, last)
    # y = 2 x1 obeys y'' = -3 sin y: period 4 K(k^2) / sqrt(3) with k = sin(amplitude)
    amp = np.arcsin(np.sqrt(2.0 * e0 / 3.0))
    period = 4.0 * ellipk(np.sin(amp) ** 2) / math.sqrt(3.0)
    assert np.all(np.abs(signs - 2.0 * h * n / period) <= 1.0), (signs, 2 * h * n / period)
