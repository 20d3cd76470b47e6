"""Physical quantities at the user-facing edge (pint); SI floats everywhere else.

``parse("300km", "length")`` returns 300000.0 (metres). A value is exactly one of:

- a number (int or float, not bool): taken in the SI unit of its dimension (m, s, kg, rad,
  1/s, N);
- a string: a decimal number, optionally followed by a unit (``"20 km"``, ``"3h"``,
  ``"2e-4 1/s"``).

Anything else is a :class:`TypeError`; a malformed text, a wrong dimension or a non-finite
value is one :class:`ValueError` naming the option or key, the text and what is allowed.
Units are read by pint, but only unit names, ``*``, ``/``, parentheses and small integer
powers reach it: no arithmetic on numbers is ever evaluated (``"1/0"``, ``"2**1024"``).
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Any

#: dimension name -> (SI unit, examples for messages)
DIMENSIONS: dict[str, tuple[str, str]] = {
    "length": ("meter", "'20 km', '500 m'"),
    "time": ("second", "'3h', '90 min', '5400 s'"),
    "mass": ("kilogram", "'500kg', '1e5 kg', '2 t'"),
    "angle": ("radian", "'10deg', '0.2 rad'"),
    "rate": ("radian / second", "'0.01deg/s', '1e-4 rad/s'"),
    "frequency": ("1 / second", "'2e-4 1/s'"),
    "force": ("newton", "'5 N', '0.1 kN'"),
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
    import pint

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
    return text if len(text) <= 40 else text[:37] + "..."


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
    """
    _, examples = DIMENSIONS[dimension]
    allowed = f"a number with a unit of {dimension}, like {examples} (a bare number is SI)"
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
        return float(ureg.Quantity(magnitude, u).to(target).magnitude)
    except ValueError as exc:
        if str(exc).startswith(f"{name}: "):
            raise
        raise bad from None
    except Exception:  # pint's own errors, and anything its parser raises on odd text
        raise bad from None
