"""``map`` and ``sweep``: the theta0-c~ map of final states, and sweeps of maps."""

from __future__ import annotations

import math
from typing import Any

import click

from tetherdyn.cli.options import ANGLE, NUMBER, engine_options, grid_options
from tetherdyn.cli.render import Progress, emit_json, note, print_table
from tetherdyn.core import limits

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


def in_memory_cells(out: str) -> int | None:
    """The cells that fit in memory for an output written whole (.nc); None for .zarr."""
    from tetherdyn.maps.api import memory_cells

    return None if str(out).endswith(".zarr") else memory_cells()


def run_store(sw: Any, out: str, resume: bool, force: bool, threads: int | None,
              scheduler: str | None, workers: int | None, quiet: bool) -> dict[str, Any]:
    """Validate the output, pick the engine and write the map or sweep to ``out``."""
    import contextlib

    from tetherdyn.maps import store
    from tetherdyn.maps.engines import dask_client

    if scheduler is not None and workers is not None:
        raise ValueError("give --scheduler or --workers, not both")
    if threads is not None and not 1 <= threads <= limits.MAX_THREADS:
        raise ValueError(f"--threads must be from 1 to {limits.MAX_THREADS}, got {threads}")
    store.check_target(out, sw, resume=resume, force=force)
    use_dask = scheduler is not None or workers is not None
    bar = Progress("chunks", quiet)
    try:
        with (dask_client(scheduler, workers) if use_dask else
              contextlib.nullcontext()) as client:
            return store.write_map(sw, out, resume=resume, force=force, threads=threads,
                                   client=client, progress=bar, notify=note)
    finally:
        bar.close()



@click.command("map")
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
def map_(ratio: float, c_range: Any, c_points: int, theta0_range: Any, theta0_points: int,
         omega0: float, law: str, criterion: str, hold: float | None, stop_ramp: float,
         max_steps: float, out: str, resume: bool, force: bool,
         chunks: tuple[int, int] | None, threads: int | None,
         scheduler: str | None, workers: int | None, quiet: bool, as_json: bool,
         boundaries_out: str | None, tol: float, phi0: float, phi_rate0: float) -> None:
    """The theta0-c~ map of states that end oscillating or spinning (the note's Fig. 6)."""
    from tetherdyn.files import atomic as io
    from tetherdyn.maps import store
    from tetherdyn.maps.api import build_grid
    from tetherdyn.maps.engines import make_sweep

    th, c = build_grid(ratio, c_range, c_points, theta0_range, theta0_points)
    if phi0 != 0.0 or phi_rate0 != 0.0:
        unsupported = [name for name, on in (
            ("--resume", resume), ("--scheduler", scheduler is not None),
            ("--workers", workers is not None), ("--boundaries", boundaries_out is not None),
            ("--criterion sign-change", criterion != "energy")) if on]
        if unsupported:
            raise ValueError(f"a 3-D map (--phi0/--phi-rate0) does not take "
                             f"{', '.join(unsupported)}")
        from tetherdyn.maps.spatial import write_spatial_map

        result = write_spatial_map(out, th, c, ratio, phi0, phi_rate0, omega0, law=law,
                                   hold=hold, stop_ramp=stop_ramp, force=force)
        if as_json:
            emit_json(result)
        else:
            print_table(f"3-D retrieval map written to {out}", [(k, v) for k, v in result.items()])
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
            table = boundaries(store.open_map(out), tol=tol, workers=threads, progress=bar)
        finally:
            bar.close()
        with io.atomic_path(boundaries_out) as tmp:
            table.to_csv(tmp, index=False, float_format="%.17g")
        result["boundaries"] = len(table)
    if as_json:
        emit_json(result)
        return
    print_table(f"retrieval map written to {out}", [(k, v) for k, v in result.items()])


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


@click.command("sweep")
@click.option("--ratio", "ratio_text", default="10", show_default=True,
              help="R values: one number, a,b,c or A:B:N.")
@click.option("--omega0", "omega0_text", default="0", show_default=True,
              help="omega0 values: one number, a,b,c or A:B:N.")
@grid_options
@engine_options
def sweep_(ratio_text: str, omega0_text: str, c_range: Any, c_points: int,
           theta0_range: Any, theta0_points: int, law: str, criterion: str,
           hold: float | None, stop_ramp: float, max_steps: float, out: str, resume: bool,
           force: bool, chunks: tuple[int, int] | None, threads: int | None,
           scheduler: str | None,
           workers: int | None, quiet: bool, as_json: bool) -> None:
    """Multi-parameter sweep theta0 x c~ x R x omega0 (local engine or Dask)."""
    from tetherdyn.maps.api import build_grid
    from tetherdyn.maps.engines import make_sweep

    ratio = parse_values("--ratio", ratio_text)
    omega0 = parse_values("--omega0", omega0_text)
    first = ratio if isinstance(ratio, float) else float(ratio[0])
    th, c = build_grid(first, c_range, c_points, theta0_range, theta0_points)
    sw = make_sweep(th, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                    chunks=chunks, stop_ramp=stop_ramp, max_steps=max_steps,
                    max_cells=in_memory_cells(out))
    warn_sign_change_reach(sw.base)
    result = run_store(sw, out, resume, force, threads, scheduler, workers, quiet)
    if as_json:
        emit_json(result)
        return
    print_table(f"sweep written to {out}", [(k, v) for k, v in result.items()])

