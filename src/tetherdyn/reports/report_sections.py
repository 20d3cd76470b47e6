"""The design report's decision and its evidence: the one decision, the comparison of laws,
the fastest reel-in and the dispersion, as rows of text with units.

The page model (:func:`tetherdyn.reports.report_page.report_context`) puts these sections on
the page; every number is formatted with its unit by
:func:`tetherdyn.mission.units.format_quantity`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from tetherdyn.mission.design import Design
from tetherdyn.mission.units import format_quantity as q

from .design_text import probability_target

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


def decision(d: Design, fastest: Any, laws: Mapping[str, Mapping[str, Any]],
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

