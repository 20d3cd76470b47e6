"""Compiled batch kernels for retrieval maps (numba, ``cache=True``, ``nogil=True``).

Pure numerics on plain floats and arrays: no units, files, plots or options parsing. The
Python layer (:mod:`tetherdyn.maps.block`) validates, preallocates and calls these ``_kernel``-style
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

Reference integrator and laws
-----------------------------
The adaptive DOP853 reference lives in :mod:`tetherdyn.maps.reference`, the law codes and
their table in :mod:`tetherdyn.maps.lawcodes`; their names are re-exported here, so that
``kernels`` is the one import of the compiled numerics.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .lawcodes import (  # noqa: F401  (re-exported: the kernels' one namespace)
    LAW_CODES,
    LAW_EXPONENTIAL,
    LAW_HOLD,
    LAW_TABLE,
    LAW_UNIFORM,
    LAWS,
    N_LAW_PARAMS,
    P_C,
    P_RAMP,
    P_RAMP_START,
    P_SLOPE,
    P_TAB_KNOTS,
    P_TAB_LOGR,
    P_TAB_N,
    P_TAB_TAU,
    TYPED_FALSE,
    TYPED_HOLD,
    TYPED_ONE,
    TYPED_TRUE,
    TYPED_ZERO,
    KernelLaw,
    _length,
    _length_accel,
    _log_rate,
    _progress,
    law_params,
    table_kernel_law,
)
from .reference import (  # noqa: F401  (re-exported, as above)
    E3_WEIGHT,
    ERR_EXPONENT,
    FIRST_STEP,
    MAX_FACTOR,
    MIN_FACTOR,
    MIN_STEP_REL,
    RAMP_TENSION_SAMPLES,
    SAFETY,
    parabola_min,
    reference_cell,
    reference_reel_tension,
    reference_shortest_ramp,
)
from .splitting import (  # noqa: F401  (re-exported, as above)
    DRIFT,
    KICK,
    blanes_moan_srkn6b,
    suzuki4,
)

#: Gauss-Legendre nodes and weights on [0, 1] for the drift integral int ds / L~(s)^2 over a
#: substep of the stop ramp (8 points: exact to degree 15, so ~1e-16 on a smooth ramp).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
GL_NODES = np.ascontiguousarray(0.5 * (_GL_X + 1.0))
GL_WEIGHTS = np.ascontiguousarray(0.5 * _GL_W)
#: Nondimensional time between two checks of the fast pass's early exit (a check costs a
#: sine per active cell; at step 0.2 it is every 4 steps).
CHECK_INTERVAL = 0.8
#: The pendulum's kick coefficient: u' = -(3/2) sin 2 x1.
KICK_GAIN = 1.5

HALF_PI = 0.5 * math.pi
_INV_PI = 1.0 / math.pi
# Cody-Waite split of pi: PI_HI has 33 significant bits, so k * PI_HI is exact for |k| < 2^20.
_PI_HI = 3.1415926534682512283325195
_PI_LO = math.pi - _PI_HI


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
def _drift_factors(law: int, lawp: np.ndarray, tau: float, d: float, ramp: bool
                   ) -> tuple[float, float]:
    """Exact drift over [tau, tau + d]: u -> u g, x1 -> x1 + u q - d. Returns (g, q).

    The angular momentum u L~^2 is constant, so g = (L0/L1)^2 and q = L0^2 int ds/L~(s)^2:
    closed forms at a constant rate, Gauss-Legendre on the (smooth) stop ramp, which the
    steps are aligned with (``ramp``: the whole substep lies inside it).
    """
    if law == LAW_HOLD:
        return 1.0, d
    if ramp or law == LAW_TABLE:  # Gauss-Legendre: any smooth L~ (a table's, the ramp)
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
    if law == LAW_UNIFORM:
        slope = lawp[P_SLOPE]
        l0 = 1.0 + slope * tau
        l1 = 1.0 + slope * (tau + d)
        ratio = l0 / l1
        return ratio * ratio, d * ratio
    raise ValueError("unknown length-law code")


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
        gi, qi, di, ki = g[i], q[i], drift[i] * h, KICK_GAIN * kick[i] * h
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



@nb.njit(cache=True, inline="always")
def _energy(x1: float, x2: float) -> float:
    """The pendulum energy E = x2^2 / 2 + (3/2) sin^2 x1 (model notes, section 4)."""
    sn = math.sin(x1)
    return 0.5 * x2 * x2 + KICK_GAIN * sn * sn


def row_schedule(lawp: np.ndarray, step: float, hold: float = 0.0
                 ) -> tuple[int, int, int, float]:
    """The ``schedule`` of :func:`fast_row` for a row at fast-pass step ``step``.

    Parameters
    ----------
    lawp : numpy.ndarray
        The row's law parameters (:mod:`tetherdyn.maps.lawcodes`).
    step : float
        Largest step (nondimensional time); each piece gets the fewest equal steps no
        longer than it.
    hold : float, optional
        Hold after the reel-in (nondimensional time; 0: none).

    Returns
    -------
    tuple
        (n_main, n_ramp, n_hold, hold): the steps of the full-rate reel-in, of the stop
        ramp and of the hold, and the hold's duration.

    Examples
    --------
    >>> lawp = law_params(LAW_EXPONENTIAL, 0.5, 10.0, stop_ramp=1.0)
    >>> row_schedule(lawp, 0.2, hold=3.0)
    (21, 5, 15, 3.0)
    """
    t1, ramp = float(lawp[P_RAMP_START]), float(lawp[P_RAMP])
    n_main = math.ceil(t1 / step) if t1 > 0.0 else 0
    n_ramp = math.ceil(ramp / step) if ramp > 0.0 else 0
    n_hold = math.ceil(hold / step) if hold > 0.0 else 0
    return n_main, n_ramp, n_hold, float(hold)


#: The fast pass's method: Blanes & Moan's SRKN_6^b as (drift, kick) for :func:`fast_row`.
METHOD = (DRIFT, KICK)


def row_outputs(n: int) -> tuple[np.ndarray, ...]:
    """Preallocated ``out`` of :func:`fast_row` for ``n`` cells.

    Parameters
    ----------
    n : int
        Cells of the row.

    Returns
    -------
    tuple of numpy.ndarray
        (energy, x1, x2, tumbled, stopped, sign_changes): float64 x 3, bool x 2, int64.

    Examples
    --------
    >>> [a.dtype.name for a in row_outputs(3)]
    ['float64', 'float64', 'float64', 'bool', 'bool', 'int64']
    """
    return (np.empty(n), np.empty(n), np.empty(n), np.zeros(n, np.bool_),
            np.zeros(n, np.bool_), np.zeros(n, np.int64))


@nb.njit(cache=True, nogil=True)
def fast_row(theta0: np.ndarray, omega0: float, law: int, lawp: np.ndarray,  # noqa: PLR0915 (one compiled step loop)
             schedule: tuple[int, int, int, float], spin_energy: float,
             method: tuple[np.ndarray, np.ndarray], out: tuple[np.ndarray, ...]) -> int:
    """Advance one c~ row of cells through the reel-in (and optional hold) in lock-step.

    Parameters
    ----------
    theta0 : numpy.ndarray
        Initial angles of the row's cells (rad), contiguous float64.
    omega0 : float
        Initial rate d theta / d tau of every cell (1).
    law : int
        Law code (:mod:`tetherdyn.maps.lawcodes`).
    lawp : numpy.ndarray
        The row's law parameters (``P_*``; D = 0 for an abrupt stop).
    schedule : tuple
        (n_main, n_ramp, n_hold, hold), see :func:`row_schedule`: the reel-in is
        [0, tau_1] in n_main equal steps at the full rate, then the stop ramp
        [tau_1, tau_1 + D] in n_ramp steps, then a hold of ``hold`` (nondimensional time)
        in n_hold steps.
    spin_energy : float
        A cell stops early as certainly spinning once E > ``spin_energy`` with the passage
        of pi/2 already seen or more than pi of time left (|x2| >= 1 once E >= 2); pass
        ``inf`` where that rule does not hold (see :mod:`tetherdyn.maps.block`).
    method : tuple
        (drift, kick) coefficients of the splitting (:data:`METHOD`).
    out : tuple
        (energy, x1, x2, tumbled, stopped, sign_changes), filled per cell
        (:func:`row_outputs`): E at the end of the reel-in or at the stop (1), the state
        there (rad, 1), the passage of pi/2, the early stop, and the sign changes of x2 at
        the hold's step points.

    Returns
    -------
    int
        Right-hand-side (sine) evaluations.

    Examples
    --------
    >>> import numpy as np
    >>> lawp = law_params(LAW_EXPONENTIAL, 0.6, 2.0)
    >>> out = row_outputs(2)
    >>> evals = fast_row(np.array([0.5, 1.4]), 0.0, LAW_EXPONENTIAL, lawp,
    ...                  row_schedule(lawp, 0.2), np.inf, METHOD, out)
    >>> out[0].round(5).tolist()  # E at the end (reference: 0.2813697, 4.911583)
    [0.28137, 4.91159]
    """
    n_main, n_ramp, n_hold, hold = schedule
    drift, kick = method
    energy, x1, x2, tumbled, stopped, sign_changes = out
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
        _factors(law, lawp, 0.0, h1, TYPED_FALSE, drift, g, q)
    total = n_main + n_ramp
    check_every = max(1, round(CHECK_INTERVAL / max(h1, h2)))
    active = n
    evals = 0
    for s in range(total):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp or law != LAW_EXPONENTIAL:  # only the exponential's factors are constant
            _factors(law, lawp, t, h, ramp, drift, g, q)
        _advance(x, u, tum, active, h, drift, kick, g, q)
        evals += active * kick.size
        if (s + 1) % check_every == 0 and s + 1 < total:
            left = t_end - (t + h)
            k = 0
            for j in range(active):
                v = u[j] - 1.0
                e = _energy(x[j], v)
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
        energy[i] = _energy(x[j], v)
        x1[i], x2[i], tumbled[i], stopped[i] = x[j], v, tum[j], False
        sign_changes[i] = 0
    if n_hold > 0 and active > 0:
        hh = hold / n_hold
        _factors(TYPED_HOLD, lawp, 0.0, hh, TYPED_FALSE, drift, g, q)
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
