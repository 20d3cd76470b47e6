"""One-dimensional searches shared by the design and map layers (plain floats, no I/O)."""

from __future__ import annotations

from collections.abc import Callable


def bisect_edge(good: Callable[[float], bool], inside: float, outside: float,
                tol: float) -> tuple[float, float]:
    """Bisect the edge of a predicate between ``inside`` (``good``) and ``outside`` (not).

    Works in either direction (``outside`` may be below or above ``inside``). Returns the
    last good and the first bad point found, ``tol`` or less apart.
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
