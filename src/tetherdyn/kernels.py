"""Compiled batch kernels for retrieval maps (numba, ``cache=True``, ``nogil=True``).

Pure numerics on plain floats and arrays: no units, files, plots or options parsing. The
Python layer (:mod:`tetherdyn.maps`) validates, preallocates and calls these ``_kernel``-style
functions, which fill the output arrays.

Fast integrator: conformally symplectic splitting
-------------------------------------------------
With u = 1 + x2 = 1 + theta', the reel-in equations are

    x1' = u - 1,        u' = -2 (L~'/L~) u - (3/2) sin 2 x1,

a Hamiltonian system (H = u^2/2 - u + (3/2) sin^2 x1) with linear (anti-)damping. It splits
into two exactly solvable parts:

- drift A: x1' = u - 1, u' = -2 (L~'/L~) u. The angular momentum u L~^2 is constant, so
  u(tau + d) = u (L0 / L1)^2 and x1(tau + d) = x1 + u L0^2 int ds / L~(s)^2 - d, with closed
  forms for both built-in laws (exponential: (e^{2 c d} - 1) / 2c; uniform: d L0 / L1);
- kick B: u' = -(3/2) sin 2 x1 at fixed x1.

Strang's ABA composed into Suzuki's fourth-order scheme (five Strang substeps of relative
lengths w, w, 1 - 4w, w, w with w = 1/(4 - 4^{1/3})) is conformally symplectic: during a
hold it conserves a modified energy within O(h^4) for all time, and during the reel-in the
energy error does not drift secularly as a Runge-Kutta method's does. Cells of one c~ row
share every step size and drift factor, so a row is advanced in lock-step, the innermost
loop running over cells (SIMD), with a polynomial sine that the compiler vectorises.

Reference integrator
--------------------
``reference_cell`` is an adaptive DOP853 (Hairer's 8(5,3) pair, step control as in SciPy) on
one cell, used to recompute cells whose verdict is in doubt.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from . import _dop853_tableau as _dop

LAW_EXPONENTIAL = 0
LAW_UNIFORM = 1
LAW_CODES = {"exponential": LAW_EXPONENTIAL, "uniform": LAW_UNIFORM}

HALF_PI = 0.5 * math.pi
_INV_PI = 1.0 / math.pi
# Cody-Waite split of pi: PI_HI has 33 significant bits, so k * PI_HI is exact for |k| < 2^20.
_PI_HI = 3.1415926534682512283325195
_PI_LO = math.pi - _PI_HI


def suzuki4() -> tuple[np.ndarray, np.ndarray]:
    """Drift and kick coefficients of the merged ABA Suzuki composition (order 4).

    Returns ``(drift, kick)`` with ``len(drift) == len(kick) + 1`` and both summing to 1.
    """
    w = 1.0 / (4.0 - 4.0 ** (1.0 / 3.0))
    strang = np.array([w, w, 1.0 - 4.0 * w, w, w])
    drift = np.empty(strang.size + 1)
    drift[0] = 0.5 * strang[0]
    drift[1:-1] = 0.5 * (strang[:-1] + strang[1:])
    drift[-1] = 0.5 * strang[-1]
    return drift, strang.copy()


DRIFT, KICK = suzuki4()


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


@nb.njit(cache=True)
def _drift_factors(law: int, c: float, slope: float, tau: float, d: float) -> tuple[float, float]:
    """Exact drift over [tau, tau + d]: u -> u g, x1 -> x1 + u q - d. Returns (g, q)."""
    if law == LAW_EXPONENTIAL:
        z = 2.0 * c * d
        return math.exp(z), (math.expm1(z) / (2.0 * c) if c != 0.0 else d)
    if law == LAW_UNIFORM:
        l0 = 1.0 + slope * tau
        l1 = 1.0 + slope * (tau + d)
        ratio = l0 / l1
        return ratio * ratio, d * ratio
    return 1.0, d  # hold: L~' = 0


@nb.njit(cache=True)
def _factors(law: int, c: float, slope: float, tau: float, h: float,
             drift: np.ndarray, g: np.ndarray, q: np.ndarray) -> None:
    t = tau
    for i in range(drift.size):
        g[i], q[i] = _drift_factors(law, c, slope, t, drift[i] * h)
        t += drift[i] * h


@nb.njit(cache=True, fastmath=True)
def _advance(x: np.ndarray, u: np.ndarray, tumbled: np.ndarray, n: int, h: float,
             drift: np.ndarray, kick: np.ndarray, g: np.ndarray, q: np.ndarray) -> None:
    """One composed step of length h for the first n cells (innermost loops over cells)."""
    m = kick.size
    for i in range(m):
        gi, qi, di, ki = g[i], q[i], drift[i] * h, 1.5 * kick[i] * h
        for j in range(n):
            x[j] += u[j] * qi - di
            u[j] = u[j] * gi - ki * _sin(2.0 * x[j])
    gi, qi, di = g[m], q[m], drift[m] * h
    for j in range(n):
        xj = x[j] + u[j] * qi - di
        x[j] = xj
        u[j] *= gi
        tumbled[j] = tumbled[j] | (abs(xj) > HALF_PI)


@nb.njit(cache=True, nogil=True)
def fast_row(theta0: np.ndarray, omega0: float, c: float, law: int, tau_r: float,
             slope: float, n_steps: int, hold: float, n_hold: int, spin_energy: float,
             check_every: int, drift: np.ndarray, kick: np.ndarray,
             energy: np.ndarray, x1: np.ndarray, x2: np.ndarray, tumbled: np.ndarray,
             stopped: np.ndarray, sign_changes: np.ndarray) -> int:
    """Advance one c~ row of cells through the reel-in (and optional hold) in lock-step.

    Fills, per cell: ``energy`` (E at the end of the reel-in, or at the stop), ``x1``/``x2``
    (state there), ``tumbled``, ``stopped`` (True if it stopped early as certainly spinning:
    E > ``spin_energy`` with the passage of pi/2 already seen or more than pi of time left,
    since |x2| >= 1 once E >= 2) and ``sign_changes`` of x2 at the hold's step points.
    Returns the number of right-hand-side (sine) evaluations.
    """
    n = theta0.size
    idx = np.arange(n)
    x = theta0.copy()
    u = np.full(n, 1.0 + omega0)
    tum = np.zeros(n, dtype=np.bool_)
    g = np.empty(drift.size)
    q = np.empty(drift.size)
    h = tau_r / n_steps if n_steps > 0 else 0.0
    _factors(law, c, slope, 0.0, h, drift, g, q)
    active = n
    evals = 0
    for s in range(n_steps):
        if law == LAW_UNIFORM:
            _factors(law, c, slope, s * h, h, drift, g, q)
        _advance(x, u, tum, active, h, drift, kick, g, q)
        evals += active * kick.size
        if (s + 1) % check_every == 0 and s + 1 < n_steps:
            left = tau_r - (s + 1) * h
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
        _factors(2, 0.0, 0.0, 0.0, hh, drift, g, q)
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


@nb.njit(cache=True)
def _log_rate(law: int, c: float, slope: float, t: float) -> float:
    if law == LAW_EXPONENTIAL:
        return -c
    if law == LAW_UNIFORM:
        return slope / (1.0 + slope * t)
    return 0.0


@nb.njit(cache=True)
def _dop853(law: int, c: float, slope: float, t0: float, t1: float, y0: float, y1: float,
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
    h = min(0.01, t1 - t0)
    f0 = b
    f1 = -2.0 * _log_rate(law, c, slope, t) * (1.0 + b) - 1.5 * math.sin(2.0 * a)
    nfev += 1
    rejected = False
    while t < t1:
        if h < 1e-14 * max(1.0, abs(t)):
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
            K1[s] = (-2.0 * _log_rate(law, c, slope, t + C[s] * h) * (1.0 + yb)
                     - 1.5 * math.sin(2.0 * ya))
        da = 0.0
        db = 0.0
        for r in range(ns):
            da += B[r] * K0[r]
            db += B[r] * K1[r]
        na = a + h * da
        nb_ = b + h * db
        K0[ns] = nb_
        K1[ns] = -2.0 * _log_rate(law, c, slope, t + h) * (1.0 + nb_) - 1.5 * math.sin(2.0 * na)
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
        err = 0.0 if e5 == 0.0 and e3 == 0.0 else h * e5 / math.sqrt((e5 + 0.01 * e3) * 2.0)
        if err < 1.0:
            factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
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
            h *= max(0.2, 0.9 * err ** (-1.0 / 8.0))
            rejected = True
    return a, b, tumbled, signs, nfev, True


@nb.njit(cache=True, nogil=True)
def reference_cell(theta0: float, omega0: float, c: float, law: int, tau_r: float,
                   slope: float, hold: float, rtol: float, atol: float
                   ) -> tuple[float, float, float, bool, int, int, bool]:
    """One cell with adaptive DOP853: reel-in, then (if ``hold`` > 0) hold.

    Returns (E at the end of the reel-in, x1, x2 there, tumbled, sign changes of x2 during
    the hold, function evaluations, success).
    """
    a, b, tumbled, _, nfev, ok = _dop853(law, c, slope, 0.0, tau_r, theta0, omega0, rtol,
                                          atol, False, _A, _B, _C, _E3, _E5)
    sn = math.sin(a)
    e = 0.5 * b * b + 1.5 * sn * sn
    signs = 0
    if hold > 0.0 and ok:
        _, _, _, signs, nf2, ok = _dop853(2, 0.0, 0.0, tau_r, tau_r + hold, a, b, rtol, atol,
                                          True, _A, _B, _C, _E3, _E5)
        nfev += nf2
    return e, a, b, tumbled, signs, nfev, ok


@nb.njit(cache=True, nogil=True)
def reference_tension_min(theta0: float, omega0: float, c: float, law: int, tau_r: float,
                          slope: float, n_samples: int, rtol: float, atol: float
                          ) -> tuple[float, int, bool]:
    """Least rigid tension T / (m_bar Omega^2 L_i) = L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~''
    over a reel-in, sampled at ``n_samples`` + 1 evenly spaced times, with the adaptive
    DOP853 from sample to sample. Returns (tension minimum, nfev, success)."""
    a, b = theta0, omega0
    t_min = math.inf
    nfev = 0
    dt = tau_r / n_samples
    for k in range(n_samples + 1):
        t = k * dt
        if k > 0:
            a, b, _, _, nf, ok = _dop853(law, c, slope, (k - 1) * dt, t, a, b, rtol, atol,
                                         False, _A, _B, _C, _E3, _E5)
            nfev += nf
            if not ok:
                return t_min, nfev, False
        if law == LAW_EXPONENTIAL:
            ell = math.exp(-c * t)
            acc = c * c * ell
        else:
            ell = 1.0 + slope * t
            acc = 0.0
        cs = math.cos(a)
        t_min = min(t_min, ell * (b * b + 2.0 * b + 3.0 * cs * cs) - acc)
    return t_min, nfev, True
