"""The compiled reference integrator of the maps: adaptive DOP853 on one cell.

Hairer's 8(5,3) pair with the step control of SciPy's ``rk.py`` (the constants below carry
its names), on the planar reel-in equations

    x1' = x2,      x2' = -2 (L~'/L~) (1 + x2) - (3/2) sin 2 x1,

whose right-hand side is one compiled function, :func:`_rhs`. One step is
:func:`_rk_step` and its error norm :func:`_error_norm`, as in SciPy's ``rk_step`` and
``_estimate_error_norm``; :func:`_dop853` is the loop that calls them. Used to recompute
the cells whose verdict the fast pass leaves in doubt (:func:`reference_cell`) and for the
least tension of a reel-in, its stop ramp resolved (:func:`reference_reel_tension`), and
the shortest stop ramp that keeps it above a limit (:func:`reference_shortest_ramp`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from . import _dop853_tableau as _dop
from .lawcodes import (
    P_RAMP,
    P_RAMP_START,
    TYPED_FALSE,
    TYPED_HOLD,
    TYPED_TRUE,
    _length_accel,
    _log_rate,
)

#: The DOP853 tableau as contiguous arrays: (A, B, C, E3, E5).
TABLEAU = tuple(np.ascontiguousarray(x) for x in (_dop.A, _dop.B, _dop.C, _dop.E3, _dop.E5))
_A, _B, _C, _E3, _E5 = TABLEAU
#: Stages of a DOP853 step (the 13th evaluation, at the step's end, is the next step's
#: first: first same as last).
N_STAGES = _dop.N_STAGES

#: DOP853 step control, as in SciPy's ``rk.py``: first step (tau), safety factor, the bounds
#: of one step's growth and shrink, the smallest step relative to |t|, and the weight of the
#: third-order error estimate in Hairer's combined norm.
FIRST_STEP = 0.01
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
MIN_STEP_REL = 1e-14
E3_WEIGHT = 0.01
#: The DOP853 error exponent: -1 / (order + 1) with the 7th-order embedded estimate.
ERR_EXPONENT = -1.0 / 8.0


@nb.njit(cache=True, inline="always")
def _rhs(law: int, lawp: np.ndarray, t: float, a: float, b: float) -> tuple[float, float]:
    """(x1', x2') at tau = t, (x1, x2) = (a, b): the reference's one right-hand side."""
    return b, -2.0 * _log_rate(law, lawp, t) * (1.0 + b) - 1.5 * math.sin(2.0 * a)


@nb.njit(cache=True, inline="always")
def _rk_step(law: int, lawp: np.ndarray, t: float, a: float, b: float, h: float,
             K0: np.ndarray, K1: np.ndarray) -> tuple[float, float]:
    """One DOP853 step of size h from (a, b) at t, K0[0], K1[0] holding f there.

    Fills the stages K0, K1 (x1' and x2'; the last, index ``N_STAGES``, at the new point) and
    returns the new (x1, x2).
    """
    for s in range(1, N_STAGES):
        da = 0.0
        db = 0.0
        for r in range(s):
            da += _A[s, r] * K0[r]
            db += _A[s, r] * K1[r]
        K0[s], K1[s] = _rhs(law, lawp, t + _C[s] * h, a + h * da, b + h * db)
    da = 0.0
    db = 0.0
    for r in range(N_STAGES):
        da += _B[r] * K0[r]
        db += _B[r] * K1[r]
    na, nb_ = a + h * da, b + h * db
    K0[N_STAGES], K1[N_STAGES] = _rhs(law, lawp, t + h, na, nb_)
    return na, nb_


@nb.njit(cache=True, inline="always")
def _error_norm(K0: np.ndarray, K1: np.ndarray, h: float, sa: float, sb: float) -> float:
    """Hairer's combined 5th/3rd-order error norm of a step (1 = at tolerance), with the
    tolerance scales sa, sb of x1 and x2."""
    e5a = e5b = e3a = e3b = 0.0
    for r in range(N_STAGES + 1):
        e5a += _E5[r] * K0[r]
        e5b += _E5[r] * K1[r]
        e3a += _E3[r] * K0[r]
        e3b += _E3[r] * K1[r]
    e5 = (e5a / sa) ** 2 + (e5b / sb) ** 2
    e3 = (e3a / sa) ** 2 + (e3b / sb) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return h * e5 / math.sqrt((e5 + E3_WEIGHT * e3) * 2.0)


@nb.njit(cache=True)
def _dop853(law: int, lawp: np.ndarray, t0: float, t1: float, y0: float, y1: float,
            rtol: float, atol: float, count_signs: bool
            ) -> tuple[float, float, bool, int, int, bool]:
    """Adaptive DOP853 from t0 to t1. Returns (x1, x2, tumbled, sign_changes, nfev, ok)."""
    K0 = np.empty(N_STAGES + 1)
    K1 = np.empty(N_STAGES + 1)
    t, a, b = t0, y0, y1
    tumbled = False
    signs = 0
    nfev = 0
    if t1 <= t0:
        return a, b, tumbled, signs, nfev, True
    h = min(FIRST_STEP, t1 - t0)
    f0, f1 = _rhs(law, lawp, t, a, b)
    nfev += 1
    rejected = False
    while t < t1:
        if h < MIN_STEP_REL * max(1.0, abs(t)):
            return a, b, tumbled, signs, nfev, False
        if t + h > t1:
            h = t1 - t
        K0[0], K1[0] = f0, f1
        na, nb_ = _rk_step(law, lawp, t, a, b, h, K0, K1)
        nfev += N_STAGES
        err = _error_norm(K0, K1, h, atol + rtol * max(abs(a), abs(na)),
                          atol + rtol * max(abs(b), abs(nb_)))
        if err < 1.0:
            factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXPONENT)
            if rejected:
                factor = min(1.0, factor)
            if count_signs and nb_ * b < 0.0:
                signs += 1
            if abs(na) > 0.5 * math.pi:
                tumbled = True
            t += h
            a, b = na, nb_
            f0, f1 = K0[N_STAGES], K1[N_STAGES]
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
    """One cell with adaptive DOP853: the reel-in, then (if ``hold`` > 0) a hold.

    The reel-in's full-rate part and its stop ramp are each integrated as one smooth piece.

    Parameters
    ----------
    theta0, omega0 : float
        Initial angle (rad) and rate d theta / d tau (1).
    law : int
        Law code (:mod:`tetherdyn.maps.lawcodes`).
    lawp : numpy.ndarray
        The law's parameters (:meth:`~tetherdyn.maps.lawcodes.KernelLaw.params`).
    hold : float
        Hold after the reel-in during which sign changes of theta' are counted
        (nondimensional time; 0: none).
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    tuple
        (E at the end of the reel-in (1), x1 (rad) and x2 (1) there, tumbled, sign changes
        of x2 during the hold, function evaluations, success).

    Examples
    --------
    >>> from tetherdyn.maps.lawcodes import LAWS
    >>> law = LAWS["exponential"]
    >>> e, *_, ok = reference_cell(0.5, 0.0, law.code, law.params(0.6, 2.0), 0.0,
    ...                            1e-12, 1e-14)
    >>> round(e, 6), ok  # E < 3/2: oscillating after the reel-in
    (0.28137, True)
    """
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    a, b, tumbled, _, nfev, ok = _dop853(law, lawp, 0.0, t1, theta0, omega0, rtol, atol,
                                          TYPED_FALSE)
    if d > 0.0 and ok:
        a, b, tum2, _, nf2, ok = _dop853(law, lawp, t1, t1 + d, a, b, rtol, atol,
                                         TYPED_FALSE)
        tumbled = tumbled or tum2
        nfev += nf2
    sn = math.sin(a)
    e = 0.5 * b * b + 1.5 * sn * sn
    signs = 0
    if hold > 0.0 and ok:
        _, _, _, signs, nf2, ok = _dop853(TYPED_HOLD, lawp, t1 + d, t1 + d + hold, a, b,
                                          rtol, atol, TYPED_TRUE)
        nfev += nf2
    return e, a, b, tumbled, signs, nfev, ok


@nb.njit(cache=True)
def parabola_min(t0: float, y0: float, t1: float, y1: float, t2: float, y2: float) -> float:
    """Least value of the parabola through three samples whose middle one is a local
    minimum (else the middle sample). Compiled (numba).

    Parameters
    ----------
    t0, y0, t1, y1, t2, y2
        The samples (t increasing; any units; t0 == t1, or y0 not finite: no left
        neighbour).

    Returns
    -------
    float
        The parabola's least value on [t0, t2], at most y1.

    Examples
    --------
    >>> from tetherdyn.maps.kernels import parabola_min
    >>> parabola_min(-1.0, 1.0, 0.5, 0.25, 1.0, 1.0)  # samples of t^2
    0.0
    """
    # the times first: a caller compiled fastmath (the dispersions' lock-step) may assume no
    # infinities, and numba can then compile this callee the same way, so "no left
    # neighbour" is told by t0 == t1 here, never by an infinite y0 alone
    if not (t0 < t1 < t2):
        return y1
    if not (math.isfinite(y0) and y1 <= y0 and y1 <= y2):
        return y1
    d1 = (y1 - y0) / (t1 - t0)
    d2 = (y2 - y1) / (t2 - t1)
    a = (d2 - d1) / (t2 - t0)
    if a <= 0.0:
        return y1
    ts = 0.5 * (t0 + t1) - d1 / (2.0 * a)
    ts = min(max(ts, t0), t2)
    return min(y1, y0 + d1 * (ts - t0) + a * (ts - t0) * (ts - t1))


#: Sampling intervals across a stop ramp in :func:`reference_reel_tension` by default: the
#: parabola through them misses the ramp's dip by about (pi / 16)^3 / 72 = 1.1e-4 of its
#: depth, and the refinement of each minimum (:data:`TENSION_REFINE_SUB`) divides that by
#: 4096, to ~3e-8 of the depth whatever the ramp's length.
RAMP_TENSION_SAMPLES = 16


@nb.njit(cache=True, inline="always")
def _tension_sample(law: int, lawp: np.ndarray, t: float, a: float, b: float) -> float:
    """The rigid tension L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~'' at tau = t, (x1, x2) = (a, b)."""
    ell, acc = _length_accel(law, lawp, t)
    cs = math.cos(a)
    return ell * (b * b + 2.0 * b + 3.0 * cs * cs) - acc


#: Sub-intervals over which a sampled local minimum of the tension is sampled again (and
#: its parabola refined) when it lies below the kernels' ``refine_below``: the parabola's
#: error, ~h^3 max|d3T/dtau3| / 72, falls 16^3 = 4096 times (2.4e-8 of the tension's scale at
#: samples 0.05 apart, measured in tests/test_tension_min.py).
TENSION_REFINE_SUB = 16
#: A sampled local minimum of the tension within this (m_bar Omega^2 L_i) above the limit is
#: refined by :func:`reference_shortest_ramp` (farther above, the parabola's error, under
#: 1e-4, cannot carry it below the limit).
REFINE_MARGIN = 0.01
#: ``refine_below`` that refines every local minimum (finite: the kernels may be compiled
#: fastmath through a caller, where an infinity is not to be compared with).
REFINE_EVERY = 1e300
#: Carried between the samples of :func:`_sampled_tension`: (t_a, y_a, t_b, y_b, least,
#: x1_a, x2_a, x1_b, x2_b), the last two samples and their states.
CARRY_SIZE = 9


@nb.njit(cache=True, nogil=True)
def _refine_minimum(law: int, lawp: np.ndarray, t0: float, a: float, b: float, t2: float,
                    rtol: float, atol: float) -> tuple[float, int]:
    """Least tension over [t0, t2] from the state (a, b) at t0: ``TENSION_REFINE_SUB``
    samples, each local minimum refined by a parabola. Returns (least, nfev)."""
    nfev = 0
    y0 = _tension_sample(law, lawp, t0, a, b)
    best = y0
    ta, ya, tb, yb = t0, y0, t0, y0  # ta == tb: no left neighbour yet
    for k in range(1, TENSION_REFINE_SUB + 1):
        t = t0 + (t2 - t0) * k / TENSION_REFINE_SUB
        a, b, _, _, nf, ok = _dop853(law, lawp, tb, t, a, b, rtol, atol, TYPED_FALSE)
        nfev += nf
        if not ok:
            return best, nfev
        y = _tension_sample(law, lawp, t, a, b)
        best = min(best, y, parabola_min(ta, ya, tb, yb, t, y))
        ta, ya, tb, yb = tb, yb, t, y
    return best, nfev


@nb.njit(cache=True, nogil=True)
def _sampled_tension(law: int, lawp: np.ndarray, t_end: float, n: int, a: float, b: float,
                     carry: np.ndarray, rtol: float, atol: float, refine_below: float
                     ) -> tuple[float, float, int, bool]:
    """Integrate from the last sample ``carry[2]`` to ``t_end`` in ``n`` equal intervals,
    sampling the tension at each end and refining each local minimum of the samples by a
    parabola; a local minimum below ``refine_below`` is sampled again over its two
    intervals (:func:`_refine_minimum`). ``carry`` (:data:`CARRY_SIZE`) is updated in place
    (t_a == t_b: one sample so far). Returns (x1, x2 at t_end, nfev, ok)."""
    nfev = 0
    t0 = carry[2]
    if t_end <= t0:
        return a, b, nfev, True
    for k in range(1, n + 1):
        t = t0 + (t_end - t0) * k / n
        a, b, _, _, nf, ok = _dop853(law, lawp, carry[2], t, a, b, rtol, atol, TYPED_FALSE)
        nfev += nf
        if not ok:
            return a, b, nfev, False
        y = _tension_sample(law, lawp, t, a, b)
        p = parabola_min(carry[0], carry[1], carry[2], carry[3], t, y)
        if p < carry[3] and p < refine_below and carry[0] < carry[2]:
            p, nf = _refine_minimum(law, lawp, carry[0], carry[5], carry[6], t, rtol, atol)
            nfev += nf
        carry[4] = min(carry[4], y, p)
        carry[0], carry[1], carry[2], carry[3] = carry[2], carry[3], t, y
        carry[5], carry[6], carry[7], carry[8] = carry[7], carry[8], a, b
    return a, b, nfev, True


@nb.njit(cache=True)
def _new_carry(law: int, lawp: np.ndarray, a: float, b: float) -> np.ndarray:
    """The carry of :func:`_sampled_tension` at tau = 0, state (a, b)."""
    y0 = _tension_sample(law, lawp, 0.0, a, b)
    return np.array([0.0, y0, 0.0, y0, y0, a, b, a, b])  # t_a == t_b: one sample so far


@nb.njit(cache=True, nogil=True)
def reference_reel_tension(theta0: float, omega0: float, law: int, lawp: np.ndarray,
                           h_main: float, n_ramp: int, rtol: float, atol: float
                           ) -> tuple[float, float, float, int, bool]:
    """Least rigid tension over a reel-in, its stop ramp resolved, by DOP853.

    The tension T / (m_bar Omega^2 L_i) = L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~'' is sampled
    every ``h_main`` (at most) over the full-rate part [0, tau_1], then at ``n_ramp`` + 1
    points across the ramp [tau_1, tau_1 + D] (the samples align with the ramp's edges,
    so a ramp of any length is sampled inside it), the state integrated from sample to
    sample; each local minimum of the samples is refined by the parabola through it and
    its two neighbours (:func:`parabola_min`). The parabola misses a minimum by at most
    about h^3 max|d3T/dtau3| / 72: on the ramp, where -L~'' ~ -c~ L~ (pi / 2D) sin(pi sigma)
    dominates, h = D / n_ramp misses (pi / n_ramp)^3 / 72 of the dip's depth, whatever D.
    Every local minimum is then sampled again over its two intervals at
    ``TENSION_REFINE_SUB`` points (:func:`_refine_minimum`), which divides that error by
    4096: within 1e-7 of the exact minimum (core.slack's turning points) in the tests.

    Parameters
    ----------
    theta0, omega0 : float
        Initial angle (rad) and rate d theta / d tau (1).
    law, lawp
        Law code and parameters (:mod:`tetherdyn.maps.lawcodes`).
    h_main : float
        Largest sample spacing over the full-rate part (tau).
    n_ramp : int
        Sampling intervals across the ramp, at least (and at most ``h_main`` apart: a
        long ramp is sampled as the full-rate part is; ignored without a ramp).
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    tuple
        (least tension in units of m_bar Omega^2 L_i, x1 and x2 at the end of the reel-in,
        function evaluations, success).

    Examples
    --------
    A 0.05 ramp ending a fast exponential reel-in: the stop's deceleration costs tension
    c~ (pi / 2D) / R = 0.94, far more than the hanging 3/R = 0.3, so the tether goes slack:

    >>> from tetherdyn.maps.lawcodes import LAWS
    >>> law = LAWS["exponential"]
    >>> t, a, b, nfev, ok = reference_reel_tension(0.1, 0.0, law.code,
    ...                                            law.params(0.3, 10.0, 0.05), 0.05, 64,
    ...                                            1e-10, 1e-12)
    >>> ok, t < -0.5
    (True, True)
    """
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    carry = _new_carry(law, lawp, theta0, omega0)
    a, b, nfev, ok = _sampled_tension(law, lawp, t1, max(1, math.ceil(t1 / h_main)), theta0,
                                      omega0, carry, rtol, atol, REFINE_EVERY)
    if ok and d > 0.0:
        a, b, nf, ok = _sampled_tension(law, lawp, t1 + d,
                                        max(1, n_ramp, math.ceil(d / h_main)), a, b, carry,
                                        rtol, atol, REFINE_EVERY)
        nfev += nf
    return carry[4], a, b, nfev, ok


@nb.njit(cache=True, nogil=True)
def _ramp_start_states(theta0: np.ndarray, omega0: float, law: int, lawp: np.ndarray,
                       tau_r: float, ramps: np.ndarray, h_main: float,
                       tolerances: tuple[float, float, float]
                       ) -> tuple[np.ndarray, int, bool]:
    """The full-rate states of :func:`reference_shortest_ramp` at every candidate's ramp
    start tau_r - D_k / 2, one pass a start (the full-rate part is the same for every D).

    Returns ``(pre, nfev, ok)``: ``pre[j, k]`` the carry of start j at candidate k's ramp
    start, then its angle and rate; ok False if a pass stopped (slack or its step cap).
    ``tolerances`` is ``(rtol, atol, refine)``.
    """
    rtol, atol, refine = tolerances
    base = lawp.copy()
    base[P_RAMP_START], base[P_RAMP] = tau_r, 0.0
    n, m = theta0.size, ramps.size
    pre = np.empty((n, m, CARRY_SIZE + 2))
    nfev = 0
    for j in range(n):
        carry = _new_carry(law, base, theta0[j], omega0)
        a, b = theta0[j], omega0
        for k in range(m - 1, -1, -1):
            t_k = tau_r - 0.5 * ramps[k]
            a, b, nf, ok = _sampled_tension(law, base, t_k,
                                            max(1, math.ceil((t_k - carry[2]) / h_main)),
                                            a, b, carry, rtol, atol, refine)
            nfev += nf
            if not ok:
                return pre, nfev, False
            for q in range(CARRY_SIZE):  # not a slice copy: see kernels3d._dop853
                pre[j, k, q] = carry[q]
            pre[j, k, CARRY_SIZE], pre[j, k, CARRY_SIZE + 1] = a, b
    return pre, nfev, True


@nb.njit(cache=True, nogil=True)
def reference_shortest_ramp(theta0: np.ndarray, omega0: float, law: int, lawp: np.ndarray,
                            limit: float, ramps: np.ndarray, rel_tol: float, h_main: float,
                            n_ramp: int, rtol: float, atol: float) -> tuple[float, int]:
    """Shortest stop ramp D that keeps the tension above ``limit`` (> 0 when it is 0)
    from every start, with the sampling of :func:`reference_reel_tension`.

    The full-rate part is the same for every candidate D up to its ramp start
    tau_r - D/2: it is integrated once per start, its state kept at each candidate's ramp
    start; each candidate then integrates only through its own stop. The candidates
    ``ramps`` (increasing) are tried in turn; between the last that fails and the first
    that passes D is bisected to ``rel_tol`` (relative to the failing one).

    Parameters
    ----------
    theta0 : ndarray
        The starts, rad.
    omega0 : float
        Start rate d theta / d tau.
    law, lawp
        Law code and parameters (any ramp: it is replaced by each candidate's).
    limit : float
        Tension limit (m_bar Omega^2 L_i).
    ramps : ndarray
        Candidate ramps, increasing, at most 2 tau_r.
    rel_tol : float
        Relative tolerance of the bisection.
    h_main, n_ramp, rtol, atol
        As :func:`reference_reel_tension`.

    Returns
    -------
    (float, int)
        (D, nan if no candidate passes; function evaluations).

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.lawcodes import LAWS
    >>> law = LAWS["exponential"]
    >>> d, nfev = reference_shortest_ramp(np.array([0.1241]), 0.0, law.code,
    ...                                   law.params(0.18429, 10.0), 0.0,
    ...                                   np.geomspace(1e-3, 1.0, 25), 1e-3, 0.05, 64,
    ...                                   1e-10, 1e-12)
    >>> round(d / 1.1568736e-3)  # s at 300 km
    85
    """
    tau_r = lawp[P_RAMP_START] + 0.5 * lawp[P_RAMP]
    n, m = theta0.size, ramps.size
    refine = limit + REFINE_MARGIN
    pre, nfev, ok = _ramp_start_states(theta0, omega0, law, lawp, tau_r, ramps, h_main,
                                       (rtol, atol, refine))
    if not ok:
        return math.nan, nfev
    lp = lawp.copy()
    carry = np.empty(CARRY_SIZE)

    def passes(d: float, k: int) -> tuple[bool, int]:
        """Whether ramp d passes, from the stored state of candidate k (ramps[k] >= d)."""
        t1 = tau_r - 0.5 * d
        lp[P_RAMP_START], lp[P_RAMP] = t1, d
        nf_all = 0
        for j in range(n):
            for q in range(CARRY_SIZE):
                carry[q] = pre[j, k, q]
            a, b = pre[j, k, CARRY_SIZE], pre[j, k, CARRY_SIZE + 1]
            if t1 > carry[2]:
                a, b, nf, ok = _sampled_tension(law, lp, t1,
                                                max(1, math.ceil((t1 - carry[2]) / h_main)),
                                                a, b, carry, rtol, atol, refine)
                nf_all += nf
                if not ok:
                    return False, nf_all
            # the ramp's dip: every local minimum refined, whatever its depth
            a, b, nf, ok = _sampled_tension(law, lp, t1 + d,
                                            max(1, n_ramp, math.ceil(d / h_main)), a, b, carry,
                                            rtol, atol, REFINE_EVERY)
            nf_all += nf
            y = carry[4]
            if not ok or not (y > limit if limit <= 0.0 else y >= limit):
                return False, nf_all
        return True, nf_all

    first = -1
    for k in range(m):
        ok, nf = passes(ramps[k], k)
        nfev += nf
        if ok:
            first = k
            break
    if first < 0:
        return math.nan, nfev
    if first == 0:
        return ramps[0], nfev
    lo, hi = ramps[first - 1], ramps[first]
    tol = rel_tol * lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        ok, nf = passes(mid, first)
        nfev += nf
        if ok:
            hi = mid
        else:
            lo = mid
    return hi, nfev
