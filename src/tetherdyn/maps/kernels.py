"""Compiled batch kernels for retrieval maps (numba, ``cache=True``, ``nogil=True``).

Pure numerics on plain floats and arrays: no units, files, plots or options parsing. The
Python layer (:mod:`tetherdyn.maps.api`) validates, preallocates and calls these ``_kernel``-style
functions, which fill the output arrays.

Fast integrator: conformally symplectic splitting
-------------------------------------------------
With u = 1 + x2 = 1 + theta', the reel-in equations are

    x1' = u - 1,        u' = -2 (L~'/L~) u - (3/2) sin 2 x1,

a Hamiltonian system (H = u^2/2 - u + (3/2) sin^2 x1) with linear (anti-)damping. It splits
into two exactly solvable parts:

- drift A: x1' = u - 1, u' = -2 (L~'/L~) u. The angular momentum u L~^2 is constant, so
  u(tau + d) = u (L0 / L1)^2 and x1(tau + d) = x1 + u L0^2 int ds / L~(s)^2 - d, with closed
  forms for both built-in laws (exponential: (e^{2 c d} - 1) / 2c; uniform: d L0 / L1) and
  an 8-point Gauss-Legendre integral on the smooth stop ramp, whose steps are aligned with it;
- kick B: u' = -(3/2) sin 2 x1 at fixed x1.

The two flows are composed by Blanes & Moan's fourth-order Runge-Kutta-Nystrom splitting
SRKN_6^b (:func:`blanes_moan_srkn6b`; seven kicks and six drifts a step), which is
conformally symplectic: during a hold it conserves a modified energy within O(h^4) for all
time, and during the reel-in the energy error does not drift secularly as a Runge-Kutta
method's does. Its error constant is small enough for a step of 0.2 (Suzuki's five-stage
composition, :func:`suzuki4`, needed 0.05 for the same energy error: 2.9 times the kicks).
The passage of pi/2 (``tumbled``) is checked after every drift, about every 0.04 in tau.
Cells of one c~ row share every step size and drift factor, so a row is advanced in
lock-step, the innermost loop running over cells (SIMD), with a polynomial sine that the
compiler vectorises.

Reference integrator
--------------------
``reference_cell`` is an adaptive DOP853 (Hairer's 8(5,3) pair, step control as in SciPy) on
one cell, used to recompute cells whose verdict is in doubt.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.laws import ramp_progress, ramp_scale, ramp_slope, uniform_slope

from . import _dop853_tableau as _dop

LAW_EXPONENTIAL = 0
LAW_UNIFORM = 1
#: Law code of the hold (L~' = 0 after the reel stops).
LAW_HOLD = 2
LAW_CODES = {"exponential": LAW_EXPONENTIAL, "uniform": LAW_UNIFORM}
#: Layout of the law-parameter array ``lawp`` the kernels take: c~, the uniform law's slope
#: L~', the start tau_1 of the stop ramp and its duration D (0: abrupt stop).
P_C, P_SLOPE, P_RAMP_START, P_RAMP = 0, 1, 2, 3
#: Gauss-Legendre nodes and weights on [0, 1] for the drift integral int ds / L~(s)^2 over a
#: substep of the stop ramp (8 points: exact to degree 15, so ~1e-16 on a smooth ramp).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
GL_NODES = np.ascontiguousarray(0.5 * (_GL_X + 1.0))
GL_WEIGHTS = np.ascontiguousarray(0.5 * _GL_W)
#: Nondimensional time between two checks of the fast pass's early exit (a check costs a
#: sine per active cell; at step 0.2 it is every 4 steps).
CHECK_INTERVAL = 0.8

HALF_PI = 0.5 * math.pi
_INV_PI = 1.0 / math.pi
# Cody-Waite split of pi: PI_HI has 33 significant bits, so k * PI_HI is exact for |k| < 2^20.
_PI_HI = 3.1415926534682512283325195
_PI_LO = math.pi - _PI_HI


def suzuki4() -> tuple[np.ndarray, np.ndarray]:
    """Drift and kick coefficients of the merged ABA Suzuki composition (order 4).

    Returns ``(drift, kick)`` with ``len(drift) == len(kick) + 1`` and both summing to 1.
    Kept as a reference method (tests compare the production method with it).
    """
    w = 1.0 / (4.0 - 4.0 ** (1.0 / 3.0))
    strang = np.array([w, w, 1.0 - 4.0 * w, w, w])
    drift = np.empty(strang.size + 1)
    drift[0] = 0.5 * strang[0]
    drift[1:-1] = 0.5 * (strang[:-1] + strang[1:])
    drift[-1] = 0.5 * strang[-1]
    return drift, strang.copy()


def blanes_moan_srkn6b() -> tuple[np.ndarray, np.ndarray]:
    """Drift and kick coefficients of Blanes & Moan's SRKN_6^b (order 4, 6 stages).

    S. Blanes, P.C. Moan, J. Comput. Appl. Math. 142 (2002) 313-330, table 3: the
    symmetric BAB composition kick b1, drift a1, kick b2, ..., drift a1, kick b1 with

        a = (0.245298957184271, 0.604872665711080, 1/2 - a1 - a2)
        b = (0.0829844064174052, 0.396309801498368, -0.0390563049223486,
             1 - 2 (b1 + b2 + b3))

    It is a Runge-Kutta-Nystrom method: it assumes [B, [B, [B, A]]] = 0, which holds here
    because the drift is affine in (x1, u) and the kick depends on x1 only. Its error
    constant is far smaller than Suzuki's: measured on the R = 10 map, step 0.2 gives the
    energy error of Suzuki's at step 0.05 with 35 instead of 100 kicks per unit tau. As
    ``(drift, kick)`` for :func:`_advance` the drift gets a zero first and last entry.
    """
    a1, a2 = 0.245298957184271, 0.604872665711080
    a3 = 0.5 - a1 - a2
    b1, b2, b3 = 0.0829844064174052, 0.396309801498368, -0.0390563049223486
    b4 = 1.0 - 2.0 * (b1 + b2 + b3)
    drift = np.array([0.0, a1, a2, a3, a3, a2, a1, 0.0])
    kick = np.array([b1, b2, b3, b4, b3, b2, b1])
    return drift, kick


DRIFT, KICK = blanes_moan_srkn6b()


@nb.njit(cache=True, inline="always")
def _sin(y: float) -> float:
    """sin(y) to ~1e-16 for |y| < 1e6: reduction modulo pi, odd Taylor series to y^19."""
    k = math.floor(y * _INV_PI + 0.5)
    r = (y - k * _PI_HI) - k * _PI_LO
    sign = 1.0 - 2.0 * (k - 2.0 * math.floor(0.5 * k))
    r2 = r * r
    p = -1.0 / 121645100408832000.0
    p = p * r2 + 1.0 / 355687428096000.0
    p = p * r2 - 1.0 / 1307674368000.0
    p = p * r2 + 1.0 / 6227020800.0
    p = p * r2 - 1.0 / 39916800.0
    p = p * r2 + 1.0 / 362880.0
    p = p * r2 - 1.0 / 5040.0
    p = p * r2 + 1.0 / 120.0
    p = p * r2 - 1.0 / 6.0
    p = p * r2 + 1.0
    return sign * r * p


_ramp_progress = nb.njit(cache=True, inline="always")(ramp_progress)
_ramp_scale = nb.njit(cache=True, inline="always")(ramp_scale)
_ramp_slope = nb.njit(cache=True, inline="always")(ramp_slope)


@nb.njit(cache=True)
def _progress(lawp: np.ndarray, t: float) -> tuple[float, float]:
    """(p, p') of the law's warped time at tau = t (:mod:`tetherdyn.core.laws`, the stop ramp)."""
    d, t1 = lawp[P_RAMP], lawp[P_RAMP_START]
    if d == 0.0 or t <= t1:
        return t, 1.0
    sig = min((t - t1) / d, 1.0)
    return t1 + d * _ramp_progress(sig), _ramp_scale(sig)


@nb.njit(cache=True)
def _length(law: int, lawp: np.ndarray, t: float) -> float:
    p = _progress(lawp, t)[0]
    if law == LAW_EXPONENTIAL:
        return math.exp(-lawp[P_C] * p)
    return 1.0 + lawp[P_SLOPE] * p


@nb.njit(cache=True)
def _drift_factors(law: int, lawp: np.ndarray, tau: float, d: float, ramp: bool
                   ) -> tuple[float, float]:
    """Exact drift over [tau, tau + d]: u -> u g, x1 -> x1 + u q - d. Returns (g, q).

    The angular momentum u L~^2 is constant, so g = (L0/L1)^2 and q = L0^2 int ds/L~(s)^2:
    closed forms at a constant rate, Gauss-Legendre on the (smooth) stop ramp, which the
    steps are aligned with (``ramp``: the whole substep lies inside it).
    """
    if law == LAW_HOLD:
        return 1.0, d
    if ramp:
        l0 = _length(law, lawp, tau)
        l1 = _length(law, lawp, tau + d)
        acc = 0.0
        for k in range(GL_NODES.size):
            lk = _length(law, lawp, tau + d * GL_NODES[k])
            acc += GL_WEIGHTS[k] / (lk * lk)
        return (l0 / l1) ** 2, d * l0 * l0 * acc
    c = lawp[P_C]
    if law == LAW_EXPONENTIAL:
        z = 2.0 * c * d
        return math.exp(z), (math.expm1(z) / (2.0 * c) if c != 0.0 else d)
    slope = lawp[P_SLOPE]
    l0 = 1.0 + slope * tau
    l1 = 1.0 + slope * (tau + d)
    ratio = l0 / l1
    return ratio * ratio, d * ratio


@nb.njit(cache=True)
def _factors(law: int, lawp: np.ndarray, tau: float, h: float, ramp: bool,
             drift: np.ndarray, g: np.ndarray, q: np.ndarray) -> None:
    t = tau
    for i in range(drift.size):
        g[i], q[i] = _drift_factors(law, lawp, t, drift[i] * h, ramp)
        t += drift[i] * h


@nb.njit(cache=True, fastmath=True)
def _advance(x: np.ndarray, u: np.ndarray, tumbled: np.ndarray, n: int, h: float,
             drift: np.ndarray, kick: np.ndarray, g: np.ndarray, q: np.ndarray) -> None:
    """One composed step of length h for the first n cells (innermost loops over cells)."""
    m = kick.size
    for i in range(m):
        gi, qi, di, ki = g[i], q[i], drift[i] * h, 1.5 * kick[i] * h
        for j in range(n):
            xj = x[j] + u[j] * qi - di
            x[j] = xj
            u[j] = u[j] * gi - ki * _sin(2.0 * xj)
            tumbled[j] = tumbled[j] | (abs(xj) > HALF_PI)
    gi, qi, di = g[m], q[m], drift[m] * h
    for j in range(n):
        xj = x[j] + u[j] * qi - di
        x[j] = xj
        u[j] *= gi
        tumbled[j] = tumbled[j] | (abs(xj) > HALF_PI)


@nb.njit(cache=True, nogil=True)
def fast_row(theta0: np.ndarray, omega0: float, law: int, lawp: np.ndarray, n_main: int,
             n_ramp: int, hold: float, n_hold: int, spin_energy: float, drift: np.ndarray,
             kick: np.ndarray, energy: np.ndarray, x1: np.ndarray, x2: np.ndarray,
             tumbled: np.ndarray, stopped: np.ndarray, sign_changes: np.ndarray) -> int:
    """Advance one c~ row of cells through the reel-in (and optional hold) in lock-step.

    The reel-in is [0, tau_1] in ``n_main`` equal steps at the full rate, then the stop ramp
    [tau_1, tau_1 + D] in ``n_ramp`` steps (``lawp``: see ``P_*``; D = 0 for an abrupt
    stop), then a hold of ``hold`` in ``n_hold`` steps. Fills, per cell: ``energy`` (E at the
    end of the reel-in, or at the stop), ``x1``/``x2`` (state there), ``tumbled``,
    ``stopped`` (True if it stopped early as certainly spinning: E > ``spin_energy`` with
    the passage of pi/2 already seen or more than pi of time left, since |x2| >= 1 once
    E >= 2; pass ``inf`` where that rule does not hold, see :mod:`tetherdyn.maps.api`) and
    ``sign_changes`` of x2 at the hold's step points. Returns the number of right-hand-side
    (sine) evaluations.
    """
    n = theta0.size
    idx = np.arange(n)
    x = theta0.copy()
    u = np.full(n, 1.0 + omega0)
    tum = np.zeros(n, dtype=np.bool_)
    g = np.empty(drift.size)
    q = np.empty(drift.size)
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    t_end = t1 + d
    h1 = t1 / n_main if n_main > 0 else 0.0
    h2 = d / n_ramp if n_ramp > 0 else 0.0
    if n_main > 0:
        _factors(law, lawp, 0.0, h1, False, drift, g, q)
    total = n_main + n_ramp
    check_every = max(1, round(CHECK_INTERVAL / max(h1, h2)))
    active = n
    evals = 0
    for s in range(total):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp or law == LAW_UNIFORM:
            _factors(law, lawp, t, h, ramp, drift, g, q)
        _advance(x, u, tum, active, h, drift, kick, g, q)
        evals += active * kick.size
        if (s + 1) % check_every == 0 and s + 1 < total:
            left = t_end - (t + h)
            k = 0
            for j in range(active):
                v = u[j] - 1.0
                sn = math.sin(x[j])
                e = 0.5 * v * v + 1.5 * sn * sn
                if e > spin_energy and (tum[j] or left > math.pi):
                    i = idx[j]
                    energy[i], x1[i], x2[i] = e, x[j], v
                    tumbled[i] = tum[j] or left > math.pi
                    stopped[i] = True
                    sign_changes[i] = 0
                else:
                    idx[k], x[k], u[k], tum[k] = idx[j], x[j], u[j], tum[j]
                    k += 1
            active = k
            if active == 0:
                break
    for j in range(active):
        i = idx[j]
        v = u[j] - 1.0
        sn = math.sin(x[j])
        energy[i] = 0.5 * v * v + 1.5 * sn * sn
        x1[i], x2[i], tumbled[i], stopped[i] = x[j], v, tum[j], False
        sign_changes[i] = 0
    if n_hold > 0 and active > 0:
        hh = hold / n_hold
        _factors(LAW_HOLD, lawp, 0.0, hh, False, drift, g, q)
        prev = u[:active] - 1.0
        dummy = np.zeros(active, dtype=np.bool_)
        for _ in range(n_hold):
            _advance(x, u, dummy, active, hh, drift, kick, g, q)
            evals += active * kick.size
            for j in range(active):
                v = u[j] - 1.0
                if v * prev[j] < 0.0:
                    sign_changes[idx[j]] += 1
                prev[j] = v
    return evals


# --------------------------------------------------------------------------- reference

_A = np.ascontiguousarray(_dop.A)
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C)
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)


#: DOP853 step control, as in SciPy's ``rk.py``: first step, safety factor, the bounds of
#: one step's growth and shrink, the smallest step relative to |t|, and the weight of the
#: third-order error estimate in Hairer's combined norm.
FIRST_STEP = 0.01
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
MIN_STEP_REL = 1e-14
E3_WEIGHT = 0.01
#: The DOP853 error exponent: -1 / (order + 1) with the 7th-order embedded estimate.
ERR_EXPONENT = -1.0 / 8.0


@nb.njit(cache=True)
def _log_rate(law: int, lawp: np.ndarray, t: float) -> float:
    """L~'/L~ at tau = t."""
    if law == LAW_HOLD:
        return 0.0
    p, p1 = _progress(lawp, t)
    if law == LAW_EXPONENTIAL:
        return -lawp[P_C] * p1
    slope = lawp[P_SLOPE]
    return slope * p1 / (1.0 + slope * p)


@nb.njit(cache=True)
def _accel(law: int, lawp: np.ndarray, t: float, a: float, b: float) -> float:
    """x2' = -2 (L~'/L~)(1 + x2) - (3/2) sin 2 x1: the right-hand side's one line."""
    return -2.0 * _log_rate(law, lawp, t) * (1.0 + b) - 1.5 * math.sin(2.0 * a)


@nb.njit(cache=True)
def _dop853(law: int, lawp: np.ndarray, t0: float, t1: float, y0: float, y1: float,
            rtol: float, atol: float, count_signs: bool, A: np.ndarray, B: np.ndarray,
            C: np.ndarray, E3: np.ndarray, E5: np.ndarray
            ) -> tuple[float, float, bool, int, int, bool]:
    """Adaptive DOP853 from t0 to t1. Returns (x1, x2, tumbled, sign_changes, nfev, ok)."""
    ns = 12
    K0 = np.empty(ns + 1)
    K1 = np.empty(ns + 1)
    t, a, b = t0, y0, y1
    tumbled = False
    signs = 0
    nfev = 0
    if t1 <= t0:
        return a, b, tumbled, signs, nfev, True
    h = min(FIRST_STEP, t1 - t0)
    f0 = b
    f1 = _accel(law, lawp, t, a, b)
    nfev += 1
    rejected = False
    while t < t1:
        if h < MIN_STEP_REL * max(1.0, abs(t)):
            return a, b, tumbled, signs, nfev, False
        if t + h > t1:
            h = t1 - t
        K0[0], K1[0] = f0, f1
        for s in range(1, ns):
            da = 0.0
            db = 0.0
            for r in range(s):
                da += A[s, r] * K0[r]
                db += A[s, r] * K1[r]
            ya = a + h * da
            yb = b + h * db
            K0[s] = yb
            K1[s] = _accel(law, lawp, t + C[s] * h, ya, yb)
        da = 0.0
        db = 0.0
        for r in range(ns):
            da += B[r] * K0[r]
            db += B[r] * K1[r]
        na = a + h * da
        nb_ = b + h * db
        K0[ns] = nb_
        K1[ns] = _accel(law, lawp, t + h, na, nb_)
        nfev += ns
        sa = atol + rtol * max(abs(a), abs(na))
        sb = atol + rtol * max(abs(b), abs(nb_))
        e5a = 0.0
        e5b = 0.0
        e3a = 0.0
        e3b = 0.0
        for r in range(ns + 1):
            e5a += E5[r] * K0[r]
            e5b += E5[r] * K1[r]
            e3a += E3[r] * K0[r]
            e3b += E3[r] * K1[r]
        e5 = (e5a / sa) ** 2 + (e5b / sb) ** 2
        e3 = (e3a / sa) ** 2 + (e3b / sb) ** 2
        err = 0.0 if e5 == 0.0 and e3 == 0.0 else h * e5 / math.sqrt((e5 + E3_WEIGHT * e3) * 2.0)
        if err < 1.0:
            factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXPONENT)
            if rejected:
                factor = min(1.0, factor)
            if count_signs and nb_ * b < 0.0:
                signs += 1
            if abs(na) > HALF_PI:
                tumbled = True
            t += h
            a, b = na, nb_
            f0, f1 = K0[ns], K1[ns]
            h *= factor
            rejected = False
        else:
            h *= max(MIN_FACTOR, SAFETY * err ** ERR_EXPONENT)
            rejected = True
    return a, b, tumbled, signs, nfev, True


@nb.njit(cache=True, nogil=True)
def reference_cell(theta0: float, omega0: float, law: int, lawp: np.ndarray, hold: float,
                   rtol: float, atol: float
                   ) -> tuple[float, float, float, bool, int, int, bool]:
    """One cell with adaptive DOP853: reel-in (full rate, then the stop ramp, each integrated
    as its own smooth piece), then (if ``hold`` > 0) hold.

    Returns (E at the end of the reel-in, x1, x2 there, tumbled, sign changes of x2 during
    the hold, function evaluations, success).
    """
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    a, b, tumbled, _, nfev, ok = _dop853(law, lawp, 0.0, t1, theta0, omega0, rtol, atol,
                                          False, _A, _B, _C, _E3, _E5)
    if d > 0.0 and ok:
        a, b, tum2, _, nf2, ok = _dop853(law, lawp, t1, t1 + d, a, b, rtol, atol, False,
                                          _A, _B, _C, _E3, _E5)
        tumbled = tumbled or tum2
        nfev += nf2
    sn = math.sin(a)
    e = 0.5 * b * b + 1.5 * sn * sn
    signs = 0
    if hold > 0.0 and ok:
        _, _, _, signs, nf2, ok = _dop853(LAW_HOLD, lawp, t1 + d, t1 + d + hold, a, b, rtol,
                                          atol, True, _A, _B, _C, _E3, _E5)
        nfev += nf2
    return e, a, b, tumbled, signs, nfev, ok


@nb.njit(cache=True)
def _length_accel(law: int, lawp: np.ndarray, t: float) -> tuple[float, float]:
    """(L~, L~'') at tau = t: f(p) and f''(p) p'^2 + f'(p) p'' (:mod:`tetherdyn.core.laws`)."""
    d, t1 = lawp[P_RAMP], lawp[P_RAMP_START]
    p, p1, p2 = t, 1.0, 0.0
    if d > 0.0 and t > t1:
        sig = min((t - t1) / d, 1.0)
        p, p1 = t1 + d * _ramp_progress(sig), _ramp_scale(sig)
        p2 = _ramp_slope(sig) / d
    if law == LAW_EXPONENTIAL:
        c = lawp[P_C]
        ell = math.exp(-c * p)
        return ell, c * c * ell * p1 * p1 - c * ell * p2
    slope = lawp[P_SLOPE]
    return 1.0 + slope * p, slope * p2


@nb.njit(cache=True, nogil=True)
def reference_tension_min(theta0: float, omega0: float, law: int, lawp: np.ndarray,
                          n_samples: int, rtol: float, atol: float
                          ) -> tuple[float, int, bool]:
    """Least rigid tension T / (m_bar Omega^2 L_i) = L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~''
    over a reel-in (its stop ramp included), sampled at ``n_samples`` + 1 evenly spaced
    times, with the adaptive DOP853 from sample to sample. Returns (tension minimum, nfev,
    success)."""
    a, b = theta0, omega0
    t_min = math.inf
    nfev = 0
    dt = (lawp[P_RAMP_START] + lawp[P_RAMP]) / n_samples
    for k in range(n_samples + 1):
        t = k * dt
        if k > 0:
            a, b, _, _, nf, ok = _dop853(law, lawp, (k - 1) * dt, t, a, b, rtol, atol,
                                         False, _A, _B, _C, _E3, _E5)
            nfev += nf
            if not ok:
                return t_min, nfev, False
        ell, acc = _length_accel(law, lawp, t)
        cs = math.cos(a)
        t_min = min(t_min, ell * (b * b + 2.0 * b + 3.0 * cs * cs) - acc)
    return t_min, nfev, True


def law_params(law: int, c: float, ratio: float, stop_ramp: float = 0.0) -> np.ndarray:
    """The ``lawp`` array of a built-in law: (c~, uniform slope, ramp start, ramp duration)."""
    tau_r = math.log(ratio) / c
    return np.array([c, uniform_slope(ratio, tau_r), tau_r - 0.5 * stop_ramp, stop_ramp])
