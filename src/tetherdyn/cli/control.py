"""``control``: a feedback law's linearisation; and the ``--control`` paths of ``simulate``
and ``map`` (closed-loop retrieval, :mod:`tetherdyn.core.control`)."""

from __future__ import annotations

import math
from typing import Any

import click

from tetherdyn.cli.options import NUMBER, json_option
from tetherdyn.cli.render import emit_json, print_quantities
from tetherdyn.maps.schema import Capabilities


def capabilities() -> Any:
    """What a controlled map or sweep takes (:func:`tetherdyn.maps.control.control_map` is
    not on the shared map engine: computed in memory and written whole), declared once for
    the map and sweep commands to refuse the rest (the record's module imports no kernel,
    so the command line's start-up does not import the map engine).

    Returns
    -------
    tetherdyn.maps.schema.Capabilities

    Examples
    --------
    >>> capabilities().refused({"--resume": True, "--criterion energy": True})
    ['--resume']
    """
    return Capabilities(criteria=("energy",), chunks=False, resume=False, dask=False,
                        boundaries=False)


#: Units of the controlled ``simulate`` summary (nondimensional, angles in rad).
RUN_UNITS = {"theta0": "rad", "omega0": "1", "theta_end": "rad", "omega_end": "1",
             "energy": "1", "tau_reel": "1", "length_end": "1", "length_final": "1",
             "tension_min": "1",
             "tension_max": "1", "tension_saturated": "1", "reel_speed_min": "1",
             "reel_speed_max": "1", "reel_accel_min": "1", "reel_accel_max": "1",
             "stop_impulse": "1", "c": "1", "ratio": "1", "hold": "1", "stop_ramp": "1"}
#: The closed-form stability conditions the linearisation is checked against (tests).
CLOSED_FORM = {"rupp": "a > 3 and b > 0 (Routh-Hurwitz)",
               "saturated": "a > 3 and b > 0 while unsaturated (Routh-Hurwitz)",
               "rate-damping": "k > c~",
               "kissel": "a > 3, b > 0 and g < 2 (Routh-Hurwitz)"}


def control_option(text: str, names: tuple[str, ...] | None = None) -> Any:
    """``--control NAME``: a feedback law of :data:`tetherdyn.core.control.CONTROLLERS`
    (``names``: those a command takes, all by default), with the command's own help."""
    from tetherdyn.core.control import CONTROL_NAMES

    return click.option("--control", default=None,
                        type=click.Choice(CONTROL_NAMES if names is None else names),
                        help=text)


def gain_option(f: Any) -> Any:
    """``--gain K=V`` (repeatable): a controller gain, nondimensional."""
    return click.option("--gain", "gain", multiple=True, metavar="K=V",
                        help="A gain of the --control law, e.g. a=4 (repeatable; "
                             "nondimensional; `tetherdyn control --help` lists them) [default: the "
                             "law's defaults].")(f)


def parse_gains(items: tuple[str, ...]) -> dict[str, float]:
    """``("a=4", "b=1")`` -> ``{"a": 4.0, "b": 1.0}`` (ValueError naming a bad item)."""
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--gain takes NAME=VALUE, e.g. a=4, got {item!r}")
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"--gain {key.strip()}: {value!r} is not a number") from None
        if key.strip() in out:
            raise ValueError(f"--gain {key.strip()} is given twice ({out[key.strip()]:g} and "
                             f"{number:g}): give each gain once")
        out[key.strip()] = number
    return out


@click.command("control")
@click.option("--law", "control", required=True,
              type=click.Choice(["rupp", "saturated", "kissel", "rate-damping"]),
              help="The feedback law: rupp, saturated, kissel (tension laws) or "
                   "rate-damping.")
@gain_option
@click.option("--c", "c", type=NUMBER, default=0.0,
              help="Reel rate c~ of the retrieval a rate law is linearised about "
                   "(0: station-keeping) [default: 0].")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the stability region in the gains as a figure (.png, .pdf, .svg) "
                   "[default: none].")
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
@json_option("Eigenvalues are [real, imaginary] pairs, per unit tau.")
def control(control: str, gain: tuple[str, ...], c: float, out: str | None, force: bool,
            as_json: bool) -> None:
    """A feedback law linearised about station-keeping (or the retrieval): eigenvalues,
    stability, least damping ratio and the characteristic polynomial."""
    from tetherdyn.core.control import get_controller, linearise
    from tetherdyn.files import atomic as io

    gains = get_controller(control).check(parse_gains(gain))
    if out is not None:
        io.check_output(out, (".png", ".pdf", ".svg"), force=force)
    lin = linearise(control, gains, c=c)
    doc = {"control": control, "gains": gains, "c": c, "about": lin.about,
           "eigenvalues": [[float(z.real), float(z.imag)] for z in lin.eigenvalues],
           "stable": lin.stable, "damping_ratio": lin.damping_ratio,
           "polynomial": [float(x) for x in lin.polynomial], "saturated": lin.saturated,
           "stable_when": CLOSED_FORM[control]}
    if out is not None:
        from tetherdyn.plots.control import save_stability_region

        with io.atomic_path(out) as tmp:
            save_stability_region(control, gains, c, tmp, out.rsplit(".", 1)[-1].lower())
        doc["out"] = out
    if as_json:
        emit_json(doc, {"c": "1", "damping_ratio": "1"})
        return
    eig = ", ".join(f"{re:.4g}{'-' if im < 0 else '+'}{abs(im):.4g}j"
                    for re, im in doc["eigenvalues"])
    poly = " ".join(f"{x:+.4g}" for x in doc["polynomial"])
    print_quantities(f"{control} law linearised about {lin.about} (rates per unit tau)", [
        ("gains", ", ".join(f"{k} = {v:g}" for k, v in gains.items()), ""),
        ("eigenvalues", eig, ""), ("stable", "yes" if lin.stable else "no", ""),
        ("least damping ratio", lin.damping_ratio, "1"),
        ("characteristic polynomial (highest power first)", poly, ""),
        ("stable when", CLOSED_FORM[control], ""),
        *([("tension saturated at the equilibrium", "yes", "")] if lin.saturated else []),
        *([("figure", out, "")] if out else [])])


def simulate_controlled(control: str, gain: tuple[str, ...], c: float, ratio: float,
                        theta0: float, omega0: float, hold: float | None, law: str,
                        stop_ramp: float, as_json: bool, out: str | None,
                        force: bool) -> None:
    """``simulate --control``: one controlled retrieval, its table or JSON, and its series
    to ``out`` (.csv), by :func:`~tetherdyn.maps.control.fly_controlled`."""
    from tetherdyn.files import atomic as io
    from tetherdyn.maps.control import SERIES, fly_controlled

    if out is not None:
        io.check_output(out, (".csv",), force=force)
    summary, series = fly_controlled(c, ratio, theta0, control, parse_gains(gain),
                                     omega0=omega0, law=law, stop_ramp=stop_ramp,
                                     hold=2.0 * math.pi if hold is None else hold)
    if out is not None:
        import numpy as np

        with io.atomic_path(out) as tmp, open(tmp, "w", encoding="utf-8") as f:
            f.write(f"# tetherdyn simulate --control {control}: accepted integrator steps\n"
                    "# units: tau 1 (Omega t), theta rad, omega rad per unit tau, length "
                    "1 (L / L_i), rate 1 (dL~/dtau), tension 1 (T / (m_bar Omega^2 L_i))\n")
            f.write(",".join(SERIES) + "\n")
            np.savetxt(f, np.column_stack([series[k] for k in SERIES]), delimiter=",",
                       fmt="%.12g")
        summary["out"] = out
    if as_json:
        emit_json(summary, RUN_UNITS)
        return
    rows = [(k.replace("_", " "), v, RUN_UNITS.get(k, "")) for k, v in summary.items()
            if k != "gains"]
    rows.insert(1, ("gains", ", ".join(f"{k} = {v:g}" for k, v in summary["gains"].items()),
                    ""))
    print_quantities(f"controlled retrieval ({control}): times in tau = Omega t, lengths in "
                     "L_i, tension in m_bar Omega^2 L_i", rows)


def map_controlled(control: str, gain: tuple[str, ...], axes: str, th: Any, c: Any,
                   c_fixed: float | None, gain_range: Any, gain_points: int, ratio: float,
                   omega0: float, law: str, hold: float | None, stop_ramp: float, out: str,
                   force: bool, threads: int | None, as_json: bool) -> None:
    """``map --control``: a controlled theta0-c~ or theta0-gain map, written whole (.nc)."""
    from tetherdyn.core import checks as _checks
    from tetherdyn.files import atomic as io
    from tetherdyn.maps.control import control_map

    io.check_output(out, (".nc",), force=force)
    gains = parse_gains(gain)
    hold_value = 2.0 * math.pi if hold is None else hold
    kw = {"omega0": omega0, "law": law, "stop_ramp": stop_ramp, "hold": hold_value,
          "threads": threads}
    if axes == "theta0,c":
        ds = control_map(th, c, ratio, control, gains, **kw)
    else:
        name = axes.split(",", 1)[1]
        if c_fixed is None:
            raise ValueError(f"--axes {axes} needs the reel rate --c")
        if gain_range is None:
            raise ValueError(f"--axes {axes} needs --{name.replace('_', '-')}-range LO HI")
        values = _checks.grid(name, gain_range[0], gain_range[1], gain_points)
        ds = control_map(th, c_fixed, ratio, control, gains, gain_axis=name,
                         gain_values=values, **kw)
    io.write_netcdf(ds, out)
    summary = {"out": out, "control": control, "cells": int(ds["state"].size),
               "oscillating_fraction": float((ds["state"] == 0).mean()),
               "unfinished": int((ds["finished"] == 0).sum())}
    if as_json:
        emit_json(summary, {"oscillating_fraction": "1"})
        return
    print_quantities(f"controlled map written to {out}", [
        ("cells", summary["cells"], ""),
        ("oscillating starts", 100.0 * summary["oscillating_fraction"], "percent"),
        ("runs whose reel did not stop", summary["unfinished"], "")])


def sweep_controlled(control: str, gain: tuple[str, ...], th: Any, c: Any, ratio: Any,
                     omega0: Any, law: str, hold: float | None, stop_ramp: float, out: str,
                     force: bool, threads: int | None, as_json: bool,
                     inputs: dict[str, Any]) -> None:
    """``sweep --control``: controlled theta0-c~ maps over R and omega0, written whole (.nc)
    with dims (ratio, omega0, c, theta0)."""
    import numpy as np
    import xarray as xr

    from tetherdyn.files import atomic as io
    from tetherdyn.maps.control import control_map

    io.check_output(out, (".nc",), force=force)
    gains = parse_gains(gain)
    hold_value = 2.0 * math.pi if hold is None else hold
    ratios = np.atleast_1d(np.asarray(ratio, dtype=float))
    rates = np.atleast_1d(np.asarray(omega0, dtype=float))
    rows = [xr.concat([control_map(th, c, float(r), control, gains, omega0=float(w),
                                   law=law, stop_ramp=stop_ramp, hold=hold_value,
                                   threads=threads)
                       for w in rates], dim="omega0") for r in ratios]
    ds = xr.concat(rows, dim="ratio")
    ds = ds.assign_coords(
        ratio=("ratio", ratios, {"units": "1", "long_name": "length ratio L_i / L_f"}),
        omega0=("omega0", rates, {"units": "1", "long_name": "start rate d theta / d tau"}))
    ds.attrs = {k: v for k, v in ds.attrs.items() if k not in ("ratio", "omega0")}
    io.write_netcdf(ds, out)
    summary = {"out": out, "control": control, "cells": int(ds["state"].size),
               "oscillating_fraction": float((ds["state"] == 0).mean()),
               "unfinished": int((ds["finished"] == 0).sum())}
    if as_json:
        emit_json(summary, {"oscillating_fraction": "1"}, inputs=inputs)
        return
    print_quantities(f"controlled sweep written to {out}", [
        ("cells", summary["cells"], ""),
        ("oscillating starts", 100.0 * summary["oscillating_fraction"], "percent"),
        ("runs whose reel did not stop", summary["unfinished"], "")])


def design_controlled_cli(mission: Any, control: str, gain: tuple[str, ...],
                          angle_error: float, fastest: bool, scan: bool, as_json: bool,
                          dispersion: tuple[Any, ...] | None = None,
                          sigma_gain: float = 0.0, *, report_dir: str | None = None,
                          force: bool = False) -> None:
    """``design --control``: a controlled plan on the mission, or the fastest at fixed
    gains, or the best gains of a scan (:mod:`tetherdyn.mission.control_design`); with
    ``dispersion`` (samples, sigmas, seed) its Monte Carlo, gain errors included."""
    from tetherdyn.mission.control_design import (
        UNITS,
        design_controlled,
        fastest_controlled,
        gains_scan,
    )

    gains = parse_gains(gain)
    doc: dict[str, Any] = {}
    if scan:
        gains, rows = gains_scan(mission, control, gains, angle_error=angle_error)
        doc["gains_scan"] = rows
    if fastest:
        d = fastest_controlled(mission, control, gains, angle_error=angle_error)
        if d is None:
            raise ValueError(f"no commanded reel-in of the scan is GO with the {control} law "
                             f"and gains {gains}")
        doc["fastest"] = {"t_reel": d.t_reel, "rate": d.c_tilde}
    else:
        d = design_controlled(mission, control, gains, angle_error=angle_error)
    doc = {**d.summary(), **doc}
    disp_units: dict[str, str] = {}
    if dispersion is not None and dispersion[0] is not None:
        from tetherdyn.cli.render import Progress
        from tetherdyn.mission.control_dispersion import UNITS as DISP_UNITS
        from tetherdyn.mission.control_dispersion import dispersion_controlled

        n, sig, seed = dispersion
        with Progress.status(f"dispersion: {n} samples"):
            doc["dispersion"] = dispersion_controlled(
                d.mission, control, d.gains, n, sig, sigma_gain=sigma_gain, seed=seed,
                angle_error=angle_error)
        doc["dispersion"].pop("plan")  # the plan is the document's own
        disp_units = {f"dispersion.{k}": v for k, v in DISP_UNITS.items()}
    elif sigma_gain:
        raise ValueError("--sigma-gain needs --dispersion N")
    if report_dir is not None:  # the controlled design report (issue 25)
        from tetherdyn.cli.render import Progress
        from tetherdyn.reports.control_report import write_control_report

        with Progress.status(f"report: figures, HTML and PDF into {report_dir}"):
            doc["report"] = str(write_control_report(d, report_dir, force=force))
    if as_json:
        emit_json(doc, {**UNITS, "fastest.t_reel": "s", "fastest.rate": "1",
                        "gains_scan.amplitude_margin": "rad", "gains_scan.tension_min": "N",
                        **disp_units})
        return
    verdict = "GO" if d.go else "NO-GO"
    failed = ", ".join(d.failed) or "none"
    print_quantities(f"closed-loop design ({control}): {verdict}", [
        ("decision", f"{verdict} (failed: {failed})", ""),
        ("gains", ", ".join(f"{k} = {v:g}" for k, v in d.gains.items()), ""),
        ("reel-in time", d.t_reel, "s"), ("commanded c~", d.c_tilde, "1"),
        ("start", d.theta0, "rad"), ("start error", d.angle_error, "rad"),
        ("stop ramp", d.stop_ramp, "s"),
        ("libration amplitude at the end (worst start)", d.amplitude_end, "rad"),
        ("amplitude margin", d.amplitude_margin, "rad"),
        ("least tension", d.tension_min, "N"), ("greatest tension", d.tension_max, "N"),
        ("time at a tension limit", d.tension_saturated, "s"),
        ("greatest reel speed", d.reel_speed_max, "m/s"),
        ("greatest reel acceleration", d.reel_accel_max, "m/s^2"),
        ("length at the reel's stop (tension law: the command's end)", d.length_end, "m"),
        ("length at the end of the run", d.length_final, "m"),
        *[(f"check: {name.replace('_', ' ')}", "pass" if ok else "FAIL", "")
          for name, ok in d.checks.items()]])
    if "dispersion" in doc:
        r = doc["dispersion"]
        lo, hi = r["p_fail_interval"]
        print_quantities(f"dispersion: {r['samples']} samples (seed {r['seed']}), gain sigma "
                         f"{100 * r['sigma_gain']:g} %", [
            ("P(fail)", f"{r['p_fail']:.4f} [{lo:.4f}, {hi:.4f}] (95 %)", ""),
            ("P(spin)", r["p_spin"], "1"), ("P(slack)", r["p_slack"], "1"),
            ("P(beyond the amplitude limit)", r["p_amplitude"], "1"),
            *[(f"amplitude, {q} % percentile", v, "rad")
              for q, v in r["amplitude_percentiles"].items()],
            *[(f"least tension, {q} % percentile", v, "N")
              for q, v in r["tension_min_percentiles"].items()]])
    if "report" in doc:
        click.echo(f"report: {doc['report']}")
