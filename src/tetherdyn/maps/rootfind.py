"""Root finding for the boundaries: a vectorised Illinois regula falsi on many brackets.

Plain numpy on arrays of brackets, each with its own function (one of two, chosen per root):
no maps, files or kernels here.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: Two functions of many points at once: ``f(x) -> (g0(x), g1(x))``.
Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
#: Most regula-falsi iterations before a root is taken as it stands (each gains several
#: digits once close; 60 bisections would already reach 1e-18 of a grid cell).
MAX_ITERATIONS = 60


def _pick(values: tuple[np.ndarray, np.ndarray], use_rate: np.ndarray) -> np.ndarray:
    """Per point, the second function's value where ``use_rate``, else the first's."""
    return np.where(use_rate, values[1], values[0])


def regula_falsi(f: Evaluate, lo: np.ndarray, hi: np.ndarray, f_lo: np.ndarray,
                 f_hi: np.ndarray, use_rate: np.ndarray, tol: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised Illinois regula falsi on brackets with f_lo f_hi < 0.

    Parameters
    ----------
    f : callable
        ``f(x) -> (g0, g1)``: two functions of the points ``x`` (for the boundaries:
        E - 3/2 and the end rate theta').
    lo, hi : numpy.ndarray
        The brackets.
    f_lo, f_hi : numpy.ndarray
        The chosen function at their ends, of opposite signs.
    use_rate : numpy.ndarray of bool
        Per root, whether the function is g1 (else g0).
    tol : float
        Stop once a bracket or the last change is below this (same unit as x).

    Returns
    -------
    tuple of numpy.ndarray
        (root, its last change: how far the iteration still moved it, slope f' there,
        f at the root).

    Examples
    --------
    >>> import numpy as np
    >>> f = lambda x: (x * x - 2.0, x - 1.0)
    >>> lo, hi = np.array([1.0, 0.0]), np.array([2.0, 3.0])
    >>> use_rate = np.array([False, True])  # the roots of x^2 - 2 and of x - 1
    >>> x, *_ = regula_falsi(f, lo, hi, np.array([-1.0, -1.0]), np.array([2.0, 2.0]),
    ...                      use_rate, 1e-12)
    >>> np.round(x, 10).tolist()
    [1.4142135624, 1.0]
    """
    lo, hi, f_lo, f_hi = (np.array(a, dtype=float) for a in (lo, hi, f_lo, f_hi))
    x = 0.5 * (lo + hi)
    fxs = np.full(lo.size, np.nan)
    side = np.zeros(lo.size, np.int8)  # which end stayed last time (Illinois)
    active = np.ones(lo.size, np.bool_)
    prev = np.full(lo.size, np.inf)
    for _ in range(MAX_ITERATIONS):
        k = np.nonzero(active)[0]
        if k.size == 0:
            break
        denom = f_hi[k] - f_lo[k]
        xs = np.where(denom != 0.0, lo[k] - f_lo[k] * (hi[k] - lo[k]) / denom,
                      0.5 * (lo[k] + hi[k]))
        bad = ~((xs > lo[k]) & (xs < hi[k]))
        xs[bad] = 0.5 * (lo[k] + hi[k])[bad]
        fx = _pick(f(xs), use_rate[k])
        left = np.sign(fx) == np.sign(f_lo[k])
        # Illinois: halve the function value of an end that stays twice in a row
        i_l, i_r = k[left], k[~left]
        f_hi[i_l] = np.where(side[i_l] == 1, 0.5 * f_hi[i_l], f_hi[i_l])
        f_lo[i_r] = np.where(side[i_r] == -1, 0.5 * f_lo[i_r], f_lo[i_r])
        lo[i_l], f_lo[i_l], side[i_l] = xs[left], fx[left], 1
        hi[i_r], f_hi[i_r], side[i_r] = xs[~left], fx[~left], -1
        done = (hi[k] - lo[k] <= tol) | (np.abs(xs - prev[k]) <= 0.5 * tol) | (fx == 0.0)
        x[k], prev[k], fxs[k] = xs, xs, fx
        active[k[done]] = False
    slope = (f_hi - f_lo) / np.where(hi > lo, hi - lo, np.inf)
    moved = np.minimum(np.abs(x - prev), hi - lo)
    return x, np.where(np.isfinite(moved), moved, hi - lo), slope, fxs
