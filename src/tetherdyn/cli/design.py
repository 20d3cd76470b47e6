"""``design``: a mission in physical units, its verdict, the fastest reel-in, dispersion."""

from __future__ import annotations

import math
from typing import Any

import click

from tetherdyn.cli.control import control_option, gain_option
from tetherdyn.cli.options import NUMBER, check_bare_angle, law_option, max_steps_option
from tetherdyn.cli.render import Progress, emit_json
from tetherdyn.core import limits

DISPERSION_FLAGS = ("dispersion", "sigma_theta", "sigma_rate", "sigma_phi", "sigma_phi_rate",
                    "sigma_c", "sigma_length_final", "seed", "p_spin_max", "p_fail_max")
SIGMA_FLAGS = DISPERSION_FLAGS[1:7]
#: The help of a mission input that has no default.
REQUIRED = " Required unless --preset or --config gives it."


def dispersion_options(f: Any) -> Any:
    """The Monte Carlo options of ``design`` (:mod:`tetherdyn.mission.dispersion`)."""
    opts = [
        click.option("--dispersion", type=int, default=None,
                     help="Monte Carlo over the sigmas below with N samples [default: none]."),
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
        click.option("--p-fail-max", type=NUMBER, default=None,
                     help="With --fastest: the largest P(fail) (95 % upper bound) over the "
                          "sigmas, instead of --angle-error; a sample fails if it spins, "
                          "ends beyond the amplitude limit, goes slack anywhere (the stop "
                          "included) or exceeds --tension-max, --reel-speed-max or "
                          "--reel-accel-max; with --stop-ramp auto each rate's ramp is sized "
                          "for the samples. --dispersion N sets the samples [4 z^2 / P]. "
                          "[default: none, the --angle-error search]"),
        click.option("--p-spin-max", type=NUMBER, default=None,
                     help="Deprecated: use --p-fail-max. With --fastest: the largest "
                          "P(spin) alone (95 % upper bound). [default: none]"),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f


def dispersion_from_flags(flags: dict[str, Any]) -> tuple[Any, ...] | None:
    """(samples, Sigmas, seed) from the dispersion flags, or None without --dispersion (or a
    P target); sigmas given without --dispersion are an error. ``--p-fail-max`` is
    checked and copied into ``flags["p_spin_max"]`` (the P-target search's key, which
    ``flags["p_fail_max"]`` then tells apart)."""
    from tetherdyn.mission import units
    from tetherdyn.mission.dispersion import engine_for
    from tetherdyn.mission.dispersion_sampling import Sigmas, check_samples, parse_relative

    given = [k for k in SIGMA_FLAGS if str(flags[k]).strip() not in ("0", "")]
    if flags.get("p_fail_max") is not None:
        from tetherdyn.mission.dispersion import check_p_fail_target

        if flags["p_spin_max"] is not None:
            raise ValueError("give one of --p-fail-max and --p-spin-max (deprecated)")
        check_p_fail_target(flags["p_fail_max"])
        # the P-target search of design (its checks, --fastest): by P(fail) from here on
        flags["p_spin_max"] = flags["p_fail_max"]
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


@click.command()
@click.option("--altitude", default=None,
              help="Circular-orbit altitude (length, e.g. 300km; a bare number is m)."
                   " Required (or --radius) unless --preset or --config gives it.")
@click.option("--radius", default=None,
              help="Or the orbit radius from Earth's centre (length, e.g. 6678km).")
@click.option("--mass-a", default=None,
              help="End mass a (mass, e.g. 1e5kg; bare: kg)."
                   + REQUIRED)
@click.option("--mass-b", default=None,
              help="End mass b (mass, e.g. 500kg; bare: kg)."
                   + REQUIRED)
@click.option("--length-initial", default=None,
              help="Initial tether length L_i (length, e.g. 20km)."
                   + REQUIRED)
@click.option("--length-final", default=None,
              help="Final tether length L_f (length, e.g. 2km)."
                   + REQUIRED)
@click.option("--duration", default=None,
              help="Reel-in duration t_r (time, e.g. 3h; bare: s). Give exactly one of "
                   "--duration and --rate, unless --preset or --config gives one (a flag "
                   "then replaces it).")
@click.option("--rate", default=None,
              help="Or the exponential law's rate c = -L'/L (1/s, e.g. 2e-4 1/s); one of "
                   "--duration and --rate.")
@click.option("--theta0", default=None,
              help="Initial angle from the local vertical (angle, e.g. 12deg) [default: the "
                   "recommended one, the lower equilibrium].")
@click.option("--omega0", default=None,
              help="Initial rate d theta / dt (angle per time, e.g. 0.01deg/s) [default: 0].")
@click.option("--hold", default=None,
              help="Hold simulated after the reel-in (time, e.g. 90min) [default: one orbit].")
@click.option("--amplitude-limit", default=None,
              help="Largest acceptable final libration amplitude (angle, e.g. 10deg) "
                   "[default: 90deg].")
@click.option("--tension-limit", default=None,
              help="Smallest acceptable tension (force, e.g. 1N) [default: 0 N, taut].")
@click.option("--tension-max", default=None,
              help="Largest acceptable tension, the reel's or the tether's rating (force, "
                   "e.g. 200N) [default: no limit].")
@click.option("--reel-speed-max", default=None,
              help="Largest acceptable reel speed abs(dL/dt) (speed, e.g. 5m/s) [default: no "
                   "limit].")
@click.option("--reel-accel-max", default=None,
              help="Largest acceptable reel acceleration abs(d2L/dt2) (e.g. 0.05m/s^2), the "
                   "start's step to full speed aside [default: no limit].")
@law_option(default=None, shown="exponential, or the --config one")
@click.option("--stop-ramp", default=None,
              help="Smooth stop: the reel rate is brought to zero over this time, e.g. 2min, "
                   "or 'auto': the shortest that keeps the tension above the limit through "
                   "the stop for every start within --angle-error, plus 10 % [default: "
                   "auto; 0: the abrupt stop, which needs a push: NO-GO].")
@click.option("--preset", default=None,
              help="A mission to start from: orbit, masses and L_i of a flown one, with "
                   "an assumed example retrieval (L_f = L_i/10, t_r = 3 h), all overridden "
                   "by flags; 'list' lists them and marks which values are assumed "
                   "[default: none].")
@click.option("--config", "config", type=click.Path(dir_okay=False), default=None,
              help="TOML file of the same keys (flags override it) [default: none].")
@click.option("--fastest", is_flag=True, help="Find the shortest safe reel-in (a scan of c~).")
@control_option("Design a closed-loop retrieval: fly this feedback law, the mission's "
                "law its command (`tetherdyn control --help`); with --fastest the "
                "shortest commanded reel-in at the given gains [default: none, open loop].")
@gain_option
@click.option("--gains-scan", is_flag=True,
              help="With --control: scan the law's main gains and fly the GO plan of the "
                   "largest amplitude margin.")
@click.option("--sigma-gain", default="0", show_default=True,
              help="With --control and --dispersion: every feedback gain's sigma, "
                   "relative: 10% or 0.1.")
@click.option("--angle-error", default="1deg", show_default=True,
              help="Start-angle error the design must tolerate (angle): every start within it "
                   "of the one flown must pass (the start is the centre of its window), in "
                   "the nominal design and in --fastest.")
@click.option("--compare-laws", is_flag=True,
              help="Every length law side by side (exponential, uniform).")
@dispersion_options
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (SI units, angles rad) instead of the table.")
@click.option("--report", "report_dir", type=click.Path(file_okay=False), default=None,
              help="Write the design report (index.html, report.pdf, figures) into DIR "
                   "[default: none].")
@click.option("--commands", "commands", type=click.Path(dir_okay=False), default=None,
              help="Write the reel command and state table of the plan flown to FILE.csv: "
                   "time_s, length_m, speed_m_s, accel_m_s2, tension_N, theta_deg, phase, "
                   "units on # lines [default: none].")
@click.option("--ephemeris", "ephemeris", type=click.Path(dir_okay=False), default=None,
              help="Write both end bodies' ephemerides to FILE.oem: a CCSDS OEM 2.0 (KVN), "
                   "EME2000, km and km/s, from --epoch [default: none].")
@click.option("--czml", "czml", type=click.Path(dir_okay=False), default=None,
              help="Write the same ephemerides as FILE.czml, the tether a polyline between "
                   "the bodies, for Cesium to animate [default: none].")
@click.option("--epoch", default=None,
              help="With --ephemeris or --czml: the start of the reel-in, ISO 8601 UTC, e.g. "
                   "2026-03-01T00:00:00Z (the centre of mass at the ascending node).")
@click.option("--inclination", default="28.5deg", show_default=True,
              help="With --ephemeris or --czml: the orbit's inclination (angle).")
@click.option("--raan", default="0deg", show_default=True,
              help="With --ephemeris or --czml: the orbit's right ascension of the "
                   "ascending node (angle).")
@click.option("--force", is_flag=True, help="Replace the report in a non-empty --report DIR "
                                             "and an existing --commands or --ephemeris FILE.")
@max_steps_option(limits.SIMULATE_MAX_STEPS, "integrator steps of each trajectory")
def design(preset: str | None, config: str | None, fastest: bool, angle_error: str,
           compare_laws: bool, as_json: bool, report_dir: str | None, commands: str | None,
           ephemeris: str | None, czml: str | None, epoch: str | None, inclination: str,
           raan: str,
           force: bool, max_steps: float, control: str | None, gain: tuple[str, ...],
           gains_scan: bool, sigma_gain: str, **flags: Any) -> None:
    """Mission design in physical units: verdict, amplitude, tension, sensitivity."""
    from tetherdyn.mission import units
    from tetherdyn.mission.config import design_layers, merge_layers, mission_from
    from tetherdyn.reports import design_text

    if preset == "list":
        click.echo(design_text.render_presets())
        return
    disp = {k: flags.pop(k) for k in DISPERSION_FLAGS}
    check_angle_flags({**flags, **disp, "angle_error": angle_error})
    layers = design_layers(preset, config, flags)
    mission = mission_from(merge_layers(layers))
    dispersion_args = dispersion_from_flags(disp)
    p_target = _checked_p_target(disp, dispersion_args, fastest)
    err = units.parse(angle_error, "angle", "--angle-error")
    if control is not None or gain or gains_scan:
        from tetherdyn.cli.control import design_controlled_cli
        from tetherdyn.mission.dispersion_sampling import parse_relative

        _check_controlled(control, gain, err, angle_error, compare_laws, p_target)
        _check_report_dir(report_dir, force)  # the controlled report (issue 25)
        design_controlled_cli(mission, control, gain, err, fastest, gains_scan, as_json,
                              dispersion_args, parse_relative(sigma_gain, "--sigma-gain"),
                              report_dir=report_dir, force=force)
        return
    _check_open_loop(sigma_gain, err, angle_error, fastest and p_target is None, report_dir,
                     commands, force)
    orbit = _ephemeris_inputs(ephemeris, czml, epoch, inclination, raan, force)
    from tetherdyn.mission.workflow import DesignRequest, run_design

    run = run_design(DesignRequest(
        mission, err, fastest=fastest, p_target=p_target,
        by_fail=disp["p_fail_max"] is not None, dispersion=dispersion_args,
        compare_laws=compare_laws, max_steps=max_steps, layers=tuple(layers), preset=preset),
        _CliReporter())
    out = run.out
    if report_dir is not None:
        out["report"] = _write_report(run, report_dir, layers, preset, force)
    if commands is not None:
        from tetherdyn.reports.commands import write_commands

        out["commands"] = str(write_commands(run.design, commands, force=force))
    _write_ephemerides(run, orbit, ephemeris, czml, epoch, force)
    if as_json:
        from tetherdyn.mission.design import DEPRECATED_KEYS_NOTE

        out["warnings"] = [*out.get("warnings", []),
                           *out.get("fastest", {}).pop("warnings", []), DEPRECATED_KEYS_NOTE]
        emit_json(out)
        return
    _echo_text(run)


class _CliReporter:
    """The design workflow's status lines and progress bars on stderr
    (:class:`~tetherdyn.mission.workflow.Reporter`)."""

    def status(self, label: str) -> Any:
        return Progress.status(label)

    def bar(self, label: str) -> Progress:
        return Progress(label, False)

    def warn(self, message: str) -> None:
        click.echo(message, err=True)


def _checked_p_target(disp: dict[str, Any], dispersion_args: tuple[Any, ...] | None,
                      fastest: bool) -> float | None:
    """The P target of ``--p-fail-max`` (or the deprecated ``--p-spin-max``), checked with
    the flags it needs; None without one."""
    p_target = disp["p_spin_max"]
    if p_target is None:
        return None
    flag = f"--{'p-fail' if disp['p_fail_max'] is not None else 'p-spin'}-max"
    if not fastest:
        raise ValueError(f"{flag} needs --fastest")
    if dispersion_args is None or not any(dispersion_args[1].as_dict().values()):
        raise ValueError(f"{flag} needs the errors to disperse (--sigma-theta, ...)")
    from tetherdyn.mission.dispersion import check_p_spin_target

    check_p_spin_target(p_target)
    return p_target


def _check_controlled(control: str | None, gain: tuple[str, ...], err: float,
                      angle_error: str, compare_laws: bool, p_target: float | None) -> None:
    """``design --control``'s flags, checked before any work."""
    others = [name for name, on in (
        ("--compare-laws", compare_laws), ("--p-fail-max", p_target is not None)) if on]
    if control is None:
        raise ValueError(f"{'--gain' if gain else '--gains-scan'} needs --control")
    if others:
        raise ValueError(f"a closed-loop design does not take {', '.join(others)} yet")
    if err < 0.0:
        raise ValueError(f"--angle-error must be >= 0, got {angle_error!r}")


def _check_report_dir(report_dir: str | None, force: bool) -> None:
    """``--report DIR`` checked before any work (empty, or ``--force``)."""
    if report_dir is not None:
        from tetherdyn.reports.figures import check_out_dir

        check_out_dir(report_dir, force=force, flag="--report")


def _check_open_loop(sigma_gain: str, err: float, angle_error: str, searches_by_angle: bool,
                     report_dir: str | None, commands: str | None, force: bool) -> None:
    """The open-loop design's flags and output paths, checked before any work."""
    if str(sigma_gain).strip() not in ("0", ""):
        raise ValueError("--sigma-gain needs --control")
    if searches_by_angle:  # --fastest by angle error: the error must be > 0
        from tetherdyn.core import checks

        checks.positive("angle error (rad)", err)
    elif err < 0.0:
        raise ValueError(f"--angle-error must be >= 0, got {angle_error!r}")
    _check_report_dir(report_dir, force)
    if commands is not None:
        from tetherdyn.files.checks import check_output

        check_output(commands, (".csv",), force=force)


def _write_report(run: Any, report_dir: str, layers: list[tuple[str, dict[str, Any]]],
                  preset: str | None, force: bool) -> str:
    """``--report DIR``: the design report of the run; returns its path."""
    from tetherdyn.reports.design_report import write_report

    out = run.out
    given = {("altitude" if k == "radius" else k): "flag" if where == "flags" else where
             for where, layer in layers for k in layer}
    with Progress.status(f"report: figures, HTML and PDF into {report_dir}"):
        return str(write_report(
            run.design, report_dir, force=force, dispersion=run.dispersion,
            fastest=run.fastest, compare=out.get("compare_laws", ()), given=given,
            decision=out["decision"], name=preset.upper() if preset else None))


def _write_ephemerides(run: Any, orbit: tuple[float, float] | None, ephemeris: str | None,
                       czml: str | None, epoch: str | None, force: bool) -> None:
    """``--ephemeris FILE.oem`` and ``--czml FILE.czml`` of the plan flown, their paths in
    the run's JSON object."""
    if orbit is None:
        return
    from tetherdyn.reports.ephemeris import write_czml, write_oem

    for key, path, write in (("ephemeris", ephemeris, write_oem), ("czml", czml, write_czml)):
        if path is not None:
            run.out[key] = str(write(run.design, path, epoch, inclination=orbit[0],
                                     raan=orbit[1], force=force))


def _echo_text(run: Any) -> None:
    """The design as text: the decision and results, the dispersion table, the files."""
    from tetherdyn.reports import design_text

    out = run.out
    click.echo(design_text.render(out))
    if run.dispersion is not None:
        dispersion_table(out["dispersion"], run.mission.tension_limit)
    if "report" in out:
        click.echo(f"report: {out['report']}")
    if "commands" in out:
        click.echo(f"commands: {out['commands']} (the reel command and state table, CSV; "
                   "units on its # lines)")
    if "ephemeris" in out:
        click.echo(f"ephemeris: {out['ephemeris']} (CCSDS OEM 2.0, both end bodies, "
                   "EME2000)")
    if "czml" in out:
        click.echo(f"czml: {out['czml']} (both end bodies and the tether, for Cesium)")


def _ephemeris_inputs(ephemeris: str | None, czml: str | None, epoch: str | None,
                      inclination: str, raan: str, force: bool) -> tuple[float, float] | None:
    """(inclination, raan) in rad for ``--ephemeris`` and ``--czml``, every input checked
    before any work (the epoch parsed, the files not clobbered); None without them."""
    if ephemeris is None and czml is None:
        if epoch is not None:
            raise ValueError("--epoch needs --ephemeris FILE.oem or --czml FILE.czml")
        return None
    from tetherdyn.files.checks import check_output
    from tetherdyn.mission import units
    from tetherdyn.reports.ephemeris import parse_epoch

    if epoch is None:
        flag = "--ephemeris" if ephemeris is not None else "--czml"
        raise ValueError(f"{flag} needs --epoch, the start of the reel-in (ISO 8601 UTC, "
                         "e.g. 2026-03-01T00:00:00Z)")
    parse_epoch(epoch)
    for path, suffix in ((ephemeris, ".oem"), (czml, ".czml")):
        if path is not None:
            check_output(path, (suffix,), force=force)
    inc = units.parse(inclination, "angle", "--inclination")
    if not 0.0 <= inc <= math.pi:
        raise ValueError(f"--inclination must be from 0 to 180 deg, got {inclination!r}")
    return inc, units.parse(raan, "angle", "--raan")


#: design's angle flags (a bare number is radians), and which of them are limits.
ANGLE_FLAGS = ("theta0", "amplitude_limit", "angle_error", "sigma_theta", "sigma_phi")
LIMIT_FLAGS = ("amplitude_limit", "angle_error")


def check_angle_flags(flags: dict[str, Any]) -> None:
    """A bare angle flag beyond a full turn refused ("did you mean 10deg?"), a bare limit
    beyond a quarter turn warned about on stderr (:func:`check_bare_angle`)."""
    for key in ANGLE_FLAGS:
        if flags.get(key) is not None:
            warning = check_bare_angle("--" + key.replace("_", "-"), flags[key],
                                       limit=key in LIMIT_FLAGS)
            if warning:
                click.echo(f"warning: {warning}", err=True)


def dispersion_table(r: dict[str, Any], tension_limit: float) -> None:
    """The dispersion summary of ``design --dispersion`` as a table with units (``r``: the
    JSON ``dispersion`` object; an infinite percentile is the string "inf")."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    def pct(p: float, ci: Any) -> str:
        return f"{p:.4g}  [{ci[0]:.4g}, {ci[1]:.4g}]"

    def num(v: Any) -> float | None:
        return None if v is None else float(v)  # float("inf") reads the JSON's "inf"

    sig = r["sigmas"]
    ramp = r.get("stop_ramp")
    click.echo(f"dispersion: {r['samples']} samples, seed {r['seed']}, engine {r['engine']}; "
               f"sigmas theta {math.degrees(sig['theta']):.4g} deg, rate "
               f"{math.degrees(sig['rate']):.4g} deg/s, c {100 * sig['c']:.4g} %, L_f "
               f"{100 * sig['length_final']:.4g} %"
               + (f", phi {math.degrees(sig['phi']):.4g} deg, phi rate "
                  f"{math.degrees(sig['phi_rate']):.4g} deg/s" if r["engine"] == "spatial"
                  else "")
               + ("" if ramp is None else
                  "; abrupt stop (a push: every sample slack)" if ramp == 0.0
                  else f"; stop ramp {ramp:.4g} s")
               + f"  ({r['seconds']:.2f} s, "
               f"{r['rechecked']} verdicts rechecked with the reference, "
               f"{r['tension_rechecked']} tension extremes at a finer step)")
    table = Table(title="probabilities (95 % Wilson interval)", title_justify="left",
                  box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("event")
    table.add_column("P  [95 %]", justify="right")
    if r.get("p_fail") is not None:
        table.add_row("fail (any check below)", pct(r["p_fail"], r["p_fail_ci"]))
    table.add_row("spin", pct(r["p_spin"], r["p_spin_ci"]))
    if r["engine"] == "spatial":
        table.add_row("undetermined (3-D: E3 >= 3/2, no passage in the hold)",
                      pct(r["p_undetermined"], r["p_undetermined_ci"]))
    table.add_row("amplitude > limit (spin included)", pct(r["p_exceed"], r["p_exceed_ci"]))
    table.add_row(f"tension <= {tension_limit:g} N (stop included)",
                  "not computed in 3-D" if r["p_slack"] is None
                  else pct(r["p_slack"], r["p_slack_ci"]))
    for key, what in (("p_tension_max", "tension > the largest"),
                      ("p_reel_speed", "reel speed > the largest"),
                      ("p_reel_accel", "reel acceleration > the largest")):
        if r.get(key) is not None:
            table.add_row(what, pct(r[key], r[key + "_ci"]))
    Console(soft_wrap=True).print(table)
    p = r["percentiles"]
    table = Table(title="percentiles ('spin': the sample ends spinning)", title_justify="left",
                  box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("quantity")
    for k in p["amplitude"]:
        table.add_column(f"{k} %", justify="right")

    def cells(d: dict[str, Any], fmt: str, inf: str = "spin") -> list[str]:
        out = []
        for v in d.values():
            x = num(v)
            out.append("n/a" if x is None else format(x, fmt) if math.isfinite(x) else inf)
        return out

    table.add_row("final amplitude (deg)", *cells(p["amplitude_deg"], ".4g"))
    table.add_row("final amplitude (rad)", *cells(p["amplitude"], ".4g"))
    if p["out_of_plane_amplitude"] is not None:
        table.add_row("out-of-plane amplitude (deg)",
                      *cells({k: None if num(v) is None else math.degrees(num(v))  # type: ignore[arg-type]
                              for k, v in p["out_of_plane_amplitude"].items()}, ".4g"))
    if p["tension_min"] is not None:
        table.add_row("least tension (N)", *cells(p["tension_min"], ".4g", "-inf"))
    for key, what in (("tension_max", "largest tension (N)"),
                      ("reel_speed_max", "largest reel speed (m/s)"),
                      ("reel_accel_max", "largest reel acceleration (m/s^2)")):
        if p.get(key) is not None:
            table.add_row(what, *cells(p[key], ".4g", "inf"))
    Console(soft_wrap=True).print(table)
