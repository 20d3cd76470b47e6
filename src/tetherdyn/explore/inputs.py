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
from tetherdyn.maps.criteria import CRITERIA
from tetherdyn.mission import units

#: Largest live grid along each axis (1000 x 1000 = 1e6 cells, ~64 MB of working memory).
MAX_LIVE_POINTS = 1000
#: Default live grid: fast enough to redraw well inside a second on two cores.
DEFAULT_POINTS = 200
#: Hold shown after the reel-in of a clicked cell (two orbits), when the criterion needs none.
DEFAULT_TRAJECTORY_HOLD = 4.0 * math.pi
#: The live map's "no controller" choice: the mission's length law flown open loop.
OPEN_LOOP = "open loop"
#: A tension law's verdict time after the commanded reel-in (one orbit,
#: :func:`tetherdyn.maps.control.control_map`'s default): the map and a clicked cell both
#: fly it, so a cell's verdict is the map's.
CONTROL_HOLD = 2.0 * math.pi
#: Relative distance within which a shorter decimal stands for a float (a few units in the
#: last place: 0.46499999999999997 is 0.465).
SHORT_RTOL = 1e-15
#: A map cell's value as the page writes it: to a millionth of the cell's width.
CELL_TEXT_TOL = 1e-6


# --------------------------------------------------------------------------- input parsing


def number(name: str, text: Any) -> float:
    """A finite number typed in the page (the CLI's ``FiniteFloat``).

    Parameters
    ----------
    name : str
        The control, for the message.
    text : object
        What the page sent.

    Returns
    -------
    float
        The number.

    Examples
    --------
    >>> from tetherdyn.explore.inputs import number
    >>> number("R", " 10 ")
    10.0
    """
    try:
        value = float(str(text).strip())
    except ValueError:
        raise ValueError(f"{name}: {text!r} is not a number") from None
    return _checks.finite(name, value)


def integer(name: str, text: Any, hi: int) -> int:
    """A grid size from 1 to ``hi``.

    Parameters
    ----------
    name : str
        The control, for the message.
    text : object
        What the page sent.
    hi : int
        The largest value allowed.

    Returns
    -------
    int
        The grid size.

    Examples
    --------
    >>> from tetherdyn.explore.inputs import integer
    >>> integer("c~ points", "40", 1000)
    40
    """
    try:
        value = int(str(text).strip())
    except ValueError:
        raise ValueError(f"{name}: {text!r} is not a whole number") from None
    if not 1 <= value <= hi:
        raise ValueError(f"{name} must be from 1 to {hi} (the live grid cap), got {value}")
    return value


def angle(name: str, text: Any) -> float:
    """An angle in rad, or with a unit (``12deg``), via :func:`tetherdyn.mission.units.parse`.

    Parameters
    ----------
    name : str
        The control, for the message.
    text : object
        An angle in rad, or with a unit.

    Returns
    -------
    float
        The angle, rad.

    Examples
    --------
    >>> from tetherdyn.explore.inputs import angle
    >>> round(angle("theta0", "90deg"), 12)
    1.570796326795
    """
    return units.parse(str(text), "angle", name)


def short(value: Any, atol: float = 0.0) -> str:
    """The shortest decimal of ``value`` to within :data:`SHORT_RTOL` relative or ``atol``
    (a grid's float noise dropped): what the page's inputs and its permalink hold.

    Parameters
    ----------
    value : float
        A number (a grid value, a designed R).
    atol : float
        An absolute tolerance too (a map cell's text: a millionth of the cell).

    Returns
    -------
    str
        Its text; ``float(short(x))`` is ``x`` up to a few units in the last place.

    Examples
    --------
    >>> from tetherdyn.explore.inputs import short
    >>> short(0.00375 * 124), short(20.7e3 / 2.07e3), short(1 / 3), short(0.0)
    ('0.465', '10', '0.333333333333333', '0')
    >>> short(-0.178951480267773, atol=4e-8)
    '-0.1789515'
    """
    x = float(value)
    if not math.isfinite(x):
        return repr(x)
    for digits in range(1, 18):
        text = repr(float(f"{x:.{digits}g}"))  # "10.0", not "1e+01"
        if abs(float(text) - x) <= max(SHORT_RTOL * abs(x), atol):
            return text[:-2] if text.endswith(".0") else text
    return repr(x)


def fmt(value: Any) -> str:
    """A value as the CLI's table prints it.

    Parameters
    ----------
    value : object
        A value of a result's summary.

    Returns
    -------
    str
        Floats with 10 significant digits, anything else as ``str``.

    Examples
    --------
    >>> from tetherdyn.explore.inputs import fmt
    >>> fmt(0.1 + 0.2), fmt("spinning")
    ('0.3', 'spinning')
    """
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


@dataclass(frozen=True)
class LiveParams:
    """One validated set of live-map controls.

    Parameters
    ----------
    ratio : float
        R = L_i / L_f.
    omega0 : float
        Initial rate theta' (nondimensional).
    law : str
        The length law's name.
    criterion : str
        "energy" or "sign-change".
    hold : float or None
        The sign-change test's hold in tau (None for the energy test).
    stop_ramp : float
        The smooth stop's duration D in tau.
    theta0, c : numpy.ndarray
        The grid: start angles (rad) and reel rates c~.
    control : str or None
        A feedback law of :data:`tetherdyn.core.control.CONTROLLERS` (None: open loop).
    gains : dict of str to float
        Its gains, checked, defaults filled in (empty for open loop).

    Examples
    --------
    >>> from tetherdyn.explore.inputs import live_params
    >>> p = live_params({"ratio": "4", "omega0": "0", "law": "uniform", "criterion": "energy",
    ...                  "hold": "", "stop_ramp": "0", "c_points": "5", "theta0_points": "7",
    ...                  "c_lo": "", "c_hi": "", "theta0_lo": "-1", "theta0_hi": "1"})
    >>> p.law, p.c.size, p.theta0.size, p.hold
    ('uniform', 5, 7, None)
    """

    ratio: float
    omega0: float
    law: str
    criterion: str
    hold: float | None
    stop_ramp: float
    theta0: np.ndarray
    c: np.ndarray
    control: str | None = None
    gains: dict[str, float] | None = None


def gains_from(control: str | None, values: dict[str, Any]) -> dict[str, float]:
    """The controller's gains from the page's ``gain_NAME`` inputs (empty: the default).

    Parameters
    ----------
    control : str or None
        The controller (None: open loop, no gains).
    values : dict of str to object
        What the page holds, by key; ``gain_a``, ``gain_k``, ... are read.

    Returns
    -------
    dict of str to float
        Checked by :meth:`tetherdyn.core.control.Controller.check` (a bad gain raises
        ValueError naming it).

    Examples
    --------
    >>> from tetherdyn.explore.inputs import gains_from
    >>> gains_from("rupp", {"gain_a": "5", "gain_b": ""})
    {'a': 5.0, 'b': 1.0, 't_min': 0.0}
    """
    if control is None:
        return {}
    from tetherdyn.core.control import get_controller

    ctl = get_controller(control)
    given = {}
    for g in ctl.gains:
        text = str(values.get(f"gain_{g.name}", "")).strip()
        if text:
            given[g.name] = number(f"gain {g.name}", text)
    return ctl.check(given)


def live_params(values: dict[str, Any]) -> LiveParams:
    """Validate the live-map controls once, as the CLI's ``map`` command does.

    Parameters
    ----------
    values : dict of str to object
        What the page's controls hold, by key (see :attr:`Explorer.live_widgets`): ratio,
        omega0, law, criterion, hold, stop_ramp, c_points, theta0_points, c_lo, c_hi (empty:
        the default c~ range), theta0_lo, theta0_hi (angles, rad or with a unit), and
        optionally control (:data:`OPEN_LOOP` or a controller's name) with its
        ``gain_NAME`` values.

    Returns
    -------
    LiveParams
        The validated parameters and grid.

    Raises
    ------
    ValueError, TypeError
        A bad value; the message names the control.

    Examples
    --------
    >>> from tetherdyn.explore.inputs import live_params
    >>> good = {"ratio": "10", "omega0": "0", "law": "exponential", "criterion": "energy",
    ...         "hold": "40", "stop_ramp": "0", "c_points": "20", "theta0_points": "30",
    ...         "c_lo": "", "c_hi": "", "theta0_lo": "-90deg", "theta0_hi": "90deg"}
    >>> live_params(good).c.size
    20
    >>> live_params({**good, "ratio": "abc"})
    Traceback (most recent call last):
    ...
    ValueError: R: 'abc' is not a number
    """
    from tetherdyn.core.control import CONTROL_NAMES, get_controller
    from tetherdyn.maps.inputs import build_grid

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
    control = str(values.get("control", OPEN_LOOP))
    if control == OPEN_LOOP:
        return LiveParams(ratio, omega0, law, criterion, hold, stop_ramp, th, c)
    control = _checks.choice("control", control, (OPEN_LOOP, *CONTROL_NAMES))
    if ratio <= 1.0 or c[0] <= 0.0:
        raise ValueError(f"a controlled retrieval reels in (R > 1, c~ > 0): R = {ratio:g}, "
                         f"c~ from {c[0]:g}")
    get_controller(control).check_law(law)
    return LiveParams(ratio, omega0, law, "energy", None, stop_ramp, th, c, control,
                      gains_from(control, values))


# --------------------------------------------------------------------------- start-up


def load_stored(path: str | os.PathLike[str]) -> Any:
    """Open ``--map`` at start-up (the browser never names a file).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.zarr`` or ``.nc`` map or sweep.

    Returns
    -------
    xarray.Dataset
        The map, lazily opened.

    Raises
    ------
    ValueError
        Not a tetherdyn map or sweep, a 3-D one, or not a regular file or folder (a FIFO
        would block the start).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import tetherdyn as td
    >>> from tetherdyn.explore.inputs import load_stored
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = td.sweep(np.linspace(-1, 1, 4), np.linspace(0.1, 0.5, 3), [4.0, 10.0],
    ...                  out=Path(tmp) / "sweep.zarr")
    ...     load_stored(Path(tmp) / "sweep.zarr")["state"].dims
    ('ratio', 'c', 'theta0')
    """
    import stat

    from tetherdyn.maps.outputs import open_map

    shown = _checks.shorten(repr(str(path)), 80)
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise ValueError(f"no map at {shown} ({exc.strerror})") from None
    # Only a file or a folder is opened: a FIFO or a device would block the start for ever.
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise ValueError(f"--map {shown} is not a map file or store (a FIFO, socket or "
                         "device)")
    ds = open_map(path)
    if "phi0" in ds.attrs or "phi0" in ds.dims or "phi_end" in ds:
        raise ValueError(f"--map {shown} is a 3-D map or sweep (out of the orbital plane); "
                         "the explorer shows planar maps and sweeps only")
    if "state" not in ds or not {"c", "theta0"} <= set(ds["state"].dims):
        raise ValueError(f"{shown} is not a tetherdyn map or sweep")
    return ds


def warm_up(controllers: bool = True) -> None:
    """Compile (or load from cache) the kernels on a tiny grid before serving: the map's,
    a clicked cell's (``simulate``) and, with ``controllers``, the controllers' (map and
    run), so that no visitor's first map or click pays for them.

    Parameters
    ----------
    controllers : bool
        Also the controlled map's and run's kernels (a first, cold compile is ~25 s of CPU;
        :func:`tetherdyn.explore.make_server` warms them in a background thread once the
        open-loop ones are ready, so the first page does not wait for them).

    Returns
    -------
    None

    Examples
    --------
    >>> from tetherdyn.explore.inputs import warm_up
    >>> warm_up()
    """
    from tetherdyn.dynamics.trajectory import simulate
    from tetherdyn.maps.api import retrieval_map

    retrieval_map([0.1, 0.2], [0.3], 10.0)
    simulate(0.3, 10.0, 0.1, hold=1.0)
    if controllers:
        warm_up_controllers()


def warm_up_controllers() -> None:
    """Compile (or load from cache) the controlled map's and run's kernels on a tiny grid,
    in this thread (no pool: the explorer runs it in a background thread, and the
    interpreter's exit would join a pool's threads).

    Returns
    -------
    None

    Examples
    --------
    >>> from tetherdyn.explore.inputs import warm_up_controllers
    >>> warm_up_controllers()
    """
    from tetherdyn.maps.control import control_map, fly_controlled

    control_map([0.1], [0.3], 10.0, "rate-damping", threads=1)
    fly_controlled(0.3, 10.0, 0.1, "rupp", hold=1.0)


def control_work(p: LiveParams) -> float:
    """The work of a controlled live map in cell-tau: over its cells, the commanded reel-in
    ln R / c~ plus, for a tension law, the :data:`CONTROL_HOLD` flown after it.

    Parameters
    ----------
    p : LiveParams
        Validated controls with a controller.

    Returns
    -------
    float
        Cell-tau (0 for open loop).

    Examples
    --------
    >>> from tetherdyn.explore.inputs import control_work, live_params
    >>> p = live_params({"ratio": "10", "omega0": "0", "law": "exponential",
    ...                  "criterion": "energy", "hold": "", "stop_ramp": "0", "c_points": "2",
    ...                  "theta0_points": "3", "c_lo": "0.2", "c_hi": "0.4", "theta0_lo": "-1",
    ...                  "theta0_hi": "1", "control": "rate-damping"})
    >>> round(control_work(p), 3)  # 3 x ln 10 x (1/0.2 + 1/0.4)
    51.808
    """
    if p.control is None:
        return 0.0
    from tetherdyn.core.control import TENSION, get_controller

    hold = CONTROL_HOLD if get_controller(p.control).kind == TENSION else 0.0
    return p.theta0.size * float(np.sum(math.log(p.ratio) / p.c + hold))
