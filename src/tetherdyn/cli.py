"""The ``tetherdyn`` command line.

Angles are radians; an angle option also accepts a ``deg`` (or ``rad``) suffix, e.g.
``12deg``. JSON output is always in radians. Every input error ends with one line on stderr
beginning ``error:``, exit status 2, no traceback and no file written.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import click

from . import __version__

# --------------------------------------------------------------------------- helpers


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


def _json_ready(value: Any) -> Any:
    """Plain JSON values: finite floats, None for NaN, lists for tuples and arrays."""
    import numpy as np

    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def emit_json(obj: Any) -> None:
    click.echo(json.dumps(_json_ready(obj), indent=2, allow_nan=False))


def _table(title: str, rows: list[tuple[str, Any]]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column("quantity", style="bold")
    table.add_column("value")
    for key, val in rows:
        if isinstance(val, float):
            val = f"{val:.10g}"
        table.add_row(key, str(val))
    Console(soft_wrap=True).print(table)


class TetherdynGroup(click.Group):
    """A group whose errors are one ``error:`` line and exit status 2, never a traceback."""

    def main(self, args: Any = None, prog_name: str | None = None,  # type: ignore[override]
             complete_var: str | None = None, standalone_mode: bool = True,
             **extra: Any) -> Any:
        try:
            rv = super().main(args, prog_name or "tetherdyn", complete_var,
                              standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            click.echo(f"error: {exc.format_message()}", err=True)
            sys.exit(2)
        except (ValueError, TypeError) as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(2)
        except (click.Abort, KeyboardInterrupt):
            click.echo("error: interrupted", err=True)
            sys.exit(130)
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=TetherdynGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tetherdyn")
def cli() -> None:
    """tetherdyn: analysis and design of no-spin tethered-satellite retrieval."""


# --------------------------------------------------------------------------- equilibria


@cli.command()
@click.option("--c", "c", type=NUMBER, required=True, help="Nondimensional reel rate c~ = c/Omega.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def equilibria(c: float, as_json: bool) -> None:
    """Equilibria for reel rate c~, their eigenvalues and true type."""
    from .equilibria import equilibria as find

    eqs = find(c)
    items = [
        {
            "branch": e.branch,
            "theta": e.theta,
            "theta_deg": math.degrees(e.theta),
            "eigenvalues": [[z.real, z.imag] for z in e.eigenvalues],
            "discriminant": e.discriminant,
            "trace": e.trace,
            "determinant": e.determinant,
            "type": e.type,
            "label": e.label,
        }
        for e in eqs
    ]
    if as_json:
        emit_json({"c": c, "exists": bool(eqs), "equilibria": items})
        return
    if not eqs:
        click.echo(f"c~ = {c:g}: no equilibria (they exist only for |c~| <= 3/4)")
        return
    for it in items:
        ev = ", ".join(f"{re:+.6g}{im:+.6g}j" for re, im in it["eigenvalues"])
        _table(f"{it['branch']} equilibrium (note: \"{it['label']}\")", [
            ("theta (rad)", it["theta"]), ("theta (deg)", it["theta_deg"]),
            ("eigenvalues", ev), ("discriminant c~^2 - 3cos2x1", it["discriminant"]),
            ("trace", it["trace"]), ("determinant", it["determinant"]), ("type", it["type"]),
        ])


# --------------------------------------------------------------------------- simulate


@cli.command()
@click.option("--c", "c", type=NUMBER, required=True, help="Nondimensional reel rate c~.")
@click.option("--ratio", type=NUMBER, required=True, help="R = L_i / L_f.")
@click.option("--theta0", type=ANGLE, required=True, help="Initial angle (rad, or e.g. 12deg).")
@click.option("--omega0", type=NUMBER, default=0.0, show_default=True,
              help="Initial rate d theta / d tau.")
@click.option("--hold", type=NUMBER, default=0.0, show_default=True,
              help="Hold duration after the reel-in (nondimensional).")
@click.option("--law", type=str, default="exponential", show_default=True,
              help="Length law: exponential or uniform.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the time series to FILE.csv or FILE.nc.")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
def simulate(c: float, ratio: float, theta0: float, omega0: float, hold: float, law: str,
             as_json: bool, out: str | None, force: bool) -> None:
    """Reel in from (theta0, omega0), optionally hold, and report the outcome."""
    from . import _checks, io
    from .laws import LAW_NAMES
    from .simulation import simulate as run

    _checks.choice("--law", law, LAW_NAMES)
    if out is not None:
        io.check_output(out, (".csv", ".nc"), force=force)
    result = run(c, ratio, theta0, omega0, hold=hold, law=law)
    if out is not None:
        io.write_series(result, out, force=force)
    summary = result.summary()
    if as_json:
        emit_json(summary)
        return
    rows = [(k, summary[k]) for k in (
        "c", "ratio", "law", "tau_reel", "theta0", "omega0", "theta_end", "omega_end",
        "energy", "margin", "state", "amplitude", "tension_min", "tension_max", "slack",
        "tumbled", "nfev", "message")]
    if "state_sign_change" in summary:
        rows.insert(11, ("state (sign-change test)", summary["state_sign_change"]))
    _table("reel-in simulation (angles rad, tension in m_bar Omega^2 L_i)", rows)


def main() -> None:
    """Console-script entry point."""
    cli()
