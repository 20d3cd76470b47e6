"""Swept values read from text: ``A:B:N`` (a grid), ``a,b,c`` (a list) or one number.

The text of the ``sweep`` command's ``--ratio`` and ``--omega0`` (and of a configuration
file's entries); the values are checked with :mod:`tetherdyn.core.checks` and counted
against :data:`~tetherdyn.core.limits.MAX_SWEEP_VALUES`, one map each.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np

from .checks import finite, grid, shorten
from .limits import MAX_SWEEP_VALUES

#: The N of ``A:B:N``: plain digits (no sign, point or exponent); too many is refused by
#: the cap of :func:`~tetherdyn.core.checks.grid`.
N_DIGITS = r"[0-9]{1,20}"


def _number(text: str) -> float:
    """One number (any finite float)."""
    return float(text)


def sweep_values(name: str, text: str, value: Callable[[str], float] = _number,
                 what: str = "a number") -> float | list[float] | np.ndarray:
    """The values of a swept parameter from text: ``A:B:N`` (N points from A to B
    inclusive), ``a,b,c`` (a list) or one value.

    Parameters
    ----------
    name
        The option or key, for messages (e.g. ``"--ratio"``).
    text
        The text to read.
    value
        Reads one value (A, B or a list item) from its text; raises ValueError if it cannot.
        A plain number by default; :func:`tetherdyn.core.angles.parse_angle` for angles.
    what
        What one value is, for the message when ``value`` refuses it.

    Returns
    -------
    float or list of float or numpy.ndarray
        One value, the listed values, or the ``A:B:N`` grid.

    Raises
    ------
    ValueError
        For a malformed value, N not an integer from 1 to
        :data:`~tetherdyn.core.limits.MAX_SWEEP_VALUES`, or more values than that.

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

    def one(x: str) -> float:
        try:
            v = value(x.strip())
        except ValueError:
            raise ValueError(f"{name}: {x.strip()!r} is not {what} (use A:B:N, a,b,c or one "
                             "value)") from None
        return finite(name, v)

    text = str(text).strip()
    shown = shorten(text)
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{name}: {shown!r} must be A:B:N")
        n_text = parts[2].strip()
        if not re.fullmatch(N_DIGITS, n_text) or int(n_text) < 1:
            raise ValueError(f"{name}: N in {shown!r} must be an integer from 1 to "
                             f"{MAX_SWEEP_VALUES:,}")
        return grid(name, one(parts[0]), one(parts[1]), int(n_text), MAX_SWEEP_VALUES)
    if "," in text:
        items = [x for x in text.split(",") if x.strip()]
        if not items:
            raise ValueError(f"{name}: {shown!r} has no values; give A:B:N, a,b,c or one "
                             "value")
        if len(items) > MAX_SWEEP_VALUES:
            raise ValueError(f"{name}: {len(items):,} values, more than "
                             f"{MAX_SWEEP_VALUES:,} (one map each)")
        return [one(x) for x in items]
    return one(text)
