"""Physical quantities at the user-facing edge (pint); SI floats everywhere else.

``parse("300km", "length")`` returns 300000.0 (metres). A bare number is taken in the SI unit
of its dimension (m, s, kg, rad, 1/s, N). A wrong dimension, a malformed text or a
non-finite value is one clear :class:`ValueError`.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

#: dimension name -> (SI unit, examples for messages)
DIMENSIONS: dict[str, tuple[str, str]] = {
    "length": ("meter", "300km, 2 km, 500 m"),
    "time": ("second", "3h, 90 min, 5400 s"),
    "mass": ("kilogram", "500kg, 1e5 kg, 2 t"),
    "angle": ("radian", "10deg, 0.2 rad"),
    "rate": ("radian / second", "0.01deg/s, 1e-4 rad/s"),
    "frequency": ("1 / second", "2e-4 1/s"),
    "force": ("newton", "5 N, 0.1 kN"),
}


@lru_cache(maxsize=1)
def registry() -> Any:
    import pint

    return pint.UnitRegistry()


def parse(text: Any, dimension: str, name: str = "value") -> float:
    """Parse ``text`` as a quantity of ``dimension`` and return its SI magnitude."""
    si, examples = DIMENSIONS[dimension]
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        import pint

        ureg = registry()
        try:
            q = ureg.Quantity(str(text).strip())
        except (pint.errors.PintError, ValueError, TypeError, AttributeError,
                SyntaxError) as exc:
            raise ValueError(f"{name}: cannot read {text!r} as a {dimension} "
                             f"(e.g. {examples}): {exc}") from None
        if isinstance(q.magnitude, complex):
            raise ValueError(f"{name}: {text!r} is not a real {dimension}")
        if q.dimensionless and not q.unitless and dimension not in ("angle",):
            raise ValueError(f"{name}: {text!r} is an angle, not a {dimension} "
                             f"(e.g. {examples})")
        if q.unitless:
            value = float(q.magnitude)
        else:
            target = ureg.Unit(si)
            if q.dimensionality != target.dimensionality:
                raise ValueError(f"{name}: {text!r} has dimension {q.dimensionality}, not "
                                 f"{dimension} (e.g. {examples})")
            value = float(q.to(target).magnitude)
    if not math.isfinite(value):
        raise ValueError(f"{name}: {text!r} is not a finite {dimension}")
    return value
