"""Swept values read from text: ``A:B:N`` (a grid), ``a,b,c`` (a list) or one number.

The text of the ``sweep`` command's ``--ratio`` and ``--omega0`` (and of a configuration
file's entries); the values are checked with :mod:`tetherdyn.core.checks` and counted
against :data:`~tetherdyn.core.limits.MAX_SWEEP_VALUES`, one map each.
"""

from __future__ import annotations

import numpy as np

from .checks import finite, grid, shorten
from .limits import MAX_SWEEP_VALUES


def sweep_values(name: str, text: str) -> float | list[float] | np.ndarray:
    """The values of a swept parameter from text: ``A:B:N`` (N points from A to B
    inclusive), ``a,b,c`` (a list) or one number.

    Parameters
    ----------
    name
        The option or key, for messages (e.g. ``"--ratio"``).
    text
        The text to read.

    Returns
    -------
    float or list of float or numpy.ndarray
        One number, the listed numbers, or the ``A:B:N`` grid.

    Examples
    --------
    >>> from tetherdyn.core.sweep_text import sweep_values
    >>> sweep_values("--ratio", "5:10:3").tolist(), sweep_values("--ratio", "2, 4")
    ([5.0, 7.5, 10.0], [2.0, 4.0])
    >>> sweep_values("--ratio", "5:10")
    Traceback (most recent call last):
    ...
    ValueError: --ratio: '5:10' must be A:B:N
    """

    def number(x: str) -> float:
        try:
            v = float(x)
        except ValueError:
            raise ValueError(f"{name}: {x!r} is not a number (use A:B:N, a,b,c or one "
                             "value)") from None
        return finite(name, v)

    text = str(text).strip()
    shown = shorten(text)
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{name}: {shown!r} must be A:B:N")
        try:
            n = int(parts[2]) if len(parts[2].strip()) <= 20 else None
        except ValueError:
            n = None
        if n is None:
            raise ValueError(f"{name}: N in {shown!r} must be an integer from 1 to "
                             f"{MAX_SWEEP_VALUES:,}")
        return grid(name, number(parts[0]), number(parts[1]), n, MAX_SWEEP_VALUES)
    if "," in text:
        items = [x for x in text.split(",") if x.strip()]
        if not items:
            raise ValueError(f"{name}: {shown!r} has no values; give A:B:N, a,b,c or one "
                             "number")
        if len(items) > MAX_SWEEP_VALUES:
            raise ValueError(f"{name}: {len(items):,} values, more than "
                             f"{MAX_SWEEP_VALUES:,} (one map each)")
        return [number(x) for x in items]
    return number(text)
