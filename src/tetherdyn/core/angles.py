"""Angles as people type them: a number in radians, or with a ``deg`` or ``rad`` suffix.

One parser for every place that reads an angle from text (the command line's angle options
and the A:B:N lists of the 3-D sweeps), so ``12deg`` means the same everywhere.
"""

from __future__ import annotations

import math

#: The suffixes an angle may carry, and the factor to radians.
SUFFIXES = (("deg", math.pi / 180.0), ("rad", 1.0))


def parse_angle(text: str) -> float:
    """The angle in radians that ``text`` names.

    Parameters
    ----------
    text : str
        A finite number in radians, or one followed by ``deg`` or ``rad`` (case and white
        space ignored): ``"0.2"``, ``"12deg"``, ``"0.5 rad"``.

    Returns
    -------
    float
        The angle, rad.

    Raises
    ------
    ValueError
        If ``text`` is not a number with at most one of those suffixes, or is not finite.

    Examples
    --------
    >>> from tetherdyn.core.angles import parse_angle
    >>> parse_angle("180deg") == math.pi, parse_angle(" 0.5 RAD "), parse_angle("-1e-3")
    (True, 0.5, -0.001)
    >>> parse_angle("inf")
    Traceback (most recent call last):
    ...
    ValueError: 'inf' is not a finite angle
    """
    word, scale = str(text).strip().lower(), 1.0
    for suffix, factor in SUFFIXES:
        if word.endswith(suffix):
            word, scale = word[: -len(suffix)].strip(), factor
            break
    try:
        value = float(word)
    except ValueError:
        raise ValueError(f"{text!r} is not an angle (a number in rad, or e.g. 12deg)") from None
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is not a finite angle")
    return value * scale
