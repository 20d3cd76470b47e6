"""The compiled kernels of the planar dispersion engine
(:mod:`tetherdyn.mission.dispersion_planar`): the batch map engine's SRKN_6^b steps
(:mod:`tetherdyn.numerics.planar`) per sample, with the rigid tension sampled at every step
point and refined by a parabola.

- :func:`planar_batch`: every sample as its own one-cell row of
  :func:`tetherdyn.numerics.planar.fast_row` (``method="rows"``), then its tension pass;
- :func:`lockstep_block`: a block of samples in lock-step, each cell with its own c~, R and
  step (``method="lockstep"``);
- the law's parameters per sample, :data:`tetherdyn.numerics.primitives.lawp_of` (the
  compiled :func:`~tetherdyn.numerics.primitives.fill_law_params` of every law's row, shared
  with the 3-D engine, :func:`tetherdyn.numerics.spatial.spatial_batch`); the parabola
  through three tension samples, :func:`tetherdyn.numerics.primitives.parabola_min`, the
  tension :func:`tetherdyn.numerics.planar.tension_sample` and the right-hand side
  :func:`tetherdyn.numerics.planar.rhs` are the maps' reference's.

The reel-in is two smooth pieces, stepped separately with steps aligned to both edges:
the full rate [0, tau_1] and the stop ramp [tau_1, tau_1 + D] in at least ``ramp_min``
steps whatever D is (the ramp's tension dip, -L~'' ~ -c~ L~ (pi / 2D) sin(pi sigma), is as
narrow as the ramp). No parabola spans the two pieces (the tension has a kink at tau_1).
Per sample the kernels return, in ``tens`` (columns ``T_*``), the least and the largest
tension, the least over the ramp alone, and an error bound of each extreme from the third
difference of the samples around it (:func:`_third_difference_error`).

All take and return nondimensional plain floats and arrays (tau = Omega t, tension in
m_bar Omega^2 L_i); the doubtful verdicts are recomputed with the DOP853 reference
(:func:`tetherdyn.numerics.planar.reference_cell`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.model import SEPARATRIX_ENERGY

from .planar import advance, fast_row, reference_cell, rhs, step_factors, tension_sample
from .primitives import (
    LAW_EXPONENTIAL,
    P_RAMP,
    P_RAMP_START,
    TYPED_FALSE,
    TYPED_ONE,
    TYPED_TRUE,
    TYPED_ZERO,
    check_law_code,
    fast_sin,
    known_drift_factors,
    lawp_of,
    parabola_min,
)

#: Columns of the per-sample tension outputs ``tens`` (nondimensional, m_bar Omega^2 L_i):
#: least tension over the reel-in (stop ramp included), least over the stop ramp alone,
#: largest over the reel-in, the error bounds of the least and of the largest, and the
#: least over the full-rate piece alone (before the ramp).
T_MIN, T_RAMP, T_MAX, T_MIN_ERR, T_MAX_ERR, T_MAIN = range(6)
#: Columns of ``tens``.
N_TENSION = 6
#: Safety factor of the third-difference error bound (f''' varies along the span).
ERROR_SAFETY = 2.0
#: Columns of the per-cell sample history ``hist``: the two last samples (t, value) and
#: the value before them.
H_TP, H_YP, H_TQ, H_YQ, H_YR = range(5)


@nb.njit(cache=True, inline="always")
def _third_difference_error(four: bool, yr: float, yp: float, yq: float, yc: float
                            ) -> float:
    """Bound on the step-point parabola's error from four equally spaced samples: the
    quadratic through three nodes h apart is within max|f'''| h^3 / (9 sqrt 3) of f on
    their span, and the third difference is f''' h^3 (to O(h^4)); ``ERROR_SAFETY`` times
    it. Without a fourth sample (``four`` false: a piece's first steps) the second
    difference (the parabola's whole correction) stands in."""
    if four:
        return ERROR_SAFETY * abs(yc - 3.0 * yq + 3.0 * yp - yr) / (9.0 * math.sqrt(3.0))
    return abs(yc - 2.0 * yq + yp)


@nb.njit(cache=True, inline="always")
def _local_extremes(k: int, tp: float, yp: float, tq: float, yq: float, yr: float,
                    tc: float, yc: float) -> tuple[float, float, float, float]:
    """The rule of a new tension sample (tc, yc) after the samples (tp, yp), (tq, yq) (and
    yr before them; ``k`` samples in the piece so far): (least, its error bound, largest,
    its error bound) it shows, a local extreme at the middle sample refined by the parabola
    through the three (:func:`_third_difference_error`; a sample itself is exact to the
    integrator's error). Free of infinities (the caller may be compiled fastmath)."""
    lo, hi = yc, yc
    err_lo, err_hi = 0.0, 0.0
    if k >= 2:
        if yq <= yp and yq <= yc:
            lo = min(yc, parabola_min(tp, yp, tq, yq, tc, yc))
            err_lo = _third_difference_error(k >= 3, yr, yp, yq, yc)
        if yq >= yp and yq >= yc:
            hi = max(yc, -parabola_min(tp, -yp, tq, -yq, tc, -yc))
            err_hi = _third_difference_error(k >= 3, yr, yp, yq, yc)
    return lo, err_lo, hi, err_hi


@nb.njit(cache=True, inline="always")
def _observe(j: int, tc: float, yc: float, hist: np.ndarray, npts: np.ndarray,
             tens: np.ndarray, in_ramp: bool) -> None:
    """A new tension sample (tc, yc) of cell j (:func:`_local_extremes`) into its least and
    largest value so far; ``hist[j]`` the last samples (``H_*``), ``npts[j]`` how many the
    piece has."""
    k = npts[j]
    tp, yp, tq, yq, yr = (hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j],
                          hist[H_YR, j])
    lo, err_lo, hi, err_hi = _local_extremes(k, tp, yp, tq, yq, yr, tc, yc)
    if lo < tens[j, T_MIN]:
        tens[j, T_MIN], tens[j, T_MIN_ERR] = lo, err_lo
    if hi > tens[j, T_MAX]:
        tens[j, T_MAX], tens[j, T_MAX_ERR] = hi, err_hi
    if in_ramp:
        tens[j, T_RAMP] = min(tens[j, T_RAMP], lo)
    else:
        tens[j, T_MAIN] = min(tens[j, T_MAIN], lo)
    hist[H_YR, j] = yp
    hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j] = tq, yq, tc, yc
    npts[j] = k + 1


@nb.njit(cache=True, inline="always")
def _start_piece(j: int, t: float, y: float, hist: np.ndarray, npts: np.ndarray,
                 tens: np.ndarray, in_ramp: bool) -> None:
    """Begin a smooth piece at (t, y): no earlier samples (no parabola spans two pieces)."""
    tens[j, T_MIN] = min(tens[j, T_MIN], y)
    tens[j, T_MAX] = max(tens[j, T_MAX], y)
    if in_ramp:
        tens[j, T_RAMP] = min(tens[j, T_RAMP], y)
    else:
        tens[j, T_MAIN] = min(tens[j, T_MAIN], y)
    hist[H_TQ, j], hist[H_YQ, j] = t, y
    npts[j] = 1


@nb.njit(cache=True)
def _init_tension(tens: np.ndarray) -> None:
    for j in range(tens.shape[0]):
        tens[j, T_MIN], tens[j, T_RAMP], tens[j, T_MAX] = math.inf, math.inf, -math.inf
        tens[j, T_MAIN] = math.inf
        tens[j, T_MIN_ERR], tens[j, T_MAX_ERR] = 0.0, 0.0


def ramp_steps(stop_ramp: float, step: float, ramp_min: int) -> int:
    """Steps of the stop ramp: ceil(D / step), at least ``ramp_min`` (0 without a ramp).

    Parameters
    ----------
    stop_ramp
        D (nondimensional).
    step
        Largest step (nondimensional).
    ramp_min
        Fewest steps of a ramp.

    Returns
    -------
    int
        The count.

    Examples
    --------
    >>> ramp_steps(0.1, 0.2, 16), ramp_steps(10.0, 0.2, 16), ramp_steps(0.0, 0.2, 16)
    (16, 50, 0)
    """
    return max(math.ceil(stop_ramp / step), ramp_min) if stop_ramp > 0.0 else 0


_ramp_steps = nb.njit(cache=True)(ramp_steps)


@nb.njit(cache=True)
def _reel_tension(theta0: float, omega0: float, law: int, lawp: np.ndarray, n_main: int,
                  n_ramp: int, drift: np.ndarray, kick: np.ndarray, tens: np.ndarray
                  ) -> tuple[float, float, float]:
    """The reel-in with the fast pass's steps (as :func:`fast_row`, no early exit),
    the tension observed into ``tens[0]``: (E, x1, x2 at the end of the reel-in)."""
    x = np.array([theta0])
    u = np.array([1.0 + omega0])
    tum = np.zeros(1, dtype=np.bool_)
    g = np.empty(drift.size)
    q = np.empty(drift.size)
    hist = np.zeros((5, 1))
    npts = np.zeros(1, np.int64)
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    h1 = t1 / n_main if n_main > 0 else 0.0
    h2 = d / n_ramp if n_ramp > 0 else 0.0
    if n_main > 0:
        step_factors(law, lawp, 0.0, h1, TYPED_FALSE, drift, g, q)
    _start_piece(0, 0.0, tension_sample(law, lawp, 0.0, theta0, omega0), hist, npts, tens,
                 n_main == 0)
    for s in range(n_main + n_ramp):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp and s == n_main and n_main > 0:
            _start_piece(0, t1, hist[H_YQ, 0], hist, npts, tens, True)
        if ramp or law != LAW_EXPONENTIAL:  # only its drift factors are constant
            step_factors(law, lawp, t, h, ramp, drift, g, q)
        advance(x, u, tum, TYPED_ONE, h, drift, kick, g, q)
        tc = t1 + (s + 1 - n_main) * h2 if ramp else (s + 1) * h1
        _observe(0, tc, tension_sample(law, lawp, tc, x[0], u[0] - 1.0), hist, npts, tens, ramp)
    v = u[0] - 1.0
    sn = math.sin(x[0])
    return 0.5 * v * v + 1.5 * sn * sn, x[0], v


@nb.njit(cache=True, nogil=True)
def planar_batch(theta0: np.ndarray, omega0: np.ndarray, c: np.ndarray, ratio: np.ndarray,
                  law: int, lawp0: np.ndarray, stop_ramp: float, step: float, ramp_min: int,
                  spin_energy: float, e_limit: float, margin: float, rtol: float,
                  atol: float, with_tension: bool, drift: np.ndarray, kick: np.ndarray,
                  energy: np.ndarray, e_end: np.ndarray, x2_end: np.ndarray,
                  tens: np.ndarray, rechecked: np.ndarray, failed: np.ndarray) -> int:
    """Every sample as its own one-cell row of :func:`fast_row`, the doubtful ones
    rechecked with the reference, plus (``with_tension``) the tension pass into ``tens``
    (columns ``T_*``); without it ``tens`` is NaN and ``e_end``/``x2_end`` come from the
    verdict. ``lawp0``: the law's parameters at any c~ and R (a shaped law's shape; the
    entries that depend on them are filled per sample by
    :data:`~tetherdyn.numerics.primitives.lawp_of`). Returns the function evaluations."""
    check_law_code(law)
    n = theta0.size
    evals = 0
    lawp = lawp0.copy()
    th = np.empty(1)
    e1, a1, b1 = np.empty(1), np.empty(1), np.empty(1)
    tum1, stop1 = np.zeros(1, np.bool_), np.zeros(1, np.bool_)
    sg1 = np.zeros(1, np.int64)
    one = np.empty((1, N_TENSION))
    for i in range(n):
        lawp_of(c[i], ratio[i], stop_ramp, lawp)
        t1 = lawp[P_RAMP_START]
        n_main = math.ceil(t1 / step) if t1 > 0.0 else 0
        n_ramp = _ramp_steps(stop_ramp, step, ramp_min)
        th[0] = theta0[i]
        evals += fast_row(th, omega0[i], law, lawp,
                                  (n_main, n_ramp, TYPED_ZERO, 0.0),
                                  spin_energy, (drift, kick), (e1, a1, b1, tum1, stop1, sg1))
        e = e1[0]
        if not stop1[0] and (abs(e - SEPARATRIX_ENERGY) < margin
                             or abs(e - e_limit) < margin):
            er, _, _, _, _, nf, ok = reference_cell(theta0[i], omega0[i], law, lawp,
                                                            0.0, rtol, atol)
            evals += nf
            e = er
            rechecked[i] = True
            failed[i] = failed[i] or not ok
        energy[i] = e
        if not with_tension:
            tens[i, :] = math.nan
            e_end[i], x2_end[i] = e, b1[0]
            continue
        _init_tension(one)
        ee, _, vv = _reel_tension(theta0[i], omega0[i], law, lawp, n_main, n_ramp, drift,
                                  kick, one)
        evals += (n_main + n_ramp) * kick.size
        for q in range(tens.shape[1]):  # not a slice copy: see numerics.spatial._dop853
            tens[i, q] = one[0, q]
        e_end[i] = e if rechecked[i] else ee
        x2_end[i] = vv
    return evals


#: Steps of :func:`_lockstep_steps` whose end states are kept before the tension pass runs
#: over them cell by cell (two (STEP_CHUNK + 1, cells) arrays, ~260 kB at 256 cells).
STEP_CHUNK = 64


@nb.njit(cache=True, nogil=True, fastmath=True)
def _lockstep_steps(x: np.ndarray, u: np.ndarray, law: int, lawp: np.ndarray,  # noqa: C901 (one compiled step loop)
                    n_steps: int, h: np.ndarray, t0: np.ndarray, ramp: bool, fixed: bool,
                    with_tension: bool, sub: int, drift: np.ndarray, kick: np.ndarray,
                    hist: np.ndarray, npts: np.ndarray, tens: np.ndarray) -> None:
    """``n_steps`` SRKN_6^b steps of every cell j at its own step h[j] from tau = t0[j],
    its own law parameters lawp[j]; ``fixed``: the drift factors do not depend on tau
    (exponential law at full rate), so they are computed once.

    With ``with_tension``, the states at the ends of ``STEP_CHUNK`` steps are kept, then
    :func:`_tension_pass` samples each cell's tension over them (``sub`` points a step)
    into ``tens``, ``hist`` and ``npts``: cell by cell, so that the law's parameters and the
    samples' history stay in registers."""
    n = x.size
    m = kick.size
    g = np.empty((m + 1, n))
    q = np.empty((m + 1, n))
    dd = np.empty((m + 1, n))
    kk = np.empty((m, n))
    rows = min(n_steps, STEP_CHUNK) + 1 if with_tension else 0
    xs, vs = np.empty((rows, n)), np.empty((rows, n))
    for j in range(n):
        for i in range(m + 1):
            dd[i, j] = drift[i] * h[j]
        for i in range(m):
            kk[i, j] = 1.5 * kick[i] * h[j]
    for s0 in range(0, n_steps, STEP_CHUNK):
        s1 = min(s0 + STEP_CHUNK, n_steps)
        if with_tension:
            for j in range(n):
                xs[0, j], vs[0, j] = x[j], u[j] - 1.0
        for s in range(s0, s1):
            if s == 0 or not fixed:
                for j in range(n):
                    t = t0[j] + s * h[j]
                    for i in range(m + 1):
                        g[i, j], q[i, j] = known_drift_factors(law, lawp[j], t, dd[i, j], ramp)
                        t += dd[i, j]
            for i in range(m):
                for j in range(n):
                    xj = x[j] + u[j] * q[i, j] - dd[i, j]
                    x[j] = xj
                    u[j] = u[j] * g[i, j] - kk[i, j] * fast_sin(2.0 * xj)
            for j in range(n):
                x[j] = x[j] + u[j] * q[m, j] - dd[m, j]
                u[j] *= g[m, j]
            if with_tension:
                for j in range(n):
                    xs[s - s0 + 1, j], vs[s - s0 + 1, j] = x[j], u[j] - 1.0
        if with_tension:
            for j in range(n):
                _tension_pass(j, law, lawp[j], s0, s1, sub, t0[j], h[j], xs, vs, hist, npts,
                              tens, T_RAMP if ramp else T_MAIN)


@nb.njit(cache=True, inline="always")
def _tension_pass(j: int, law: int, lp: np.ndarray, s0: int, s1: int, sub: int, t0: float,
                  hj: float, xs: np.ndarray, vs: np.ndarray, hist: np.ndarray,
                  npts: np.ndarray, tens: np.ndarray, piece: int) -> None:
    """Cell j's tension over steps s0 ... s1 - 1 (their start and end states in rows
    0 ... s1 - s0 of ``xs``, ``vs``): ``sub`` samples a step, its end included (``sub`` > 1:
    the states between by the cubic Hermite polynomials of x1 through (x1, x2) and of x2
    through (x2, x2') at both ends, error O(h^4)), each through :func:`_observe`'s rule
    into ``tens[j]`` (``piece``: the column of the least over this piece), the last samples
    in ``hist[:, j]``, their count in ``npts[j]`` (:func:`_observe`'s rule on registers)."""
    t_lo, t_lo_err = tens[j, T_MIN], tens[j, T_MIN_ERR]
    t_hi, t_hi_err = tens[j, T_MAX], tens[j, T_MAX_ERR]
    t_piece = tens[j, piece]
    tp, yp, tq, yq = hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j]
    yr = hist[H_YR, j]
    k = npts[j]
    xb, vb = xs[0, j], vs[0, j]
    fb = rhs(law, lp, t0 + s0 * hj, xb, vb)[1] if sub > 1 else 0.0
    for s in range(s0, s1):
        xa, va, fa = xb, vb, fb
        ta, tb = t0 + s * hj, t0 + (s + 1) * hj
        xb, vb = xs[s - s0 + 1, j], vs[s - s0 + 1, j]
        if sub > 1:
            fb = rhs(law, lp, tb, xb, vb)[1]
        for i in range(1, sub + 1):
            if i == sub:
                tc, xc, vc = tb, xb, vb
            else:
                w = i / sub
                w2, w3 = w * w, w * w * w
                h00, h10 = 2.0 * w3 - 3.0 * w2 + 1.0, w3 - 2.0 * w2 + w
                h01, h11 = -2.0 * w3 + 3.0 * w2, w3 - w2
                xc = h00 * xa + h10 * hj * va + h01 * xb + h11 * hj * vb
                vc = h00 * va + h10 * hj * fa + h01 * vb + h11 * hj * fb
                tc = ta + w * hj
            yc = tension_sample(law, lp, tc, xc, vc)
            lo, e_lo, hi, e_hi = _local_extremes(k, tp, yp, tq, yq, yr, tc, yc)
            if lo < t_lo:
                t_lo, t_lo_err = lo, e_lo
            if hi > t_hi:
                t_hi, t_hi_err = hi, e_hi
            t_piece = min(t_piece, lo)
            yr = yp
            tp, yp, tq, yq = tq, yq, tc, yc
            k += 1
    tens[j, T_MIN], tens[j, T_MIN_ERR] = t_lo, t_lo_err
    tens[j, T_MAX], tens[j, T_MAX_ERR] = t_hi, t_hi_err
    tens[j, piece] = t_piece
    hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j] = tp, yp, tq, yq
    hist[H_YR, j] = yr
    npts[j] = k


@nb.njit(cache=True, nogil=True)
def lockstep_block(theta0: np.ndarray, omega0: np.ndarray, c: np.ndarray,
                    ratio: np.ndarray, law: int, lawp0: np.ndarray, stop_ramp: float,
                    step: float, ramp_min: int, sub_main: int, sub_ramp: int, e_limit: float,
                    margin: float, rtol: float, atol: float, with_tension: bool,
                    drift: np.ndarray, kick: np.ndarray, energy: np.ndarray,
                    e_end: np.ndarray, x2_end: np.ndarray, tens: np.ndarray,
                    rechecked: np.ndarray, failed: np.ndarray) -> int:
    """A block of samples in lock-step (one fast_row-like row whose cells each carry their
    own c~, R and step), then the reference rechecks of :func:`planar_batch`. All cells
    take the same number of steps, ceil(max tau_1 / step) at full rate (each its own
    h = tau_1 / steps <= step) and :func:`ramp_steps` on the stop ramp (at least
    ``ramp_min``); sort a block by tau_1 so that few cells step finer than they need.
    The tension is sampled ``sub_main`` times a step at full rate and ``sub_ramp`` times
    on the ramp (:func:`_lockstep_steps`); ``tens`` (n, ``N_TENSION``) gets its extremes
    (NaN without ``with_tension``)."""
    check_law_code(law)  # the step loop evaluates the law unchecked
    n = theta0.size
    lawp = np.empty((n, lawp0.size))
    t1 = np.empty(n)
    for j in range(n):
        for k in range(lawp0.size):  # a loop: a row assignment compiles numba's shape
            lawp[j, k] = lawp0[k]    # check and its message (~1.6 s of a cold compile)
        lawp_of(c[j], ratio[j], stop_ramp, lawp[j])
        t1[j] = lawp[j, P_RAMP_START]
    t1_max = t1.max()
    n_main = math.ceil(t1_max / step) if t1_max > 0.0 else 0
    n_ramp = _ramp_steps(stop_ramp, step, ramp_min)
    x = theta0.copy()
    u = 1.0 + omega0
    hist = np.zeros((5, n))
    npts = np.zeros(n, np.int64)
    _init_tension(tens)
    for j in range(n):
        _start_piece(j, 0.0, tension_sample(law, lawp[j], 0.0, theta0[j], omega0[j]), hist,
                     npts, tens, n_main == 0)
    h = t1 / n_main if n_main > 0 else np.zeros(n)
    evals = 0
    if n_main > 0:
        _lockstep_steps(x, u, law, lawp, n_main, h, np.zeros(n), TYPED_FALSE,
                        law == LAW_EXPONENTIAL, with_tension, sub_main, drift, kick,
                        hist, npts, tens)
        evals += n * n_main * kick.size
    if n_ramp > 0:
        if with_tension and n_main > 0:
            for j in range(n):  # the kink at tau_1: the ramp is a piece of its own
                _start_piece(j, t1[j], hist[H_YQ, j], hist, npts, tens, True)
        h2 = np.full(n, stop_ramp / n_ramp)
        _lockstep_steps(x, u, law, lawp, n_ramp, h2, t1, TYPED_TRUE,
                        TYPED_FALSE, with_tension, sub_ramp, drift, kick, hist, npts,
                        tens)
        evals += n * n_ramp * kick.size
    for j in range(n):
        v = u[j] - 1.0
        sn = math.sin(x[j])
        e = 0.5 * v * v + 1.5 * sn * sn
        e_end[j], x2_end[j] = e, v
        if abs(e - SEPARATRIX_ENERGY) < margin or abs(e - e_limit) < margin:
            er, _, xr2, _, _, nf, ok = reference_cell(theta0[j], omega0[j], law,
                                                              lawp[j], 0.0, rtol, atol)
            evals += nf
            e, e_end[j], x2_end[j] = er, er, xr2
            rechecked[j] = True
            failed[j] = failed[j] or not ok
        energy[j] = e
        if not with_tension:
            tens[j, :] = math.nan
    return evals


@nb.njit(cache=True)
def _ramp_accel(ct: float, ell1: float, d: float, sig: float) -> float:
    """L~'' = c~ L~ (c~ s^2 + (pi / 2D) sin(pi sigma)) on an exponential law's stop ramp."""
    s = 0.5 * (1.0 + math.cos(math.pi * sig))
    big_s = 0.5 * sig + math.sin(math.pi * sig) / (2.0 * math.pi)
    return ell1 * math.exp(-ct * d * big_s) * ct * (
        ct * s * s + math.pi / (2.0 * d) * math.sin(math.pi * sig))


@nb.njit(cache=True, nogil=True)
def ramp_accel_max(c: np.ndarray, ratio: np.ndarray, stop_ramp: float, out: np.ndarray
                   ) -> None:
    """Largest L~'' over each sample's exponential stop ramp (D = ``stop_ramp`` > 0) into
    ``out``: the largest of 17 equally spaced sigma, then golden sections to 1e-5 in sigma
    around it (nondimensional; at a smooth maximum the value's error is of the order of
    (1e-5)^2 relative).

    Parameters
    ----------
    c, ratio
        Per sample c~ and R.
    stop_ramp
        D (nondimensional, > 0).
    out
        The maxima (nondimensional), filled.

    Returns
    -------
    None

    Examples
    --------
    >>> import numpy as np
    >>> out = np.empty(1)
    >>> ramp_accel_max(np.array([0.2]), np.array([10.0]), 1.0, out)
    >>> bool(0.1 * 0.2 * np.pi / 2 < out[0] < 0.2 * 0.2 * np.pi / 2)  # c~ L~ pi / 2D
    True
    """
    inv = (math.sqrt(5.0) - 1.0) / 2.0
    d = stop_ramp
    for i in range(c.size):
        ct = c[i]
        ell1 = math.exp(-ct * (math.log(ratio[i]) / ct - 0.5 * d))
        best, kb = -1.0, 0
        for k in range(17):
            v = _ramp_accel(ct, ell1, d, k / 16.0)
            if v > best:
                best, kb = v, k
        lo, hi = max(kb - 1, 0) / 16.0, min(kb + 1, 16) / 16.0
        a, b = hi - inv * (hi - lo), lo + inv * (hi - lo)
        fa, fb = _ramp_accel(ct, ell1, d, a), _ramp_accel(ct, ell1, d, b)
        while hi - lo > 1e-5:
            if fa > fb:
                hi, b, fb = b, a, fa
                a = hi - inv * (hi - lo)
                fa = _ramp_accel(ct, ell1, d, a)
            else:
                lo, a, fa = a, b, fb
                b = lo + inv * (hi - lo)
                fb = _ramp_accel(ct, ell1, d, b)
        out[i] = max(best, fa, fb)
