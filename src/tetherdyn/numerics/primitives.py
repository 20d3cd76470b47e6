"""The primitives every compiled kernel shares (numba, ``cache=True``): the DOP853 tableau and
its step control, the length laws as the kernels see them, the fast sines, and the least
value of a parabola through three samples.

Pure numerics on plain floats and arrays: no units, files, plots or options parsing; it
imports :mod:`tetherdyn.core` (the laws' float formulas, compiled here) and numpy, numba and
math only.

DOP853
------
The Butcher tableau of the Dormand-Prince 8(5,3) method: E. Hairer, S. P. Norsett,
G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer (1993), section
II.10; the values are those of Hairer's Fortran code as carried by SciPy
(``scipy/integrate/_ivp/dop853_coefficients.py``, BSD-3-Clause), copied here so that the
compiled integrators do not depend on a private SciPy module; and the step control of
SciPy's ``rk.py`` (the constants carry its names). The planar reference
(:mod:`tetherdyn.numerics.planar`), the 3-D cell (:mod:`tetherdyn.numerics.spatial`) and the
controlled flights (:mod:`tetherdyn.numerics.control`) step with them; the loops on an array
state (the 3-D and the controlled flights') share one step's arithmetic,
:func:`dop853_stage`, :func:`dop853_solution` and :func:`dop853_error` (the planar
reference's scalar loop writes the same sums, in the same order, on its two components).

Length laws
-----------
A compiled kernel cannot call a Python object per step, so each law is an integer code plus
a parameter array ``lawp``; the Python side looks a law up by name in
:data:`tetherdyn.maps.lawcodes.LAWS` and gets its code and the ``lawp`` of a row. The
compiled functions here (:func:`known_length`, :func:`known_log_rate`,
:func:`known_length_accel`, :func:`known_drift_factors`) are the only places that branch on
a code (every other kernel asks only whether the law is the exponential one, whose drift
factors are constant); none has a default branch. A kernel checks its code once, on entry
(:func:`check_law_code`, or :func:`check_length_law` where the hold is no law to fly:
an unknown code raises ValueError), and its loops then call these
unchecked forms, which give NaN for any other code, never another law's formula: a call
that can raise, even one never taken, makes an evaluation in the kernels' loops several
times dearer (numba's error path; measured in docs/performance.md).
:func:`length`, :func:`log_rate`, :func:`length_accel` and :func:`drift_factors` are the
same behind the check, for callers outside a kernel. (Numpy's error model, which would
drop the division-by-zero checks too, is not used: it changes the last bit of the uniform
law's log rate about once in 7,000 evaluations, and so the maps' bits.)

Layout of ``lawp`` (indices ``P_*``): c~, the uniform law's slope L~', the start tau_1 of the
stop ramp and its duration D (0: abrupt stop). The hold (L~' = 0 after the reel stops) is
the law code :data:`LAW_HOLD`. A tabulated law (:data:`LAW_TABLE`, ``"table:FILE.csv"``,
:class:`tetherdyn.core.laws.TableLaw`, or a registered law) appends tau_r, ln R, the number
N of its pieces, their N + 1 knots in s and the N x 6 quintic coefficients of its shape
h(s) (:mod:`tetherdyn.core.table`): L~ = exp(-ln(R) h(p / tau_r)).

Fast sines
----------
Two polynomial sines that the compiler vectorises (``math.sin`` is a library call):
:func:`fast_sin`, the planar fast pass's kick and the controlled lock-step's, and
:func:`fast_sincos`, the 3-D fast pass's sine and cosine of one angle. They are not folded
into one: each map's bits depend on its own (one reduction modulo pi and a series to y^19,
against one modulo pi/2 and series to r^15 and r^16 with the quadrant by selects), and
either in the other's place changes the last bits of every map that uses it.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba.extending import register_jitable

from tetherdyn.core.laws import ramp_progress, ramp_scale, ramp_slope, uniform_slope

# ---- DOP853: the tableau and SciPy's step control ----------------------------------

#: Stages of a DOP853 step (SciPy's n_stages; the 13th evaluation, at the step's end, is the
#: next step's first: first same as last).
N_STAGES = 12

A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [
            0.02958758547680685,
            0.0,
            0.08876275643042054,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.2413651341592667,
            0.0,
            -0.8845494793282861,
            0.924834003261792,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.037037037037037035,
            0.0,
            0.0,
            0.17082860872947386,
            0.12546768756682242,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.037109375,
            0.0,
            0.0,
            0.17025221101954405,
            0.06021653898045596,
            -0.017578125,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.03709200011850479,
            0.0,
            0.0,
            0.17038392571223998,
            0.10726203044637328,
            -0.015319437748624402,
            0.008273789163814023,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.6241109587160757,
            0.0,
            0.0,
            -3.3608926294469414,
            -0.868219346841726,
            27.59209969944671,
            20.154067550477894,
            -43.48988418106996,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.47766253643826434,
            0.0,
            0.0,
            -2.4881146199716677,
            -0.590290826836843,
            21.230051448181193,
            15.279233632882423,
            -33.28821096898486,
            -0.020331201708508627,
            0.0,
            0.0,
            0.0,
        ],
        [
            -0.9371424300859873,
            0.0,
            0.0,
            5.186372428844064,
            1.0914373489967295,
            -8.149787010746927,
            -18.52006565999696,
            22.739487099350505,
            2.4936055526796523,
            -3.0467644718982196,
            0.0,
            0.0,
        ],
        [
            2.273310147516538,
            0.0,
            0.0,
            -10.53449546673725,
            -2.0008720582248625,
            -17.9589318631188,
            27.94888452941996,
            -2.8589982771350235,
            -8.87285693353063,
            12.360567175794303,
            0.6433927460157636,
            0.0,
        ],
    ]
)

B = np.array(
    [
        0.054293734116568765,
        0.0,
        0.0,
        0.0,
        0.0,
        4.450312892752409,
        1.8915178993145003,
        -5.801203960010585,
        0.3111643669578199,
        -0.1521609496625161,
        0.20136540080403034,
        0.04471061572777259,
    ]
)

C = np.array(
    [
        0.0,
        0.05260015195876773,
        0.0789002279381516,
        0.1183503419072274,
        0.2816496580927726,
        0.3333333333333333,
        0.25,
        0.3076923076923077,
        0.6512820512820513,
        0.6,
        0.8571428571428571,
        1.0,
    ]
)

E3 = np.array(
    [
        -0.18980075407240762,
        0.0,
        0.0,
        0.0,
        0.0,
        4.450312892752409,
        1.8915178993145003,
        -5.801203960010585,
        -0.4226823213237919,
        -0.1521609496625161,
        0.20136540080403034,
        0.02265179219836082,
        0.0,
    ]
)

E5 = np.array(
    [
        0.01312004499419488,
        0.0,
        0.0,
        0.0,
        0.0,
        -1.2251564463762044,
        -0.4957589496572502,
        1.6643771824549864,
        -0.35032884874997366,
        0.3341791187130175,
        0.08192320648511571,
        -0.022355307863886294,
        0.0,
    ]
)

#: The tableau as contiguous arrays: (A, B, C, E3, E5).
TABLEAU = tuple(np.ascontiguousarray(x) for x in (A, B, C, E3, E5))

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

_TA, _TB, _, _TE3, _TE5 = TABLEAU  # the nodes C are the loops' own (their rhs)


@nb.njit(cache=True, inline="always")
def dop853_shrink(err: float) -> float:
    """The factor a rejected step of error norm ``err`` (>= 1, or NaN) is shrunk by."""
    return max(MIN_FACTOR, SAFETY * err ** ERR_EXPONENT)


@nb.njit(cache=True, inline="always")
def dop853_growth(err: float, rejected: bool) -> float:
    """The factor the step after an accepted one (``err`` < 1) grows by: at most
    :data:`MAX_FACTOR`, and none right after a rejection (SciPy's rule)."""
    factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXPONENT)
    return min(1.0, factor) if rejected else factor


@nb.njit(cache=True, inline="always")
def dop853_stage(s: int, h: float, y: np.ndarray, K: np.ndarray, out: np.ndarray) -> None:
    """``out`` = y + h sum_{r < s} A[s, r] K[r]: where stage s of a DOP853 step of size h
    from ``y`` is evaluated (``K``: the stages so far, one row each). The array-state loops'
    one stage rule (the 3-D and the controlled flights'; the planar reference's scalar loop
    writes the same sums on its two components)."""
    for i in range(y.size):
        acc = 0.0
        for r in range(s):
            acc += _TA[s, r] * K[r, i]
        out[i] = y[i] + h * acc


@nb.njit(cache=True, inline="always")
def dop853_solution(h: float, y: np.ndarray, K: np.ndarray, out: np.ndarray) -> None:
    """``out`` = the 8th-order solution y + h sum_r B[r] K[r] of a DOP853 step of size h."""
    for i in range(y.size):
        acc = 0.0
        for r in range(N_STAGES):
            acc += _TB[r] * K[r, i]
        out[i] = y[i] + h * acc


@nb.njit(cache=True, inline="always")
def dop853_error(K: np.ndarray, h: float, y: np.ndarray, yn: np.ndarray, rtol: float,
                 atol: float) -> float:
    """Hairer's combined 5th/3rd-order error norm of a DOP853 step from ``y`` to ``yn``
    (``K``: its N_STAGES + 1 stages, the last at ``yn``), scipy's: accept the step if < 1."""
    e5 = 0.0
    e3 = 0.0
    for i in range(y.size):
        sc = atol + rtol * max(abs(y[i]), abs(yn[i]))
        a5 = 0.0
        a3 = 0.0
        for r in range(N_STAGES + 1):
            a5 += _TE5[r] * K[r, i]
            a3 += _TE3[r] * K[r, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return h * e5 / math.sqrt((e5 + E3_WEIGHT * e3) * y.size)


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


# ---- the fast sines -------------------------------------------------------------------

_INV_PI = 1.0 / math.pi
# Cody-Waite split of pi: PI_HI has 33 significant bits, so k * PI_HI is exact for |k| < 2^20.
_PI_HI = 3.1415926534682512283325195
_PI_LO = math.pi - _PI_HI


@nb.njit(cache=True, inline="always")
def fast_sin(y: float) -> float:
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


_TWO_OVER_PI = 2.0 / math.pi
# Cody-Waite split of pi/2 (halves of the split of pi, so k * hi is exact)
_PIO2_HI, _PIO2_LO = 0.5 * _PI_HI, 0.5 * _PI_LO


@nb.njit(cache=True, inline="always")
def fast_sincos(a: float) -> tuple[float, float]:
    """(sin a, cos a) to ~1e-16 for |a| < 1e6: one reduction modulo pi/2 to |r| <= pi/4,
    Taylor series of sin r to r^15 and cos r to r^16 (truncation < 5e-17), the quadrant
    by selects (vectorisable; tests compare with math.sin and math.cos)."""
    k = math.floor(a * _TWO_OVER_PI + 0.5)
    r = (a - k * _PIO2_HI) - k * _PIO2_LO
    r2 = r * r
    sp = -1.0 / 1307674368000.0
    sp = sp * r2 + 1.0 / 6227020800.0
    sp = sp * r2 - 1.0 / 39916800.0
    sp = sp * r2 + 1.0 / 362880.0
    sp = sp * r2 - 1.0 / 5040.0
    sp = sp * r2 + 1.0 / 120.0
    sp = sp * r2 - 1.0 / 6.0
    sr = r + r * r2 * sp
    cp = 1.0 / 20922789888000.0
    cp = cp * r2 - 1.0 / 87178291200.0
    cp = cp * r2 + 1.0 / 479001600.0
    cp = cp * r2 - 1.0 / 3628800.0
    cp = cp * r2 + 1.0 / 40320.0
    cp = cp * r2 - 1.0 / 720.0
    cp = cp * r2 + 1.0 / 24.0
    cp = cp * r2 - 0.5
    cr = 1.0 + r2 * cp
    q = k - 4.0 * math.floor(0.25 * k)   # quadrant 0..3
    odd = q == 1.0 or q == 3.0
    s = cr if odd else sr
    c = sr if odd else cr
    return (s if q < 2.0 else -s), (c if (q == 0.0 or q == 3.0) else -c)


# ---- the length laws: codes, lawp, the one switch on a code ------------------------

#: Law codes of the compiled kernels: L~ = exp(-c~ p), L~ = 1 + L~' p, the hold, and a
#: tabulated shape L~ = exp(-ln(R) h(p / tau_r)).
LAW_EXPONENTIAL = 0
LAW_UNIFORM = 1
LAW_HOLD = 2
LAW_TABLE = 3
#: The hold's code, the flags and small counts as numpy scalars, for the constant arguments
#: of one kernel's call to another: numba types a Python int or bool constant as a literal
#: and compiles the callee once more for it (a full DOP853 compile, for some), while a numpy
#: scalar has the plain type (int64, bool) the other calls pass. Same code, same results.
TYPED_HOLD = np.int64(LAW_HOLD)
TYPED_FALSE = np.bool_(False)
TYPED_TRUE = np.bool_(True)
TYPED_ZERO, TYPED_ONE = np.int64(0), np.int64(1)
#: Indices of the law-parameter array ``lawp`` (see the module docstring).
P_C, P_SLOPE, P_RAMP_START, P_RAMP = 0, 1, 2, 3
#: Length of ``lawp`` (of a built-in law; a table's is longer).
N_LAW_PARAMS = 4
#: A table's entries after those: tau_r, ln R, the pieces N, then N + 1 knots and N x 6
#: coefficients.
P_TAB_TAU, P_TAB_LOGR, P_TAB_N, P_TAB_KNOTS = 4, 5, 6, 7
#: The built-in laws' codes (their ``lawp`` is :data:`N_LAW_PARAMS` long).
BUILTIN_CODES = (LAW_EXPONENTIAL, LAW_UNIFORM)


# uniform_slope compiled into the kernels that call it (lawp_of): the one formula
register_jitable(uniform_slope)


def fill_law_params(c: float, ratio: float, stop_ramp: float, out: np.ndarray) -> None:
    """The entries of ``lawp`` that depend on the row, into ``out``: the one implementation,
    run as Python by :meth:`tetherdyn.maps.lawcodes.KernelLaw.params` and compiled
    (:data:`lawp_of`) per sample by the dispersion kernels (:mod:`tetherdyn.numerics.planar`).

    Parameters
    ----------
    c
        Reel rate c~ (nondimensional, > 0).
    ratio
        R = L_i / L_f (> 1).
    stop_ramp
        Duration of the smooth stop (nondimensional).
    out
        The array to fill: c~, the uniform law's slope, the ramp's start, its duration;
        a shaped law's (``LAW_TABLE``: a table or a registered law, longer than
        :data:`N_LAW_PARAMS`) also its tau_r and ln R; its shape (a shape h(s) does not
        depend on c~ or R) is left as it is.

    Returns
    -------
    None

    Examples
    --------
    >>> import numpy as np
    >>> p, q = np.empty(4), np.empty(4)
    >>> fill_law_params(0.5, float(np.exp(1.0)), 0.0, p)
    >>> [round(float(v), 6) for v in p]
    [0.5, -0.31606, 2.0, 0.0]
    >>> lawp_of(0.5, float(np.exp(1.0)), 0.0, q)  # compiled: the same numbers
    >>> bool((p == q).all())
    True
    """
    tau_r = math.log(ratio) / c
    out[P_C] = c
    out[P_SLOPE] = uniform_slope(ratio, tau_r)
    out[P_RAMP_START] = tau_r - 0.5 * stop_ramp
    out[P_RAMP] = stop_ramp
    if out.size > P_TAB_LOGR:  # a shaped law: its shape's time and length scales
        out[P_TAB_TAU] = tau_r
        out[P_TAB_LOGR] = math.log(ratio)


#: :func:`fill_law_params` compiled, for the kernels.
lawp_of = nb.njit(cache=True)(fill_law_params)


def law_params(law: int, c: float, ratio: float, stop_ramp: float = 0.0) -> np.ndarray:
    """The ``lawp`` array of the built-in law with code ``law`` (:func:`fill_law_params`;
    a shaped law's comes from :data:`tetherdyn.maps.lawcodes.LAWS`).

    Parameters
    ----------
    law : int
        A built-in law's code, ``LAW_EXPONENTIAL`` or ``LAW_UNIFORM``.
    c, ratio, stop_ramp : float
        c~ (1), R = L_i / L_f (1) and the smooth-stop duration D (nondimensional time).

    Returns
    -------
    numpy.ndarray
        (c~, uniform slope L~', ramp start tau_1, ramp duration D).

    Examples
    --------
    >>> law_params(LAW_EXPONENTIAL, 0.5, 10.0).round(4).tolist()
    [0.5, -0.1954, 4.6052, 0.0]
    """
    if law not in BUILTIN_CODES:
        raise ValueError(f"law code must be one of {sorted(BUILTIN_CODES)} "
                         f"(a shaped law's parameters come from LAWS[name]), got {law!r}")
    out = np.empty(N_LAW_PARAMS)
    fill_law_params(c, ratio, stop_ramp, out)
    return out


_ramp_progress = nb.njit(cache=True, inline="always")(ramp_progress)
_ramp_scale = nb.njit(cache=True, inline="always")(ramp_scale)
_ramp_slope = nb.njit(cache=True, inline="always")(ramp_slope)


@nb.njit(cache=True)
def progress(lawp: np.ndarray, t: float) -> tuple[float, float]:
    """(p, p') of the law's warped time at tau = t (:mod:`tetherdyn.core.laws`, the ramp)."""
    d, t1 = lawp[P_RAMP], lawp[P_RAMP_START]
    if d == 0.0 or t <= t1:
        return t, 1.0
    sig = min((t - t1) / d, 1.0)
    return t1 + d * _ramp_progress(sig), _ramp_scale(sig)


@nb.njit(cache=True)
def table_log(lawp: np.ndarray, p: float) -> tuple[float, float, float]:
    """(y, y', y'') of y = ln L~ = -ln(R) h(p / tau_r) of a table law, derivatives in p."""
    tau, k, n = lawp[P_TAB_TAU], -lawp[P_TAB_LOGR], int(lawp[P_TAB_N])
    s = min(max(p / tau, 0.0), 1.0)
    lo, hi = 0, n  # bisection: knots[lo] <= s < knots[hi] (the last piece holds s = 1)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if lawp[P_TAB_KNOTS + mid] <= s:
            lo = mid
        else:
            hi = mid
    s0 = lawp[P_TAB_KNOTS + lo]
    width = lawp[P_TAB_KNOTS + lo + 1] - s0
    x = (s - s0) / width
    b = P_TAB_KNOTS + n + 1 + 6 * lo
    h = h1 = h2 = 0.0
    for m in range(5, -1, -1):
        h2 = h2 * x + 2.0 * h1
        h1 = h1 * x + h
        h = h * x + lawp[b + m]
    scale = 1.0 / (width * tau)
    return k * h, k * h1 * scale, k * h2 * scale * scale


@nb.njit(cache=True, inline="always")
def is_length_law(law: int) -> bool:
    """Whether ``law`` is the code of a law with a length (exponential, uniform, table)."""
    return law == LAW_EXPONENTIAL or law == LAW_UNIFORM or law == LAW_TABLE


@nb.njit(cache=True)
def check_law_code(law: int) -> None:
    """Raise ValueError("unknown length-law code") unless ``law`` is a length law's code or
    :data:`LAW_HOLD`: what a kernel does once, on entry, before the ``known_*`` functions
    (which give NaN, never another law's formula, for any other code) run in its loops."""
    if not (is_length_law(law) or law == LAW_HOLD):
        raise ValueError("unknown length-law code")


@nb.njit(cache=True)
def check_length_law(law: int) -> None:
    """Raise ValueError("unknown length-law code") unless ``law`` is a length law's code
    (not :data:`LAW_HOLD`, which has no length of its own): the entry check of a kernel
    that evaluates the length or the tension."""
    if not is_length_law(law):
        raise ValueError("unknown length-law code")


@nb.njit(cache=True, inline="always")
def known_length(law: int, lawp: np.ndarray, t: float) -> float:
    """L~ at tau = t of a law whose code the caller has checked (:func:`check_law_code`):
    :func:`length` without its raise (NaN for any other code), for the kernels' loops,
    where a call that can raise, though never taken, makes an evaluation several times
    dearer (module docstring)."""
    p = progress(lawp, t)[0]
    if law == LAW_EXPONENTIAL:
        return math.exp(-lawp[P_C] * p)
    if law == LAW_UNIFORM:
        return 1.0 + lawp[P_SLOPE] * p
    if law == LAW_TABLE:
        return math.exp(table_log(lawp, p)[0])
    return math.nan


@nb.njit(cache=True)
def length(law: int, lawp: np.ndarray, t: float) -> float:
    """L~ at tau = t (:func:`known_length`; an unknown code raises)."""
    check_length_law(law)
    return known_length(law, lawp, t)


@nb.njit(cache=True)
def known_log_rate(law: int, lawp: np.ndarray, t: float) -> float:
    """L~'/L~ at tau = t of a checked code (:func:`known_length`'s rule: NaN otherwise)."""
    if law == LAW_HOLD:
        return 0.0
    p, p1 = progress(lawp, t)
    if law == LAW_EXPONENTIAL:
        return -lawp[P_C] * p1
    if law == LAW_UNIFORM:
        slope = lawp[P_SLOPE]
        return slope * p1 / (1.0 + slope * p)
    if law == LAW_TABLE:
        return table_log(lawp, p)[1] * p1
    return math.nan


@nb.njit(cache=True)
def log_rate(law: int, lawp: np.ndarray, t: float) -> float:
    """L~'/L~ at tau = t (:func:`known_log_rate`; an unknown code raises)."""
    check_law_code(law)
    return known_log_rate(law, lawp, t)


@nb.njit(cache=True)
def known_length_accel(law: int, lawp: np.ndarray, t: float) -> tuple[float, float]:
    """(L~, L~'') at tau = t of a checked code: f(p) and f''(p) p'^2 + f'(p) p''
    (:mod:`tetherdyn.core.laws`; :func:`known_length`'s rule: NaN otherwise)."""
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
    if law == LAW_UNIFORM:
        slope = lawp[P_SLOPE]
        return 1.0 + slope * p, slope * p2
    if law == LAW_TABLE:
        y, y1, y2 = table_log(lawp, p)
        ell = math.exp(y)
        return ell, ell * (y2 + y1 * y1) * p1 * p1 + ell * y1 * p2
    return math.nan, math.nan


@nb.njit(cache=True)
def length_accel(law: int, lawp: np.ndarray, t: float) -> tuple[float, float]:
    """(L~, L~'') at tau = t (:func:`known_length_accel`; an unknown code raises)."""
    check_length_law(law)
    return known_length_accel(law, lawp, t)


#: Gauss-Legendre nodes and weights on [0, 1] for the drift integral int ds / L~(s)^2 over a
#: substep of the stop ramp (8 points: exact to degree 15, so ~1e-16 on a smooth ramp).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
GL_NODES = np.ascontiguousarray(0.5 * (_GL_X + 1.0))
GL_WEIGHTS = np.ascontiguousarray(0.5 * _GL_W)


@nb.njit(cache=True)
def known_drift_factors(law: int, lawp: np.ndarray, tau: float, d: float, ramp: bool
                   ) -> tuple[float, float]:
    """Exact drift over [tau, tau + d] of a checked code: u -> u g, x1 -> x1 + u q - d.
    Returns (g, q) (:func:`known_length`'s rule: NaN for any other code).

    The angular momentum u L~^2 is constant, so g = (L0/L1)^2 and q = L0^2 int ds/L~(s)^2:
    closed forms at a constant rate, Gauss-Legendre on the (smooth) stop ramp, which the
    steps are aligned with (``ramp``: the whole substep lies inside it).
    """
    if law == LAW_HOLD:
        return 1.0, d
    if not is_length_law(law):
        return math.nan, math.nan
    if ramp or law == LAW_TABLE:  # Gauss-Legendre: any smooth L~ (a table's, the ramp)
        if d == 0.0:  # an empty substep (SRKN_6^b's first and last): what the sum gives
            return 1.0, d
        l0 = known_length(law, lawp, tau)
        l1 = known_length(law, lawp, tau + d)
        acc = 0.0
        for k in range(GL_NODES.size):
            lk = known_length(law, lawp, tau + d * GL_NODES[k])
            acc += GL_WEIGHTS[k] / (lk * lk)
        return (l0 / l1) ** 2, d * l0 * l0 * acc
    c = lawp[P_C]
    if law == LAW_EXPONENTIAL:
        z = 2.0 * c * d
        return math.exp(z), (math.expm1(z) / (2.0 * c) if c != 0.0 else d)
    slope = lawp[P_SLOPE]  # the uniform law: the one length law left
    l0 = 1.0 + slope * tau
    l1 = 1.0 + slope * (tau + d)
    ratio = l0 / l1
    return ratio * ratio, d * ratio


@nb.njit(cache=True)
def drift_factors(law: int, lawp: np.ndarray, tau: float, d: float, ramp: bool
                   ) -> tuple[float, float]:
    """Exact drift over [tau, tau + d]: (g, q) of :func:`known_drift_factors`; an unknown
    code raises."""
    check_law_code(law)
    return known_drift_factors(law, lawp, tau, d, ramp)
