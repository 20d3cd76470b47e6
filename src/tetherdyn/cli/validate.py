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

#: The tension laws (length a state); validate flies every law since issue 25's rate law on
#: the two-mass models (kept for its importers).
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
@control_option("Fly this law in the dumbbell and in a two-mass model, each from its own "
                "state (the --law its command; `tetherdyn control --help`): the inertial "
                "rigid model, or with --elastic the elastic tether through its winch "
                "[default: none, the open-loop law].")
@gain_option
@click.option("--winch-mass", default=None,
              help="With --control (a tension law) and --elastic: the brake winch's drum "
                   "mass J / r^2 referred to the tether (mass, e.g. 10kg; bare: kg) "
                   "[default: 10 kg].")
def validate(altitude: str, mass_a: str, mass_b: str, length_initial: str,
             ratio: float | None, length_final: str | None, c: float | None,
             rate: str | None, duration: str | None, theta0: float | None, omega0: str,
             phi0: float, phi_rate0: float, eccentricity: float, j2: bool,
             elastic: str | None, damping: str, beads: int | None, tether_density: str | None,
             drag: bool, gap_map: bool, c_range: tuple[float, float] | None, c_points: int,
             theta0_range: tuple[float, float], theta0_points: int, out: str | None,
             threads: int | None, hold: str | None, law: str, stop_ramp: str,
             as_json: bool, plot_file: str | None, force: bool, max_steps: float,
             control: str | None = None, gain: tuple[str, ...] = (),
             winch_mass: str | None = None) -> None:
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
    if control is None and not gain and winch_mass is not None:
        raise ValueError("--winch-mass is an option of --control (with --elastic)")
    if control is not None or gain:
        _validate_controlled(m, control, gain, given, j2=j2, max_steps=max_steps,
                             as_json=as_json, plot_file=plot_file, force=force)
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
        out["plot"] = _save_overlay(red, hi, plot_file, force)
    extra = {} if beads is None else {"beads": beads, "tether_density": rho, "drag": drag}
    inputs.envelope(out, m, given=given, elastic=ea, damping=d, j2=j2, max_steps=max_steps,
                    **extra)
    if as_json:
        emit_json(out)
        return
    click.echo(validate_text.render(out))


def _save_overlay(red, hi, plot_file: str, force: bool) -> str:
    """Write the overlay of theta(tau) of the two runs to ``plot_file``, atomically."""
    from tetherdyn import __version__
    from tetherdyn.files import atomic as io
    from tetherdyn.plots.fidelity import plot_overlay

    fig = plot_overlay(red, hi)
    # checked again: the file may have appeared while the models ran
    io.check_output(plot_file, (".png", ".pdf", ".svg"), force=force)
    with io.atomic_path(plot_file) as tmp:  # the Creator marks the file as tetherdyn's
        fig.savefig(tmp, format=plot_file.rsplit(".", 1)[1].lower(), dpi=200,
                    metadata={"Creator": f"tetherdyn {__version__}"})
    return plot_file


#: Units of ``validate --control``'s JSON (the model's keys end in ``_inertial`` or
#: ``_elastic``).
CONTROL_UNITS = {**{f"{k}_{model}": u for model in ("reduced", "inertial", "elastic")
                    for k, u in (("theta_end", "rad"), ("omega_end", "1"),
                                 ("length_final", "m"), ("tension_min", "N"),
                                 ("tension_max", "N"), ("tau_reel", "1"))},
                 "gains.*": "1", "length_unstretched_final_elastic": "m",
                 "slack_intervals_elastic": "1",
                 "stiffness": "N",
                 "damping": "N s/m", "winch_mass": "kg", "theta_end_difference": "rad",
                 "omega_end_difference": "1", "length_final_difference": "m",
                 "tau_reel_difference": "1", "max_difference": "1"}


def _validate_controlled(m, control: str | None, gain: tuple[str, ...], given: dict, *,
                         j2: bool, max_steps: float, as_json: bool,
                         plot_file: str | None = None, force: bool = False) -> None:
    """``validate --control``: the dumbbell and a two-mass model fly the same law, each from
    its own state, compared at the end of the run: the inertial rigid model
    (:func:`tetherdyn.fidelity.inertial.simulate_inertial_controlled`), or with
    --elastic EA the elastic tether through its winch
    (:func:`tetherdyn.fidelity.elastic.simulate_elastic_controlled`)."""
    from tetherdyn.maps.control import fly_controlled

    elastic = given["elastic"] is not None
    rate_law = _check_controlled(m, control, given, elastic=elastic)
    gains = parse_gains(gain)
    if plot_file is not None:
        from tetherdyn.files import atomic as io

        io.check_output(plot_file, (".png", ".pdf", ".svg"), force=force)
    tether = _controlled_tether(given, rate_law) if elastic else None  # checked before
    s, ser = fly_controlled(m.c, m.ratio, m.theta0, control, gains, omega0=m.omega0,
                            law=m.law, stop_ramp=m.stop_ramp, hold=m.hold)
    out: dict = {"control": control, "gains": s["gains"]}
    if tether is not None:
        out.update({"stiffness": tether[0], "damping": tether[1], "winch_mass": tether[2]})
    hi = _fly_two_mass(m, control, gains, tether, j2=j2, max_steps=max_steps)
    key = "elastic" if elastic else "inertial"
    scale = m.m_bar * m.orbit_rate ** 2 * m.length_initial
    out.update(_controlled_gap(s, hi, key, m.length_initial, scale))
    if plot_file is not None:  # theta(tau) of the dumbbell's flight (its accepted steps)
        from tetherdyn.fidelity.runs import Trajectory

        red = Trajectory(f"dumbbell, {control}", ser["tau"], ser["theta"], ser["omega"],
                         ser["tension"] * scale, s["tau_reel"], s["theta_end"],
                         s["omega_end"], s["state"])
        out["plot"] = _save_overlay(red, hi, plot_file, force)
    if as_json:
        emit_json(out, CONTROL_UNITS, inputs=given)
        return
    rows = _controlled_rows(out, key, tether, rate_law)
    print_quantities(f"{control}: the dumbbell against the {hi.model} model", rows)


def _check_controlled(m, control: str | None, given: dict, *, elastic: bool) -> bool:
    """Refuse what ``validate --control`` does not take; whether the law is a rate law."""
    if control is None:
        raise ValueError("--gain needs --control")
    other = [name for name, on in (
        ("--beads", given["beads"] is not None), ("--phi0/--phi-rate0", m.spatial),
        ("--eccentricity", m.eccentricity > 0.0)) if on]
    if other:
        raise ValueError(f"validate --control flies the planar two-mass models on a circular "
                         f"orbit: it does not take {', '.join(other)}")
    rate_law = CONTROLLERS[control].kind != TENSION
    if given["winch_mass"] is not None and (rate_law or not elastic):
        raise ValueError("--winch-mass is the brake winch of a tension law on the elastic "
                         "tether: it needs --control with a tension law and --elastic")
    return rate_law


def _controlled_tether(given: dict, rate_law: bool) -> tuple[float, float, float | None]:
    """The elastic tether of ``validate --control --elastic``: EA (N), D (N s/m) and the
    brake winch's mass (kg; None for a rate law's ideal winch), checked."""
    from tetherdyn.core import checks as _checks
    from tetherdyn.fidelity.elastic import WINCH_MASS, check_tether, check_winch_mass
    from tetherdyn.mission import units

    ea = units.parse(given["elastic"], "force", "--elastic")
    d = _checks.nonnegative("--damping (N s/m)",
                            units.parse(given["damping"], "damping", "--damping"))
    check_tether(ea, d)
    mw = None
    if not rate_law:
        mw = check_winch_mass(WINCH_MASS if given["winch_mass"] is None else
                              units.parse(given["winch_mass"], "mass", "--winch-mass"))
    return ea, d, mw


def _fly_two_mass(m, control: str, gains: dict, tether: tuple | None, *, j2: bool,
                  max_steps: float):
    """The two-mass model's flight of the law with a progress bar: the elastic tether
    (EA, D, winch mass) through its winch, or the inertial rigid model (``tether`` None)."""
    from tetherdyn.fidelity.elastic import WINCH_MASS, simulate_elastic_controlled
    from tetherdyn.fidelity.inertial import simulate_inertial_controlled

    bar = Progress("tau", False)
    try:
        if tether is not None:
            ea, d, mw = tether
            return simulate_elastic_controlled(m, control, ea, gains, damping=d,
                                               winch_mass=WINCH_MASS if mw is None else mw,
                                               j2=j2, max_steps=max_steps, progress=bar)
        return simulate_inertial_controlled(m, control, gains, j2=j2, max_steps=max_steps,
                                            progress=bar)
    finally:
        bar.close()


def _controlled_gap(s: dict, hi, key: str, li: float, scale: float) -> dict:
    """Both flights' end figures (``_reduced`` and ``_KEY``), their gap, each with its unit,
    the largest in the dumbbell's terms, and whether the verdicts agree."""
    import math

    th_hi, om_hi = float(hi.theta[-1]), float(hi.omega[-1])
    len_hi = float(hi.extra["length"][-1])
    tau_hi = hi.tau_reel if math.isfinite(hi.tau_reel) else None
    out = {"model": hi.model,
           "theta_end_reduced": s["theta_end"], f"theta_end_{key}": th_hi,
           "omega_end_reduced": s["omega_end"], f"omega_end_{key}": om_hi,
           "state_reduced": s["state"], f"state_{key}": hi.state,
           "length_final_reduced": s["length_final"] * li, f"length_final_{key}": len_hi,
           "tension_min_reduced": s["tension_min"] * scale,
           f"tension_min_{key}": hi.tension_min,
           "tension_max_reduced": s["tension_max"] * scale,
           f"tension_max_{key}": hi.tension_max,
           "tau_reel_reduced": s["tau_reel"], f"tau_reel_{key}": tau_hi}
    if key == "elastic":
        out["length_unstretched_final_elastic"] = float(hi.extra["length_unstretched"][-1])
        out["slack_intervals_elastic"] = [list(iv) for iv in hi.slack_intervals]
    # the gap to the dumbbell, each with its unit, and the largest in the dumbbell's terms
    out.update({"theta_end_difference": th_hi - s["theta_end"],
                "omega_end_difference": om_hi - s["omega_end"],
                "length_final_difference": len_hi - s["length_final"] * li,
                "tau_reel_difference": None if tau_hi is None else tau_hi - s["tau_reel"]})
    out["max_difference"] = max(abs(out["theta_end_difference"]),
                                abs(out["omega_end_difference"]),
                                abs(out["length_final_difference"]) / li)
    # librating or not: the dumbbell names the way it spins (spinning_prograde, ...),
    # the two-mass models say "spinning"
    out["verdicts_agree"] = (s["state"] == "oscillating") == (hi.state == "oscillating")
    return out


def _controlled_rows(out: dict, key: str, tether: tuple | None,
                     rate_law: bool) -> list[tuple[str, object, str]]:
    """The text table of ``validate --control``: (quantity, value, unit) rows."""
    rows = [("theta at the end, dumbbell", out["theta_end_reduced"], "rad"),
            (f"theta at the end, {key}", out[f"theta_end_{key}"], "rad"),
            ("difference of theta at the end", out["theta_end_difference"], "rad"),
            ("difference of theta' at the end", out["omega_end_difference"], ""),
            ("length at the end, dumbbell", out["length_final_reduced"], "m"),
            (f"length at the end, {key}", out[f"length_final_{key}"], "m"),
            ("difference of the length at the end", out["length_final_difference"], "m")]
    if tether is not None:
        ea, d, mw = tether
        rows += [("unstretched length at the end, elastic",
                  out["length_unstretched_final_elastic"], "m"),
                 ("tether stiffness EA", ea, "N"), ("tether damping D", d, "N s/m")]
        if mw is not None:
            rows.append(("winch mass (drum J / r^2)", mw, "kg"))
    if rate_law:
        rows += [("reel-in time, dumbbell", out["tau_reel_reduced"], "tau"),
                 (f"reel-in time, {key}", out[f"tau_reel_{key}"], "tau")]
    rows += [("least tension, dumbbell", out["tension_min_reduced"], "N"),
             (f"least tension, {key}", out[f"tension_min_{key}"], "N"),
             ("largest tension, dumbbell", out["tension_max_reduced"], "N"),
             (f"largest tension, {key}", out[f"tension_max_{key}"], "N"),
             ("largest end difference of theta (rad), theta' and L / Li",
              out["max_difference"], ""),
             ("verdicts agree", "yes" if out["verdicts_agree"] else "no", "")]
    return rows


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
    from tetherdyn.fidelity.compare import bead_tether, check_gap_out, gap_map, write_gap_map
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
