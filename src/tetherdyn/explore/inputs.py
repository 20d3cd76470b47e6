"""The explorer's inputs: what the browser sends, validated like CLI input; start-up.

No web library is imported here: the parsing is usable (and tested) without Panel or Bokeh.
Every value the page sends goes through :func:`live_params` (the live-map controls) or the
scalar parsers :func:`number`, :func:`integer` and :func:`angle`; a bad value raises
ValueError or TypeError with a message the page shows.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core.laws import LAW_NAMES
from tetherdyn.maps.api import CRITERIA
from tetherdyn.mission import units

#: Largest live grid along each axis (1000 x 1000 = 1e6 cells, ~64 MB of working memory).
MAX_LIVE_POINTS = 1000
#: Default live grid: fast enough to redraw well inside a second on two cores.
DEFAULT_POINTS = 200
#: Hold shown after the reel-in of a clicked cell (two orbits), when the criterion needs none.
DEFAULT_TRAJECTORY_HOLD = 4.0 * math.pi


# --------------------------------------------------------------------------- input parsing


def number(name: str, text: Any) -> float:
    """A finite number typed in the page (the CLI's ``FiniteFloat``)."""
    try:
        value = float(str(text).strip())
    except ValueError:
        raise ValueError(f"{name}: {text!r} is not a number") from None
    return _checks.finite(name, value)


def integer(name: str, text: Any, hi: int) -> int:
    """A grid size from 1 to ``hi``."""
    try:
        value = int(str(text).strip())
    except ValueError:
        raise ValueError(f"{name}: {text!r} is not a whole number") from None
    if not 1 <= value <= hi:
        raise ValueError(f"{name} must be from 1 to {hi} (the live grid cap), got {value}")
    return value


def angle(name: str, text: Any) -> float:
    """An angle in rad, or with a unit (``12deg``), via :func:`tetherdyn.mission.units.parse`."""
    return units.parse(str(text), "angle", name)


def fmt(value: Any) -> str:
    """A value as the CLI's table prints it."""
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


@dataclass(frozen=True)
class LiveParams:
    """One validated set of live-map controls."""

    ratio: float
    omega0: float
    law: str
    criterion: str
    hold: float | None
    stop_ramp: float
    theta0: np.ndarray
    c: np.ndarray


def live_params(values: dict[str, Any]) -> LiveParams:
    """Validate the live-map controls once, as the CLI's ``map`` command does."""
    from tetherdyn.maps.api import build_grid

    ratio = number("R", values["ratio"])
    omega0 = number("omega0", values["omega0"])
    law = _checks.choice("law", values["law"], LAW_NAMES)
    criterion = _checks.choice("criterion", values["criterion"], CRITERIA)
    hold = None
    if criterion == "sign-change":
        hold = _checks.positive("hold", number("hold", values["hold"]))
    stop_ramp = _checks.nonnegative("stop ramp", number("stop ramp", values["stop_ramp"]))
    nc = integer("c~ points", values["c_points"], MAX_LIVE_POINTS)
    nth = integer("theta0 points", values["theta0_points"], MAX_LIVE_POINTS)
    lo, hi = str(values["c_lo"]).strip(), str(values["c_hi"]).strip()
    c_range = None if not lo and not hi else (number("c~ from", lo), number("c~ to", hi))
    th_range = (angle("theta0 from", values["theta0_lo"]), angle("theta0 to", values["theta0_hi"]))
    th, c = build_grid(ratio, c_range, nc, th_range, nth)
    _checks.reel_in(float(c[0]), ratio)
    _checks.reel_in(float(c[-1]), ratio)
    return LiveParams(ratio, omega0, law, criterion, hold, stop_ramp, th, c)


# --------------------------------------------------------------------------- start-up


def load_stored(path: str | os.PathLike[str]) -> Any:
    """Open ``--map`` at start-up (the browser never names a file)."""
    from tetherdyn.maps.store import open_map

    ds = open_map(path)
    if "state" not in ds or not {"c", "theta0"} <= set(ds["state"].dims):
        raise ValueError(f"{str(path)!r} is not a tetherdyn map or sweep")
    return ds


def warm_up() -> None:
    """Compile (or load from cache) the map kernels on a tiny grid before serving."""
    from tetherdyn.maps.api import retrieval_map

    retrieval_map([0.1, 0.2], [0.3], 10.0)

