"""One-dimensional searches shared by the design and map layers (plain floats, no I/O)."""

from __future__ import annotations

from collections.abc import Callable


def bisect_edge(good: Callable[[float], bool], inside: float, outside: float,
                tol: float) -> tuple[float, float]:
    """Bisect the edge of a predicate between ``inside`` (``good``) and ``outside`` (not).

    Works in either direction (``outside`` may be below or above ``inside``). Returns the
    last good and the first bad point found, ``tol`` or less apart.

    Parameters
    ----------
    good : callable
        ``good(x) -> bool``, True at ``inside``, False at ``outside``.
    inside, outside : float
        A good and a bad point (the caller's unit).
    tol : float
        Width of the final bracket, same unit (> 0).

    Returns
    -------
    last_good, first_bad : float
        The final bracket.

    Examples
    --------
    >>> from tetherdyn.core.search import bisect_edge
    >>> lo, hi = bisect_edge(lambda x: x * x < 2.0, 0.0, 2.0, 1e-9)
    >>> round(lo, 8), hi - lo <= 1e-9
    (1.41421356, True)
    """
    while abs(outside - inside) > tol:
        mid = 0.5 * (inside + outside)
        if mid in (inside, outside):  # below the floating-point spacing
            break
        if good(mid):
            inside = mid
        else:
            outside = mid
    return inside, outside
