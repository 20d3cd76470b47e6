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

from tetherdyn import __version__
from tetherdyn.core import limits
from tetherdyn.files.atomic import json_ready as _json_ready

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
STOP_RAMP_HELP = ("Smooth stop: the reel rate is brought to zero over this nondimensional "
                  "duration D (tau = Omega t), centred on the abrupt stop; the final length "
                  "is still L_f. 0 is the note's abrupt stop, which needs a push.")


def max_steps_option(default: float, what: str) -> Any:
    """``--max-steps N``: the cap on estimated work of a command (README, "Limits")."""
    return click.option("--max-steps", "max_steps", type=NUMBER, default=default,
                        show_default=True,
                        help=f"Refuse work beyond N {what} (estimated before starting).")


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
        except OSError as exc:  # a file that could not be read or written mid-run
            where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
            click.echo(f"error: {exc.strerror or exc}{where}", err=True)
            sys.exit(2)
        except MemoryError:
            click.echo("error: out of memory; no existing output was replaced", err=True)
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
@click.option("--ratio", type=NUMBER, default=None,
              help="R = L_i / L_f: also report the out-of-plane growth over the reel-in.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def equilibria(c: float, ratio: float | None, as_json: bool) -> None:
    """Equilibria for reel rate c~, their eigenvalues and true type (in and out of plane)."""
    from tetherdyn.core import checks as _checks
    from tetherdyn.core.equilibria import equilibria as find

    if ratio is not None:
        _checks.reel_in(c, ratio)
    eqs = find(c)

    def oop(e: Any) -> dict[str, Any]:
        o = e.out_of_plane
        d = {"frequency": o.frequency, "eigenvalues": [[z.real, z.imag] for z in o.eigenvalues],
             "discriminant": o.discriminant, "trace": o.trace, "determinant": o.determinant,
             "type": o.type, "growth_rate": o.growth_rate}
        if ratio is not None:
            d["growth"] = o.growth(ratio)
        return d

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
            "out_of_plane": oop(e),
        }
        for e in eqs
    ]
    if as_json:
        emit_json({"c": c, "exists": bool(eqs), "equilibria": items}
                  | ({} if ratio is None else {"ratio": ratio}))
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
            ("out-of-plane frequency", it["out_of_plane"]["frequency"]),
            ("out-of-plane type", it["out_of_plane"]["type"]),
            *([("out-of-plane growth over the reel-in", it["out_of_plane"]["growth"])]
              if "growth" in it["out_of_plane"] else []),
        ])


# --------------------------------------------------------------------------- simulate


@cli.command()
@click.option("--c", "c", type=NUMBER, required=True, help="Nondimensional reel rate c~.")
@click.option("--ratio", type=NUMBER, required=True, help="R = L_i / L_f.")
@click.option("--theta0", type=ANGLE, required=True, help="Initial angle (rad, or e.g. 12deg).")
@click.option("--omega0", type=NUMBER, default=0.0, show_default=True,
              help="Initial rate d theta / d tau.")
@click.option("--phi0", type=ANGLE, default=0.0, show_default=True,
              help="Initial angle out of the orbital plane, toward the orbit normal "
                   "(rad, or e.g. 1deg); nonzero runs the 3-D dumbbell.")
@click.option("--phi-rate0", type=ANGLE, default=0.0, show_default=True,
              help="Initial d phi / d tau (rad per unit tau, or e.g. 0.5deg).")
@click.option("--hold", type=NUMBER, default=None,
              help="Hold duration after the reel-in (nondimensional) [default: 0, or "
                   "20 pi for a 3-D run, whose verdict needs a hold].")
@click.option("--law", type=str, default="exponential", show_default=True,
              help="Length law: exponential or uniform.")
@click.option("--stop-ramp", type=NUMBER, default=0.0, show_default=True, help=STOP_RAMP_HELP)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the time series to FILE.csv or FILE.nc.")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
@max_steps_option(limits.SIMULATE_MAX_STEPS, "integrator steps")
def simulate(c: float, ratio: float, theta0: float, omega0: float, phi0: float,
             phi_rate0: float, hold: float | None, law: str, stop_ramp: float,
             as_json: bool, out: str | None, force: bool, max_steps: float) -> None:
    """Reel in from (theta0, omega0[, phi0, phi_rate0]), optionally hold, and report."""
    from tetherdyn.core import checks as _checks
    from tetherdyn.core.laws import LAW_NAMES
    from tetherdyn.dynamics.trajectory import simulate as run
    from tetherdyn.files import atomic as io

    _checks.choice("--law", law, LAW_NAMES)
    if out is not None:
        io.check_output(out, (".csv", ".nc"), force=force)
    bar = Progress("tau", False)
    try:
        result = run(c, ratio, theta0, omega0, phi0=phi0, phi_rate0=phi_rate0, hold=hold,
                     law=law, stop_ramp=stop_ramp, max_steps=max_steps, progress=bar)
    finally:
        bar.close()
    if out is not None:
        io.write_series(result, out, force=force)
    summary = result.summary()
    if as_json:
        emit_json(summary)
        return
    rows = [(k, summary[k]) for k in (
        "c", "ratio", "law", "tau_reel", "theta0", "omega0", "theta_end", "omega_end",
        "energy", "margin", "state", "amplitude", "tension_min", "tension_max", "slack",
        "stop_ramp", "stop_impulse", "stop_slack", "tumbled", "nfev", "message")]
    if "state_sign_change" in summary:
        rows.insert(11, ("state (sign-change test)", summary["state_sign_change"]))
    if summary.get("out_of_plane_method", "planar") != "planar":
        rows[8:8] = [(k, summary[k]) for k in ("phi0", "phi_rate0", "phi_end", "phi_rate_end",
                                               "phi_max", "out_of_plane_amplitude", "hold")]
    _table("reel-in simulation (angles rad, tension in m_bar Omega^2 L_i)", rows)


# --------------------------------------------------------------------------- map


class Progress:
    """A rich progress bar on stderr that appears only once a job has run for a second."""

    def __init__(self, label: str, quiet: bool) -> None:
        import time

        self.label, self.quiet, self.t0 = label, quiet, time.perf_counter()
        self.bar: Any = None
        self.task: Any = None

    def __call__(self, done: int, total: int) -> None:
        import time

        if self.quiet:
            return
        if self.bar is None:
            if time.perf_counter() - self.t0 < 1.0 and done < total:
                return
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress("[progress.description]{task.description}", BarColumn(),
                                    MofNCompleteColumn(), TimeRemainingColumn(),
                                    console=Console(stderr=True), transient=False)
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done, total=total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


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


#: Below this reach (deg) the sign-change criterion's hold gets a warning.
SIGN_CHANGE_WARN_DEG = 85.0


def warn_sign_change_reach(spec: Any) -> None:
    """Warn when the sign-change criterion's hold cannot see large librations."""
    from tetherdyn.core.model import sign_change_reach

    if spec.criterion != "sign-change":
        return
    reach = math.degrees(sign_change_reach(spec.hold))
    if reach < SIGN_CHANGE_WARN_DEG:
        click.echo(f"warning: with --hold {spec.hold:g} the sign-change test sees only "
                   f"librations up to {reach:.1f} deg (half their period must fit in the "
                   "hold); larger ones are labelled spinning. Lengthen --hold or use "
                   "--criterion energy", err=True)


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


def in_memory_cells(out: str) -> int | None:
    """The cells that fit in memory for an output written whole (.nc); None for .zarr."""
    from tetherdyn.maps.api import memory_cells

    return None if str(out).endswith(".zarr") else memory_cells()


def run_store(sw: Any, out: str, resume: bool, force: bool, threads: int | None,
              scheduler: str | None, workers: int | None, quiet: bool) -> dict[str, Any]:
    """Write the map or sweep to ``out`` (:func:`tetherdyn.maps.api.run_store`) with a
    progress bar and ``note:`` lines."""
    from tetherdyn.maps.api import run_store as write

    bar = Progress("chunks", quiet)
    try:
        return write(sw, out, resume=resume, force=force, threads=threads,
                     scheduler=scheduler, workers=workers, progress=bar, notify=note)
    finally:
        bar.close()


def note(message: str) -> None:
    """One ``note:`` line on stderr."""
    click.echo(f"note: {message}", err=True)


@cli.command("map")
@click.option("--ratio", type=NUMBER, default=10.0, show_default=True, help="R = L_i / L_f.")
@click.option("--omega0", type=NUMBER, default=0.0, show_default=True,
              help="Initial rate d theta / d tau.")
@grid_options
@engine_options
@click.option("--boundaries", "boundaries_out", type=click.Path(dir_okay=False), default=None,
              help="Also write the refined class boundaries to FILE.csv.")
@click.option("--tol", type=NUMBER, default=1e-10, show_default=True,
              help="Boundary bisection tolerance (rad).")
@click.option("--phi0", type=ANGLE, default=0.0, show_default=True,
              help="Out-of-plane start of every cell (rad or deg): a 3-D map (.nc only; "
                   "state 3 = undetermined).")
@click.option("--phi-rate0", type=ANGLE, default=0.0, show_default=True,
              help="Initial d phi / d tau of every cell (3-D map).")
@click.option("--axes", type=click.Choice(["theta0,c", "theta0,phi0"]), default="theta0,c",
              show_default=True, help="theta0,phi0: a 3-D map over (theta0, phi0) at the "
                                      "fixed reel rate --c.")
@click.option("--c", "c_fixed", type=NUMBER, default=None,
              help="Reel rate c~ of a --axes theta0,phi0 map.")
@click.option("--phi0-range", type=(ANGLE, ANGLE), default=(0.0, math.pi / 2),
              help="phi0 from LO to HI inclusive (rad or deg) of a --axes theta0,phi0 map "
                   "[default: 0 pi/2].")
@click.option("--phi0-points", type=int, default=91, show_default=True)
def map_(ratio: float, c_range: Any, c_points: int, theta0_range: Any, theta0_points: int,
         omega0: float, law: str, criterion: str, hold: float | None, stop_ramp: float,
         max_steps: float, out: str, resume: bool, force: bool,
         chunks: tuple[int, int] | None, threads: int | None,
         scheduler: str | None, workers: int | None, quiet: bool, as_json: bool,
         boundaries_out: str | None, tol: float, phi0: float, phi_rate0: float,
         axes: str, c_fixed: float | None, phi0_range: Any, phi0_points: int) -> None:
    """The theta0-c~ map of states that end oscillating or spinning (the note's Fig. 6),
    or with --axes theta0,phi0 the theta0-phi0 map at one c~."""
    from tetherdyn.files import atomic as io
    from tetherdyn.maps.api import build_grid, make_sweep, open_map

    by_phi = axes == "theta0,phi0"
    if by_phi or phi0 != 0.0 or phi_rate0 != 0.0:
        what = "a theta0,phi0 map" if by_phi else "a 3-D map (--phi0/--phi-rate0)"
        unsupported = [name for name, on in (
            ("--resume", resume), ("--scheduler", scheduler is not None),
            ("--workers", workers is not None), ("--boundaries", boundaries_out is not None),
            ("--criterion sign-change", criterion != "energy"),
            ("--phi0 (use --phi0-range)", by_phi and phi0 != 0.0),
            ("--c-range (use --c)", by_phi and c_range is not None),
            ("--c (use --axes theta0,phi0)", not by_phi and c_fixed is not None)) if on]
        if unsupported:
            raise ValueError(f"{what} does not take {', '.join(unsupported)}")
    if by_phi:
        from tetherdyn.core import checks as _checks
        from tetherdyn.maps.spatial_phi import write_phi_map

        if c_fixed is None:
            raise ValueError("--axes theta0,phi0 needs the reel rate --c")
        th = _checks.grid("theta0", theta0_range[0], theta0_range[1], theta0_points)
        ph = _checks.grid("phi0", phi0_range[0], phi0_range[1], phi0_points)
        result = write_phi_map(out, th, ph, c_fixed, ratio, phi_rate0, omega0, law=law,
                               hold=hold, stop_ramp=stop_ramp, force=force)
        if as_json:
            emit_json(result)
        else:
            _table(f"theta0-phi0 map written to {out}", list(result.items()))
        return
    th, c = build_grid(ratio, c_range, c_points, theta0_range, theta0_points)
    if phi0 != 0.0 or phi_rate0 != 0.0:
        from tetherdyn.maps.spatial import write_spatial_map

        result = write_spatial_map(out, th, c, ratio, phi0, phi_rate0, omega0, law=law,
                                   hold=hold, stop_ramp=stop_ramp, force=force)
        if as_json:
            emit_json(result)
        else:
            _table(f"3-D retrieval map written to {out}", [(k, v) for k, v in result.items()])
        return
    sw = make_sweep(th, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                    chunks=chunks, stop_ramp=stop_ramp, max_steps=max_steps,
                    max_cells=in_memory_cells(out))
    warn_sign_change_reach(sw.base)
    if boundaries_out is not None:
        from tetherdyn.core import checks as _checks

        _checks.positive("--tol", tol)
        io.check_output(boundaries_out, (".csv",), force=force)
    result = run_store(sw, out, resume, force, threads, scheduler, workers, quiet)
    if boundaries_out is not None:
        from tetherdyn.maps.boundary import boundaries

        bar = Progress("boundaries (rows)", quiet)
        try:  # Ctrl-C here leaves the finished map as it is and writes no CSV
            ds = open_map(out)
            table = boundaries(ds, tol=tol, workers=threads, progress=bar)
        finally:
            bar.close()
        from tetherdyn.maps.boundary_table import write_csv

        with io.atomic_path(boundaries_out) as tmp:
            write_csv(table, tmp, ds.attrs)
        result["boundaries"] = len(table)
    if as_json:
        emit_json(result)
        return
    _table(f"retrieval map written to {out}", [(k, v) for k, v in result.items()])


def parse_values(name: str, text: str) -> Any:
    """``A:B:N`` (N points from A to B inclusive), ``a,b,c`` (a list) or one number."""
    from tetherdyn.core import checks as _checks

    def number(x: str) -> float:
        try:
            v = float(x)
        except ValueError:
            raise ValueError(f"{name}: {x!r} is not a number (use A:B:N, a,b,c or one "
                             "value)") from None
        return _checks.finite(name, v)

    from tetherdyn.core.limits import MAX_SWEEP_VALUES

    text = text.strip()
    shown = text if len(text) <= 40 else text[:37] + "..."
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{name}: {shown!r} must be A:B:N")
        try:
            n = int(parts[2]) if len(parts[2].strip()) <= 20 else None
        except ValueError:
            n = None
        if n is None:
            raise ValueError(f"{name}: N in {shown!r} must be an integer from 1 to "
                             f"{MAX_SWEEP_VALUES:,}")
        return _checks.grid(name, number(parts[0]), number(parts[1]), n, MAX_SWEEP_VALUES)
    if "," in text:
        items = [x for x in text.split(",") if x.strip()]
        if not items:
            raise ValueError(f"{name}: {shown!r} has no values; give A:B:N, a,b,c or one "
                             "number")
        if len(items) > MAX_SWEEP_VALUES:
            raise ValueError(f"{name}: {len(items):,} values, more than "
                             f"{MAX_SWEEP_VALUES:,} (one map each)")
        return [number(x) for x in items]
    return number(text)


@cli.command("sweep")
@click.option("--ratio", "ratio_text", default="10", show_default=True,
              help="R values: one number, a,b,c or A:B:N.")
@click.option("--omega0", "omega0_text", default="0", show_default=True,
              help="omega0 values: one number, a,b,c or A:B:N.")
@click.option("--phi0", "phi0_text", default=None,
              help="phi0 values (rad or deg): one, a,b,c or A:B:N, e.g. 0:10deg:6: a 3-D "
                   "sweep (local threads only; state 3 = undetermined; --hold its hold).")
@grid_options
@engine_options
def sweep_(ratio_text: str, omega0_text: str, phi0_text: str | None, c_range: Any,
           c_points: int,
           theta0_range: Any, theta0_points: int, law: str, criterion: str,
           hold: float | None, stop_ramp: float, max_steps: float, out: str, resume: bool,
           force: bool, chunks: tuple[int, int] | None, threads: int | None,
           scheduler: str | None,
           workers: int | None, quiet: bool, as_json: bool) -> None:
    """Multi-parameter sweep theta0 x c~ x R x omega0 (local engine or Dask)."""
    from tetherdyn.maps.api import build_grid, make_sweep

    ratio = parse_values("--ratio", ratio_text)
    omega0 = parse_values("--omega0", omega0_text)
    first = ratio if isinstance(ratio, float) else float(ratio[0])
    th, c = build_grid(first, c_range, c_points, theta0_range, theta0_points)
    if phi0_text is not None:
        from tetherdyn.maps.spatial_sweep import run_cli

        bar = Progress("slices", quiet)
        try:
            result = run_cli(phi0_text, th, c, ratio, omega0, law=law, criterion=criterion,
                             hold=hold, stop_ramp=stop_ramp, max_steps=max_steps, out=out,
                             resume=resume, force=force, chunks=chunks, threads=threads,
                             scheduler=scheduler, workers=workers, progress=bar)
        finally:
            bar.close()
    else:
        sw = make_sweep(th, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                        chunks=chunks, stop_ramp=stop_ramp, max_steps=max_steps,
                        max_cells=in_memory_cells(out))
        warn_sign_change_reach(sw.base)
        result = run_store(sw, out, resume, force, threads, scheduler, workers, quiet)
    if as_json:
        emit_json(result)
        return
    _table(f"sweep written to {out}", [(k, v) for k, v in result.items()])


# --------------------------------------------------------------------------- figures


@cli.command()
@click.option("--out", type=click.Path(file_okay=False), default="figures", show_default=True,
              help="Folder for the figures and index.html.")
@click.option("--format", "fmt", type=str, default="png", show_default=True,
              help="png, pdf or svg.")
@click.option("--ratio", type=NUMBER, default=10.0, show_default=True,
              help="R = L_i/L_f of the maps and Fig. 5.")
@click.option("--c", "c", type=NUMBER, default=0.3, show_default=True,
              help="c~ of the phase portrait and Fig. 5.")
@click.option("--dpi", type=int, default=300, show_default=True)
@click.option("--grid", type=int, default=600, show_default=True,
              help="Map resolution (grid x grid).")
@click.option("--quiet", is_flag=True, help="No progress display.")
@click.option("--force", is_flag=True, help="Replace the figures in a non-empty --out folder.")
@max_steps_option(limits.SIMULATE_MAX_STEPS, "integrator steps of each trajectory")
def figures(out: str, fmt: str, ratio: float, c: float, dpi: int, grid: int,
            quiet: bool, force: bool, max_steps: float) -> None:
    """Reproduce every figure of the note (and more) into a folder with an index.html."""
    import time

    from tetherdyn.reports.figures import make_figures

    t0 = time.perf_counter()

    def progress(label: str, k: int, n: int) -> None:
        if not quiet:
            click.echo(f"[{k:2d}/{n}] {label}", err=True)

    written = make_figures(out, fmt=fmt, ratio=ratio, c=c, dpi=dpi, grid=grid,
                           progress=progress, force=force, max_steps=max_steps)
    if not quiet:
        click.echo(f"{len(written)} figures and index.html written to {out} in "
                   f"{time.perf_counter() - t0:.1f} s", err=True)


# --------------------------------------------------------------------------- design

DISPERSION_FLAGS = ("dispersion", "sigma_theta", "sigma_rate", "sigma_phi", "sigma_phi_rate",
                    "sigma_c", "sigma_length_final", "seed", "p_spin_max")
SIGMA_FLAGS = DISPERSION_FLAGS[1:7]


def dispersion_options(f: Any) -> Any:
    """The Monte Carlo options of ``design`` (:mod:`tetherdyn.mission.dispersion`)."""
    opts = [
        click.option("--dispersion", type=int, default=None,
                     help="Monte Carlo over the sigmas below with N samples."),
        click.option("--sigma-theta", default="0", show_default=True,
                     help="Start-angle sigma, e.g. 1deg."),
        click.option("--sigma-rate", default="0", show_default=True,
                     help="Start-rate sigma, e.g. 0.001deg/s."),
        click.option("--sigma-phi", default="0", show_default=True,
                     help="Out-of-plane angle sigma, e.g. 0.5deg (3-D engine)."),
        click.option("--sigma-phi-rate", default="0", show_default=True,
                     help="Out-of-plane rate sigma, e.g. 0.001deg/s (3-D engine)."),
        click.option("--sigma-c", default="0", show_default=True,
                     help="Reel-rate sigma, relative: 2% or 0.02."),
        click.option("--sigma-length-final", default="0", show_default=True,
                     help="Final-length sigma, relative: 1% or 0.01."),
        click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
                     help="Random seed of the dispersion (same seed, same numbers)."),
        click.option("--p-spin-max", type=NUMBER, default=None,
                     help="With --fastest: the largest P(spin) (95 % upper bound) over the "
                          "sigmas, instead of --angle-error; --dispersion N sets the samples "
                          "[4 z^2 / P]."),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f


def dispersion_from_flags(flags: dict[str, Any]) -> tuple[Any, ...] | None:
    """(samples, Sigmas, seed) from the dispersion flags, or None without --dispersion;
    sigmas given without --dispersion are an error."""
    from tetherdyn.mission import units
    from tetherdyn.mission.dispersion import Sigmas, check_samples, engine_for
    from tetherdyn.mission.dispersion_sampling import parse_relative

    given = [k for k in SIGMA_FLAGS if str(flags[k]).strip() not in ("0", "")]
    if flags["dispersion"] is None and flags["p_spin_max"] is None:
        if given:
            raise ValueError(f"--{given[0].replace('_', '-')} needs --dispersion N")
        return None
    dims = {"sigma_theta": "angle", "sigma_rate": "rate", "sigma_phi": "angle",
            "sigma_phi_rate": "rate"}
    values = {}
    for key in SIGMA_FLAGS:
        flag = "--" + key.replace("_", "-")
        v = (units.parse(flags[key], dims[key], flag) if key in dims
             else parse_relative(flags[key], flag))
        if v < 0.0:
            raise ValueError(f"{flag} must be >= 0, got {flags[key]!r}")
        values[key.removeprefix("sigma_")] = v
    sig = Sigmas(**values).validated()
    engine_for(sig)
    n = None if flags["dispersion"] is None else check_samples(flags["dispersion"])
    return n, sig, flags["seed"]


@cli.command()
@click.option("--altitude", default=None, help="Circular-orbit altitude, e.g. 300km.")
@click.option("--radius", default=None, help="Or the orbit radius, e.g. 6678km.")
@click.option("--mass-a", default=None, help="End mass a, e.g. 1e5kg.")
@click.option("--mass-b", default=None, help="End mass b, e.g. 500kg.")
@click.option("--length-initial", default=None, help="Initial tether length, e.g. 20km.")
@click.option("--length-final", default=None, help="Final tether length, e.g. 2km.")
@click.option("--duration", default=None, help="Reel-in duration t_r, e.g. 3h.")
@click.option("--rate", default=None, help="Or the exponential rate c, e.g. 2e-4 1/s.")
@click.option("--theta0", default=None, help="Initial angle [default: the recommended one].")
@click.option("--omega0", default=None, help="Initial rate, e.g. 0.01deg/s [default: 0].")
@click.option("--hold", default=None, help="Hold simulated after the reel-in [1 orbit].")
@click.option("--amplitude-limit", default=None, help="Largest final amplitude, e.g. 10deg.")
@click.option("--tension-limit", default=None, help="Smallest tension, e.g. 1N [0].")
@click.option("--law", default=None, help="exponential or uniform.")
@click.option("--stop-ramp", default=None,
              help="Smooth stop: the reel rate is brought to zero over this time, e.g. 2min "
                   "[0: abrupt; the output recommends the shortest safe one].")
@click.option("--preset", default=None, help="A flown mission to start from; 'list' lists.")
@click.option("--config", "config", type=click.Path(dir_okay=False), default=None,
              help="TOML file of the same keys (flags override it).")
@click.option("--fastest", is_flag=True, help="Find the shortest safe reel-in.")
@click.option("--angle-error", default="1deg", show_default=True,
              help="Start-angle error the fastest reel-in must tolerate.")
@click.option("--compare-laws", is_flag=True, help="Exponential and uniform side by side.")
@dispersion_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (SI, rad).")
@click.option("--report", "report_dir", type=click.Path(file_okay=False), default=None,
              help="Write the design report (index.html, report.pdf, figures) into DIR.")
@click.option("--force", is_flag=True, help="Replace the report in a non-empty --report DIR.")
@max_steps_option(limits.SIMULATE_MAX_STEPS, "integrator steps of each trajectory")
def design(preset: str | None, config: str | None, fastest: bool, angle_error: str,
           compare_laws: bool, as_json: bool, report_dir: str | None, force: bool,
           max_steps: float,
           **flags: Any) -> None:
    """Mission design in physical units: verdict, amplitude, tension, sensitivity."""
    import dataclasses
    import tomllib

    from tetherdyn.mission import units
    from tetherdyn.mission.config import merge_layers, mission_from
    from tetherdyn.mission.decision import compare_laws as compare
    from tetherdyn.mission.decision import envelope
    from tetherdyn.mission.design import design as run
    from tetherdyn.mission.design import fastest as find_fastest
    from tetherdyn.mission.presets import preset as get_preset
    from tetherdyn.reports import design_text

    if preset == "list":
        click.echo(design_text.render_presets())
        return
    layers: list[tuple[str, dict[str, Any]]] = []
    if preset is not None:
        layers.append((f"preset {preset}", get_preset(preset)))
    if config is not None:
        try:
            with open(config, "rb") as fh:
                layers.append((f"config {config}", tomllib.load(fh)))
        except OSError as exc:
            raise ValueError(f"--config {config!r}: {exc.strerror}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"--config {config!r} is not valid TOML: {exc}") from None
        except RecursionError:
            raise ValueError(f"--config {config!r} nests arrays or tables too deeply to "
                             "read (a mission file is one flat table)") from None
        except (UnicodeDecodeError, MemoryError) as exc:
            raise ValueError(f"--config {config!r} cannot be read as TOML "
                             f"({type(exc).__name__})") from None
        if not isinstance(layers[-1][1], dict):  # pragma: no cover - tomllib gives a dict
            raise ValueError(f"--config {config!r} is not a TOML table")
    disp = {k: flags.pop(k) for k in DISPERSION_FLAGS}
    layers.append(("flags", {k: v for k, v in flags.items() if v is not None}))
    mission = mission_from(merge_layers(layers))
    dispersion_args = dispersion_from_flags(disp)
    p_spin_max = disp["p_spin_max"]
    if p_spin_max is not None and not fastest:
        raise ValueError("--p-spin-max needs --fastest")
    if p_spin_max is not None and (dispersion_args is None or not any(
            dispersion_args[1].as_dict().values())):
        raise ValueError("--p-spin-max needs the errors to disperse (--sigma-theta, ...)")
    if p_spin_max is not None:
        from tetherdyn.mission.dispersion import check_p_spin_target

        check_p_spin_target(p_spin_max)
    if report_dir is not None:
        from tetherdyn.reports.figures import check_out_dir

        check_out_dir(report_dir, force=force, flag="--report")
    d = run(mission, max_steps=max_steps)
    out = d.summary()
    disp_result = fast = None
    if dispersion_args is not None and dispersion_args[0] is not None:
        from tetherdyn.mission.dispersion import dispersion as run_dispersion

        disp_result = run_dispersion(mission, *dispersion_args)
        out["dispersion"] = disp_result.summary()
    if fastest and p_spin_max is not None:
        from tetherdyn.mission.dispersion import fastest_p_spin

        n, sig, seed = dispersion_args or (None, None, 0)
        fast = fastest_p_spin(mission, p_spin_max, sig, seed, samples=n)
        out["fastest"] = dataclasses.asdict(fast)
    elif fastest:
        bar = Progress("fastest: c~ scan", False)
        try:
            fast = find_fastest(mission, units.parse(angle_error, "angle", "--angle-error"),
                                progress=bar)
        finally:
            bar.close()
        out["fastest"] = fast.summary()
    if compare_laws:
        out["compare_laws"] = compare(d, max_steps=max_steps)
    if report_dir is not None:
        from tetherdyn.reports.design_report import write_report

        given = {("altitude" if k == "radius" else k): "flag" if where == "flags" else where
                 for where, layer in layers for k in layer}
        out["report"] = str(write_report(d, report_dir, force=force, dispersion=disp_result,
                                         fastest=fast, compare=out.get("compare_laws", ()),
                                         given=given, name=preset.upper() if preset else None))
    envelope(out, layers=layers, preset=preset, options=dict(
        fastest=fastest, compare_laws=compare_laws, p_spin_max=p_spin_max, max_steps=max_steps,
        angle_error=units.parse(angle_error, "angle", "--angle-error") if fastest else None))
    if as_json:
        emit_json(out)
        return
    click.echo(design_text.render(out))
    if disp_result is not None:
        _dispersion_table(out["dispersion"], mission.tension_limit)
    if report_dir is not None:
        click.echo(f"report: {out['report']}")


def _dispersion_table(r: dict[str, Any], tension_limit: float) -> None:
    """The dispersion summary of ``design --dispersion`` as a table with units."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    def pct(p: float, ci: Any) -> str:
        return f"{p:.4g}  [{ci[0]:.4g}, {ci[1]:.4g}]"

    sig = r["sigmas"]
    click.echo(f"dispersion: {r['samples']} samples, seed {r['seed']}, engine {r['engine']}; "
               f"sigmas theta {math.degrees(sig['theta']):.4g} deg, rate "
               f"{math.degrees(sig['rate']):.4g} deg/s, c {100 * sig['c']:.4g} %, L_f "
               f"{100 * sig['length_final']:.4g} %"
               + (f", phi {math.degrees(sig['phi']):.4g} deg, phi rate "
                  f"{math.degrees(sig['phi_rate']):.4g} deg/s" if r["engine"] == "spatial"
                  else "")
               + f"  ({r['seconds']:.2f} s, "
               f"{r['rechecked']} verdicts rechecked with the reference, "
               f"{r['tension_rechecked']} tension minima at a finer step)")
    table = Table(title="probabilities (95 % Wilson interval)", title_justify="left",
                  box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("event")
    table.add_column("P  [95 %]", justify="right")
    table.add_row("spin", pct(r["p_spin"], r["p_spin_ci"]))
    if r["engine"] == "spatial":
        table.add_row("undetermined (3-D: E3 >= 3/2, no passage in the hold)",
                      pct(r["p_undetermined"], r["p_undetermined_ci"]))
    table.add_row("amplitude > limit (spin included)", pct(r["p_exceed"], r["p_exceed_ci"]))
    table.add_row(f"tension <= {tension_limit:g} N",
                  "not computed in 3-D" if r["p_slack"] is None
                  else pct(r["p_slack"], r["p_slack_ci"]))
    Console(soft_wrap=True).print(table)
    p = r["percentiles"]
    table = Table(title="percentiles ('spin': the sample ends spinning)", title_justify="left",
                  box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("quantity")
    for k in p["amplitude"]:
        table.add_column(f"{k} %", justify="right")

    def cells(d: dict[str, Any], fmt: str) -> list[str]:
        return ["spin" if v is None or not math.isfinite(v) else format(v, fmt)
                for v in d.values()]

    table.add_row("final amplitude (deg)", *cells(p["amplitude_deg"], ".4g"))
    table.add_row("final amplitude (rad)", *cells(p["amplitude"], ".4g"))
    if p["out_of_plane_amplitude"] is not None:
        table.add_row("out-of-plane amplitude (deg)",
                      *cells({k: None if v is None else math.degrees(v)
                              for k, v in p["out_of_plane_amplitude"].items()}, ".4g"))
    if p["tension_min"] is not None:
        table.add_row("least tension (N)",
                      *[format(v, ".4g") for v in p["tension_min"].values()])
    Console(soft_wrap=True).print(table)


# --------------------------------------------------------------------------- validate


@cli.command()
@click.option("--altitude", required=True, help="Orbit (perigee) altitude, e.g. 300km.")
@click.option("--mass-a", required=True, help="End mass a, e.g. 1e5kg.")
@click.option("--mass-b", required=True, help="End mass b, e.g. 500kg.")
@click.option("--length-initial", required=True, help="Initial tether length, e.g. 20km.")
@click.option("--ratio", type=NUMBER, default=None, help="R = L_i / L_f (or --length-final).")
@click.option("--length-final", default=None, help="Or the final tether length, e.g. 2km.")
@click.option("--c", "c", type=NUMBER, default=None,
              help="Nondimensional reel rate c~ = c / n (or --rate, or --duration).")
@click.option("--rate", default=None, help="Or the exponential rate c, e.g. 2e-4 1/s.")
@click.option("--duration", default=None, help="Or the reel-in duration t_r, e.g. 3h.")
@click.option("--theta0", type=ANGLE, required=True, help="Initial angle (rad or deg).")
@click.option("--omega0", default="0", show_default=True,
              help="Initial rate: a bare number is d theta / d tau (nondimensional, tau = n t "
                   "with n the mean motion; theta from the local vertical), one with a unit "
                   "d theta / dt (e.g. 0.01deg/s); at the start (perigee).")
@click.option("--phi0", type=ANGLE, default=0.0, show_default=True,
              help="Initial angle out of the orbital plane (rad or deg): 3-D models.")
@click.option("--phi-rate0", type=ANGLE, default=0.0, show_default=True,
              help="Initial d phi / d tau (rad per unit tau, or e.g. 0.5deg).")
@click.option("--eccentricity", type=NUMBER, default=0.0, show_default=True,
              help="Orbit eccentricity; the reel-in starts at perigee, --altitude is the "
                   "perigee's (the reduced model then integrates in true anomaly).")
@click.option("--j2", is_flag=True, help="Add Earth's J2 (equatorial orbit).")
@click.option("--elastic", default=None, help="Elastic tether of axial stiffness EA, e.g. 1e7N.")
@click.option("--damping", default="0", show_default=True,
              help="Elastic tether damping D (N s/m).")
@click.option("--hold", default=None,
              help="Hold after the reel-in for the verdict: tau (2 pi is one orbit) or a "
                   "time with a unit, e.g. 3h [4 pi: two orbits].")
@click.option("--law", default="exponential", show_default=True)
@click.option("--stop-ramp", default="0", show_default=True,
              help=STOP_RAMP_HELP + " Or a time with a unit, e.g. 2min.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--plot", "plot_file", type=click.Path(dir_okay=False), default=None,
              help="Write an overlay of theta(tau) to FILE (.png/.pdf/.svg).")
@max_steps_option(limits.VALIDATE_MAX_STEPS, "integrator steps")
def validate(altitude: str, mass_a: str, mass_b: str, length_initial: str,
             ratio: float | None, length_final: str | None, c: float | None,
             rate: str | None, duration: str | None, theta0: float, omega0: str,
             phi0: float, phi_rate0: float, eccentricity: float, j2: bool,
             elastic: str | None, damping: str, hold: str | None, law: str, stop_ramp: str,
             as_json: bool, plot_file: str | None, max_steps: float) -> None:
    """Check the dumbbell's prediction against a higher-fidelity model.

    On an elliptic orbit (--eccentricity e > 0) the reel-in starts with the centre of mass
    at perigee; tau = n t with n = sqrt(mu / a^3) the mean motion (one orbit is tau = 2 pi),
    c~ = c / n, and --omega0 is d theta / d tau at that start, i.e. theta_dot(0) / n
    relative to the local vertical. A start out of the plane (--phi0, --phi-rate0) compares
    the 3-D dumbbell with a 3-D inertial two-mass model.
    """
    from tetherdyn.fidelity import inputs
    from tetherdyn.fidelity.compare import compare
    from tetherdyn.files import atomic as io
    from tetherdyn.mission import units
    from tetherdyn.reports import validate_text

    m = inputs.manoeuvre_from_options(**inputs.pick(locals()))
    ea = None if elastic is None else units.parse(elastic, "force", "--elastic")
    if ea is not None and ea <= 0:
        raise ValueError(f"--elastic EA must be > 0 N, got {ea:g}")
    try:
        d = float(damping)
    except ValueError:
        raise ValueError(f"--damping must be a number (N s/m), got {damping!r}") from None
    if not math.isfinite(d) or d < 0:
        raise ValueError(f"--damping must be a finite number >= 0, got {damping!r}")
    if ea is not None:
        from tetherdyn.fidelity.elastic import check_tether

        check_tether(ea, d)
    if plot_file is not None:
        io.check_output(plot_file, (".png", ".pdf", ".svg"), force=True)
    bar = Progress("tau", False)
    try:
        out, red, hi = compare(m, j2=j2, elastic=ea, damping=d, max_steps=max_steps,
                               progress=bar)
    finally:
        bar.close()
    if plot_file is not None:
        from tetherdyn.plots.fidelity import plot_overlay

        fig = plot_overlay(red, hi)
        with io.atomic_path(plot_file) as tmp:
            fig.savefig(tmp, format=plot_file.rsplit(".", 1)[1].lower(), dpi=200)
        out["plot"] = plot_file
    inputs.envelope(out, m, elastic=ea, damping=d, j2=j2, max_steps=max_steps)
    if as_json:
        emit_json(out)
        return
    click.echo(validate_text.render(out))


# --------------------------------------------------------------------------- explore


@cli.command()
@click.option("--map", "map_path", type=click.Path(), default=None,
              help="Show a stored map or sweep (FILE.zarr or FILE.nc) [default: compute live].")
@click.option("--port", type=int, default=5006, show_default=True,
              help="Port to serve on (0: a free one).")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to bind; anything but loopback serves anyone who can reach it.")
@click.option("--no-browser", is_flag=True, help="Do not open the default browser.")
def explore(map_path: str | None, port: int, host: str, no_browser: bool) -> None:
    """Interactive explorer in the browser: click a cell of the map, see its retrieval.

    Needs the optional extra: pip install 'tetherdyn[explore]'.
    """
    try:
        from tetherdyn.explore import app as _app  # noqa: F401  (the web libraries, checked here)
        from tetherdyn.explore import serve
    except ImportError as exc:
        raise ValueError(f"the explorer needs its extra: pip install 'tetherdyn[explore]' "
                         f"({exc})") from None
    serve(map_path, port=port, host=host, open_browser=not no_browser,
          echo=lambda text: click.echo(text, err=True))


def main() -> None:
    """Console-script entry point."""
    cli()
