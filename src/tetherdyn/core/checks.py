"""Input checks shared by every public entry point (one place, as scipy's ``_ivp/common.py``).

Each check takes ``name``, what the value is (quoted in the message, e.g. ``"hold
(nondimensional duration)"``), then the value as given (any object), and returns the value
as a plain ``float`` (``int``, ``str`` or float64 array where it says so). It raises
:class:`ValueError` (or :class:`TypeError` for a wrong kind of object) with a message that
names the argument, says what was wrong and what is allowed. The CLI prints these messages
as ``error: ...`` lines; the library lets them propagate. The bounds are those of
:mod:`tetherdyn.core.limits`.

**Angles as people type them: a number in radians, or with a ``deg`` or ``rad`` suffix**.

One parser for every place that reads an angle from text (the command line's angle options
and the A:B:N lists of the 3-D sweeps), so ``12deg`` means the same everywhere.

**Swept values read from text: ``A:B:N`` (a grid), ``a,b,c`` (a list) or one number**.

The text of the ``sweep`` command's ``--ratio`` and ``--omega0`` (and of a configuration
file's entries); the values are checked with :mod:`tetherdyn.core.checks` and counted
against :data:`~tetherdyn.core.limits.MAX_SWEEP_VALUES`, one map each.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .limits import (
    MAX_ANGLE,
    MAX_AXIS_POINTS,
    MAX_OMEGA0,
    MAX_RATE,
    MAX_RATIO,
    MAX_SWEEP_VALUES,
    MAX_TAU,
    MIN_RATIO,
)

#: Characters of a bad value quoted in an error message before it is cut with "...".
SHOWN_CHARS = 40
#: Digits of an integer quoted in an error message; a longer one is given by its length.
SHOWN_DIGITS = 24


def shorten(text: str, width: int = SHOWN_CHARS) -> str:
    """``text`` cut to at most ``width`` characters, "..." marking a cut (error messages).

    >>> shorten("x" * 50, 10), shorten("short")
    ('xxxxxxx...', 'short')
    """
    return text if len(text) <= width else text[:width - 3] + "..."


def integer_text(n: int) -> str:
    """An integer for a message: with thousands separators, or its number of digits when
    it is too long to show (never through a float, which overflows past 1e308).

    >>> integer_text(1_000_001), integer_text(10**400)
    ('1,000,001', 'an integer of 401 digits')
    """
    n = int(n)
    if abs(n) < 10**SHOWN_DIGITS:
        return f"{n:,}"
    kind = "a negative integer" if n < 0 else "an integer"
    n = abs(n)
    if n.bit_length() < 10_000:  # str() of an int is capped near 4,300 digits
        return f"{kind} of {len(str(n))} digits"
    return f"{kind} of about {math.floor(n.bit_length() * math.log10(2)) + 1:,} digits"


def finite(name: str, value: Any) -> float:
    """A finite real number (int, float, numpy scalar; not a bool).

    Raises
    ------
    TypeError
        Not a real number (a bool, a string).
    ValueError
        NaN or infinite.

    Examples
    --------
    >>> from tetherdyn.core.checks import finite
    >>> finite("c~", 1)
    1.0
    >>> finite("c~", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: c~ must be a finite number, got nan
    >>> finite("theta0", 10**400)
    Traceback (most recent call last):
    ...
    ValueError: theta0 must be a finite number, got an integer of 401 digits
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        out = float(value)
    except OverflowError:  # an int beyond the floats (> 1.8e308)
        raise ValueError(f"{name} must be a finite number, got "
                         f"{integer_text(value)}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be a finite number, got {out!r}")
    return out


def positive(name: str, value: Any) -> float:
    """A finite number > 0.

    >>> from tetherdyn.core.checks import positive
    >>> positive("rtol", 1e-10)
    1e-10
    >>> positive("rtol", 0.0)
    Traceback (most recent call last):
    ...
    ValueError: rtol must be > 0, got 0.0
    """
    out = finite(name, value)
    if out <= 0.0:
        raise ValueError(f"{name} must be > 0, got {out!r}")
    return out


def nonnegative(name: str, value: Any) -> float:
    """A finite number >= 0.

    >>> from tetherdyn.core.checks import nonnegative
    >>> nonnegative("hold", 0)
    0.0
    """
    out = finite(name, value)
    if out < 0.0:
        raise ValueError(f"{name} must be >= 0, got {out!r}")
    return out


def choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    """One of the names ``allowed`` (a sequence of str), returned as given.

    >>> from tetherdyn.core.checks import choice
    >>> choice("law", "uniform", ("exponential", "uniform"))
    'uniform'
    """
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")
    return value


def finite_array(name: str, values: Any, *, ndim: int = 1) -> np.ndarray:
    """A non-empty float64 array of ``ndim`` dimensions (a scalar is one value when
    ``ndim`` is 1), of finite entries, at most MAX_AXIS_POINTS of them.

    >>> from tetherdyn.core.checks import finite_array
    >>> finite_array("theta0", [0.1, 0.2]).tolist()
    [0.1, 0.2]
    """
    try:
        arr = np.asarray(values, dtype=np.float64)
    except OverflowError:  # an int beyond the floats (> 1.8e308)
        raise ValueError(f"{name} must contain only finite numbers (an integer of it is "
                         "beyond 1.8e308)") from None
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers ({exc})") from None
    if arr.ndim == 0 and ndim == 1:
        arr = arr.reshape(1)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    if arr.size > MAX_AXIS_POINTS:
        raise ValueError(f"{name} must have at most {MAX_AXIS_POINTS:,} values, got "
                         f"{arr.size:,}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers")
    return arr


def bounded(name: str, value: Any, lo: float, hi: float, unit: str = "",
            why: str = "") -> float:
    """A finite number in [lo, hi]; the message gives the range (and its reason).

    Parameters
    ----------
    lo, hi : float
        The closed range allowed, in the value's unit.
    unit, why : str
        The unit and the reason for the range, for the message.

    Examples
    --------
    >>> from tetherdyn.core.checks import bounded
    >>> bounded("eccentricity", 0.1, 0.0, 0.9)
    0.1
    """
    out = finite(name, value)
    if not lo <= out <= hi:
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be between {lo:g}{u} and {hi:g}{u}"
                         f"{' (' + why + ')' if why else ''}, got {out:g}{u}")
    return out


def angle(name: str, value: Any) -> float:
    """An initial angle (rad) within one turn either way (MAX_ANGLE).

    >>> from tetherdyn.core.checks import angle
    >>> angle("theta0 (rad)", 0.5)
    0.5
    """
    return bounded(name, value, -MAX_ANGLE, MAX_ANGLE, "rad",
                   "one turn either way; the dumbbell repeats every pi")


def rate(name: str, value: Any) -> float:
    """An initial rate d theta / d tau (nondimensional, in orbital rates) within
    +-MAX_OMEGA0.

    >>> from tetherdyn.core.checks import rate
    >>> rate("omega0", -0.5)
    -0.5
    """
    return bounded(name, value, -MAX_OMEGA0, MAX_OMEGA0, "",
                   f"|theta'| in orbital rates; {MAX_OMEGA0:g} is far into spinning")


def duration(name: str, value: Any) -> float:
    """A nondimensional duration (in tau) >= 0 and at most MAX_TAU.

    >>> from tetherdyn.core.checks import duration
    >>> duration("hold", 20)
    20.0
    """
    out = nonnegative(name, value)
    if out > MAX_TAU:
        raise ValueError(f"{name} must be at most {MAX_TAU:g} (about "
                         f"{MAX_TAU / (2 * math.pi):.2g} orbits), got {out:g}")
    return out


def finite_results(what: str, values: dict[str, Any]) -> None:
    """Refuse a NaN or infinite result: it is an error, never an answer.

    ``what`` names the computation and ``values`` its named results (scalars or arrays, None
    counting as none) for the message: a ValueError if any entry is NaN or infinite.

    >>> from tetherdyn.core.checks import finite_results
    >>> finite_results("simulate", {"energy": 0.2, "theta": [0.1, 0.2]})
    """
    bad = []
    for key, v in values.items():
        arr = np.asarray(v, dtype=np.float64) if v is not None else np.zeros(0)
        if not np.all(np.isfinite(arr)):
            bad.append(key)
    if bad:
        raise ValueError(f"{what} gave a non-finite result ({', '.join(bad)}): the inputs "
                         "are outside what the integration can resolve; check them against "
                         "the Limits of the user guide (docs/guide/usage.md)")


def reel_in(c: Any, ratio: Any) -> tuple[float, float, float]:
    """Check a reel-in (c~, R) pair and return ``(c, ratio, tau_reel)``.

    ``tau_reel = ln(R) / c~`` must be positive: retrieval has R > 1 and c~ > 0, deployment
    R < 1 and c~ < 0. R = 1 with c~ = 0 is the trivial manoeuvre of zero duration.

    Parameters
    ----------
    c : object
        c~ = c / Omega, nondimensional.
    ratio : object
        R = L_i / L_f.

    Returns
    -------
    c, ratio, tau_reel : float
        The checked pair and tau_r = ln(R) / c~ (nondimensional).

    Examples
    --------
    >>> from tetherdyn.core.checks import reel_in
    >>> c, ratio, tau_r = reel_in(0.3, 10.0)
    >>> round(tau_r, 4)
    7.6753
    """
    c_ = finite("c (nondimensional reel rate c~)", c)
    r_ = finite("ratio (R = L_i / L_f)", ratio)
    if r_ <= 0.0:
        raise ValueError(f"ratio (R = L_i / L_f) must be > 0, got {r_!r}")
    if not MIN_RATIO <= r_ <= MAX_RATIO:
        raise ValueError(f"ratio (R = L_i / L_f) must be between {MIN_RATIO:g} and "
                         f"{MAX_RATIO:g}, got {r_!r}")
    if abs(c_) > MAX_RATE:
        raise ValueError(f"|c~| must be <= {MAX_RATE:g} (a reel-in {MAX_RATE:g} times faster "
                         f"than the orbital rate is outside the model), got {c_!r}")
    if r_ == 1.0 and c_ == 0.0:
        return c_, r_, 0.0
    if c_ == 0.0:
        raise ValueError(
            f"c~ = 0 means no reel-in, which needs ratio R = 1; got R = {r_!r} "
            "(use c~ > 0 with R > 1 for retrieval, c~ < 0 with R < 1 for deployment)"
        )
    tau = math.log(r_) / c_
    if not tau > 0.0:
        raise ValueError(
            f"the sign of c~ ({c_!r}) must match ln R (R = {r_!r}): the reel-in duration "
            f"ln(R)/c~ = {tau!r} must be > 0 (c~ > 0 with R > 1 retrieves, c~ < 0 with "
            "R < 1 deploys)"
        )
    if tau > MAX_TAU:
        raise ValueError(
            f"the reel-in would last tau_r = ln(R)/c~ = {tau:.3g} (about "
            f"{tau / (2 * math.pi):.3g} orbits; c~ = {c_!r}, R = {r_!r}), more than "
            f"{MAX_TAU:g}: reel in faster (|c~| >= {abs(math.log(r_)) / MAX_TAU:.3g})")
    return c_, r_, tau


def points(name: str, n: Any, cap: int = MAX_AXIS_POINTS) -> int:
    """A number of grid points ``n``: an integer (not a bool, not a float) from 1 to
    ``cap``, as an ``int``.

    >>> from tetherdyn.core.checks import points
    >>> points("c~ points", 40)
    40
    >>> points("c", 1_000_001)
    Traceback (most recent call last):
    ...
    ValueError: c points must be at most 1,000,000, got 1,000,001
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise ValueError(f"{name} points must be an integer >= 1, got {shorten(repr(n))}")
    if n < 1:
        raise ValueError(f"{name} points must be an integer >= 1, got {integer_text(n)}")
    if n > cap:
        raise ValueError(f"{name} points must be at most {cap:,}, got {integer_text(n)}")
    return int(n)


def grid(name: str, lo: Any, hi: Any, n: Any, cap: int = MAX_AXIS_POINTS) -> np.ndarray:
    """``numpy.linspace(lo, hi, n)``, endpoints included, after checking the range and that
    ``n`` is at most ``cap`` (before anything is allocated).

    The end points must be finite, lo < hi unless n = 1 (in the grid's unit).

    >>> from tetherdyn.core.checks import grid
    >>> grid("c~", 0.1, 0.3, 3).tolist()
    [0.1, 0.2, 0.3]
    """
    lo_ = finite(f"{name} range start", lo)
    hi_ = finite(f"{name} range end", hi)
    n = points(name, n, cap)
    if hi_ < lo_:
        raise ValueError(f"{name} range is reversed ({lo_!r} > {hi_!r}); give LO <= HI")
    if hi_ == lo_ and n > 1:
        raise ValueError(f"{name} range is empty ({lo_!r} to {hi_!r}) but {n} points asked")
    return np.linspace(lo_, hi_, int(n))


# ---- angles as people type them ------------------------------------------------------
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
    >>> from tetherdyn.core.checks import parse_angle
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


# ---- swept values read from text -----------------------------------------------------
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
        A plain number by default; :func:`tetherdyn.core.checks.parse_angle` for angles.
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
    >>> from tetherdyn.core.checks import sweep_values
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
