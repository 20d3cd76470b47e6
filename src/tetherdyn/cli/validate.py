"""``validate``: the dumbbell against a higher-fidelity model."""

from __future__ import annotations

import click

from tetherdyn.cli.options import (
    ANGLE,
    NUMBER,
    RATIO_HELP,
    STOP_RAMP_HELP,
    TAU,
    json_option,
    law_option,
    max_steps_option,
    phi_rate0_option,
    theta0_option,
)
from tetherdyn.cli.render import Progress, emit_json
from tetherdyn.core import limits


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
@theta0_option()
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
              help="Overwrite an existing --plot FILE (one tetherdyn wrote).")
@max_steps_option(limits.VALIDATE_MAX_STEPS, "integrator steps")
def validate(altitude: str, mass_a: str, mass_b: str, length_initial: str,
             ratio: float | None, length_final: str | None, c: float | None,
             rate: str | None, duration: str | None, theta0: float, omega0: str,
             phi0: float, phi_rate0: float, eccentricity: float, j2: bool,
             elastic: str | None, damping: str, hold: str | None, law: str, stop_ramp: str,
             as_json: bool, plot_file: str | None, force: bool, max_steps: float) -> None:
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
    """
    # the options as given (echoed as the JSON's "inputs"), before any local name is bound
    given = {k: v for k, v in locals().items() if k not in ("as_json", "plot_file", "force")}
    from tetherdyn.core import checks as _checks
    from tetherdyn.fidelity import inputs
    from tetherdyn.fidelity.compare import compare
    from tetherdyn.files import atomic as io
    from tetherdyn.mission import units
    from tetherdyn.reports import validate_text

    m = inputs.manoeuvre_from_options(**inputs.pick(given))
    ea = None if elastic is None else units.parse(elastic, "force", "--elastic")
    if ea is not None and ea <= 0:
        raise ValueError(f"--elastic EA must be > 0 N, got {ea:g}")
    d = _checks.nonnegative("--damping (N s/m)", units.parse(damping, "damping", "--damping"))
    if ea is not None:
        from tetherdyn.fidelity.elastic import check_tether

        check_tether(ea, d)
    if plot_file is not None:
        io.check_output(plot_file, (".png", ".pdf", ".svg"), force=force)
    bar = Progress("tau", False)
    try:
        out, red, hi = compare(m, j2=j2, elastic=ea, damping=d, max_steps=max_steps,
                               progress=bar)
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
    inputs.envelope(out, m, given=given, elastic=ea, damping=d, j2=j2, max_steps=max_steps)
    if as_json:
        emit_json(out)
        return
    click.echo(validate_text.render(out))
