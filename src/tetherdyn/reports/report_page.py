"""The design report's page model: what goes on the page, as text with units.

:func:`report_context` gathers the inputs, the decision, the checks, the results, the
tables of the comparison, fastest search and dispersion (:mod:`.report_sections`), the
figures' captions and the method; the HTML page (:mod:`.rendering`) and the PDF
(:mod:`.design_report`) are both made from it.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Mapping, Sequence
from typing import Any

from tetherdyn import __version__
from tetherdyn.mission.design import Design
from tetherdyn.mission.units import format_quantity as q

from .report_sections import (
    CHECK_NAMES,
    compare_section,
    dispersion_section,
    fastest_section,
    law_rows,
    row,
    span,
)
from .report_sections import decision as decision_section

#: Cells per side of the report's theta0-c~ map.
DEFAULT_MAP_GRID = 300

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
        :func:`tetherdyn.reports.report_sections.law_rows`). The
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


