"""Option types, help texts and option groups shared by the commands.

Every option's help says its meaning, its unit and (through the group's ``show_default``)
its default. Nondimensional times are in tau = Omega t, Omega the orbit rate: 2 pi is one
orbit."""

from __future__ import annotations

import importlib
import math
import re
from typing import Any

import click

from tetherdyn.core import limits
from tetherdyn.core.checks import parse_angle

#: Words that are units: after a number as a separate argument (``--theta0 12 deg``) they
#: are a unit typed with a space, which the command line cannot take.
UNIT_WORDS = frozenset({"deg", "rad", "km", "m", "cm", "mm", "s", "min", "h", "kg", "g", "t",
                        "N", "deg/s", "rad/s", "m/s", "%", "1/s"})
#: An extra argument click refused: "Got unexpected extra argument (deg)".
_EXTRA = re.compile(r"unexpected extra arguments? \(([^)\s]+)")


def is_bare(text: Any) -> bool:
    """True if ``text`` is a number with no unit (a bare angle is radians)."""
    try:
        float(str(text).strip())
    except ValueError:
        return False
    return True


def check_bare_angle(flag: str, text: Any, *, limit: bool = False) -> str | None:
    """Refuse a bare angle beyond a full turn, which is a degree value typed without its
    unit; return a warning for a bare limit beyond a quarter turn (read as radians), else
    None.

    Examples
    --------
    >>> check_bare_angle("--amplitude-limit", "10", limit=True)
    Traceback (most recent call last):
    ...
    ValueError: --amplitude-limit 10: a bare angle is in radians, and 10 rad is more than a \
full turn (2 pi); did you mean 10deg?
    >>> check_bare_angle("--angle-error", "2", limit=True)
    '--angle-error 2 is read as 2 rad (114.6 deg), beyond a quarter turn; write 2deg for degrees'
    >>> check_bare_angle("--amplitude-limit", "25deg", limit=True) is None
    True
    """
    if not is_bare(text):
        return None
    value = float(str(text).strip())
    shown = str(text).strip()
    given = f"{flag} {shown}".strip()  # no flag: click names the option itself
    if 2 * math.pi < abs(value) <= 360.0:  # a degree value (beyond: the range check's)
        raise ValueError(f"{given}: a bare angle is in radians, and {shown} rad is more "
                         f"than a full turn (2 pi); did you mean {shown}deg?")
    if limit and abs(value) > math.pi / 2:
        return (f"{given} is read as {shown} rad ({math.degrees(value):.1f} deg), beyond "
                f"a quarter turn; write {shown}deg for degrees")
    return None


def usage_hint(message: str, argv: list[str]) -> str:
    """A usage error with a hint where the cause is plain: a unit typed after a space.

    Examples
    --------
    >>> usage_hint("Got unexpected extra argument (deg)", ["simulate", "--theta0", "12", "deg"])
    'Got unexpected extra argument (deg); write a value and its unit without a space: \
--theta0 12deg'
    >>> usage_hint("No such option: --x", ["simulate", "--x"])
    'No such option: --x'
    """
    m = _EXTRA.search(message)
    if not m or m.group(1) not in UNIT_WORDS:
        return message
    for k in range(1, len(argv) - 1):
        if argv[k + 1] == m.group(1) and is_bare(argv[k]):
            flag = argv[k - 1] if argv[k - 1].startswith("--") else "the option"
            return (f"{message}; write a value and its unit without a space: "
                    f"{flag} {argv[k]}{m.group(1)}")
    return message


class AngleType(click.ParamType):
    """A float in radians, or a number with a ``deg``/``rad`` suffix; an angle (not a
    rate) given bare beyond a full turn is refused with a "did you mean ...deg?"."""

    name = "angle"

    def __init__(self, turn_hint: bool = True) -> None:
        self.turn_hint = turn_hint

    def convert(self, value: Any, param: Any, ctx: Any) -> float:
        if isinstance(value, float):
            return value
        try:
            if self.turn_hint:
                check_bare_angle("", value)
            return parse_angle(value)
        except ValueError as e:
            self.fail(str(e), param, ctx)


class FiniteFloat(click.ParamType):
    """A finite float (rejects nan and inf at parse time)."""

    name = "number"

    def convert(self, value: Any, param: Any, ctx: Any) -> float:
        if isinstance(value, float) and math.isfinite(value):
            return value
        try:
            number = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number


ANGLE = AngleType()
#: An angle per unit tau (``--phi-rate0``): a bare value beyond 2 pi is a rate, not refused.
ANGLE_RATE = AngleType(turn_hint=False)
NUMBER = FiniteFloat()
#: What a nondimensional time means, for the help of every such option.
TAU = "tau = Omega t (nondimensional time, Omega the orbit rate; 2 pi is one orbit)"
STOP_RAMP_HELP = ("Smooth stop: the reel rate is brought to zero over this duration D, "
                  "centred on the abrupt stop (the final length is still L_f), in "
                  f"{TAU}. 0 is the note's abrupt stop, which needs a push.")
C_HELP = ("Nondimensional reel rate c~ = c / Omega (c = -L'/L of the exponential law, "
          "in 1/s; > 0 reels in).")
RATIO_HELP = "Length ratio R = L_i / L_f (nondimensional; > 1 is a retrieval)."
THETA0_HELP = "Initial in-plane angle from the local vertical (rad, or e.g. 12deg)."
#: ``--phi-rate0``: a rate per unit tau, in rad or, with a ``deg`` suffix, deg per unit tau.
PHI_RATE0_HELP = ("Initial d phi / d tau (rad per unit tau; or deg per unit tau with a deg "
                  "suffix, e.g. 0.5deg)")
OMEGA0_HELP = "Initial rate d theta / d tau (rad per unit tau; nondimensional)."
LAW_HELP = ("Length law L(tau): exponential (constant relative rate c~), uniform "
            "(constant reel speed, the same duration as the exponential at c~), or "
            "table:FILE.csv (columns time_s,length_m[,speed_m_s,accel_m_s2], '#' comments: "
            "its shape flown at c~ and R; design and optimize fly it as given, its lengths "
            "and duration the mission's); a law registered in this process "
            "(tetherdyn.register_law) is a choice too.")
#: ``--hold`` of map and sweep: its two defaults (maps.inputs.DEFAULT_SIGN_CHANGE_HOLD,
#: core.spatial.DEFAULT_HOLD_3D; tests/maps/test_map3d_files.py checks them).
HOLD_HELP = (f"Hold after the reel-in, in {TAU}: that of the sign-change test [default: 40, "
             "about 6.4 orbits], or of a 3-D map or sweep (--phi0, --phi-rate0, --axes "
             "theta0,phi0), ended at the first passage [default: 20 pi, 10 orbits].")
JSON_HELP = ("Print one JSON object instead of the table: full precision, angles in rad, "
             "with tetherdyn_version, the echoed inputs and a units map.")


#: Units of the options echoed as ``inputs`` in JSON output (pint unit strings; "1" is a
#: pure number: c~, R, times in tau, counts; rates per unit tau are "rad", tau being a pure
#: number, as in every output). Options given with their own unit (design's,
#: validate's) are echoed as text and need none.
INPUT_UNITS: dict[str, str] = {
    "c": "1", "ratio": "1", "theta0": "rad", "omega0": "rad", "phi0": "rad",
    "phi_rate0": "rad", "hold": "1", "stop_ramp": "1", "max_steps": "1", "c_range": "1",
    "c_points": "1", "theta0_range": "rad", "theta0_points": "1", "chunks": "1",
    "threads": "1", "workers": "1", "tol": "rad", "eccentricity": "1", "dpi": "1",
    "grid": "1", "port": "1", "dispersion": "1", "seed": "1", "p_spin_max": "1",
    "c_fixed": "1", "phi0_range": "rad", "phi0_points": "1",
    # closed-loop gains and their axes (nondimensional)
    "gain_points": "1", "k_range": "1", "a_range": "1", "b_range": "1",
}


class LazyChoice(click.Choice):
    """A :class:`click.Choice` whose choices are a library table read on first use, so
    that defining the option does not import the library module."""

    def __init__(self, module: str, name: str) -> None:
        self._where = (module, name)
        self.case_sensitive = True

    @property
    def choices(self) -> tuple[str, ...]:  # type: ignore[override]
        module, name = self._where
        return tuple(getattr(importlib.import_module(module), name))

    @choices.setter
    def choices(self, value: Any) -> None:  # pragma: no cover - click never sets it
        raise AttributeError("LazyChoice choices come from the library")


class LawChoice(LazyChoice):
    """``--law``: a named law (built in, or registered in this process:
    :func:`tetherdyn.core.laws.register_law`), or ``table:FILE.csv`` (the table checked
    here); anything else fails naming them all."""

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, str) and value.startswith("table:"):
            from tetherdyn.core.laws import check_law

            try:
                return check_law(value)
            except ValueError as exc:
                self.fail(str(exc), param, ctx)
        if value not in self.choices:
            allowed = ", ".join(repr(c) for c in self.choices)
            self.fail(f"{value!r} is not one of {allowed} or 'table:FILE.csv'.", param, ctx)
        return super().convert(value, param, ctx)

    def get_metavar(self, param: Any, ctx: Any = None) -> str:
        return "[" + "|".join((*self.choices, "table:FILE.csv")) + "]"


#: ``--law``: the library's named length laws (a live list: registered laws included), or
#: a tabulated law.
LAW = LawChoice("tetherdyn.core.laws", "LAW_NAMES")
#: ``--criterion``: the library's table of final-state criteria.
CRITERION = LazyChoice("tetherdyn.maps.criteria", "CRITERIA")


def law_option(default: str | None = "exponential", shown: str | None = None) -> Any:
    """``--law NAME``: one of the library's length laws; ``shown`` is the default the help
    states when ``default`` is None (resolved later, e.g. from a preset)."""
    return click.option("--law", type=LAW, default=default, help=LAW_HELP,
                        show_default=shown if shown is not None else default is not None)


def max_steps_option(default: float, what: str) -> Any:
    """``--max-steps N``: the cap on estimated work of a command (docs/guide/usage.md, "Limits")."""
    return click.option("--max-steps", "max_steps", type=NUMBER, default=default,
                        help=f"Refuse work beyond N {what} (a count, estimated before "
                             "starting).")


def json_option(more: str = "") -> Any:
    """``--json``: one JSON object instead of the table; ``more`` adds to the help."""
    return click.option("--json", "as_json", is_flag=True,
                        help=f"{JSON_HELP} {more}" if more else JSON_HELP)


def theta0_option() -> Any:
    """``--theta0 ANGLE`` (required): the initial in-plane angle of one trajectory."""
    return click.option("--theta0", type=ANGLE, required=True, help=THETA0_HELP)


def phi_rate0_option() -> Any:
    """``--phi-rate0 ANGLE``: the initial out-of-plane rate of one trajectory [default: 0]."""
    return click.option("--phi-rate0", type=ANGLE_RATE, default=0.0,
                        help=f"{PHI_RATE0_HELP}.")


def stop_ramp_option() -> Any:
    """``--stop-ramp D``: the smooth stop's duration, in tau [default: 0, the abrupt stop]."""
    return click.option("--stop-ramp", type=NUMBER, default=0.0, help=STOP_RAMP_HELP)


def grid_options(f: Any) -> Any:
    """The grid and model options shared by ``map`` and ``sweep``."""
    opts = [
        click.option("--c-range", type=(NUMBER, NUMBER), default=None,
                     help="c~ axis from LO to HI inclusive (nondimensional reel rate c / "
                          "Omega) [default: (0, 0.75] without 0; [-0.75, 0) for R < 1]."),
        click.option("--c-points", type=int, default=limits.MAP_AXIS_POINTS,
                     help="Number of points on the c~ axis (grid columns)."),
        click.option("--theta0-range", type=(ANGLE, ANGLE), default=limits.MAP_THETA0_RANGE,
                     show_default="-pi/2 pi/2",
                     help="theta0 axis from LO to HI inclusive (initial angle from the local "
                          "vertical; rad, or e.g. -90deg 90deg)."),
        click.option("--theta0-points", type=int, default=limits.MAP_AXIS_POINTS,
                     help="Number of points on the theta0 axis (grid rows)."),
        law_option(),
        click.option("--criterion", type=CRITERION, default="energy",
                     help="Final-state test: energy (exact, from the energy at the stop) or "
                          "sign-change (the note's: theta' changes sign during a hold)."),
        click.option("--hold", type=NUMBER, default=None, help=HOLD_HELP),
        stop_ramp_option(),
        max_steps_option(limits.MAP_MAX_STEPS, "fast-pass cell-steps"),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f


def engine_options(f: Any) -> Any:
    """Output, resume and engine options shared by ``map`` and ``sweep``."""
    opts = [
        click.option("--out", type=click.Path(), required=True,
                     help="Output FILE.zarr (streamed, resumable) or FILE.nc (NetCDF, "
                          "written whole)."),
        click.option("--resume", is_flag=True, help="Continue an interrupted .zarr store."),
        click.option("--force", is_flag=True, help="Overwrite an existing output."),
        click.option("--chunks", type=(int, int), default=None,
                     help="Rows x columns of one storage chunk (Zarr chunk; the unit of "
                          "resume) [default: about 65,536 cells, up to 2048 columns]."),
        click.option("--threads", type=int, default=None,
                     help="Local engine threads [default: all cores]."),
        click.option("--scheduler", default=None,
                     help="Run on the Dask scheduler at tcp://HOST:PORT [default: the local "
                          "engine]."),
        click.option("--workers", type=int, default=None,
                     help="Run on a local Dask cluster of N worker processes [default: the "
                          "local engine]."),
        click.option("--quiet", is_flag=True, help="No progress bar."),
        json_option(),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f
