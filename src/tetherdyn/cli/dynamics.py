"""``equilibria`` and ``simulate``: one reel rate, one trajectory."""

from __future__ import annotations

from typing import Any

import click

from tetherdyn.cli.control import control_option, gain_option
from tetherdyn.cli.options import (
    ANGLE,
    C_HELP,
    NUMBER,
    OMEGA0_HELP,
    RATIO_HELP,
    TAU,
    json_option,
    law_option,
    max_steps_option,
    phi_rate0_option,
    stop_ramp_option,
    theta0_option,
)
from tetherdyn.cli.render import TAU_UNIT, Progress, emit_json, label, print_quantities
from tetherdyn.core import limits

#: The rows of the ``simulate`` table, in order (keys of the result's summary).
SIMULATE_ROWS = ("c", "ratio", "law", "tau_reel", "hold", "theta0", "omega0", "theta_end",
                 "omega_end", "energy", "margin", "state", "amplitude", "tension_min",
                 "tension_max", "slack", "stop_ramp", "stop_impulse", "stop_slack", "tumbled",
                 "nfev", "message")
#: Rates per unit tau: shown as pure numbers with "rad / unit tau" in the label (their JSON
#: unit is "rad", tau being a pure number), not converted to degrees like angles.
RATE_KEYS = ("omega0", "omega_end", "phi_rate0", "phi_rate_end")
#: Nondimensional times: shown also in orbits.
TAU_KEYS = ("tau_reel", "hold", "stop_ramp")
#: The extra rows of a 3-D run, after ``omega_end``.
SPATIAL_ROWS = ("phi0", "phi_rate0", "phi_end", "phi_rate_end", "phi_max",
                "out_of_plane_amplitude")


@click.command()
@click.option("--c", "c", type=NUMBER, required=True, help=C_HELP)
@click.option("--ratio", type=NUMBER, default=None,
              help=f"{RATIO_HELP} If given, also report the out-of-plane growth over the "
                   "reel-in.")
@json_option("Eigenvalues are [real, imaginary] pairs, per unit tau.")
def equilibria(c: float, ratio: float | None, as_json: bool) -> None:
    """Equilibria for reel rate c~, their eigenvalues and true type (in and out of plane)."""
    from tetherdyn.core.equilibria import EIGENVALUE_ENCODING, REPORT_UNITS, report

    out = report(c, ratio)
    if as_json:
        emit_json(out, REPORT_UNITS, encoding={
            "equilibria.eigenvalues": EIGENVALUE_ENCODING,
            "equilibria.out_of_plane.eigenvalues": EIGENVALUE_ENCODING})
        return
    if not out["exists"]:
        click.echo(f"c~ = {c:g}: no equilibria (they exist only for |c~| <= 3/4)")
        return
    from tetherdyn.mission.units import format_quantity

    def complex_list(pairs: list[list[float]]) -> str:
        return ", ".join(f"{format_quantity(re, '1')}{'-' if im < 0 else '+'}"
                         f"{format_quantity(abs(im), '1')}j" for re, im in pairs)

    for it in out["equilibria"]:
        o = it["out_of_plane"]
        print_quantities(f"{it['branch']} equilibrium (note: \"{it['label']}\"), "
                         "rates per unit τ = Ωt", [
            ("equilibrium angle x₁*", it["theta"], "rad"),
            ("eigenvalues", complex_list(it["eigenvalues"]), ""),
            ("discriminant c~² − 3 cos 2x₁*", it["discriminant"], "1"),
            ("trace", it["trace"], "1"), ("determinant", it["determinant"], "1"),
            ("type", it["type"], ""),
            ("out-of-plane frequency", o["frequency"], "1"),
            ("out-of-plane type", o["type"], ""),
            *([("out-of-plane growth over the reel-in", o["growth"], "1")]
              if "growth" in o else []),
        ])


@click.command()
@click.option("--c", "c", type=NUMBER, required=True, help=C_HELP)
@click.option("--ratio", type=NUMBER, required=True, help=RATIO_HELP)
@theta0_option()
@click.option("--omega0", type=NUMBER, default=0.0, help=OMEGA0_HELP)
@click.option("--phi0", type=ANGLE, default=0.0,
              help="Initial angle out of the orbital plane, toward the orbit normal "
                   "(rad, or e.g. 1deg); nonzero runs the 3-D dumbbell.")
@phi_rate0_option()
@click.option("--hold", type=NUMBER, default=None,
              help=f"Hold after the reel-in, in {TAU} [default: 0, or 20 pi (10 orbits) for "
                   "a 3-D run, whose verdict needs a hold].")
@law_option()
@stop_ramp_option()
@json_option()
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the time series to FILE.csv (commented header with units) or "
                   "FILE.nc (CF-style NetCDF) [default: not written].")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
@max_steps_option(limits.SIMULATE_MAX_STEPS, "integrator steps")
@control_option("Fly a feedback law instead of the open-loop law (which becomes the "
                "command): `tetherdyn control --help`. The hold is then the time a "
                "law flies on after the reel-in (one orbit unless given). "
                "[default: none, the open-loop law]")
@gain_option
def simulate(c: float, ratio: float, theta0: float, omega0: float, phi0: float,
             phi_rate0: float, hold: float | None, law: str, stop_ramp: float,
             as_json: bool, out: str | None, force: bool, max_steps: float,
             control: str | None, gain: tuple[str, ...]) -> None:
    """Reel in from (theta0, omega0[, phi0, phi_rate0]), optionally hold, and report."""
    if control is not None or gain:
        from tetherdyn.cli.control import simulate_controlled

        if control is None:
            raise ValueError("--gain needs --control")
        if phi0 != 0.0 or phi_rate0 != 0.0:
            raise ValueError("a controlled run is planar: it does not take --phi0/--phi-rate0")
        simulate_controlled(control, gain, c, ratio, theta0, omega0, hold, law, stop_ramp,
                            as_json, out, force)
        return
    from tetherdyn.dynamics.trajectory import simulate as run
    from tetherdyn.files import atomic as io
    from tetherdyn.files.series import write_series

    if out is not None:
        io.check_output(out, (".csv", ".nc"), force=force)
    bar = Progress("tau", False)
    try:
        result = run(c, ratio, theta0, omega0, phi0=phi0, phi_rate0=phi_rate0, hold=hold,
                     law=law, stop_ramp=stop_ramp, max_steps=max_steps, progress=bar)
    finally:
        bar.close()
    if out is not None:
        write_series(result, out, force=force)
    summary = result.summary()
    if as_json:
        emit_json(summary | ({} if out is None else {"out": out}), result.UNITS)
        return
    keys: list[Any] = list(SIMULATE_ROWS)
    if "state_sign_change" in summary:
        keys.insert(keys.index("state") + 1, ("state (sign-change test)", "state_sign_change"))
    if summary.get("out_of_plane_method", "planar") != "planar":
        at = keys.index("omega_end") + 1
        keys[at:at] = SPATIAL_ROWS
    shown = summary | {"slack": slack_text(summary)}
    rows = [(f"{label(name)} (rad per unit τ)", shown[key], "1") if key in RATE_KEYS else
            (label(name), shown[key], TAU_UNIT if key in TAU_KEYS else
             result.UNITS.get(key, ""))
            for name, key in ((k, k) if isinstance(k, str) else k for k in keys)]
    print_quantities("reel-in simulation: times in τ = Ωt (2π is one orbit), rates per unit "
                     "τ, tension in m_bar Ω² L_i", rows)
    if out is not None:
        click.echo(wrote(out, result))


def wrote(out: str, result: Any) -> str:
    """What ``simulate --out`` wrote, in one line.

    >>> from types import SimpleNamespace
    >>> wrote("run.csv", SimpleNamespace(tau=[0.0, 1.0, 2.0]))
    'wrote run.csv: the time series, 3 samples (CSV; units on its # lines)'
    """
    kind = ("CSV; units on its # lines" if str(out).endswith(".csv")
            else "CF-style NetCDF; units on every variable")
    return f"wrote {out}: the time series, {len(result.tau)} samples ({kind})"


def slack_text(summary: dict[str, Any]) -> str:
    """The ``slack`` row of ``simulate``: the one verdict (tension <= 0 anywhere, the stop
    and the start included) and where it comes from. An abrupt stop's slack starts at the
    stop instant (tau_reel), where the law needs a push; it has no interval in
    ``slack_intervals``, which are those of the continuous tension.

    Parameters
    ----------
    summary : dict
        The run's :meth:`~tetherdyn.dynamics.trajectory_result.SimulationResult.summary`.

    Returns
    -------
    str

    Examples
    --------
    >>> slack_text({"slack": True, "slack_source": "stop", "tau_reel": 7.675,
    ...             "slack_intervals": []})
    'yes, from the stop (a push, tau 7.675)'
    >>> slack_text({"slack": False, "slack_source": "none", "slack_intervals": []})
    'no'
    """
    if not summary["slack"]:
        return "no"
    parts = []
    source = summary.get("slack_source", "tension").split("+")
    if "tension" in source:
        n = len(summary["slack_intervals"])
        parts.append(f"tension <= 0 ({n} interval{'s' if n != 1 else ''})")
    if "start" in source:
        parts.append("from the start (a push)")
    if "stop" in source:
        parts.append(f"from the stop (a push, tau {summary['tau_reel']:.4g})")
    return "yes, " + "; ".join(parts)
