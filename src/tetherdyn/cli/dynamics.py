"""``equilibria`` and ``simulate``: one reel rate, one trajectory."""

from __future__ import annotations

import math
from typing import Any

import click

from tetherdyn.cli.options import ANGLE, NUMBER, STOP_RAMP_HELP, max_steps_option
from tetherdyn.cli.render import Progress, emit_json, print_table
from tetherdyn.core import limits


@click.command()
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
        print_table(f"{it['branch']} equilibrium (note: \"{it['label']}\")", [
            ("theta (rad)", it["theta"]), ("theta (deg)", it["theta_deg"]),
            ("eigenvalues", ev), ("discriminant c~^2 - 3cos2x1", it["discriminant"]),
            ("trace", it["trace"]), ("determinant", it["determinant"]), ("type", it["type"]),
            ("out-of-plane frequency", it["out_of_plane"]["frequency"]),
            ("out-of-plane type", it["out_of_plane"]["type"]),
            *([("out-of-plane growth over the reel-in", it["out_of_plane"]["growth"])]
              if "growth" in it["out_of_plane"] else []),
        ])


# --------------------------------------------------------------------------- simulate


@click.command()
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
    print_table("reel-in simulation (angles rad, tension in m_bar Omega^2 L_i)", rows)
