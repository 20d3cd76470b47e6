"""``optimize``: the time-optimal reel-in of a mission, re-flown and designed before GO."""

from __future__ import annotations

import math
from typing import Any

import click

from tetherdyn.cli.render import Progress, emit_json

#: The mission inputs of ``design`` that the optimum depends on (same names, same units).
MISSION_FLAGS = (
    ("--altitude", "Circular-orbit altitude (length, e.g. 300km)."),
    ("--radius", "Or the orbit radius from Earth's centre (length)."),
    ("--mass-a", "End mass a (mass, e.g. 1e5kg)."),
    ("--mass-b", "End mass b (mass, e.g. 500kg)."),
    ("--length-initial", "Initial tether length L_i (length, e.g. 20km)."),
    ("--length-final", "Final tether length L_f (length, e.g. 2km)."),
    ("--omega0", "Initial rate d theta / dt (angle per time) [default: 0]."),
    ("--hold", "Hold after the reel-in, re-flown and designed (time) [default: one orbit]."),
    ("--amplitude-limit", "Largest final libration amplitude (angle, e.g. 25deg) "
                          "[default: 90deg]."),
    ("--tension-limit", "Smallest tension throughout (force) [default: 0 N, taut]."),
    ("--tension-max", "Largest tension throughout (force) [default: no limit]."),
    ("--reel-speed-max", "Largest reel speed abs(dL/dt) (speed, e.g. 5m/s) "
                         "[default: no limit]."),
    ("--reel-accel-max", "Largest reel acceleration abs(d2L/dt2) (e.g. 0.01m/s^2) "
                         "[default: no limit]."),
)
#: Rows of the text output: (key, label, unit).
ROWS = (
    ("t_reel", "reel-in time, start to rest", "s"),
    ("fastest_exponential_duration", "fastest exponential design, flown (with its stop)", "s"),
    ("fastest_exponential_t_reel", "fastest exponential design, t_reel = ln R / c", "s"),
    ("speedup", "exponential's duration / optimum's", "1"),
    ("theta0", "start angle θ₀", "rad"),
    ("amplitude_end", "final amplitude from θ₀", "rad"),
    ("amplitude_worst", "worst final amplitude over θ₀ ± error", "rad"),
    ("tension_min", "least tension from θ₀", "N"),
    ("tension_max", "greatest tension from θ₀", "N"),
    ("iterations", "IPOPT iterations", "1"),
)


def _mission_options(f: Any) -> Any:
    for flag, text in reversed(MISSION_FLAGS):
        f = click.option(flag, default=None, help=text)(f)
    return f


@click.command()
@_mission_options
@click.option("--preset", default=None, help="A mission to start from (as design's; "
              "`tetherdyn design --preset list`) [default: none].")
@click.option("--config", "config", type=click.Path(dir_okay=False), default=None,
              help="TOML file of design's keys (flags override it) [default: none].")
@click.option("--angle-error", default="1deg", show_default=True,
              help="Start-angle error the profile must tolerate (angle): the starts "
                   "theta0 +- it are flown too, and the design of the profile checks the "
                   "whole window.")
@click.option("--nodes", type=click.IntRange(8, 1000), default=60, show_default=True,
              help="Collocation intervals (3 Legendre points each).")
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Write the profile to FILE.csv: time_s,length_m,speed_m_s,accel_m_s2,"
                   "tension_N, units on # lines; fly it with --law table:FILE.csv "
                   "[default: a temporary file, for the re-flight].")
@click.option("--plot", "plot", type=click.Path(dir_okay=False), default=None,
              help="Write the figure against the fastest exponential design (.png, .pdf, "
                   ".svg) [default: none].")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (SI units, angles rad) instead of the table.")
@click.option("--force", is_flag=True, help="Replace an existing --out or --plot FILE.")
def optimize(preset: str | None, config: str | None, angle_error: str, nodes: int,
             out: str | None, plot: str | None, as_json: bool, force: bool,
             **flags: Any) -> None:
    """The shortest reel-in profile (and start angle) that ends librating within the
    amplitude limit, taut throughout, at rest (direct collocation, CasADi + IPOPT, from
    the fastest exponential design), re-flown with the project's integrator and designed
    (`design --law table:`): GO only if they agree with the optimiser and the design is GO.
    Needs the optimize extra: pip install 'tetherdyn[optimize]'."""
    import os
    import tempfile

    from tetherdyn.files import check_output
    from tetherdyn.mission import units
    from tetherdyn.mission.config import design_layers, merge_layers, mission_from
    from tetherdyn.mission.optimize import optimize as run
    from tetherdyn.mission.optimize import verify, write_profile

    err = units.parse(angle_error, "angle", "--angle-error")
    if not 0.0 <= err < math.radians(20.0):
        raise ValueError(f"--angle-error must be from 0 to 20deg, got {angle_error!r}")
    for path, suffixes in ((out, (".csv",)), (plot, (".png", ".pdf", ".svg"))):
        if path is not None:
            check_output(path, suffixes, force=force)
    merged = merge_layers(design_layers(preset, config, flags))
    if merged.get("duration") is None and merged.get("rate") is None:
        merged["duration"] = 3 * 3600.0  # not used: the duration is the answer
    mission = mission_from(merged)
    with Progress.status("optimize: the fastest exponential design, then IPOPT"):
        opt = run(mission, err, nodes=nodes)
    with tempfile.TemporaryDirectory() as tmp:
        path = out if out is not None else os.path.join(tmp, "profile.csv")
        write_profile(opt, path)
        with Progress.status("optimize: the optimum re-flown and designed"):
            verify(opt, path)
        if out is None:
            opt.verification["law"] = "table:(temporary; give --out to keep it)"
    if plot is not None:
        from tetherdyn.mission.optimize import exponential_profile
        from tetherdyn.plots.design import save_optimum

        save_optimum(opt, exponential_profile(opt), plot)
    summary = opt.summary()
    if as_json:
        emit_json({**summary, "mission": {k: getattr(opt.mission, k) for k in (
            "altitude", "mass_a", "mass_b", "length_initial", "length_final",
            "amplitude_limit", "tension_limit")}}, opt.UNITS,
            inputs={"angle_error": err, "nodes": nodes})
        return
    _table(summary)


def _table(s: dict[str, Any]) -> None:
    from tetherdyn.mission.units import format_quantity

    v = s["verification"]
    verdict = "GO" if s["go"] else "NO-GO"
    click.echo(f"time-optimal retrieval: {verdict} (IPOPT: {s['status']})")
    rows = [(label, format_quantity(s[key], unit)) for key, label, unit in ROWS]
    rows += [("re-flown final amplitude (simulate)", format_quantity(v["amplitude_end"], "rad")),
             ("re-flown least tension (simulate)", format_quantity(v["tension_min"], "N")),
             ("re-flight agrees with the optimiser", format_quantity(v["agree"], "")),
             ("design --law table: of the profile", "GO" if v["design_go"] else
              "NO-GO (" + ", ".join(v["design_failed_checks"]) + ")"),
             ("profile", v["law"])]
    width = max(len(r[0]) for r in rows) + 3
    for label, value in rows:
        click.echo(f"{label:<{width}}{value}")
