"""Option types and option groups shared by the commands."""

from __future__ import annotations

import math
from typing import Any

import click

from tetherdyn.core import limits


class AngleType(click.ParamType):
    """A float in radians, or a number with a ``deg``/``rad`` suffix."""

    name = "angle"

    def convert(self, value: Any, param: Any, ctx: Any) -> float:
        if isinstance(value, float):
            return value
        text = str(value).strip().lower()
        scale = 1.0
        for suffix, factor in (("deg", math.pi / 180.0), ("rad", 1.0)):
            if text.endswith(suffix):
                text, scale = text[: -len(suffix)].strip(), factor
                break
        try:
            number = float(text)
        except ValueError:
            self.fail(f"{value!r} is not an angle (a number in rad, or e.g. 12deg)", param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite angle", param, ctx)
        return number * scale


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
NUMBER = FiniteFloat()
STOP_RAMP_HELP = ("Smooth stop: the reel rate is brought to zero over this nondimensional "
                  "duration D (tau = Omega t), centred on the abrupt stop; the final length "
                  "is still L_f. 0 is the note's abrupt stop, which needs a push.")


def max_steps_option(default: float, what: str) -> Any:
    """``--max-steps N``: the cap on estimated work of a command (README, "Limits")."""
    return click.option("--max-steps", "max_steps", type=NUMBER, default=default,
                        show_default=True,
                        help=f"Refuse work beyond N {what} (estimated before starting).")


def grid_options(f: Any) -> Any:
    """The grid and model options shared by ``map`` and ``sweep``."""
    opts = [
        click.option("--c-range", type=(NUMBER, NUMBER), default=None,
                     help="c~ from LO to HI inclusive [default: (0, 0.75] without 0]."),
        click.option("--c-points", type=int, default=400, show_default=True),
        click.option("--theta0-range", type=(ANGLE, ANGLE), default=(-math.pi / 2, math.pi / 2),
                     help="theta0 from LO to HI inclusive (rad or deg) [default: -pi/2 pi/2]."),
        click.option("--theta0-points", type=int, default=400, show_default=True),
        click.option("--law", type=str, default="exponential", show_default=True),
        click.option("--criterion", type=str, default="energy", show_default=True,
                     help="energy (exact) or sign-change (the note's test)."),
        click.option("--hold", type=NUMBER, default=None,
                     help="Hold duration of the sign-change test [default: 40]."),
        click.option("--stop-ramp", type=NUMBER, default=0.0, show_default=True,
                     help=STOP_RAMP_HELP),
        max_steps_option(limits.MAP_MAX_STEPS, "fast-pass cell-steps"),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f



def engine_options(f: Any) -> Any:
    """Output, resume and engine options shared by ``map`` and ``sweep``."""
    opts = [
        click.option("--out", type=click.Path(), required=True, help="FILE.zarr or FILE.nc."),
        click.option("--resume", is_flag=True, help="Continue an interrupted .zarr store."),
        click.option("--force", is_flag=True, help="Overwrite an existing output."),
        click.option("--chunks", type=(int, int), default=None,
                     help="Rows x columns of one storage chunk (Zarr chunk; the unit of "
                          "resume) [default: about 65,536 cells, up to 2048 columns]."),
        click.option("--threads", type=int, default=None,
                     help="Local engine threads [default: all cores]."),
        click.option("--scheduler", default=None,
                     help="Run on the Dask scheduler at tcp://HOST:PORT."),
        click.option("--workers", type=int, default=None,
                     help="Run on a local Dask cluster of N worker processes."),
        click.option("--quiet", is_flag=True, help="No progress bar."),
        click.option("--json", "as_json", is_flag=True, help="Print a JSON summary."),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f
