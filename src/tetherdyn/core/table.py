"""The shape of a tabulated length law: h(s) as quintic pieces, for Python and the kernels.

A table (:mod:`tetherdyn.files.length_table`) gives L(t) from L_0 to L_end over a duration
T. Its unit-free shape is

    s = t / T in [0, 1],    h(s) = ln(L / L_0) / ln(L_end / L_0),  h(0) = 0, h(1) = 1,

and a table law flies it at any c~ and R with tau_r = ln(R) / c~ (as every law):

    ln L~(tau) = -ln(R) h(tau / tau_r).

So the exponential law is h(s) = s exactly, whatever c~ and R, and a mission's own table
(flown at its own R and tau_r = Omega T) is the table itself. Through the data h is the
quintic Hermite interpolant when speed and accel are given (h' = (v/L) T / ln rho and
h'' = (a/L - v^2/L^2) T^2 / ln rho, rho = L_end / L_0: values and two derivatives matched at
every row), else scipy's interpolating spline of degree min(5, rows - 1) with not-a-knot
ends (two rows: h = s, the exponential law). The law is that interpolant as quintic Hermite
pieces between the table's own rows (h, h', h'' matched at each: h is C^2, so L~'' and the
tension are continuous; with speed and accel given it is the interpolant exactly), or, for
a table of more than :data:`MAX_PIECES` rows, between that many uniform knots: the form the
compiled kernels evaluate (:mod:`tetherdyn.numerics.primitives`, the piece found by bisection).
Python evaluates the same pieces (:func:`evaluate`).

A registered law (:func:`tetherdyn.core.laws.register_law`) gives h(s), h'(s) and h''(s) as
a function; :func:`sampled_shape` samples it at uniform knots into the same pieces, so it
is flown exactly as a table is. Quintic Hermite interpolation of a C^6 shape has the error

    h(s) - H(s) = h^(6)(xi) / 6! (s - s_i)^3 (s - s_{i+1})^3,
    abs(h - H) <= max abs(h^(6)) ds^6 / 46080      (46080 = 6! 2^6, the midpoint's weight),

O(ds^6) on pieces of width ds (and O(ds^5) in h', O(ds^4) in h''). The sixth derivative
is not given, so the bound is measured instead: the pieces are doubled from
:data:`FIRST_PIECES` until abs(H - h) at :data:`CHECK_POINTS` of every piece (the midpoint,
where the weight peaks, among them) is at most the tolerance (:data:`SHAPE_TOL` by default).
The flown L~ = exp(-ln(R) h) then has a relative error of abs(ln R) times that (to first
order). The bound is rigorous for a C^6 shape; the measured figure tracks it where h^(6)
varies little across a piece (the tests check both on a law whose h^(6) is known).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tetherdyn._lazy import moved_names

__all__ = [
    "CHECK_POINTS",
    "END_TOL",
    "EXTREME_SAMPLES",
    "FIRST_PIECES",
    "FLAT_TOL",
    "HERMITE5_WEIGHT",
    "LINE",
    "MAX_PIECES",
    "ORDER",
    "RAMP_EXTREME_SAMPLES",
    "REST_RATE",
    "SHAPE_ACCEL_TOL",
    "SHAPE_TOL",
    "Shape",
    "evaluate",
    "flatness",
    "hermite5",
    "sampled_shape",
    "shape_coefficients",
]

#: Names this module used to define, each with the module that now does: they still import
#: from here, with a DeprecationWarning, until 0.2.
MOVED = {"reel_extremes": "tetherdyn.core.laws"}
__getattr__ = moved_names(__name__, MOVED)

#: The most pieces of h(s) on [0, 1] (each a quintic: 6 coefficients); a longer table is
#: resampled on this many uniform pieces.
MAX_PIECES = 2048
#: Coefficients per piece.
ORDER = 6
#: Samples of :func:`tetherdyn.core.laws.reel_extremes` per law: across the whole reel, then
#: across the ramp.
EXTREME_SAMPLES, RAMP_EXTREME_SAMPLES = 1025, 257
#: Relative end rate below which an abrupt stop needs no impulse (a profile at rest there).
REST_RATE = 1e-12

#: A registered shape's first count of uniform pieces (doubled until it is accurate).
FIRST_PIECES = 16
#: The default tolerance on a registered shape's interpolation error, abs(H - h) in h (1).
SHAPE_TOL = 1e-11
#: The tolerance on a registered shape's h'' (1), checked beside ``tol`` on h: the law's
#: L~'' carries h'', and the tension carries L~'' (an h'' off by 1e-8 moves T~ by ~1e-9 at
#: ln R ~ 2); a given h'' that is not the derivative of the given h' never meets it.
SHAPE_ACCEL_TOL = 1e-8
#: Where a registered shape's interpolant is checked in each piece (local x in [0, 1]).
CHECK_POINTS = (0.25, 0.5, 0.75)
#: How far h(0) and h(1) may be from 0 and 1 (the law must start at L_i and reach L_f).
END_TOL = 1e-12
#: How negative the interpolant's slope may be (rounding) before it counts as decreasing.
FLAT_TOL = 1e-9
#: 6! 2^6: the quintic Hermite error bound is max abs(h^(6)) ds^6 / HERMITE5_WEIGHT.
HERMITE5_WEIGHT = 46080.0

Shape = tuple[np.ndarray, np.ndarray]


def shape_coefficients(time: np.ndarray, length: np.ndarray, speed: np.ndarray | None = None,
                       accel: np.ndarray | None = None, max_pieces: int = MAX_PIECES
                       ) -> Shape:
    """The knots 0 = s_0 < ... < s_N = 1 of h(s) and its (N, 6) coefficients in each
    piece's local x = (s - s_i) / (s_{i+1} - s_i) in [0, 1].

    Parameters
    ----------
    time, length : numpy.ndarray
        Strictly increasing times and positive, monotone lengths (any consistent units).
    speed, accel : numpy.ndarray or None
        dL/dt and d2L/dt2 at the rows, in the same units, or None (a spline through L).
    max_pieces : int
        The most pieces: the rows are the knots up to this many, else as many uniform
        knots.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The knots (N + 1) and the coefficients: row i is c0..c5 of h = sum c_k x^k on
        piece i.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 11)
    >>> _, co = shape_coefficients(t, 100.0 * np.exp(-0.2 * t), max_pieces=4)  # exponential
    >>> bool(np.abs(co[:, 2:]).max() < 1e-12), co[:, :2].round(12).tolist()[:2]
    (True, [[0.0, 0.25], [0.25, 0.25]])
    >>> shape_coefficients(t, 100.0 * np.exp(-0.2 * t))[0][:3].tolist()  # the rows
    [0.0, 0.1, 0.2]
    """
    from scipy import interpolate

    tt = np.asarray(time, float) - float(time[0])
    big_t = float(tt[-1])
    s = tt / big_t
    ell = np.asarray(length, float)
    log_rho = math.log(ell[-1] / ell[0])
    h = np.log(ell / ell[0]) / log_rho
    knots = s if s.size <= max_pieces + 1 else np.linspace(0.0, 1.0, max_pieces + 1)
    if speed is not None and accel is not None:
        v, a = np.asarray(speed, float), np.asarray(accel, float)
        h1 = v / ell * big_t / log_rho
        h2 = (a / ell - (v / ell) ** 2) * big_t**2 / log_rho
        if knots is s:
            vals = [h, h1, h2]  # the rows' own values: the Hermite interpolant exactly
        else:
            f = interpolate.BPoly.from_derivatives(s, np.column_stack([h, h1, h2]))
            vals = [f(knots), f.derivative(1)(knots), f.derivative(2)(knots)]
    else:
        k = min(5, s.size - 1)
        f = interpolate.make_interp_spline(s, h, k=k)
        vals = [f(knots), f.derivative(1)(knots),
                f.derivative(2)(knots) if k >= 2 else np.zeros(knots.size)]
    dx = np.diff(knots)
    p, v, a = (np.array(x, float) for x in vals)
    p[0], p[-1] = 0.0, 1.0
    return knots, hermite5(p[:-1], v[:-1] * dx, a[:-1] * dx * dx, p[1:], v[1:] * dx,
                           a[1:] * dx * dx)


def hermite5(p0: ArrayLike, v0: ArrayLike, a0: ArrayLike, p1: ArrayLike, v1: ArrayLike,
             a1: ArrayLike) -> np.ndarray:
    """Coefficients (..., 6) of the quintic on [0, 1] with value, slope and curvature
    (p0, v0, a0) at 0 and (p1, v1, a1) at 1.

    >>> hermite5(0.0, 1.0, 0.0, 1.0, 1.0, 0.0).round(12).tolist()  # the line x
    [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    """
    p0, v0, a0, p1, v1, a1 = (np.asarray(x, float) for x in (p0, v0, a0, p1, v1, a1))
    d = p1 - p0
    return np.stack([p0, v0, 0.5 * a0,
                     10.0 * d - 6.0 * v0 - 4.0 * v1 - 0.5 * (3.0 * a0 - a1),
                     -15.0 * d + 8.0 * v0 + 7.0 * v1 + 0.5 * (3.0 * a0 - 2.0 * a1),
                     6.0 * d - 3.0 * v0 - 3.0 * v1 - 0.5 * (a0 - a1)], axis=-1)


#: The shape h = s (the exponential law), one piece.
LINE: Shape = (np.array([0.0, 1.0]), hermite5([0.0], [1.0], [0.0], [1.0], [1.0], [0.0]))


def evaluate(shape: Shape, s: ArrayLike) -> tuple[np.ndarray, ...]:
    """(h, h', h'', h''') in s (derivatives per unit s) at ``s``, clipped to [0, 1].

    >>> [float(x) for x in evaluate(LINE, 0.25)]
    [0.25, 1.0, 0.0, 0.0]
    """
    knots, coef = shape
    n = coef.shape[0]
    ss = np.clip(np.asarray(s, float), 0.0, 1.0)
    i = np.clip(np.searchsorted(knots, ss, side="right") - 1, 0, n - 1)
    width = knots[i + 1] - knots[i]
    x = (ss - knots[i]) / width
    c = coef[i]
    out = []
    for order in range(4):
        acc = np.zeros(np.shape(x))
        for k in range(ORDER - 1, order - 1, -1):
            acc = acc * x + c[..., k] * (math.factorial(k) / math.factorial(k - order))
        out.append(acc / width**order)
    return tuple(out)


def flatness(shape: Shape) -> float:
    """The most negative slope h'(s), 16 points per piece (>= 0 for a monotone shape).

    >>> flatness(LINE)
    1.0
    """
    knots = shape[0]
    s = (knots[:-1, None] + np.diff(knots)[:, None] * np.linspace(0.0, 1.0, 17)).ravel()
    return float(np.min(evaluate(shape, s)[1]))



def _call_shape(fn: Callable[[np.ndarray], Any], s: np.ndarray) -> np.ndarray:
    """(3, n) array of h, h', h'' from ``fn(s)``, checked finite."""
    try:
        out = fn(s)
    except Exception as exc:  # the user's function: its own error, said as bad input
        raise ValueError(f"the shape function raised {type(exc).__name__}: {exc}") from None
    try:
        if any(np.iscomplexobj(v) for v in out):
            raise TypeError("complex values")
        vals = np.array([np.broadcast_to(np.asarray(v, dtype=float), s.shape)
                         for v in out])
    except (TypeError, ValueError) as exc:
        raise ValueError("the shape function must return (h, h', h'') for an array of s, "
                         f"each a real float or an array of its shape ({exc})") from None
    if vals.shape != (3, s.size):
        raise ValueError("the shape function must return three values (h, h', h''), got "
                         f"{vals.shape[0]}")
    bad = ~np.isfinite(vals).all(axis=0)
    if bad.any():
        raise ValueError(f"the shape is not finite at s = {float(s[bad][0]):.6g} (h, h', h'' "
                         "must be finite on [0, 1])")
    return vals


def sampled_shape(fn: Callable[[np.ndarray], Any], tol: float = SHAPE_TOL,
                  max_pieces: int = MAX_PIECES,
                  accel_tol: float = SHAPE_ACCEL_TOL) -> tuple[Shape, float]:
    """The quintic pieces of an analytic shape, and their measured interpolation error.

    Parameters
    ----------
    fn : callable
        ``fn(s) -> (h, h', h'')`` for an array ``s`` in [0, 1] (derivatives per unit s),
        with h(0) = 0, h(1) = 1 and h' >= 0.
    tol : float
        The largest abs(H - h) allowed at :data:`CHECK_POINTS` of every piece (1).
    max_pieces : int
        The most uniform pieces tried (doubling from :data:`FIRST_PIECES`).
    accel_tol : float
        The largest abs(H'' - h'') allowed at the same points (1;
        :data:`SHAPE_ACCEL_TOL`): a given h'' inconsistent with h never meets it.

    Returns
    -------
    (Shape, float)
        The knots and coefficients (as :func:`shape_coefficients`) and the largest
        abs(H - h) measured at the check points (1).

    Raises
    ------
    ValueError
        A non-finite value, h(0) != 0 or h(1) != 1 (to :data:`END_TOL`), a decreasing h, or
        an error above ``tol`` at ``max_pieces`` pieces (a shape that is not smooth).

    Examples
    --------
    >>> import numpy as np
    >>> shape, err = sampled_shape(lambda s: (s * s, 2 * s, 2.0))  # a quadratic: exact
    >>> shape[1].shape, err < 1e-15
    ((16, 6), True)
    """
    ends = _call_shape(fn, np.array([0.0, 1.0]))[0]
    if abs(ends[0]) > END_TOL or abs(ends[1] - 1.0) > END_TOL:
        raise ValueError(f"the shape must start at h(0) = 0 and reach h(1) = 1 (the law goes "
                         f"from L_i to L_f = L_i / R, to {END_TOL:g}), got h(0) = "
                         f"{float(ends[0])!r}, h(1) = {float(ends[1])!r}")
    x = np.asarray(CHECK_POINTS)
    n = FIRST_PIECES
    while True:
        knots = np.linspace(0.0, 1.0, n + 1)
        h, h1, h2 = _call_shape(fn, knots)
        s = (knots[:-1, None] + x / n).ravel()
        exact = _call_shape(fn, s)
        if min(h1.min(), exact[1].min()) < -END_TOL:
            raise ValueError("the shape must not decrease (h'(s) >= 0: the tether only "
                             "shortens, or only lengthens)")
        dx = 1.0 / n
        h[0], h[-1] = 0.0, 1.0
        coef = hermite5(h[:-1], h1[:-1] * dx, h2[:-1] * dx * dx, h[1:], h1[1:] * dx,
                        h2[1:] * dx * dx)
        fit = evaluate((knots, coef), s)
        err = float(np.max(np.abs(fit[0] - exact[0])))
        err_accel = float(np.max(np.abs(fit[2] - exact[2])))
        if err <= tol and err_accel <= accel_tol:
            if flatness((knots, coef)) < -FLAT_TOL:
                raise ValueError("the shape's interpolant decreases between its knots; "
                                 "h must not decrease")
            return (knots, coef), err
        if 2 * n > max_pieces:
            if err <= tol:  # h is matched, its given h'' is not: not h's second derivative
                raise ValueError(
                    f"the shape's h'' does not match its h and h': their quintic "
                    f"interpolant on {n} pieces has h'' off by {err_accel:.3g} (more than "
                    f"{accel_tol:.3g}); give h' and h'' as the derivatives of h")
            raise ValueError(f"the shape is not smooth enough: its quintic interpolant on "
                             f"{n} pieces is off by {err:.3g} (more than {tol:.3g}); h must "
                             "have continuous derivatives up to the sixth")
        n *= 2
