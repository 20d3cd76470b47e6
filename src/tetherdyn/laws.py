"""Length laws: the prescribed tether length L~(tau) during a reel-in, held afterwards.

A law is a small object with the contract of :class:`LengthLaw`:

- ``duration``: the nondimensional reel-in time tau_r > 0;
- ``length(tau)``, ``rate(tau)``, ``accel(tau)``: L~, L~' and L~'' for 0 <= tau <= tau_r
  (vectorised over ``tau``), with L~(0) = 1 and L~(tau_r) = 1 / R;
- ``name``: a short identifier recorded in results.

After ``duration`` the integrator holds the length at 1/R with zero rate and acceleration;
laws never have to handle tau > tau_r. A user adds a law by subclassing :class:`LengthLaw`
(or writing any object with the same attributes); the integrator needs nothing else.

Built in:

- :class:`ExponentialLaw`, the note's eq. (3): L~ = exp(-c~ tau), tau_r = ln(R) / c~;
- :class:`UniformLaw`: constant L~' between the same end lengths in the same duration, so
  that the two can be compared manoeuvre for manoeuvre.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _checks

LAW_NAMES = ("exponential", "uniform")


class LengthLaw:
    """Base class of a length law; see the module docstring for the contract."""

    name = "custom"

    def __init__(self, c: float, ratio: float) -> None:
        self.c, self.ratio, self.duration = _checks.reel_in(c, ratio)

    def length(self, tau: ArrayLike) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def rate(self, tau: ArrayLike) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def accel(self, tau: ArrayLike) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def log_rate(self, tau: ArrayLike) -> np.ndarray:
        """L~'/L~, the coefficient that enters the angular equation."""
        return self.rate(tau) / self.length(tau)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(c={self.c!r}, ratio={self.ratio!r})"


class ExponentialLaw(LengthLaw):
    """L~ = exp(-c~ tau) (note eq. 3 nondimensionalised); L~' = -c~ L~, L~'' = c~^2 L~."""

    name = "exponential"

    def length(self, tau: ArrayLike) -> np.ndarray:
        return np.exp(-self.c * np.asarray(tau, dtype=float))

    def rate(self, tau: ArrayLike) -> np.ndarray:
        return -self.c * self.length(tau)

    def accel(self, tau: ArrayLike) -> np.ndarray:
        return self.c * self.c * self.length(tau)

    def log_rate(self, tau: ArrayLike) -> np.ndarray:
        return np.full(np.shape(tau), -self.c)


class UniformLaw(LengthLaw):
    """L~ = 1 - (1 - 1/R) tau / tau_r: the same end lengths and duration at a constant rate."""

    name = "uniform"

    def __init__(self, c: float, ratio: float) -> None:
        super().__init__(c, ratio)
        self._slope = -(1.0 - 1.0 / self.ratio) / self.duration if self.duration else 0.0

    def length(self, tau: ArrayLike) -> np.ndarray:
        return 1.0 + self._slope * np.asarray(tau, dtype=float)

    def rate(self, tau: ArrayLike) -> np.ndarray:
        return np.full(np.shape(tau), self._slope)

    def accel(self, tau: ArrayLike) -> np.ndarray:
        return np.zeros(np.shape(tau))


_LAWS: dict[str, type[LengthLaw]] = {"exponential": ExponentialLaw, "uniform": UniformLaw}


def make_law(law: Any, c: float, ratio: float) -> LengthLaw:
    """Build a law from its name, or check and return a :class:`LengthLaw` instance.

    ``c`` and ``ratio`` are ignored when ``law`` is already an instance.
    """
    if isinstance(law, str):
        _checks.choice("law", law, LAW_NAMES)
        return _LAWS[law](c, ratio)
    for attr in ("duration", "length", "rate", "accel", "name"):
        if not hasattr(law, attr):
            raise TypeError(
                f"law must be one of {', '.join(LAW_NAMES)} or an object with the LengthLaw "
                f"contract (missing {attr!r}); got {law!r}"
            )
    if not (math.isfinite(law.duration) and law.duration >= 0.0):
        raise ValueError(f"law.duration must be finite and >= 0, got {law.duration!r}")
    return law
