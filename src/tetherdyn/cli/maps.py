"""``map`` and ``sweep``: the theta0-c~ map of final states, and sweeps of maps."""

from __future__ import annotations

import math
from typing import Any

import click

from tetherdyn.cli.control import control_option, gain_option
from tetherdyn.cli.options import (
    ANGLE,
    NUMBER,
    OMEGA0_HELP,
    PHI_RATE0_HELP,
    RATIO_HELP,
    engine_options,
    grid_options,
)
from tetherdyn.cli.render import (
    TAU_UNIT,
    Progress,
    emit_json,
    note,
    print_quantities,
    status,
)
from tetherdyn.maps.schema import SUMMARY_UNITS

#: The gain axes of a controlled map (``--axes theta0,GAIN``).
GAIN_AXES = ("theta0,k", "theta0,a", "theta0,b")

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


def print_summary(title: str, result: dict[str, Any], units: dict[str, str]) -> None:
    """A map's or sweep's summary as a table of quantities with units; the shape with its
    dimensions, e.g. ``6 × 8 (c × theta0)``."""
    rows: list[tuple[str, Any, str]] = []
    for key, value in result.items():
        if key == "dims":
            continue
        if key == "shape" and "dims" in result:
            shape = " × ".join(str(n) for n in value)
            rows.append((key, f"{shape} ({' × '.join(map(str, result['dims']))})", ""))
        else:
            rows.append((key, value, TAU_UNIT if key == "hold" else units.get(key, "")))
    print_quantities(title, rows)


def in_memory_cells(out: str) -> int | None:
    """The cells that fit in memory for an output written whole (.nc); None for .zarr."""
    from tetherdyn.maps.inputs import memory_cells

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


def write_3d(writer: Any, label: str, title: str, quiet: bool, as_json: bool, *args: Any,
             **kw: Any) -> None:
    """Run a 3-D map writer (:func:`tetherdyn.maps.spatial.write_spatial_map` or
    :func:`tetherdyn.maps.spatial.write_phi_map`) with ``args`` and ``kw``, a progress
    bar of ``label``, the status lines and the output's ``note:`` lines, then print its
    summary (the JSON document, or a table under ``title``)."""
    from tetherdyn.maps.schema import SPATIAL_SUMMARY_UNITS as UNITS_3D

    bar = Progress(label, quiet)
    try:
        result = writer(*args, progress=bar, notify=status(quiet), notes=note, **kw)
    finally:
        bar.close()
    if as_json:
        emit_json(result, UNITS_3D)
    else:
        print_summary(title, result, UNITS_3D)


@click.command("map")
@click.option("--ratio", type=NUMBER, default=10.0, help=RATIO_HELP)
@click.option("--omega0", type=NUMBER, default=0.0, help=OMEGA0_HELP)
@grid_options
@engine_options
@click.option("--boundaries", "boundaries_out", type=click.Path(dir_okay=False), default=None,
              help="Also write the refined class boundaries (theta0 of each state change "
                   "per c~, rad) to FILE.csv [default: not written].")
@click.option("--tol", type=NUMBER, default=1e-10,
              help="Boundary root-finding tolerance on theta0 (rad): the Illinois regula "
                   "falsi stops when the bracket or the step is below it.")
@click.option("--phi0", type=ANGLE, default=0.0,
              help="Out-of-plane start of every cell (rad or deg): a 3-D map (state 3 = "
                   "undetermined; .zarr streamed and resumable, local threads or Dask, "
                   "--boundaries by the 3-D reference; --criterion energy or sign-change).")
@click.option("--phi-rate0", type=ANGLE, default=0.0,
              help=f"{PHI_RATE0_HELP} of every cell (3-D map).")
@click.option("--axes", type=click.Choice(["theta0,c", "theta0,phi0", *GAIN_AXES]),
              default="theta0,c",
              help="The map's axes: theta0,c (the note's Fig. 6), theta0,phi0 (a 3-D map "
                   "over (theta0, phi0) at the fixed reel rate --c), or theta0,GAIN: a "
                   "--control map over one of its gains at the reel rate --c.")
@click.option("--c", "c_fixed", type=NUMBER, default=None,
              help="Nondimensional reel rate c~ = c / Omega of a --axes theta0,phi0 map "
                   "[default: none, required there].")
@click.option("--phi0-range", type=(ANGLE, ANGLE), default=(0.0, math.radians(89.0)),
              show_default="0 89deg",
              help="phi0 axis from LO to HI inclusive (angle out of the orbital plane; rad "
                   "or deg) of a --axes theta0,phi0 map; +-90deg at rest is the orbit "
                   "normal's equilibrium (a compressed tether) and is refused.")
@click.option("--phi0-points", type=int, default=90,
              help="Number of points on the phi0 axis of a --axes theta0,phi0 map.")
@control_option("A controlled map: fly this feedback law, the --law being its command "
                "(written whole to .nc; `tetherdyn control --help`) [default: none].")
@gain_option
@click.option("--k-range", "k_range", type=(NUMBER, NUMBER), default=None,
              help="Gain axis of --axes theta0,k, LO HI [default: none].")
@click.option("--a-range", "a_range", type=(NUMBER, NUMBER), default=None,
              help="Gain axis of --axes theta0,a, LO HI [default: none].")
@click.option("--b-range", "b_range", type=(NUMBER, NUMBER), default=None,
              help="Gain axis of --axes theta0,b, LO HI [default: none].")
@click.option("--gain-points", type=int, default=31,
              help="Number of points on the gain axis of --axes theta0,GAIN.")
def map_(ratio: float, c_range: Any, c_points: int, theta0_range: Any, theta0_points: int,
         omega0: float, law: str, criterion: str, hold: float | None, stop_ramp: float,
         max_steps: float, out: str, resume: bool, force: bool,
         chunks: tuple[int, int] | None, threads: int | None,
         scheduler: str | None, workers: int | None, quiet: bool, as_json: bool,
         boundaries_out: str | None, tol: float, phi0: float, phi_rate0: float,
         axes: str, c_fixed: float | None, phi0_range: Any, phi0_points: int,
         control: str | None, gain: tuple[str, ...], k_range: Any, a_range: Any,
         b_range: Any, gain_points: int) -> None:
    """The theta0-c~ map of states that end oscillating or spinning (the note's Fig. 6),
    or with --axes theta0,phi0 the theta0-phi0 map at one c~, or with --control a
    controlled map (over theta0 and c~ or a gain)."""
    from tetherdyn.files import atomic as io
    from tetherdyn.maps.inputs import build_grid, make_sweep

    if control is not None or axes in GAIN_AXES or gain:
        from tetherdyn.cli.control import map_controlled

        _refuse_controlled_map(control, gain, axes, resume=resume, scheduler=scheduler,
                               workers=workers, boundaries_out=boundaries_out, chunks=chunks,
                               criterion=criterion, spatial=phi0 != 0.0 or phi_rate0 != 0.0)
        th, c = build_grid(ratio, c_range, c_points, theta0_range, theta0_points)
        ranges = {"k": k_range, "a": a_range, "b": b_range}
        map_controlled(control, gain, axes, th, c, c_fixed,
                       ranges.get(axes.split(",", 1)[1]), gain_points, ratio, omega0, law,
                       hold, stop_ramp, out, force, threads, as_json)
        return

    by_phi = axes == "theta0,phi0"
    spatial = phi0 != 0.0 or phi_rate0 != 0.0
    engine = {"resume": resume, "scheduler": scheduler, "workers": workers, "chunks": chunks}
    if by_phi:  # its own engine yet (computed and written whole): its declared capabilities
        _refuse_phi_map(criterion=criterion, phi0=phi0, c_range=c_range,
                        boundaries_out=boundaries_out, **engine)
    elif spatial:
        _refuse_spatial_map(criterion=criterion, c_fixed=c_fixed,
                            boundaries_out=boundaries_out, **engine)
    if by_phi:
        _write_phi_map(out, theta0_range, theta0_points, phi0_range, phi0_points, c_fixed,
                       ratio, phi_rate0, omega0, law=law, hold=hold, stop_ramp=stop_ramp,
                       force=force, max_steps=max_steps, threads=threads, quiet=quiet,
                       as_json=as_json)
        return
    th, c = build_grid(ratio, c_range, c_points, theta0_range, theta0_points)
    if boundaries_out is not None:  # checked before any work
        from tetherdyn.core import checks as _checks

        _checks.positive("--tol", tol)
        io.check_output(boundaries_out, (".csv",), force=force)
    if spatial:
        from tetherdyn.maps.schema import SPATIAL_SUMMARY_UNITS as units

        title = f"3-D retrieval map written to {out}"
        result = _run_spatial_map(out, th, c, ratio, phi0, phi_rate0, omega0, law=law,
                                  criterion=criterion, hold=hold, stop_ramp=stop_ramp,
                                  force=force, max_steps=max_steps, threads=threads,
                                  quiet=quiet, **engine)
    else:
        units, title = SUMMARY_UNITS, f"retrieval map written to {out}"
        sw = make_sweep(th, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                        chunks=chunks, stop_ramp=stop_ramp, max_steps=max_steps,
                        max_cells=in_memory_cells(out))
        warn_sign_change_reach(sw.base)
        result = run_store(sw, out, resume, force, threads, scheduler, workers, quiet)
    if boundaries_out is not None:
        result["boundaries"] = _write_boundaries(out, boundaries_out, tol=tol,
                                                 threads=threads, quiet=quiet)
    if as_json:
        emit_json(result, units)
        return
    print_summary(title, result, units)


def _refuse_controlled_map(control: str | None, gain: tuple[str, ...], axes: str, *,
                           resume: bool, scheduler: str | None, workers: int | None,
                           boundaries_out: str | None, chunks: tuple[int, int] | None,
                           criterion: str, spatial: bool) -> None:
    """Refuse a controlled map without --control, or with an option it does not take."""
    from tetherdyn.cli.control import capabilities

    unsupported = capabilities().refused({
        "--resume": resume, "--scheduler": scheduler is not None,
        "--workers": workers is not None, "--boundaries": boundaries_out is not None,
        "--chunks (written whole)": chunks is not None, f"--criterion {criterion}": True})
    unsupported += [name for name, on in (
        ("--phi0/--phi-rate0", spatial), ("--axes theta0,phi0", axes == "theta0,phi0")) if on]
    if control is None:
        raise ValueError(f"{'--gain' if gain else '--axes ' + axes} needs --control")
    if unsupported:
        raise ValueError(f"a controlled map does not take {', '.join(unsupported)}")


def _refuse_phi_map(*, criterion: str, resume: bool, scheduler: str | None,
                    workers: int | None, boundaries_out: str | None,
                    chunks: tuple[int, int] | None, phi0: float, c_range: Any) -> None:
    """Refuse the options a --axes theta0,phi0 map does not take (its declared
    capabilities, and the axes it sets itself)."""
    from tetherdyn.maps.spatial import CAPABILITIES

    unsupported = CAPABILITIES.refused({
        f"--criterion {criterion}": True, "--resume": resume,
        "--scheduler": scheduler is not None, "--workers": workers is not None,
        "--boundaries": boundaries_out is not None, "--chunks": chunks is not None})
    unsupported += [name for name, on in (
        ("--phi0 (use --phi0-range)", phi0 != 0.0),
        ("--c-range (use --c)", c_range is not None)) if on]
    if unsupported:
        raise ValueError(f"a theta0,phi0 map does not take {', '.join(unsupported)}")


def _refuse_spatial_map(*, criterion: str, c_fixed: float | None, resume: bool,
                        scheduler: str | None, workers: int | None,
                        boundaries_out: str | None, chunks: tuple[int, int] | None) -> None:
    """Refuse the options a 3-D map (--phi0/--phi-rate0) does not take."""
    from tetherdyn.maps.spatial_sweep import refuse_options

    if c_fixed is not None:
        raise ValueError("a 3-D map (--phi0/--phi-rate0) does not take --c (use --axes "
                         "theta0,phi0)")
    refuse_options("a 3-D map (--phi0/--phi-rate0)", criterion=criterion,
                   resume=resume, scheduler=scheduler is not None,
                   workers=workers is not None, chunks=chunks is not None,
                   boundaries=boundaries_out is not None)


def _write_phi_map(out: str, theta0_range: Any, theta0_points: int, phi0_range: Any,
                   phi0_points: int, c_fixed: float | None, ratio: float, phi_rate0: float,
                   omega0: float, *, law: str, hold: float | None, stop_ramp: float,
                   force: bool, max_steps: float, threads: int | None, quiet: bool,
                   as_json: bool) -> None:
    """Write the --axes theta0,phi0 map at the reel rate --c and print its summary."""
    from tetherdyn.core import checks as _checks
    from tetherdyn.maps.spatial import write_phi_map

    if c_fixed is None:
        raise ValueError("--axes theta0,phi0 needs the reel rate --c")
    th = _checks.grid("theta0", theta0_range[0], theta0_range[1], theta0_points)
    ph = _checks.grid("phi0", phi0_range[0], phi0_range[1], phi0_points)
    write_3d(write_phi_map, "rows (phi0)", f"theta0-phi0 map written to {out}", quiet,
             as_json, out, th, ph, c_fixed, ratio, phi_rate0, omega0, law=law,
             hold=hold, stop_ramp=stop_ramp, force=force, max_steps=max_steps,
             threads=threads)


def _run_spatial_map(out: str, th: Any, c: Any, ratio: float, phi0: float, phi_rate0: float,
                     omega0: float, *, law: str, criterion: str, hold: float | None,
                     stop_ramp: float, force: bool, resume: bool, max_steps: float,
                     threads: int | None, scheduler: str | None, workers: int | None,
                     chunks: tuple[int, int] | None, quiet: bool) -> dict[str, Any]:
    """Write the 3-D map (--phi0/--phi-rate0) with a progress bar; its summary."""
    from tetherdyn.maps.spatial import write_spatial_map

    bar = Progress("chunks", quiet)
    try:
        return write_spatial_map(out, th, c, ratio, phi0, phi_rate0, omega0, law=law,
                                 criterion=criterion, hold=hold, stop_ramp=stop_ramp,
                                 force=force,
                                 resume=resume, max_steps=max_steps, threads=threads,
                                 scheduler=scheduler, workers=workers, chunks=chunks,
                                 progress=bar, notify=status(quiet), notes=note)
    finally:
        bar.close()


def _write_boundaries(out: str, boundaries_out: str, *, tol: float, threads: int | None,
                      quiet: bool) -> int:
    """Refine the class boundaries of the map written to ``out`` and write them to
    ``boundaries_out`` (CSV, atomically); the number of rows."""
    from tetherdyn.files import atomic as io
    from tetherdyn.maps.boundary import boundaries
    from tetherdyn.maps.outputs import open_map

    bar = Progress("boundaries (rows)", quiet)
    try:  # Ctrl-C here leaves the finished map as it is and writes no CSV
        ds = open_map(out)
        table = boundaries(ds, tol=tol, workers=threads, progress=bar)
    finally:
        bar.close()
    from tetherdyn.maps.boundary import write_csv

    with io.atomic_path(boundaries_out) as tmp:
        write_csv(table, tmp, ds.attrs)
    return len(table)


@click.command("sweep")
@click.option("--ratio", "ratio_text", default="10",
              help="Length ratios R = L_i / L_f (nondimensional): one number, a,b,c or "
                   "A:B:N (N values from A to B inclusive).")
@click.option("--omega0", "omega0_text", default="0",
              help="Initial rates d theta / d tau (rad per unit tau): one number, a,b,c or "
                   "A:B:N.")
@click.option("--phi0", "phi0_text", default=None,
              help="phi0 values (rad or deg): one, a,b,c or A:B:N, e.g. 0:10deg:6: a 3-D "
                   "sweep (state 3 = undetermined; --hold its hold; local threads or Dask, "
                   ".zarr resumable; --criterion energy or sign-change) [default: none, a "
                   "planar sweep].")
@grid_options
@engine_options
@control_option("A controlled sweep: fly this feedback law at every R and omega0, the "
                "--law being its command (local threads; written whole to .nc; "
                "`tetherdyn control --help`) [default: none].")
@gain_option
def sweep_(ratio_text: str, omega0_text: str, phi0_text: str | None, c_range: Any,
           c_points: int, theta0_range: Any, theta0_points: int, law: str, criterion: str,
           hold: float | None, stop_ramp: float, max_steps: float, out: str, resume: bool,
           force: bool, chunks: tuple[int, int] | None, threads: int | None,
           scheduler: str | None,
           workers: int | None, quiet: bool, as_json: bool, control: str | None,
           gain: tuple[str, ...]) -> None:
    """Multi-parameter sweep theta0 x c~ x R x omega0 (local engine or Dask)."""
    from tetherdyn.core.checks import sweep_values
    from tetherdyn.maps.inputs import build_grid, make_sweep

    ratio = sweep_values("--ratio", ratio_text)
    omega0 = sweep_values("--omega0", omega0_text)
    inputs = {"ratio": ratio, "omega0": omega0}  # echoed as values, not as the text given
    first = ratio if isinstance(ratio, float) else float(ratio[0])
    th, c = build_grid(first, c_range, c_points, theta0_range, theta0_points)
    if control is not None or gain:
        from tetherdyn.cli.control import capabilities, sweep_controlled

        unsupported = ["--phi0"] if phi0_text is not None else []
        unsupported += capabilities().refused({
            "--resume": resume, "--scheduler": scheduler is not None,
            "--workers": workers is not None, "--chunks (written whole)": chunks is not None,
            f"--criterion {criterion}": True})
        if control is None:
            raise ValueError("--gain needs --control")
        if unsupported:
            raise ValueError(f"a controlled sweep does not take {', '.join(unsupported)}")
        sweep_controlled(control, gain, th, c, ratio, omega0, law, hold, stop_ramp, out,
                         force, threads, as_json, inputs)
        return
    if phi0_text is not None:
        from tetherdyn.maps.spatial_sweep import run_cli

        bar = Progress("chunks", quiet)
        try:
            result = run_cli(phi0_text, th, c, ratio, omega0, law=law, criterion=criterion,
                             hold=hold, stop_ramp=stop_ramp, max_steps=max_steps, out=out,
                             resume=resume, force=force, chunks=chunks, threads=threads,
                             scheduler=scheduler, workers=workers, progress=bar,
                             notify=status(quiet), notes=note)
        finally:
            bar.close()
    else:
        sw = make_sweep(th, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                        chunks=chunks, stop_ramp=stop_ramp, max_steps=max_steps,
                        max_cells=in_memory_cells(out))
        warn_sign_change_reach(sw.base)
        result = run_store(sw, out, resume, force, threads, scheduler, workers, quiet)
    if as_json:
        emit_json(result, SUMMARY_UNITS, inputs=inputs)
        return
    print_summary(f"sweep written to {out}", result, SUMMARY_UNITS)

