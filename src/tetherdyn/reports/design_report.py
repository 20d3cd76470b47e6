"""The mission-design report: an HTML document and a PDF with inputs, decision, checks, figures.

``write_report`` fills the Jinja2 template ``reports/templates/design_report.html.j2``
(package data) from a :class:`~tetherdyn.mission.design.Design` and writes beside it the figures
(PNG) and ``report.pdf`` (a rendered summary and the figures, by
:mod:`tetherdyn.plots.document`). Every number on the page and in the PDF is formatted with
its unit by :func:`tetherdyn.mission.units.format_quantity`. The page's print CSS (A4 ``@page``,
headings kept with what follows, no table or figure cut across pages) makes a browser's
"print to PDF" give clean pages as well.
"""

from __future__ import annotations

import math
import os
import platform
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from tetherdyn import __version__
from tetherdyn.files import atomic as io
from tetherdyn.mission.design import Design
from tetherdyn.mission.units import format_quantity as q

from .figures import check_out_dir

#: The template, in the package data folder ``tetherdyn/reports/templates``.
TEMPLATE = "design_report.html.j2"
TEMPLATE_DIR = "templates"
#: Resolution of the report's PNG figures, dots per inch (print quality at column width).
DEFAULT_DPI = 200
#: Cells per side of the report's theta0-c~ map.
DEFAULT_MAP_GRID = 300

#: The start perturbation of :func:`tetherdyn.mission.design.design`'s error growth, rad
#: (for the method section's text).
START_PERTURBATION = 1e-6
#: Significant figures of the fastest c~ and of the failing rate above it: their edge is
#: bisected to 1e-6 in c~ (``EDGE_TOL``), which 4 figures would hide.
EDGE_DIGITS = 6
#: Mission inputs: field -> (label, unit shown, factor from SI to that unit).
MISSION_INPUTS: dict[str, tuple[str, str, float]] = {
    "altitude": ("Orbit altitude (circular)", "km", 1e-3),
    "mass_a": ("End mass a", "kg", 1.0),
    "mass_b": ("End mass b", "kg", 1.0),
    "length_initial": ("Initial tether length L_i", "km", 1e-3),
    "length_final": ("Final tether length L_f", "km", 1e-3),
    "duration": ("Reel-in duration t_r", "s", 1.0),
    "rate": ("Exponential reel rate c", "1/s", 1.0),
    "theta0": ("Start angle θ0", "rad", 1.0),
    "omega0": ("Start rate dθ/dt", "rad/s", 1.0),
    "hold": ("Hold simulated after the reel-in", "s", 1.0),
    "amplitude_limit": ("Largest final libration amplitude", "rad", 1.0),
    "tension_limit": ("Smallest tension", "N", 1.0),
    "stop_ramp": ("Smooth stop of the reel", "s", 1.0),
}
#: What an input left unset means.
UNSET = {"duration": "from the rate c", "rate": "from the duration", "theta0":
         "the recommended start (lower equilibrium)", "hold": "one orbital period"}
#: Human names of the design checks: key -> name.
CHECK_NAMES = {
    "no_spin": "No spin-up",
    "no_slack": "Tether taut (reel-in and hold)",
    "no_stop_slack": "No push at the stop of the reel",
    "amplitude_within_limit": "Final amplitude within the limit",
    "tension_above_limit": "Tension above the limit",
}


# --------------------------------------------------------------------------- content


def _row(label: str, value: str, **extra: Any) -> dict[str, Any]:
    return {"label": label, "value": value, **extra}


def _span(pair: Sequence[float] | None, unit: str) -> str:
    if pair is None:
        return "none"
    return f"{q(pair[0], unit)} to {q(pair[1], unit)}"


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
        rows.append(_row(label, text, source=source))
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
        _row("Orbital rate Ω", q(d.orbit_rate, "rad/s")),
        _row("Orbital period", q(d.period, "s")),
        _row("Reduced mass m̄", q(d.reduced_mass, "kg")),
        _row("Length ratio R = L_i/L_f", q(d.ratio, "")),
        _row("Reel rate c", q(d.c, "1/s")),
        _row("Nondimensional reel rate c~ = c/Ω", q(d.c_tilde, "")),
        _row("Reel-in time t_r", q(d.t_reel, "s")),
        _row("Reel-in time τ_r = Ω t_r", q(d.tau_reel, "")),
        _row("Lower equilibrium x1*", "none (c~ > 3/4)" if d.theta_lower is None
             else q(d.theta_lower, "rad")),
        _row("Upper equilibrium (saddle)", "none (c~ > 3/4)" if d.theta_upper is None
             else q(d.theta_upper, "rad")),
        _row("Start angle θ0 flown", q(d.theta0, "rad")),
        _row("Start rate flown", q(d.omega0, "rad/s")),
        _row("End state", d.state),
        _row("Final libration amplitude", "spins" if d.amplitude is None
             else q(d.amplitude, "rad")),
        _row("Least tension", q(d.tension_min, "N")),
        _row("Greatest tension", q(d.tension_max, "N")),
        _row("Slack", f"{len(d.slack_intervals)} interval(s), {q(slack_total, 's')} in all"),
        _row("Stop ramp flown", q(d.stop_ramp, "s")),
        _row("Impulse at the stop of the reel", q(d.stop_impulse, "N*s")),
        _row("Shortest safe smooth stop", "none up to 2 t_r"
             if d.recommended_stop_ramp is None else q(d.recommended_stop_ramp, "s")),
        _row("Start-error growth, predicted (R)", q(d.growth_predicted, "")),
        _row("Start-error growth, measured", q(d.growth_measured, "")),
        _row("Start window within the amplitude limit", _span(d.theta0_window, "rad")),
    ]
    return rows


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
            f"θ0 = {q(d.theta0, 'rad')}")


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


def _decision(d: Design, fastest: Any, laws: Mapping[str, Mapping[str, Any]]
              ) -> dict[str, Any]:
    dec = decision_of(d, fastest, laws)
    details: list[str] = []
    if d.go:
        planned = f"GO: fly {_plan(d)} with zero rate; {_margin(d)}."
    else:
        planned = (f"NO-GO: {_plan(d)} fails the checks: " + "; ".join(_failing(d)) + ".")
    if dec["basis"] == "fastest_p_spin":
        headline = (f"Fastest reel-in with P(spin) ≤ {q(dec['p_spin_max'], '')}: fly the "
                    f"{dec['law']} law in t_r = {q(dec['t_reel'], 's')} (c~ = "
                    f"{q(dec['c_tilde'], '')}); P(spin) = {q(dec['p_spin'], '')}, 95 % "
                    f"upper bound {q(fastest.p_spin_ci[1], '')}.")
    elif dec["basis"] == "fastest":
        headline = (f"Fastest safe reel-in: fly the {dec['law']} law in t_r = "
                    f"{q(dec['t_reel'], 's')} (c~ = {q(dec['c_tilde'], '')}), tolerating a "
                    f"start error of ±{q(dec['angle_error'], 'rad')}; amplitude margin "
                    f"{q(dec['amplitude_margin'], 'rad')}.")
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
        details.append(f"The plan as given ({_plan(d)}) is "
                       + (f"GO: {_margin(d)}." if d.go else
                          "NO-GO; it fails the checks: " + "; ".join(_failing(d)) + "."))
    if dec["basis"] in ("fastest", "fastest_p_spin") and laws:
        ok = [law for law, r in laws.items() if r["go"]]
        details.insert(0, "Of the laws compared at the planned duration, "
                       + (f"{' and '.join(ok)} pass{'es' if len(ok) == 1 else ''} every "
                          "check." if ok else "none passes every check."))
    details.extend(_advice(d))
    return {"headline": headline, "details": details, "basis": dec["basis"]}


def _compare(d: Design, laws: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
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


def _fastest(f: Any) -> dict[str, Any]:
    if hasattr(f, "p_spin_max"):  # tetherdyn.dispersion.FastestPSpin
        summary = [
            _row("Required P(spin)", f"≤ {q(f.p_spin_max, '')}"),
            _row("Reel rate c~ (fastest)", q(f.c_tilde, "", EDGE_DIGITS)),
            _row("Reel rate c", q(f.c, "1/s")),
            _row("Reel-in time t_r", q(f.t_reel, "s")),
            _row("P(spin) at the answer", f"{q(f.p_spin, '')} (95 % interval "
                 f"{q(f.p_spin_ci[0], '')} to {q(f.p_spin_ci[1], '')})"),
            _row("Next faster rate tested (fails)", q(f.next_c_tilde, "", EDGE_DIGITS)),
            _row("Samples per rate", q(f.samples, "")),
            _row("Rates tested", q(f.rows, "")),
        ]
        return {"intro": "The shortest reel-in whose probability of spin-up, over the given "
                         "dispersions, stays below the target (upper end of the 95 % Wilson "
                         "interval).", "summary": summary, "bands": []}
    summary = [
        _row("Start error tolerated", f"±{q(f.angle_error, 'rad')}"),
        _row("Reel rate c~ (fastest)", q(f.c_tilde, "", EDGE_DIGITS)),
        _row("Reel rate c", q(f.c, "1/s")),
        _row("Reel-in time t_r", q(f.t_reel, "s")),
        _row("Worst final amplitude over the error window", q(f.worst_amplitude, "rad")),
        _row("Amplitude margin", q(f.amplitude_margin, "rad")),
        _row("Least tension", q(f.tension_min, "N")),
        _row("Next faster rate (fails)", q(f.next_c_tilde, "", EDGE_DIGITS)),
        _row("Starts sampled per rate", q(f.starts, "")),
        _row("Trajectories integrated", q(f.evaluations, "")),
    ]
    head = ["Band", "c~ from", "c~ to", "t_r from", "t_r to", "Worst amplitude",
            "Least tension", "Rate tolerance ±", "Verdict"]
    bands = []
    for k, b in enumerate(f.bands, 1):
        bands.append({"verdict": "PASS" + (" (fastest)" if k == len(f.bands) else ""),
                      "cells": [str(k), ("≤ " if b.open_low else "") + q(b.c_tilde_low, ""),
                                q(b.c_tilde_high, ""), q(b.t_reel_low, "s"),
                                q(b.t_reel_high, "s"), q(b.worst_amplitude, "rad"),
                                q(b.tension_min, "N"), q(100 * b.relative_width, "%")]})
    return {"intro": "The shortest reel-in for which every start within the error window "
                     "ends librating within the amplitude limit, with the tension above its "
                     "limit.", "summary": summary, "head": head, "bands": bands,
            "bands_intro": "Every contiguous run of reel rates c~ that passes, slowest first; "
                           "the answer is the top of the last band. ≤: the band reaches down "
                           "to the slowest rate scanned."}


def _dispersion(r: Any) -> dict[str, Any]:
    sig = r.sigmas
    pct = r.percentiles
    summary = [
        _row("Start-angle sigma", q(sig["theta"], "rad")),
        _row("Start-rate sigma", q(sig["rate"], "rad/s")),
        _row("Reel-rate sigma", q(100 * sig["c"], "%")),
        _row("Final-length sigma", q(100 * sig["length_final"], "%")),
        _row("Probability of spin-up", f"P(spin) = {q(r.p_spin, '')} (95 % Wilson interval "
             f"{q(r.p_spin_ci[0], '')} to {q(r.p_spin_ci[1], '')})"),
        _row("P(amplitude > limit)", q(r.p_exceed, "")),
        _row("P(tension ≤ limit)", "not computed in 3-D" if r.p_slack is None
             else q(r.p_slack, "")),
        _row("Engine", r.engine),
    ]
    if r.engine == "spatial":
        summary.append(_row("P(undetermined)", q(r.p_undetermined, "")))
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


def _method(d: Design, map_attrs: dict[str, Any], map_grid: int, fastest: Any,
            dispersion: Any) -> list[dict[str, Any]]:
    import inspect

    import numpy
    import scipy

    from tetherdyn.mission.design import start_window

    window = inspect.signature(start_window).parameters  # the slice design() flies
    sim = d.simulation
    m = d.mission
    rows = [
        _row("Model", "planar rigid dumbbell: two point masses on a massless rigid tether "
             "whose centre of mass is on a circular Keplerian orbit (the engineering note's "
             "equations with the corrections of the tetherdyn model notes); nondimensional "
             "time τ = Ω t, tension in units of m̄ Ω² L_i."),
        _row("Length law", f"{m.law}; stop of the reel "
             + ("abrupt" if m.stop_ramp == 0 else f"smooth over {q(m.stop_ramp, 's')}")),
        _row("Trajectory integrator", f"{sim.method} (scipy solve_ivp), rtol = "
             f"{q(sim.rtol, '')}, atol = {q(sim.atol, '')}; the tension's extrema and "
             "slack intervals are exact, not sampled: every turning point and zero of the "
             "tension is found by root finding on the dense output (tetherdyn.core.slack)."),
        _row("End state", "the pendulum energy E after the reel-in: E < 3/2 librates, "
             "amplitude asin(√(2E/3))."),
        _row("Start-error growth", "finite difference of the end state for a start "
             f"perturbed by {q(START_PERTURBATION, 'rad')}."),
        _row("Start window", f"a 1-D slice of {q(window['points'].default, '')} starts of the map "
             "engine around the chosen start, both edges bisected with the DOP853 "
             f"reference to {q(window['tol'].default, 'rad')}."),
        _row("Map figure", f"{map_grid} × {map_grid} cells; fast pass: "
             f"{map_attrs.get('fast_integrator', '')} at step {q(map_attrs.get('step'), '')}; "
             f"cells in doubt rechecked with DOP853 (rtol = {q(map_attrs.get('ref_rtol'), '')}"
             f", atol = {q(map_attrs.get('ref_atol'), '')}); "
             f"{q(map_attrs.get('rechecked', 0), '')} rechecked."),
    ]
    if fastest is not None and not hasattr(fastest, "p_spin_max"):
        import importlib

        # the search's constants live beside its result class
        search = importlib.import_module(type(fastest).__module__)
        rows.append(_row("Fastest search", f"scan of c~ from {q(search.SCAN_C_START, '')} in "
                         f"steps of at most {q(search.SCAN_C_STEP, '')}, "
                         f"{q(fastest.starts, '')} starts across the error window at each "
                         f"rate, band edges bisected to {q(search.EDGE_TOL, '')} in c~."))
    if dispersion is not None:
        rows.append(_row("Dispersion", f"{dispersion.samples} Monte Carlo samples (seed "
                         f"{dispersion.seed}), {dispersion.engine} engine; Wilson 95 % "
                         "intervals."))
    rows.append(_row("Software", f"tetherdyn {__version__}, Python "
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
         "caption": f"Start angles θ0 and reel rates c~ that end librating (black) or spinning "
                    f"(white) after the reel-in, from the start rate {q(w0, '')} "
                    f"(nondimensional), {map_grid} × {map_grid} cells; the star marks this "
                    f"mission's start, the dash-dot line its c~ = {q(d.c_tilde, '')}."},
        {"id": "fig-window", "file": "window.png", "title": "Sensitivity to the start angle",
         "caption": "The final libration amplitude against the start angle around the chosen "
                    "start (solid vertical line); dashed: the amplitude limit; shaded: the "
                    "window of starts that stays within it "
                    f"({_span(d.theta0_window, 'rad')}); gaps: spinning."},
    ]
    if dispersion is not None:
        figs += [
            {"id": "fig-dispersion", "file": "dispersion.png",
             "title": "Dispersion of the outcomes",
             "caption": f"Histograms of the final amplitude and the least tension over the "
                        f"{dispersion.samples} Monte Carlo samples, with their limits."},
            {"id": "fig-dispersion-starts", "file": "dispersion_starts.png",
             "title": "Sampled starts on the map",
             "caption": "The sampled starts (θ0, c~) on a local map around them, marked by "
                        "their outcome."}]
    return figs


def report_context(d: Design, *, fastest: Any = None,
                   compare: Sequence[Design] | Mapping[str, Mapping[str, Any]] = (),
                   dispersion: Any = None, map_attrs: dict[str, Any] | None = None,
                   map_grid: int = DEFAULT_MAP_GRID, given: dict[str, str] | None = None,
                   name: str | None = None) -> dict[str, Any]:
    """Everything the report shows, as text with units: the template's and the PDF's input.

    Parameters
    ----------
    d
        The design of the mission as planned.
    fastest
        A :class:`~tetherdyn.mission.design.Fastest` or
        :class:`~tetherdyn.mission.dispersion.FastestPSpin` of the same mission, or None.
    compare
        The same mission with the other length laws (``--compare-laws``): their designs,
        or the ``compare_laws`` object of ``design --json`` (see :func:`law_rows`). The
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
        preset's.
    """
    name = d.mission.name or name or "mission"
    verdict = "GO" if d.go else "NO-GO"
    laws = law_rows(d, compare)
    m = d.mission
    ctx: dict[str, Any] = {
        "title": f"Retrieval design: {name}", "verdict": verdict, "go": d.go,
        "mission_name": name,
        "subtitle": (f"{m.law.capitalize()} reel-in of the tether from "
                     f"{q(m.length_initial / 1e3, 'km')} to {q(m.length_final / 1e3, 'km')} "
                     f"in {q(d.t_reel, 's')}, at {q(m.altitude / 1e3, 'km')} altitude"),
        "version": __version__,
        "created": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "decision": _decision(d, fastest, laws),
        "warnings": list(d.warnings),
        "inputs": _inputs(d, given),
        "show_source": given is not None,
        "checks": _checks(d),
        "outputs": _outputs(d),
        "compare": _compare(d, laws) if laws else None,
        "fastest": _fastest(fastest) if fastest is not None else None,
        "dispersion": _dispersion(dispersion) if dispersion is not None else None,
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


def environment() -> Any:
    """The Jinja2 environment of tetherdyn's HTML templates (autoescaped), with the filter
    ``quantity`` (:func:`tetherdyn.mission.units.format_quantity`)."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("tetherdyn.reports", TEMPLATE_DIR),
                             autoescape=True, undefined=jinja2.StrictUndefined,
                             trim_blocks=False, keep_trailing_newline=True)
    env.filters["quantity"] = q
    return env


def render_html(ctx: dict[str, Any]) -> str:
    """The report page of :func:`report_context`'s ``ctx``."""
    return str(environment().get_template(TEMPLATE).render(**ctx))


def pdf_sections(ctx: dict[str, Any]) -> list[dict[str, Any]]:
    """The report's text as sections for :func:`tetherdyn.plots.document.text_pages`."""
    def table(rows: list[dict[str, Any]]) -> list[list[str]]:
        return [[r["label"], r["value"]] for r in rows]

    out = [{"title": "Decision", "paragraphs": [ctx["decision"]["headline"],
                                                 *ctx["decision"]["details"],
                                                 *(f"Warning: {w}." for w in ctx["warnings"])]},
           {"title": "Inputs", "head": ["Input", "Value", "Source"] if ctx["show_source"]
            else ["Input", "Value"],
            "rows": [[r["label"], r["value"], r["source"]] for r in ctx["inputs"]]
            if ctx["show_source"] else table(ctx["inputs"])},
           {"title": "Checks", "head": ["Check", "Requirement", "Result", "Verdict"],
            "rows": [[c["name"], c["required"], c["measured"], "PASS" if c["ok"] else "FAIL"]
                     for c in ctx["checks"]]},
           {"title": "Results", "head": ["Quantity", "Value"], "rows": table(ctx["outputs"])}]
    if ctx["compare"]:
        c = ctx["compare"]
        out.append({"title": "Comparison of reel-in laws", "paragraphs": [c["intro"]],
                    "head": c["head"], "rows": [[*r["cells"], "GO" if r["ok"] else "NO-GO"]
                                                for r in c["rows"]]})
    if ctx["fastest"]:
        f = ctx["fastest"]
        out.append({"title": "Fastest safe reel-in", "paragraphs": [f["intro"]],
                    "head": ["Quantity", "Value"], "rows": table(f["summary"])})
        if f["bands"]:
            out.append({"title": "Feasible bands of reel rate", "paragraphs":
                        [f["bands_intro"]], "head": f["head"],
                        "rows": [[*b["cells"], b["verdict"]] for b in f["bands"]]})
    if ctx["dispersion"]:
        s = ctx["dispersion"]
        out.append({"title": s["title"], "paragraphs": [s["intro"]],
                    "head": ["Quantity", "Value"], "rows": table(s["summary"])})
        out.append({"title": "Percentiles", "head": s["head"], "rows": s["rows"]})
    out.append({"title": "How this was computed", "head": ["", ""],
                "rows": table(ctx["method"])})
    return out


# --------------------------------------------------------------------------- writing


def write_report(d: Design, out: str | os.PathLike[str], *, dpi: int = DEFAULT_DPI,
                 map_grid: int = DEFAULT_MAP_GRID, force: bool = False,
                 dispersion: Any = None, fastest: Any = None,
                 compare: Sequence[Design] | Mapping[str, Mapping[str, Any]] = (),
                 given: dict[str, str] | None = None, name: str | None = None) -> Path:
    """Write ``out/index.html``, its figures and ``out/report.pdf`` for design ``d``.

    Parameters
    ----------
    d
        The design of the mission as planned.
    out
        The report folder. A non-empty one needs ``force=True`` (``--force``); the files
        are made in a temporary folder beside ``out`` and moved there at the end, so a
        failure leaves ``out`` as it was.
    dpi
        Resolution of the PNG figures, dots per inch.
    map_grid
        Cells per side of the map figure.
    dispersion, fastest, compare, given, name
        As for :func:`report_context`.

    Returns
    -------
    Path
        The page, ``out/index.html``.
    """
    check_out_dir(out, force=force, flag="--report")
    with io.staging_dir(out) as tmp:
        _write_report(d, tmp, dpi=dpi, map_grid=map_grid, dispersion=dispersion,
                      fastest=fastest, compare=compare, given=given, name=name)
    return Path(out) / "index.html"


def _write_report(d: Design, out_dir: Path, *, dpi: int, map_grid: int, dispersion: Any,
                  fastest: Any, compare: Any, given: dict[str, str] | None,
                  name: str | None) -> None:
    from tetherdyn.maps.api import retrieval_map
    from tetherdyn.maps.inputs import square_grid
    from tetherdyn.plots.design import plot_design_map, plot_history, plot_window
    from tetherdyn.plots.document import text_pages, write_pdf

    th, cs = square_grid(map_grid)
    ds = retrieval_map(th, cs, d.ratio, d.omega0 / d.orbit_rate, law=d.mission.law,
                       stop_ramp=d.stop_ramp * d.orbit_rate)
    figs = {"history.png": plot_history(d), "map.png": plot_design_map(ds, d),
            "window.png": plot_window(d)}
    if dispersion is not None:
        from tetherdyn.plots import dispersion as dplots

        local = retrieval_map(*dplots.start_grid(dispersion), d.ratio, d.omega0 / d.orbit_rate,
                              law=d.mission.law, stop_ramp=d.stop_ramp * d.orbit_rate)
        figs["dispersion.png"] = dplots.plot_dispersion_histograms(
            dispersion, d.mission.amplitude_limit, d.mission.tension_limit)
        figs["dispersion_starts.png"] = dplots.plot_dispersion_starts(local, d, dispersion)
    ctx = report_context(d, fastest=fastest, compare=compare, dispersion=dispersion,
                         map_attrs=dict(ds.attrs), map_grid=map_grid, given=given,
                         name=name)
    for name, fig in figs.items():
        with io.atomic_path(out_dir / name) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
    captions = {f["file"]: f for f in ctx["figures"]}
    pages = text_pages(f"{ctx['title']} — {ctx['verdict']}",
                       [ctx["subtitle"], f"tetherdyn {ctx['version']} · {ctx['created']}"],
                       pdf_sections(ctx))
    figured = [(fig, f"Figure {k}. {captions[name]['title']}. {captions[name]['caption']}")
               for k, (name, fig) in enumerate(figs.items(), 1)]
    with io.atomic_path(out_dir / "report.pdf") as tmp:
        write_pdf(tmp, pages, figured, title=f"{ctx['title']} — {ctx['verdict']}",
                  creator=f"tetherdyn {__version__}")
    with io.atomic_path(out_dir / "index.html") as tmp:
        tmp.write_text(render_html(ctx), encoding="utf-8")
