"""The design report's page model: what goes on the page, as text with units.

:func:`report_context` gathers the inputs, the decision, the checks, the results, the
tables of the comparison, fastest search and dispersion (:mod:`.report_page`), the
figures' captions and the method; the HTML page (:mod:`.rendering`) and the PDF
(:mod:`.design_report`) are both made from it.

**The design report's decision and its evidence: the one decision, the comparison of laws,
the fastest reel-in and the dispersion, as rows of text with units**.

The page model (:func:`tetherdyn.reports.report_page.report_context`) puts these sections on
the page; every number is formatted with its unit by
:func:`tetherdyn.mission.units.format_quantity`.
"""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Mapping, Sequence
from typing import Any

from tetherdyn import __version__
from tetherdyn._lazy import moved_names
from tetherdyn.mission.design import Design
from tetherdyn.mission.units import format_quantity as q

from .design_text import probability_target

#: Cells per side of the report's theta0-c~ map.
DEFAULT_MAP_GRID = 300

#: Renamed names that still import from here, with a DeprecationWarning, until 0.2.
MOVED = {"decision": "tetherdyn.reports.report_page:decision_section"}
__getattr__ = moved_names(__name__, MOVED)

#: The start perturbation of :func:`tetherdyn.mission.design.design`'s error growth, rad
#: (for the method section's text).
START_PERTURBATION = 1e-6
#: Mission inputs: field -> (label, unit shown, factor from SI to that unit).
MISSION_INPUTS: dict[str, tuple[str, str, float]] = {
    "altitude": ("Orbit altitude (circular)", "km", 1e-3),
    "mass_a": ("End mass a", "kg", 1.0),
    "mass_b": ("End mass b", "kg", 1.0),
    "length_initial": ("Initial tether length L_i", "km", 1e-3),
    "length_final": ("Final tether length L_f", "km", 1e-3),
    "duration": ("Reel-in duration t_r", "s", 1.0),
    "rate": ("Exponential reel rate c", "1/s", 1.0),
    "theta0": ("Start angle θ₀", "rad", 1.0),
    "omega0": ("Start rate dθ/dt", "rad/s", 1.0),
    "hold": ("Hold simulated after the reel-in", "s", 1.0),
    "amplitude_limit": ("Largest final libration amplitude", "rad", 1.0),
    "tension_limit": ("Smallest tension", "N", 1.0),
    "stop_ramp": ("Smooth stop of the reel", "s", 1.0),
}
#: What an input left unset means.
UNSET = {"duration": "from the rate c", "rate": "from the duration", "theta0":
         "the robust start (near the centre of its window)", "hold": "one orbital period"}


def _inputs(d: Design, given: dict[str, str] | None) -> list[dict[str, Any]]:
    m = d.mission
    rows = []
    for key, (label, unit, factor) in [*MISSION_INPUTS.items(), ("law", ("Reel-in law", "",
                                                                         1.0))]:
        value = getattr(m, key)
        if value is None:
            text = UNSET[key]
            source = "derived" if key in ("duration", "rate") else "default"
        else:
            text = value if isinstance(value, str) else q(value * factor, unit)
            source = given.get(key, "default") if given is not None else ""
        if given is None:
            source = ""
        rows.append(row(label, text, source=source))
    return rows


def _checks(d: Design) -> list[dict[str, Any]]:
    m = d.mission
    amp = "spins" if d.amplitude is None else q(d.amplitude, "rad")
    detail = {
        "no_spin": ("ends librating (E < 3/2)", d.state),
        "no_slack": ("tension > 0 N throughout",
                     f"least {q(d.tension_min, 'N')}; "
                     f"{len(d.slack_intervals)} slack interval(s)"),
        "no_stop_slack": ("the stop needs no push (impulse ≥ 0)",
                          f"impulse {q(d.stop_impulse, 'N*s')}"),
        "amplitude_within_limit": (f"≤ {q(m.amplitude_limit, 'rad')}", amp),
        "tension_above_limit": (f"≥ {q(m.tension_limit, 'N')}", f"least {q(d.tension_min, 'N')}"),
    }
    out = []
    for key, ok in d.checks.items():
        required, measured = detail.get(key, ("", ""))
        out.append({"key": key, "name": CHECK_NAMES.get(key, key.replace("_", " ")),
                    "required": required, "measured": measured, "ok": bool(ok)})
    return out


def _outputs(d: Design) -> list[dict[str, Any]]:
    slack_total = sum(b - a for a, b in d.slack_intervals)
    rows = [
        row("Orbital rate Ω", q(d.orbit_rate, "rad/s")),
        row("Orbital period", q(d.period, "s")),
        row("Reduced mass m̄", q(d.reduced_mass, "kg")),
        row("Length ratio R = L_i/L_f", q(d.ratio, "")),
        row("Reel rate c", q(d.rate, "1/s")),
        row("Nondimensional reel rate c̃ = c/Ω", q(d.c_tilde, "")),
        row("Reel-in time t_r", q(d.t_reel, "s")),
        row("Reel-in time τ_r = Ω t_r", q(d.tau_reel, "")),
        row("Lower equilibrium x₁*", "none (c̃ > 3/4)" if d.theta_lower is None
             else q(d.theta_lower, "rad")),
        row("Upper equilibrium (saddle)", "none (c̃ > 3/4)" if d.theta_upper is None
             else q(d.theta_upper, "rad")),
        row("Start angle θ₀ flown", q(d.theta0, "rad")),
        row("Start rate flown", q(d.omega0, "rad/s")),
        row("End state", d.state),
        row("Final libration amplitude", "spins" if d.amplitude is None
             else q(d.amplitude, "rad")),
        row("Least tension", q(d.tension_min, "N")),
        row("Greatest tension", q(d.tension_max, "N")),
        row("Slack", f"{len(d.slack_intervals)} interval(s), {q(slack_total, 's')} in all"),
        row("Stop ramp flown", q(d.stop_ramp, "s")
            + (" (designed: the shortest safe + 10 %)" if d.stop_ramp_designed else "")),
        row("Impulse at the stop of the reel", q(d.stop_impulse, "N*s")),
        row("Shortest safe smooth stop", "none up to 2 t_r"
             if d.recommended_stop_ramp is None else q(d.recommended_stop_ramp, "s")),
        row("Start-error growth, predicted (R)", q(d.growth_predicted, "")),
        row("Start-error growth, measured", q(d.growth_measured, "")),
        row("Start window within the amplitude limit", span(d.theta0_window, "rad")),
        row("Start's margins to the window's edges", "—" if d.theta0_margins is None
             else f"{q(d.theta0_margins[0], 'rad')} and {q(d.theta0_margins[1], 'rad')}"),
        row("Least tension over the start error", "—" if d.angle_error is None
             else q(d.window_tension_min, "N")),
        row("Greatest reel speed", q(d.reel_speed_max, "m/s")),
        row("Greatest reel acceleration", q(d.reel_accel_max, "m/s**2")),
    ]
    return rows



def _method(d: Design, map_attrs: dict[str, Any], map_grid: int, fastest: Any,
            dispersion: Any) -> list[dict[str, Any]]:
    import inspect

    import numpy
    import scipy

    from tetherdyn.mission.start_stop import start_window

    window = inspect.signature(start_window).parameters  # the slice design() flies
    sim = d.simulation
    m = d.mission
    rows = [
        row("Model", "planar rigid dumbbell: two point masses on a massless rigid tether "
             "whose centre of mass is on a circular Keplerian orbit (the engineering note's "
             "equations with the corrections of the tetherdyn model notes); nondimensional "
             "time τ = Ω t, tension in units of m̄ Ω² L_i."),
        row("Length law", f"{m.law}; stop of the reel "
             + ("abrupt" if m.stop_ramp == 0 else f"smooth over {q(m.stop_ramp, 's')}")),
        row("Trajectory integrator", f"{sim.method} (scipy solve_ivp), rtol = "
             f"{q(sim.rtol, '')}, atol = {q(sim.atol, '')}; the tension's extrema and "
             "slack intervals are exact, not sampled: every turning point and zero of the "
             "tension is found by root finding on the dense output (tetherdyn.core.slack)."),
        row("End state", "the pendulum energy E after the reel-in: E < 3/2 librates, "
             "amplitude asin(√(2E/3))."),
        row("Start-error growth", "finite difference of the end state for a start "
             f"perturbed by {q(START_PERTURBATION, 'rad')}."),
        row("Start window", f"a 1-D slice of {q(window['points'].default, '')} starts of the map "
             "engine around the chosen start, both edges bisected with the DOP853 "
             f"reference to {q(window['tol'].default, 'rad')}."),
        row("Map figure", f"{map_grid} × {map_grid} cells; fast pass: "
             f"{map_attrs.get('fast_integrator', '')} at step {q(map_attrs.get('step'), '')}; "
             f"cells in doubt rechecked with DOP853 (rtol = {q(map_attrs.get('ref_rtol'), '')}"
             f", atol = {q(map_attrs.get('ref_atol'), '')}); "
             f"{q(map_attrs.get('rechecked', 0), '')} rechecked."),
    ]
    if fastest is not None and not hasattr(fastest, "p_spin_max"):
        import importlib

        # the search's constants live beside its result class
        search = importlib.import_module(type(fastest).__module__)
        rows.append(row("Fastest search", f"scan of c̃ from {q(search.SCAN_C_START, '')} in "
                         f"steps of at most {q(search.SCAN_C_STEP, '')}, "
                         f"{q(fastest.starts, '')} starts across the error window at each "
                         f"rate, band edges bisected to {q(search.EDGE_TOL, '')} in c̃."))
    if dispersion is not None:
        rows.append(row("Dispersion", f"{dispersion.samples} Monte Carlo samples (seed "
                         f"{dispersion.seed}), {dispersion.engine} engine; Wilson 95 % "
                         "intervals."))
    rows.append(row("Software", f"tetherdyn {__version__}, Python "
                     f"{platform.python_version()}, numpy {numpy.__version__}, scipy "
                     f"{scipy.__version__}"))
    return rows


def _figures(d: Design, map_grid: int, dispersion: Any) -> list[dict[str, Any]]:
    w0 = d.omega0 / d.orbit_rate
    figs = [
        {"id": "fig-history", "file": "history.png", "title": "Angle and tension against time",
         "caption": "The libration angle θ (top) and the tension (middle) from the start of "
                    "the reel-in through the hold; dotted: the end of the reel-in; shaded: "
                    "slack; dashed: the tension limit. Bottom: the tension through the stop of "
                    "the reel (the smooth stop's ramp, or the abrupt stop's impulse)."},
        {"id": "fig-map", "file": "map.png",
         "title": f"The retrieval map at R = {q(d.ratio, '')}",
         "caption": f"Start angles θ₀ and reel rates c̃ that end librating (black) or spinning "
                    f"(white) after the reel-in, from the start rate {q(w0, '')} "
                    f"(nondimensional), {map_grid} × {map_grid} cells; the star marks this "
                    f"mission's start, the dash-dot line its c̃ = {q(d.c_tilde, '')}."},
        {"id": "fig-window", "file": "window.png", "title": "Sensitivity to the start angle",
         "caption": "The final libration amplitude against the start angle around the chosen "
                    "start (solid vertical line); dashed: the amplitude limit; shaded: the "
                    "window of starts that stays within it "
                    f"({span(d.theta0_window, 'rad')}); gaps: spinning."},
    ]
    if dispersion is not None:
        figs += [
            {"id": "fig-dispersion", "file": "dispersion.png",
             "title": "Dispersion of the outcomes",
             "caption": f"Histograms of the final amplitude and the least tension over the "
                        f"{dispersion.samples} Monte Carlo samples, with their limits; the "
                        "samples that fail a check are stacked in vermillion over those "
                        "that pass."},
            {"id": "fig-dispersion-starts", "file": "dispersion_starts.png",
             "title": "Sampled starts on the map",
             "caption": "The sampled starts (θ₀, c̃) on a local map around them, marked by "
                        "their outcome: passes every check (blue dots), fails one though it "
                        "librates (purple crosses: amplitude, slack or a reel limit), spins "
                        "(vermillion dots); every failing sample is drawn."}]
    return figs


def report_context(d: Design, *, fastest: Any = None,  # noqa: PLR0913 (documented entry point; options keyword-only)
                   compare: Sequence[Design] | Mapping[str, Mapping[str, Any]] = (),
                   dispersion: Any = None, map_attrs: dict[str, Any] | None = None,
                   map_grid: int = DEFAULT_MAP_GRID, given: dict[str, str] | None = None,
                   name: str | None = None, decision: Mapping[str, Any] | None = None
                   ) -> dict[str, Any]:
    """Everything the report shows, as text with units: the template's and the PDF's input.

    Parameters
    ----------
    d
        The design of the mission as planned.
    fastest
        A :class:`~tetherdyn.mission.bands.Fastest` or
        :class:`~tetherdyn.mission.dispersion.FastestPSpin` of the same mission, or None.
    compare
        The same mission with the other length laws (``--compare-laws``): their designs,
        or the ``compare_laws`` object of ``design --json`` (see
        :func:`tetherdyn.reports.report_page.law_rows`). The
        decision is :func:`tetherdyn.mission.decision.decide`'s, as in the text output.
    dispersion
        A :class:`~tetherdyn.mission.dispersion.Dispersion` of the same mission, or None.
    map_attrs
        The attributes of the map figure's dataset (integrators and their tolerances).
    map_grid
        Cells per side of that map.
    given
        Where each mission input the user gave came from (key -> e.g. "preset tss-1r",
        "config m.toml", "flag"); the others are shown as defaults. None: no source column.
    name
        The title's name of a mission that has none (``Mission.name`` empty), e.g. its
        preset's; with neither, the title is "Retrieval design" alone.
    """
    name = d.mission.name or name or ""
    verdict = "GO" if d.go else "NO-GO"
    laws = law_rows(d, compare)
    m = d.mission
    ctx: dict[str, Any] = {
        # an unnamed mission is titled by what it is, not "mission"
        "title": f"Retrieval design: {name}" if name else "Retrieval design",
        "verdict": verdict, "go": d.go,
        "mission_name": name,
        "subtitle": (f"{m.law.capitalize()} reel-in of the tether from "
                     f"{q(m.length_initial / 1e3, 'km')} to {q(m.length_final / 1e3, 'km')} "
                     f"in {q(d.t_reel, 's')}, at {q(m.altitude / 1e3, 'km')} altitude"),
        "version": __version__,
        "created": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "decision": decision_section(d, fastest, laws, decision),
        "warnings": list(d.warnings),
        "inputs": _inputs(d, given),
        "show_source": given is not None,
        "checks": _checks(d),
        "outputs": _outputs(d),
        "compare": compare_section(d, laws) if laws else None,
        "fastest": fastest_section(fastest) if fastest is not None else None,
        "dispersion": dispersion_section(dispersion) if dispersion is not None else None,
        "figures": _figures(d, map_grid, dispersion),
        "method": _method(d, map_attrs or {}, map_grid, fastest, dispersion),
    }
    toc = [("decision", "Decision"), ("inputs", "Inputs"), ("checks", "Checks"),
           ("results", "Results")]
    if ctx["compare"]:
        toc.append(("compare-laws", "Comparison of reel-in laws"))
    if ctx["fastest"]:
        toc.append(("fastest", "Fastest safe reel-in"))
    if ctx["dispersion"]:
        toc.append(("dispersion", "Dispersion"))
    toc += [("figures", "Figures"), ("method", "How this was computed")]
    ctx["toc"] = [{"id": i, "title": t} for i, t in toc]
    return ctx


# ---- the decision and its evidence ---------------------------------------------------
#: Significant figures of the fastest c~ and of the failing rate above it: their edge is
#: bisected to 1e-6 in c~ (``EDGE_TOL``), which 4 figures would hide.
EDGE_DIGITS = 6
#: Human names of the design checks: key -> name.
CHECK_NAMES = {
    "no_spin": "No spin-up",
    "no_slack": "Tether taut (reel-in and hold)",
    "no_stop_slack": "No push at the stop of the reel",
    "amplitude_within_limit": "Final amplitude within the limit",
    "tension_above_limit": "Tension above the limit",
    "window_covers_angle_error": "Start window covers the start error",
    "window_tension_above_limit": "Tension above the limit over the error window",
    "tension_max_within_limit": "Greatest tension within its limit",
    "reel_speed_within_limit": "Reel speed within its limit",
    "reel_accel_within_limit": "Reel acceleration within its limit",
}



def row(label: str, value: str, **extra: Any) -> dict[str, Any]:
    return {"label": label, "value": value, **extra}


def span(pair: Sequence[float] | None, unit: str) -> str:
    if pair is None:
        return "none"
    return f"{q(pair[0], unit)} to {q(pair[1], unit)}"


def _failing(d: Design) -> list[str]:
    return [CHECK_NAMES.get(k, k).lower() for k, ok in d.checks.items() if not ok]


def _margin(d: Design) -> str:
    if d.amplitude is None:
        return "no margin: the tether spins"
    return (f"amplitude margin {q(d.mission.amplitude_limit - d.amplitude, 'rad')}, "
            f"tension margin {q(d.tension_min - d.mission.tension_limit, 'N')}")


def _plan(d: Design) -> str:
    m = d.mission
    return (f"the {m.law} reel-in from {q(m.length_initial / 1e3, 'km')} to "
            f"{q(m.length_final / 1e3, 'km')} in t_r = {q(d.t_reel, 's')}, starting at "
            f"θ₀ = {q(d.theta0, 'rad')}")


def _advice(d: Design) -> list[str]:
    out = []
    if not d.checks.get("no_stop_slack", True) and d.recommended_stop_ramp is not None:
        out.append(f"Stop the reel smoothly over at least {q(d.recommended_stop_ramp, 's')} "
                   "(--stop-ramp): the abrupt stop needs a push the tether cannot give.")
    if not d.checks.get("no_spin", True) or not d.checks.get("amplitude_within_limit", True):
        out.append("Slow the reel-in (a longer duration) or start nearer the recommended "
                   "angle; --fastest finds the shortest duration that still passes.")
    if not d.checks.get("tension_above_limit", True) or not d.checks.get("no_slack", True):
        out.append("Raise the tension: a slower reel-in or a smaller start angle.")
    return out


def law_rows(d: Design, compare: Sequence[Design] | Mapping[str, Mapping[str, Any]]
             ) -> dict[str, dict[str, Any]]:
    """The laws compared, the mission's own first: law -> its row
    (:func:`tetherdyn.mission.decision.law_row`: state, amplitude, tension_min,
    tension_max, slack, go, failed, amplitude_margin, t_reel, c_tilde).

    ``compare`` is either the designs of the other laws or the ``compare_laws`` object of
    ``design --json`` (law -> row); empty when no comparison was asked.
    """
    from tetherdyn.mission.decision import law_row

    if isinstance(compare, Mapping):
        rows = {k: dict(v) for k, v in compare.items()}
    else:
        rows = {x.mission.law: law_row(x) for x in compare if x is not d}
    if not rows:
        return {}
    return {d.mission.law: law_row(d), **{k: v for k, v in rows.items()
                                           if k != d.mission.law}}


def _names(keys: Sequence[str]) -> str:
    return ", ".join(CHECK_NAMES.get(k, k.replace("_", " ")).lower() for k in keys)


def decision_of(d: Design, fastest: Any, laws: Mapping[str, Mapping[str, Any]]
                ) -> dict[str, Any]:
    """The run's one decision, :func:`tetherdyn.mission.decision.decide` of the same JSON
    object ``design --json`` builds, so that the text output and the report agree."""
    import dataclasses

    from tetherdyn.mission.decision import decide

    out = d.summary()
    if fastest is not None:
        out["fastest"] = (fastest.summary() if hasattr(fastest, "summary")
                          else dataclasses.asdict(fastest))
    if laws:
        out["compare_laws"] = dict(laws)
    return decide(out)


def decision_section(d: Design, fastest: Any, laws: Mapping[str, Mapping[str, Any]],
                     dec: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The decision section: ``dec`` (the run's :func:`tetherdyn.mission.decision.decide`,
    as the text and JSON show it; computed from ``d`` when not given) in words."""
    dec = decision_of(d, fastest, laws) if dec is None else dec
    details: list[str] = []
    if d.go:
        planned = f"GO: fly {_plan(d)} with zero rate; {_margin(d)}."
    else:
        planned = (f"NO-GO: {_plan(d)} fails the checks: " + "; ".join(_failing(d)) + ".")
    if dec["basis"] in ("fastest_p_spin", "fastest_p_fail"):
        key, label = probability_target(dec)
        headline = (f"Fastest reel-in with {label} ≤ {q(dec[key + '_max'], '')} ("
                    + ("GO" if dec["go"] else "NO-GO") + f"): fly the "
                    f"{dec['law']} law in t_r = {q(dec['t_reel'], 's')} (c̃ = "
                    f"{q(dec['c_tilde'], '', EDGE_DIGITS)}) with a stop ramp of "
                    f"{q(dec['stop_ramp'], 's')}; {label} = {q(dec[key], '')}, 95 % "
                    f"upper bound {q(getattr(fastest, key + '_ci')[1], '')}.")
    elif dec["basis"] == "fastest":
        headline = ("Fastest safe reel-in (" + ("GO" if dec["go"] else "NO-GO") + "): fly the "
                    f"{dec['law']} law in t_r = {q(dec['t_reel'], 's')} (c̃ = "
                    f"{q(dec['c_tilde'], '', EDGE_DIGITS)}) with a stop ramp of "
                    f"{q(dec['stop_ramp'], 's')}, starting at θ₀ = {q(dec['theta0'], 'rad')}, "
                    f"tolerating a start error of ±{q(dec['angle_error'], 'rad')}; "
                    f"amplitude margin {q(dec['amplitude_margin'], 'rad')}.")
    elif dec["basis"] == "compare_laws" and dec["go"]:
        headline = (f"Of the laws compared, fly the {dec['law']} law in t_r = "
                    f"{q(dec['t_reel'], 's')}: amplitude margin "
                    f"{q(dec['amplitude_margin'], 'rad')}, tension margin "
                    f"{q(dec['tension_min'] - dec['tension_limit'], 'N')}.")
    elif dec["basis"] == "compare_laws":
        headline = "NO-GO with every law compared: " + "; ".join(
            f"{law} fails {_names(r['failed'])}" for law, r in laws.items()) + "."
    else:
        headline = planned
    if dec["basis"] != "nominal":
        # with --fastest the design shown is the answer's, not the mission as given
        which = "as given" if dec["basis"] == "compare_laws" else "flown"
        details.append(f"The plan {which} ({_plan(d)}) is "
                       + (f"GO: {_margin(d)}." if d.go else
                          "NO-GO; it fails the checks: " + "; ".join(_failing(d)) + "."))
    if dec["basis"] in ("fastest", "fastest_p_spin", "fastest_p_fail") and laws:
        ok = [law for law, r in laws.items() if r["go"]]
        details.insert(0, "Of the laws compared at the planned duration, "
                       + (f"{' and '.join(ok)} pass{'es' if len(ok) == 1 else ''} every "
                          "check." if ok else "none passes every check."))
    details.append(d.recommended[:1].upper() + d.recommended[1:] + ".")  # the start, why
    details.extend(_advice(d))
    return {"headline": headline, "details": details, "basis": dec["basis"]}


def compare_section(d: Design, laws: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    head = ["Law", "End state", "Final amplitude", "Least tension", "Greatest tension",
            "Slack", "Verdict"]
    rows = []
    for law, r in laws.items():
        rows.append({"ok": r["go"], "law": law, "cells": [
            law, r["state"], "spins" if r["amplitude"] is None else q(r["amplitude"], "rad"),
            q(r["tension_min"], "N"), q(r["tension_max"], "N"), q(r["slack"], "")]})
    return {"head": head, "rows": rows,
            "intro": f"The same mission (t_r = {q(d.t_reel, 's')}) flown with each length "
                     "law; GO means every check passes."}


def fastest_section(f: Any) -> dict[str, Any]:
    if hasattr(f, "p_spin_max"):  # FastestPSpin, or FastestPFail
        key, label = probability_target(f)
        ci = getattr(f, key + "_ci")
        summary = [
            row(f"Required {label}", f"≤ {q(getattr(f, key + '_max'), '')}"),
            row("Reel rate c̃ (fastest)", q(f.c_tilde, "", EDGE_DIGITS)),
            row("Reel rate c", q(f.c, "1/s")),
            row("Reel-in time t_r", q(f.t_reel, "s")),
            row(f"{label} at the answer", f"{q(getattr(f, key), '')} (95 % interval "
                 f"{q(ci[0], '')} to {q(ci[1], '')})"),
            row("Next faster rate tested (fails)", q(f.next_c_tilde, "", EDGE_DIGITS)),
            row("Samples per rate", q(f.samples, "")),
            row("Rates tested", q(f.rows, "")),
        ]
        what = ("failure (spin, amplitude, slack, the stop included, or a reel limit)"
                if key == "p_fail" else "spin-up")
        return {"intro": f"The shortest reel-in whose probability of {what}, over the given "
                         "dispersions, stays below the target (upper end of the 95 % Wilson "
                         "interval).", "summary": summary, "bands": []}
    summary = [
        row("Start error tolerated", f"±{q(f.angle_error, 'rad')}"),
        row("Reel rate c̃ (fastest)", q(f.c_tilde, "", EDGE_DIGITS)),
        row("Reel rate c", q(f.c, "1/s")),
        row("Reel-in time t_r", q(f.t_reel, "s")),
        row("Worst final amplitude over the error window", q(f.worst_amplitude, "rad")),
        row("Amplitude margin", q(f.amplitude_margin, "rad")),
        row("Least tension", q(f.tension_min, "N")),
        row("Next faster rate (fails)", q(f.next_c_tilde, "", EDGE_DIGITS)),
        row("Starts sampled per rate", q(f.starts, "")),
        row("Trajectories integrated", q(f.evaluations, "")),
    ]
    head = ["Band", "c̃ from", "c̃ to", "t_r from", "t_r to", "Worst amplitude",
            "Least tension", "Rate tolerance ±", "Verdict"]
    bands = []
    for k, b in enumerate(f.bands, 1):
        bands.append({"verdict": "PASS" + (" (fastest)" if k == len(f.bands) else ""),
                      "cells": [str(k), ("open, ≤ " if b.open_low else "")
                                + q(b.c_tilde_low, "", EDGE_DIGITS),
                                q(b.c_tilde_high, "", EDGE_DIGITS), q(b.t_reel_low, "s"),
                                q(b.t_reel_high, "s"), q(b.worst_amplitude, "rad"),
                                q(b.tension_min, "N"),
                                "open" if b.open_low else q(100 * b.relative_width, "%")]})
    return {"intro": "The shortest reel-in for which every start within the error window "
                     "ends librating within the amplitude limit, with the tension above its "
                     "limit.", "summary": summary, "head": head, "bands": bands,
            "bands_intro": "Every contiguous run of reel rates c̃ that passes, slowest first; "
                           "the answer is the top of the last band. ≤: the band reaches down "
                           "to the slowest rate scanned."}


def dispersion_section(r: Any) -> dict[str, Any]:
    sig = r.sigmas
    pct = r.percentiles
    summary = [
        row("Start-angle sigma", q(sig["theta"], "rad")),
        row("Start-rate sigma", q(sig["rate"], "rad/s")),
        row("Reel-rate sigma", q(100 * sig["c"], "%")),
        row("Final-length sigma", q(100 * sig["length_final"], "%")),
        row("Probability of spin-up", f"P(spin) = {q(r.p_spin, '')} (95 % Wilson interval "
             f"{q(r.p_spin_ci[0], '')} to {q(r.p_spin_ci[1], '')})"),
        row("P(amplitude > limit)", q(r.p_exceed, "")),
        row("P(tension ≤ limit)", "not computed in 3-D" if r.p_slack is None
             else q(r.p_slack, "")),
        row("Engine", r.engine),
    ]
    if r.engine == "spatial":
        summary.append(row("P(undetermined)", q(r.p_undetermined, "")))
    keys = list(pct["amplitude"])
    rows = [["final amplitude", *("spins" if v is None or not math.isfinite(v)
                                  else q(v, "rad") for v in pct["amplitude"].values())]]
    if pct["tension_min"]:
        rows.append(["least tension", *("—" if v is None else q(v, "N")
                                        for v in pct["tension_min"].values())])
    if pct["out_of_plane_amplitude"]:
        rows.append(["out-of-plane amplitude", *("—" if v is None else q(v, "rad") for v
                                                 in pct["out_of_plane_amplitude"].values())])
    return {"title": f"Dispersion (Monte Carlo, {r.samples} samples, seed {r.seed})",
            "intro": "Gaussian errors drawn around the mission's start and reel; the "
                     "percentiles of the outcomes over the samples.",
            "summary": summary, "head": ["Percentile", *(f"{k} %" for k in keys)],
            "rows": rows}

