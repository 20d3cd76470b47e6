"""Physical quantities at the user-facing edge (pint); SI floats everywhere else.

``parse("300km", "length")`` returns 300000.0 (metres). A value is exactly one of:

- a number (int or float, not bool): taken in the SI unit of its dimension (m, s, kg, rad,
  1/s, N);
- a string: a decimal number, optionally followed by a unit (``"20 km"``, ``"3h"``,
  ``"2e-4 1/s"``);
- a pint quantity (of any registry) with a scalar magnitude, like ``ureg("300 km")``.

The way back: :func:`format_quantity` shows one number with its unit, as a person reads it;
the units of whole results (tables of dotted keys, pint quantities of a result's SI numbers)
are :mod:`.units`.

Anything else is a :class:`TypeError`; a malformed text, a wrong dimension or a non-finite
value is one :class:`ValueError` naming the option or key, the text and what is allowed.
A unit never scales a quantity by a pure number: ``"30000 km percent"``, ``"300 km deg"``
or ``"2 ppm h"`` are refused (only the explicit number scales); an angle unit (``deg``,
``rad``, ``rpm``'s revolution) appears only in an angle or a rate, exactly once.
Units are read by pint, but only unit names, ``*``, ``/``, parentheses and small integer
powers reach it: no arithmetic on numbers is ever evaluated (``"1/0"``, ``"2**1024"``).

**Unit tables of JSON objects**: a table of dotted keys (``"fastest.t_reel": "s"``; list
items without an index; ``"parent.*"`` for every child of ``parent``) gives the unit of each
numeric field of a result.

:func:`unit_map` lists the units of a JSON object's numeric fields (its ``units`` map),
:func:`missing_units` the fields a table forgets, and :func:`to_quantities` turns a result's
SI numbers into pint quantities (for a notebook user, through the same registry that parses
and formats single quantities).
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks

#: dimension name -> (SI unit, examples for messages)
DIMENSIONS: dict[str, tuple[str, str]] = {
    "length": ("meter", "'20 km', '500 m'"),
    "time": ("second", "'3h', '90 min', '5400 s'"),
    "mass": ("kilogram", "'500kg', '1e5 kg', '2 t'"),
    "angle": ("radian", "'10deg', '0.2 rad'"),
    "rate": ("radian / second", "'0.01deg/s', '1e-4 rad/s'"),
    "frequency": ("1 / second", "'2e-4 1/s'"),
    "force": ("newton", "'5 N', '0.1 kN'"),
    "speed": ("meter / second", "'3 m/s', '10 km/h'"),
    "acceleration": ("meter / second ** 2", "'0.05 m/s^2', '0.1 m/s**2'"),
    "damping": ("newton * second / meter", "'0', '50 N s/m', '0.05 kN*s/m'"),
    "linear density": ("kilogram / meter", "'8 g/m', '0.008 kg/m'"),
}

#: The longest text read as a quantity: a number and a unit fit easily in it.
MAX_TEXT = 64
_NUMBER = re.compile(r"\s*([+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*(.*?)\s*",
                     re.ASCII)
#: A unit expression: names, '*', '/', '^' or '**', parentheses, '1' (as in 1/s) and powers
#: of at most two digits, never one power of another.
_UNIT = re.compile(r"[A-Za-z_ \t*/^()0-9.-]*", re.ASCII)
_POWER_CHAIN = re.compile(r"(\*\*|\^)\s*-?[0-9.]+\s*(\*\*|\^)")
_BIG_INT = re.compile(r"[0-9]{3,}")


@lru_cache(maxsize=1)
def registry() -> Any:
    """The package's one pint unit registry (made on first use).

    Returns
    -------
    pint.UnitRegistry

    Examples
    --------
    >>> registry()("3 h").to("s")
    <Quantity(10800, 'second')>
    """
    import pint

    try:  # pint's own cache of its parsed definitions (~0.05 s instead of ~0.4 s a start)
        return pint.UnitRegistry(cache_folder=":auto:")
    except OSError:  # no writable cache folder: parse them every time
        return pint.UnitRegistry()


def _kind(value: Any) -> str:
    """A value's type in the words of a TOML file."""
    import datetime

    for t, word in ((bool, "boolean"), (list, "array"), (tuple, "array"), (dict, "table"),
                    (datetime.datetime, "datetime"), (datetime.date, "date"),
                    (datetime.time, "time")):
        if isinstance(value, t):
            return word
    return type(value).__name__


def _show(value: Any) -> str:
    text = repr(value)
    return _checks.shorten(text)


def parse(text: Any, dimension: str, name: str = "value") -> float:
    """Parse ``text`` as a quantity of ``dimension`` and return its SI magnitude.

    Parameters
    ----------
    text
        A number (SI) or a string ``"<number> [unit]"``.
    dimension
        A key of :data:`DIMENSIONS`.
    name
        The option or key, for messages.

    Returns
    -------
    float
        The magnitude in the SI unit of ``dimension`` (see :data:`DIMENSIONS`).

    Examples
    --------
    >>> parse("300 km", "length")
    300000.0
    >>> parse(registry()("2 h"), "time")
    7200.0
    >>> parse(12, "angle")
    12.0
    """
    _, examples = DIMENSIONS[dimension]
    allowed = f"a number with a unit of {dimension}, like {examples} (a bare number is SI)"
    if _is_quantity(text):
        return _parse_quantity(text, dimension, name, allowed)
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        try:
            value = float(text)
        except OverflowError:
            raise ValueError(f"{name}: {_show(text)} is too large for a {dimension}") from None
    elif isinstance(text, str):
        value = _parse_text(text, dimension, name, allowed)
    else:
        raise TypeError(f"{name} must be a number (SI) or a string with a unit, like "
                        f"{examples}; got {_kind(text)} {_show(text)}")
    if not math.isfinite(value):
        raise ValueError(f"{name}: {_show(text)} is not a finite {dimension}; give {allowed}")
    return value


def _is_quantity(value: Any) -> bool:
    """Whether ``value`` is a pint quantity (of any registry)."""
    import sys

    pint = sys.modules.get("pint")  # a quantity exists only once pint was imported
    return pint is not None and isinstance(value, pint.Quantity)


def _parse_quantity(q: Any, dimension: str, name: str, allowed: str) -> float:
    """The SI magnitude of a pint quantity, through this module's registry (so that a
    quantity of the user's own registry works too)."""
    mag = q.magnitude
    if isinstance(mag, bool) or not isinstance(mag, (int, float)):
        try:
            mag = mag.item()  # a NumPy scalar or 0-d array
        except (AttributeError, ValueError):
            raise TypeError(f"{name} must be one number with a unit, got the quantity "
                            f"{_show(q)}") from None
    if not math.isfinite(float(mag)):
        raise ValueError(f"{name}: {_show(q)} is not a finite {dimension}; give {allowed}")
    ureg = registry()
    si, _ = DIMENSIONS[dimension]
    u = ureg.parse_units(str(q.units))
    if u.dimensionless and dimension != "angle" and not ureg.Unit(si).dimensionless:
        raise ValueError(f"{name}: {_show(q)} is an angle or a pure number, not a "
                         f"{dimension}; give {allowed}")
    if u.dimensionality != ureg.Unit(si).dimensionality:
        raise ValueError(f"{name}: {_show(q)} has dimension {u.dimensionality}, not "
                         f"{dimension}; give {allowed}")
    _check_factors(u, dimension, name, _show(q), allowed)
    return float(ureg.Quantity(float(mag), u).to(si).magnitude)


#: The dimensions whose unit holds an angle (pint counts radians as pure numbers).
ANGULAR = ("angle", "rate")


def _check_factors(u: Any, dimension: str, name: str, shown: str, allowed: str) -> None:
    """Refuse a unit with a factor that scales by a pure number: a dimensionless unit
    (``percent``, ``ppm``, ``count``) anywhere, an angle unit outside an angle or a rate, or
    more than one angle unit (``deg/rad``) in one; only the explicit number scales.

    Examples
    --------
    >>> ureg = registry()
    >>> _check_factors(ureg.parse_units("deg/s"), "rate", "--omega0", "'1 deg/s'", "...")
    >>> _check_factors(ureg.parse_units("km percent"), "length", "--altitude",
    ...                "'1 km percent'", "a length")
    Traceback (most recent call last):
    ...
    ValueError: --altitude: '1 km percent' scales the length by the pure number 'percent'; \
give a length, with one unit of length and no pure-number factor (percent, ppm, ...)
    """
    ureg = registry()
    angles = []
    for factor, power in u._units.items():
        _, root = ureg.get_root_units(factor)
        if "radian" in root._units:
            angles.append((factor, power * root._units["radian"]))
        elif ureg.Unit(factor).dimensionless:
            raise ValueError(f"{name}: {shown} scales the {dimension} by the pure number "
                             f"{factor!r}; give {allowed}, with one unit of {dimension} and "
                             "no pure-number factor (percent, ppm, ...)")
    if not angles:
        return
    if dimension not in ANGULAR:
        raise ValueError(f"{name}: {shown} scales the {dimension} by the angle "
                         f"{angles[0][0]!r}; give {allowed}, with no angle unit in it")
    if len(angles) > 1 or angles[0][1] != 1:
        raise ValueError(f"{name}: {shown} scales the {dimension} by a ratio or power of "
                         f"angles; give {allowed}, with one angle unit (deg or rad) once")


def _parse_text(text: str, dimension: str, name: str, allowed: str) -> float:
    si, _ = DIMENSIONS[dimension]
    bad = ValueError(f"{name}: cannot read {_show(text)} as a {dimension}; give {allowed}")
    m = _NUMBER.fullmatch(text) if len(text) <= MAX_TEXT else None
    if m is None:
        raise bad
    magnitude, unit = float(m.group(1)), m.group(2)
    if not math.isfinite(magnitude):
        raise ValueError(f"{name}: {_show(text)} is not a finite {dimension}; give {allowed}")
    if not unit:
        return magnitude
    if (not _UNIT.fullmatch(unit) or _POWER_CHAIN.search(unit) or _BIG_INT.search(unit)
            or not re.search(r"[A-Za-z]", unit)):
        raise bad
    ureg = registry()
    try:
        u = ureg.parse_units(unit)
        target = ureg.Unit(si)
        if u.dimensionless and dimension != "angle":
            raise ValueError(f"{name}: {_show(text)} is an angle or a pure number, not a "
                             f"{dimension}; give {allowed}")
        if u.dimensionality != target.dimensionality:
            raise ValueError(f"{name}: {_show(text)} has dimension {u.dimensionality}, not "
                             f"{dimension}; give {allowed}")
        _check_factors(u, dimension, name, _show(text), allowed)
        return float(ureg.Quantity(magnitude, u).to(target).magnitude)
    except ValueError as exc:
        if str(exc).startswith(f"{name}: "):
            raise
        raise bad from None
    except Exception:  # pint's own errors, and anything its parser raises on odd text
        raise bad from None


#: Significant figures shown in text tables and reports (JSON keeps full precision).
TABLE_DIGITS = 4
#: Numbers in [1e-4, 1e6) are written plainly; beyond, as mantissa e exponent.
PLAIN_MAX = 1e6
#: Units shown beside the SI one for readers: an angle also in degrees, a long time in
#: minutes or hours.
_ALSO: dict[str, tuple[tuple[float, str], ...]] = {
    "radian": ((0.0, "degree"),),
    "radian / second": ((0.0, "degree / second"),),
    "second": ((3600.0 * 2, "hour"), (120.0, "minute")),
    "meter": ((1000.0, "kilometer"),),
}


def _unit_text(unit: Any) -> str:
    text = f"{unit:~P}".replace(" ", "")
    return re.sub(r"\bdeg\b", "°", text)


def format_quantity(value: Any, unit: str, digits: int = TABLE_DIGITS) -> str:
    """One number with its unit, as a person reads it, formatted by pint.

    Parameters
    ----------
    value
        A number (in ``unit``), ``None`` (shown as an em dash) or a bool (yes/no).
    unit
        A pint unit expression, ``""`` or ``"1"`` for a pure number.
    digits
        Significant figures.

    Returns
    -------
    str
        The number, its unit (pint's short form) and, for angles and long times, the same
        in degrees or minutes/hours.

    Examples
    --------
    >>> format_quantity(0.12409, "rad")
    '0.1241 rad (7.11°)'
    >>> format_quantity(5430.0, "s")
    '5430 s (90.5 min)'
    >>> format_quantity(12, "deg")
    '12°'
    >>> format_quantity(3.4912, "N")
    '3.491 N'
    >>> format_quantity(1.15691e-3, "rad/s")
    '0.001157 rad/s (0.0663°/s)'
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return str(value)
    v = float(value)
    text = _number(v, digits)
    if unit in ("", "1", "dimensionless"):
        return text
    ureg = registry()
    q = ureg.Quantity(v, ureg.parse_units(unit))
    shown = _unit_text(q.units)
    out = f"{text}{'' if shown.startswith('°') else ' '}{shown}"
    for base, others in _ALSO.items():
        try:
            si = abs(q.to(base).magnitude)
        except Exception:  # pint: not this dimension
            continue
        if not (math.isfinite(si) and _same_kind(q, base)):
            continue
        for threshold, other in others:
            if si >= threshold and str(q.units) != other:
                o = q.to(other)
                sep = "" if "degree" in other else " "
                out += f" ({_number(o.magnitude, 3)}{sep}{_unit_text(o.units)})"
                break
        break
    return out


def _same_kind(q: Any, base: str) -> bool:
    """Whether ``q`` is measured in ``base``'s kind (pint counts radians as pure numbers)."""
    angle = "radian" in base
    return ("radian" in str(q.units) or "degree" in str(q.units)) == angle and \
        q.dimensionality == registry().Unit(base).dimensionality


def _number(v: float, digits: int) -> str:
    """``digits`` significant figures, no trailing zeros (an input of 0.2 stays 0.2), plain
    notation in [1e-4, :data:`PLAIN_MAX`)."""
    if not math.isfinite(v):
        return str(v)
    if v == 0:
        return "0"
    text = f"{v:.{digits}g}"
    if "e" in text:
        mant, exp = text.split("e")
        e = int(exp)
        if -4 <= e and abs(v) < PLAIN_MAX:
            text = f"{v:.{max(digits - 1 - e, 0)}f}"
        else:
            return f"{mant}e{e}"
    return text


# ---- unit tables of JSON objects -----------------------------------------------------
def _leaves(obj: Any, prefix: str = ""):
    """(dotted key, value) of every leaf of nested dicts and lists (lists add no index)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, f"{prefix}{k}.")
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from _leaves(v, prefix)
    else:
        yield prefix[:-1], obj


def _numeric(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _unit_of(key: str, table: dict[str, str]) -> str | None:
    """``table``'s unit for a dotted key, or for its parent's ``*`` (any child key)."""
    if key in table:
        return table[key]
    parent = key.rpartition(".")[0]
    return table.get(f"{parent}.*") if parent else None


def unit_map(obj: Any, table: dict[str, str]) -> dict[str, str]:
    """The ``units`` map of a JSON object: dotted key -> pint unit string of each numeric
    leaf found in ``table`` (``"1"`` for a pure number; list items share their key; a
    ``"parent.*"`` entry covers every child of ``parent``).

    Parameters
    ----------
    obj : dict or list
        The JSON object.
    table : dict
        Dotted key -> pint unit string.

    Returns
    -------
    dict
        Dotted key -> unit, for the numeric leaves (and nulls) ``table`` knows.

    Examples
    --------
    >>> unit_map({"t_reel": 5.0, "bands": [{"c_tilde_low": 0.1}], "go": True},
    ...          {"t_reel": "s", "bands.c_tilde_low": "1"})
    {'t_reel': 's', 'bands.c_tilde_low': '1'}
    """
    out: dict[str, str] = {}
    for key, value in _leaves(obj):
        unit = _unit_of(key, table)
        if (_numeric(value) or value is None) and unit is not None:
            out[key] = unit
    return out


def missing_units(obj: Any, table: dict[str, str]) -> list[str]:
    """Dotted keys of the numeric leaves of ``obj`` that ``table`` gives no unit.

    Parameters
    ----------
    obj : dict or list
        The JSON object.
    table : dict
        Dotted key -> pint unit string.

    Returns
    -------
    list of str
        The keys without a unit, sorted.

    Examples
    --------
    >>> missing_units({"t_reel": 1.0, "n": 3, "law": "uniform"}, {"t_reel": "s"})
    ['n']
    """
    return sorted({k for k, v in _leaves(obj) if _numeric(v) and _unit_of(k, table) is None})


def to_quantities(obj: Any, table: dict[str, str], prefix: str = "") -> Any:
    """``obj`` (nested dicts and lists of SI numbers) with every number whose dotted key is
    in ``table`` made a pint quantity of that unit; other values as they are.

    Parameters
    ----------
    obj : dict, list or number
        SI values.
    table : dict
        Dotted key -> pint unit string.
    prefix : str
        The dotted key of ``obj`` itself (with a trailing dot), for recursion.

    Returns
    -------
    dict, list or value
        ``obj`` with quantities.

    Examples
    --------
    >>> q = to_quantities({"t_reel": 5400.0, "state": "oscillating", "starts": 35},
    ...                   {"t_reel": "s", "starts": "1"})
    >>> q["t_reel"].to("min"), q["state"], q["starts"]  # a count stays an int
    (<Quantity(90.0, 'minute')>, 'oscillating', 35)
    """
    if isinstance(obj, dict):
        return {k: to_quantities(v, table, f"{prefix}{k}.") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_quantities(v, table, prefix) for v in obj)
    unit = _unit_of(prefix[:-1], table)
    if isinstance(obj, (int, np.integer)) and not isinstance(obj, bool) and unit == "1":
        return int(obj)  # a count (evaluations, starts, nfev): a number, not a quantity
    if _numeric(obj) and unit is not None:
        return registry().Quantity(float(obj), unit)
    return obj
