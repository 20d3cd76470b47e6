"""``validate``: the dumbbell against a higher-fidelity model."""

from __future__ import annotations

import click
import numpy as np

from tetherdyn.cli.control import control_option, gain_option, parse_gains
from tetherdyn.cli.options import (
    ANGLE,
    NUMBER,
    RATIO_HELP,
    STOP_RAMP_HELP,
    TAU,
    THETA0_HELP,
    json_option,
    law_option,
    max_steps_option,
    phi_rate0_option,
)
from tetherdyn.cli.render import Progress, emit_json, print_quantities
from tetherdyn.core import limits
from tetherdyn.core.control import CONTROLLERS, TENSION

#: The laws validate flies in the inertial model: the tension laws (length a state).
TENSION_NAMES = tuple(n for n, c in CONTROLLERS.items() if c.kind == TENSION)


@click.command()
@click.option("--altitude", required=True,
              help="Orbit (perigee) altitude (length, e.g. 300km; a bare number is m).")
@click.option("--mass-a", required=True,
              help="End mass a, the upper one: farther from the Earth at theta = 0 (mass, "
                   "e.g. 1e5kg; bare: kg).")
@click.option("--mass-b", required=True,
              help="End mass b, the lower one (mass, e.g. 500kg; bare: kg).")
@click.option("--length-initial", required=True,
              help="Initial tether length L_i (length, e.g. 20km).")
@click.option("--ratio", type=NUMBER, default=None,
              help=f"{RATIO_HELP} Or give --length-final.")
@click.option("--length-final", default=None,
              help="Or the final tether length L_f (length, e.g. 2km).")
@click.option("--c", "c", type=NUMBER, default=None,
              help="Nondimensional reel rate c~ = c / n, n the mean motion (or --rate, or "
                   "--duration).")
@click.option("--rate", default=None,
              help="Or the exponential law's rate c = -L'/L (1/s, e.g. 2e-4 1/s).")
@click.option("--duration", default=None,
              help="Or the reel-in duration t_r (time, e.g. 3h; bare: s).")
@click.option("--theta0", type=ANGLE, default=None,
              help=f"{THETA0_HELP} Required but with --gap-map (its grid gives it).")
@click.option("--omega0", default="0",
              help="Initial rate: a bare number is d theta / d tau (nondimensional, tau = n t "
                   "with n the mean motion; theta from the local vertical), one with a unit "
                   "d theta / dt (e.g. 0.01deg/s); at the start (perigee).")
@click.option("--phi0", type=ANGLE, default=0.0,
              help="Initial angle out of the orbital plane (rad or deg): 3-D models.")
@phi_rate0_option()
@click.option("--eccentricity", type=NUMBER, default=0.0,
              help=f"Orbit eccentricity (0 <= e <= {limits.MAX_ECCENTRICITY:g}); the reel-in "
                   "starts at perigee, --altitude is the perigee's (the reduced model then "
                   "integrates in true anomaly).")
@click.option("--j2", is_flag=True, help="Add Earth's J2 (equatorial orbit).")
@click.option("--elastic", default=None,
              help="Elastic tether of axial stiffness EA (N, e.g. 1e7N) [default: rigid].")
@click.option("--damping", default="0",
              help="Elastic tether damping D (N s/m; a number, or e.g. '50 N s/m').")
@click.option("--beads", type=int, default=None,
              help="Add the lumped-mass tether of N beads (1 to 1000), reeled in at mass a's "
                   "reel; takes --elastic (EA), --damping and --tether-density.")
@click.option("--tether-density", default=None,
              help="The bead tether's linear density (e.g. 8g/m; bare: kg/m).")
@click.option("--drag", is_flag=True,
              help="Drag of an exponential atmosphere on the beads [default: off].")
@click.option("--gap-map", is_flag=True,
              help="Instead of one run: the dumbbell and the bead model over a theta0-c~ grid "
                   "of the mission (--c-points, --theta0-points, --c-range, --theta0-range), "
                   "written to --out FILE.nc.")
@click.option("--c-range", type=(NUMBER, NUMBER), default=None,
              help="Gap map: c~ from LO to HI inclusive [default: (0, 0.75] without 0].")
@click.option("--c-points", type=int, default=8, help="Gap map: points on the c~ axis.")
@click.option("--theta0-range", type=(ANGLE, ANGLE), default=limits.MAP_THETA0_RANGE,
              show_default="-pi/2 pi/2", help="Gap map: theta0 from LO to HI inclusive.")
@click.option("--theta0-points", type=int, default=8,
              help="Gap map: points on the theta0 axis.")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Gap map: the output FILE.nc (CF NetCDF).")
@click.option("--threads", type=int, default=None,
              help="Gap map: cells run at once [default: all cores].")
@click.option("--hold", default=None,
              help=f"Hold after the reel-in for the verdict, in {TAU}, or a time with a "
                   "unit, e.g. 3h [default: 4 pi, two orbits].")
@law_option()
@click.option("--stop-ramp", default="0",
              help=STOP_RAMP_HELP + " Or a time with a unit, e.g. 2min.")
@json_option()
@click.option("--plot", "plot_file", type=click.Path(dir_okay=False), default=None,
              help="Write an overlay of theta(tau) to FILE (.png/.pdf/.svg) [default: none].")
@click.option("--force", is_flag=True,
              help="Overwrite an existing --plot or --out FILE (one tetherdyn wrote).")
@max_steps_option(limits.VALIDATE_MAX_STEPS, "integrator steps")
@control_option("Fly this tension law in the dumbbell and in the inertial model, each "
                "from its own state (the --law its command; `tetherdyn control --help`) "
                "[default: none, the open-loop law].", TENSION_NAMES)
@gain_option
def validate(altitude: str, mass_a: str, mass_b: str, length_initial: str,
             ratio: float | None, length_final: str | None, c: float | None,
             rate: str | None, duration: str | None, theta0: float | None, omega0: str,
             phi0: float, phi_rate0: float, eccentricity: float, j2: bool,
             elastic: str | None, damping: str, beads: int | None, tether_density: str | None,
             drag: bool, gap_map: bool, c_range: tuple[float, float] | None, c_points: int,
             theta0_range: tuple[float, float], theta0_points: int, out: str | None,
             threads: int | None, hold: str | None, law: str, stop_ramp: str,
             as_json: bool, plot_file: str | None, force: bool, max_steps: float,
             control: str | None = None, gain: tuple[str, ...] = ()) -> None:
    """Check the dumbbell's prediction against a higher-fidelity model.

    On an elliptic orbit (--eccentricity e > 0) the reel-in starts with the centre of mass
    at perigee; tau = n t with n = sqrt(mu / a^3) the mean motion (one orbit is tau = 2 pi),
    c~ = c / n, and --omega0 is d theta / d tau at that start, i.e. theta_dot(0) / n
    relative to the local vertical. A start out of the plane (--phi0, --phi-rate0) compares
    the 3-D dumbbell with a 3-D inertial two-mass model.

    Mass a is the upper end: theta is the angle of the tether vector from mass b to mass
    a from the local vertical, so at theta = 0 mass a is farther from the Earth (the JSON
    says ``upper_mass: "a"``; swap the masses for the other way up). ``verdicts_agree``
    compares the libration verdicts; ``slack_agree`` the slack verdicts (the tension <= 0
    anywhere, an abrupt stop's push included), with a warning line (also in the JSON
    ``warnings``) when the higher-fidelity model goes slack where the rigid one does not:
    its slack intervals and snap load.

    --beads N adds a lumped-mass tether (N beads of the --tether-density, segments of
    --elastic EA and --damping that pull only, reeled in at mass a's reel; its keys end in
    ``_beads``, and ``tether_mass`` is given); ``verdicts_agree`` and ``slack_agree`` then
    cover all three models. --gap-map runs the dumbbell and the bead model over a theta0-c~
    grid and writes their states, agreement and amplitude difference to --out FILE.nc.
    """
    # the options as given (echoed as the JSON's "inputs"), before any local name is bound
    given = {k: v for k, v in locals().items() if k not in ("as_json", "plot_file", "force")}
    if gap_map:
        if plot_file is not None:
            raise ValueError("--plot is for one run, not --gap-map")
        _gap_map(given, force=force, as_json=as_json)
        return
    gap_given = [k for k in GAP_ONLY if given[k] is not None]
    if gap_given:
        raise ValueError(f"--{gap_given[0].replace('_', '-')} is an option of --gap-map")
    for k in ("gap_map", *GAP_ONLY, *GAP_DEFAULTS):
        del given[k]  # a single run echoes its own options only
    if theta0 is None:
        raise ValueError("--theta0 is required (the initial angle; only --gap-map takes it "
                         "from its grid)")
    from tetherdyn.core import checks as _checks
    from tetherdyn.fidelity import inputs
    from tetherdyn.fidelity.compare import compare
    from tetherdyn.files import atomic as io
    from tetherdyn.mission import units
    from tetherdyn.reports import validate_text

    m = inputs.manoeuvre_from_options(**inputs.pick(given))
    if control is not None or gain:
        _validate_controlled(m, control, gain, given, j2=j2, max_steps=max_steps,
                             as_json=as_json)
        return
    ea = None if elastic is None else units.parse(elastic, "force", "--elastic")
    if ea is not None and ea <= 0:
        raise ValueError(f"--elastic EA must be > 0 N, got {ea:g}")
    d = _checks.nonnegative("--damping (N s/m)", units.parse(damping, "damping", "--damping"))
    if ea is not None:
        from tetherdyn.fidelity.elastic import check_tether

        check_tether(ea, d)
    rho = _density(tether_density)
    if plot_file is not None:
        io.check_output(plot_file, (".png", ".pdf", ".svg"), force=force)
    bar = Progress("tau", False)
    try:
        out, red, hi = compare(m, j2=j2, elastic=ea, damping=d, max_steps=max_steps,
                               progress=bar, beads=beads, density=rho, drag=drag)
    finally:
        bar.close()
    if plot_file is not None:
        from tetherdyn import __version__
        from tetherdyn.plots.fidelity import plot_overlay

        fig = plot_overlay(red, hi)
        # checked again: the file may have appeared while the models ran
        io.check_output(plot_file, (".png", ".pdf", ".svg"), force=force)
        with io.atomic_path(plot_file) as tmp:  # the Creator marks the file as tetherdyn's
            fig.savefig(tmp, format=plot_file.rsplit(".", 1)[1].lower(), dpi=200,
                        metadata={"Creator": f"tetherdyn {__version__}"})
        out["plot"] = plot_file
    extra = {} if beads is None else {"beads": beads, "tether_density": rho, "drag": drag}
    inputs.envelope(out, m, given=given, elastic=ea, damping=d, j2=j2, max_steps=max_steps,
                    **extra)
    if as_json:
        emit_json(out)
        return
    click.echo(validate_text.render(out))


#: Units of ``validate --control``'s JSON.
CONTROL_UNITS = {"theta_end_reduced": "rad", "theta_end_inertial": "rad",
                 "omega_end_reduced": "1", "omega_end_inertial": "1",
                 "length_final_reduced": "m", "length_final_inertial": "m",
                 "tension_min_reduced": "N", "tension_min_inertial": "N",
                 "max_difference": "1"}


def _validate_controlled(m, control: str | None, gain: tuple[str, ...], given: dict, *,
                         j2: bool, max_steps: float, as_json: bool) -> None:
    """``validate --control``: the dumbbell and the inertial model fly the same tension law,
    each from its own state (:func:`tetherdyn.fidelity.inertial.simulate_inertial_controlled`),
    compared at the end of the run."""
    from tetherdyn.fidelity.inertial import simulate_inertial_controlled
    from tetherdyn.maps.control import fly_controlled

    if control is None:
        raise ValueError("--gain needs --control")
    other = [name for name, on in (
        ("--elastic", given["elastic"] is not None), ("--beads", given["beads"] is not None),
        ("--plot", False), ("--phi0/--phi-rate0", m.spatial),
        ("--eccentricity", m.eccentricity > 0.0)) if on]
    if other:
        raise ValueError(f"validate --control flies the inertial rigid model on a circular "
                         f"orbit: it does not take {', '.join(other)}")
    gains = parse_gains(gain)
    s, _ = fly_controlled(m.c, m.ratio, m.theta0, control, gains, omega0=m.omega0,
                          law=m.law, stop_ramp=m.stop_ramp, hold=m.hold)
    bar = Progress("tau", False)
    try:
        hi = simulate_inertial_controlled(m, control, gains, j2=j2, max_steps=max_steps,
                                          progress=bar)
    finally:
        bar.close()
    scale = m.m_bar * m.orbit_rate ** 2 * m.length_initial
    th_hi, om_hi = float(hi.theta[-1]), float(hi.omega[-1])
    out = {"control": control, "gains": s["gains"], "model": hi.model,
           "theta_end_reduced": s["theta_end"], "theta_end_inertial": th_hi,
           "omega_end_reduced": s["omega_end"], "omega_end_inertial": om_hi,
           "state_reduced": s["state"], "state_inertial": hi.state,
           "length_final_reduced": s["length_final"] * m.length_initial,
           "length_final_inertial": float(hi.extra["length"][-1]),
           "tension_min_reduced": s["tension_min"] * scale,
           "tension_min_inertial": hi.tension_min,
           "max_difference": max(abs(s["theta_end"] - th_hi), abs(s["omega_end"] - om_hi),
                                 abs(s["length_final"] - hi.extra["length"][-1]
                                     / m.length_initial)),
           "verdicts_agree": s["state"] == hi.state}
    if as_json:
        emit_json(out, CONTROL_UNITS, inputs=given)
        return
    print_quantities(f"{control}: the dumbbell against the {hi.model} model", [
        ("theta at the end, dumbbell", out["theta_end_reduced"], "rad"),
        ("theta at the end, inertial", th_hi, "rad"),
        ("length at the end, dumbbell", out["length_final_reduced"], "m"),
        ("length at the end, inertial", out["length_final_inertial"], "m"),
        ("least tension, dumbbell", out["tension_min_reduced"], "N"),
        ("least tension, inertial", out["tension_min_inertial"], "N"),
        ("largest end difference of theta (rad), theta' and L / Li", out["max_difference"],
         ""),
        ("verdicts agree", "yes" if out["verdicts_agree"] else "no", "")])


#: The options that only the gap map takes, and those it sets itself.
GAP_ONLY = ("c_range", "out", "threads")
GAP_DEFAULTS = ("c_points", "theta0_points", "theta0_range")
GRID_SET = ("c", "rate", "duration", "theta0")


def _density(text: str | None) -> float | None:
    """``--tether-density`` in kg/m (None: not given)."""
    from tetherdyn.mission import units

    return None if text is None else units.parse(text, "linear density", "--tether-density")


def _gap_map(given: dict, *, force: bool, as_json: bool) -> None:
    """``validate --gap-map``: the dumbbell and the bead model over the grid, to --out."""
    from tetherdyn.fidelity import inputs
    from tetherdyn.fidelity.beads_gap import check_gap_out, gap_map, write_gap_map
    from tetherdyn.fidelity.compare import bead_tether
    from tetherdyn.maps.inputs import build_grid
    from tetherdyn.mission import units

    set_by_grid = [f"--{k.replace('_', '-')}" for k in GRID_SET if given.get(k) is not None]
    if set_by_grid:
        raise ValueError(f"the gap map's grid sets c~ and theta0: drop {', '.join(set_by_grid)}")
    if given["out"] is None:
        raise ValueError("--gap-map needs --out FILE.nc")
    if given["threads"] is not None and not 1 <= given["threads"] <= 256:
        raise ValueError(f"--threads must be from 1 to 256, got {given['threads']}")
    ea = None if given["elastic"] is None else units.parse(given["elastic"], "force", "--elastic")
    d = units.parse(given["damping"], "damping", "--damping")
    if given["beads"] is None:
        raise ValueError("--gap-map needs --beads N (the bead model it compares)")
    tether = bead_tether(given["beads"], _density(given["tether_density"]), ea, d,
                          given["drag"])
    base = {**inputs.pick(given), "c": 0.5, "theta0": 0.0}
    m = inputs.manoeuvre_from_options(**base)
    if m.spatial or m.eccentricity > 0.0 or given["j2"]:
        raise ValueError("the gap map is planar on a circular orbit: drop --phi0, "
                         "--phi-rate0, --eccentricity and --j2")
    theta0, c = build_grid(m.ratio, given["c_range"], given["c_points"],
                           given["theta0_range"], given["theta0_points"])
    check_gap_out(given["out"], force=force)
    bar = Progress("cells", False)
    try:
        ds = gap_map(m, tether, c, theta0, threads=given["threads"],
                     max_steps=given["max_steps"], progress=bar)
    finally:
        bar.close()
    write_gap_map(ds, given["out"], force=force)
    agree = int(ds["agree"].sum())
    diff = ds["amplitude_difference"]
    summary = {"out": given["out"], "cells": int(ds["agree"].size), "agree": agree,
               "disagree": int(ds["agree"].size) - agree - ds.attrs["failed"],
               "failed": ds.attrs["failed"], "tether_mass": tether.mass(m),
               "max_amplitude_difference": float(np.nanmax(np.abs(diff)))
               if np.isfinite(diff).any() else None, "seconds": ds.attrs["seconds"]}
    if as_json:
        emit_json(summary, {"tether_mass": "kg", "max_amplitude_difference": "rad",
                            "seconds": "s", "cells": "1", "agree": "1", "disagree": "1",
                            "failed": "1"})
        return
    amp = summary["max_amplitude_difference"]
    failed = f" ({summary['failed']} bead runs past their cap)" if summary["failed"] else ""
    click.echo(f"gap map: {summary['agree']} of {summary['cells']} cells agree{failed} "
               f"(dumbbell against {tether.beads} beads, tether mass "
               f"{summary['tether_mass']:.4g} kg); largest amplitude difference "
               + ("none (no cell librates in both)" if amp is None else f"{amp:.3g} rad")
               + f"; written to {given['out']}")
