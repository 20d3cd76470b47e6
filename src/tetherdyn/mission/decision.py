"""What to fly: the one decision of a design run, the comparison of laws, the nominal checks
at a fastest answer and the fastest search's pass/fail rows.

Plain data in and out (the design's :meth:`~tetherdyn.mission.design.Design.summary` dict and SI
floats), so that the text output (:mod:`tetherdyn.reports.design_text`), the HTML report
and a notebook user read the same decision. The JSON envelope around it (version, echoed
inputs, units) is :mod:`.envelope`'s.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from tetherdyn.core import limits
from tetherdyn.core.equilibria import EXISTENCE_LIMIT

from .design import Band, Design, Mission, design


def law_row(d: Design) -> dict[str, Any]:
    """One law's row of the comparison.

    Parameters
    ----------
    d : Design
        The design flown with that law.

    Returns
    -------
    dict
        The old keys (state, amplitude in rad, tension_min and tension_max in N, slack) and
        the verdict ``go``, the checks that ``failed``, the ``amplitude_margin`` (limit -
        amplitude, rad; None when spinning), ``t_reel`` (s) and ``c_tilde``.

    Examples
    --------
    >>> from tetherdyn.mission.design import Mission, design
    >>> d = design(Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...                    length_initial="20 km", length_final="2 km", duration="3 h",
    ...                    stop_ramp="100 s", hold=0))
    >>> row = law_row(d)
    >>> row["go"], row["failed"], round(row["amplitude_margin"], 4)
    (True, [], 1.4468)
    """
    amp = d.amplitude
    return {"state": d.state, "amplitude": amp, "tension_min": d.tension_min,
            "tension_max": d.tension_max, "slack": d.slack, "go": d.go,
            "failed": [k for k, ok in d.checks.items() if not ok],
            "amplitude_margin": None if amp is None else d.mission.amplitude_limit - amp,
            "t_reel": d.t_reel, "c_tilde": d.c_tilde}


def compare_laws(nominal: Design, *, max_steps: float | None = limits.SIMULATE_MAX_STEPS
                 ) -> dict[str, dict[str, Any]]:
    """The nominal design beside the same mission flown with the other length law.

    Parameters
    ----------
    nominal : Design
        The design of the mission as given.
    max_steps : float or None
        Cap on the integrator steps of each trajectory of the second design.

    Returns
    -------
    dict
        Law name -> :func:`law_row`, the nominal law first.

    Examples
    --------
    >>> from tetherdyn.mission.design import Mission, design
    >>> d = design(Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...                    length_initial="20 km", length_final="10 km", duration="1 h",
    ...                    amplitude_limit="20deg", stop_ramp="100 s", hold=0))
    >>> {law: (row["go"], row["failed"]) for law, row in compare_laws(d).items()}
    {'exponential': (True, []), 'uniform': (False, ['no_slack', 'tension_above_limit'])}
    """
    m = nominal.mission
    other = "uniform" if m.law == "exponential" else "exponential"
    second = design(replace(m, law=other), max_steps=max_steps)
    return {x.mission.law: law_row(x) for x in (nominal, second)}


def _check_row(d: Design, angle_error: float | None) -> dict[str, Any]:
    """The checks of one design, for :func:`nominal_checks`."""
    m = d.mission
    w = d.theta0_window
    covers = None if angle_error is None else bool(
        w is not None and w[0] <= d.theta0 - angle_error and w[1] >= d.theta0 + angle_error)
    return {"t_reel": d.t_reel, "stop_ramp": m.stop_ramp, "go": d.go,
            "failed": _failed(d.checks), "checks": dict(d.checks), "amplitude": d.amplitude,
            "amplitude_margin": None if d.amplitude is None
            else m.amplitude_limit - d.amplitude,
            "tension_min": d.tension_min, "tension_margin": d.tension_min - m.tension_limit,
            "recommended_stop_ramp": d.recommended_stop_ramp,
            "window_covers_angle_error": covers}


def nominal_checks(mission: Mission, t_reel: float, *, angle_error: float | None = None,
                   max_steps: float | None = None) -> dict[str, Any]:
    """The nominal design's checks at a duration chosen by a fastest search.

    The band search (:func:`~tetherdyn.mission.search.fastest`) tests the start window's
    amplitude and the tension over the reel-in, not the push an abrupt stop needs; so the
    decision re-runs the nominal :func:`design` at the answer, with the mission's stop
    ramp. If the stop needs a push there and a safe ramp exists, the design is run once more
    with that shortest safe ramp (same duration): ``with_stop_ramp``. That is one design,
    not a new band search with the ramp.

    Parameters
    ----------
    mission : Mission
        The mission (its duration/rate replaced by ``t_reel``).
    t_reel : float
        The chosen reel-in time, s.
    angle_error : float or None
        The start error the search tolerated, rad: ``window_covers_angle_error`` says
        whether the design's start window holds the recommended start +- it.
    max_steps : float or None
        Cap on the integrator steps of each trajectory.

    Returns
    -------
    dict
        ``t_reel`` (s), ``stop_ramp`` (s), ``go``, ``failed``, ``checks``, ``amplitude``
        and ``amplitude_margin`` (rad), ``tension_min`` and ``tension_margin`` (N, over the
        limit), ``recommended_stop_ramp`` (s), ``window_covers_angle_error`` and
        ``with_stop_ramp`` (the same keys, or None).
    """
    kw = {} if max_steps is None else {"max_steps": max_steps}
    at = replace(mission, duration=t_reel, rate=None)
    d = design(at, **kw)
    row = _check_row(d, angle_error)
    row["with_stop_ramp"] = None
    if not d.checks["no_stop_slack"] and d.recommended_stop_ramp is not None:
        ramped = design(replace(at, stop_ramp=d.recommended_stop_ramp), **kw)
        row["with_stop_ramp"] = {**_check_row(ramped, angle_error), "with_stop_ramp": None}
    return row


def _fastest_verdict(f: dict[str, Any]) -> tuple[bool, list[str], str]:
    """(go, failed checks, advice) of a fastest answer from its ``nominal_checks``."""
    at = f.get("nominal_checks")
    if at is None:
        return True, [], ""
    if at["go"]:
        return True, [], ""
    tips = []
    ramp = at["recommended_stop_ramp"]
    if "no_stop_slack" in at["failed"] and ramp is not None:
        r = at["with_stop_ramp"] or {}
        tip = (f"the abrupt stop needs a push at t_r = {at['t_reel']:.6g} s: fly it with "
               f"--stop-ramp {ramp:.4g}s (the shortest safe stop ramp at that duration)")
        if r.get("go"):
            tip += ("; with it the nominal design passes every check"
                    + (" and its start window covers the angle error"
                       if r.get("window_covers_angle_error") else
                       "" if r.get("window_covers_angle_error") is None else
                       ", but its start window does not cover the angle error"))
        elif r:
            tip += ("; with it the nominal design still fails "
                    + ", ".join(r["failed"]))
        tip += (". The band search assumed this stop and was not repeated with the ramp "
                f"(--fastest --stop-ramp {ramp:.4g}s searches with it)")
        tips.append(tip)
    if set(at["failed"]) - {"no_stop_slack"}:
        tips.append("the nominal design at the answer fails where the band search passed "
                    "(it samples the window's tension); slow the reel-in to a t_r inside the "
                    "band or a slower band")
    return False, list(at["failed"]), "; ".join(tips)


def _failed(checks: dict[str, bool]) -> list[str]:
    return [k for k, ok in checks.items() if not ok]


def _advice(failed: list[str], out: dict[str, Any]) -> str:
    """What to change when the nominal mission fails.

    A smooth stop shorter than the shortest safe one fails the tension checks through the
    stop; the advice is then to lengthen the ramp, not to slow the reel-in.
    """
    tips = []
    rec = out.get("recommended_stop_ramp")
    flown = out.get("stop_ramp") or 0.0
    tension = {"no_slack", "tension_above_limit"}
    short_ramp = rec is not None and 0.0 < flown < rec and bool(set(failed) & tension)
    if short_ramp:
        tips.append(f"lengthen --stop-ramp to at least {rec:.4g} s (the shortest safe stop "
                    f"ramp; {flown:.4g} s lets the tension fall below the limit in the stop)")
    elif "no_stop_slack" in failed and rec is not None:
        tips.append(f"stop the reel smoothly over at least {rec:.4g} s (--stop-ramp)")
    if "no_stop_slack" in failed and rec is None:
        tips.append("no smooth stop up to twice the reel-in time avoids the push; slow the "
                    "reel-in")
    rest = set(failed) - {"no_stop_slack"} - (tension if short_ramp else set())
    if rest:
        tips.append("slow the reel-in or search a safe duration with --fastest")
    return "; ".join(tips)


def decide(out: dict[str, Any]) -> dict[str, Any]:
    """The one decision of a design run: which law and reel-in duration to fly, and its
    margin.

    With ``fastest`` in ``out`` it is the fastest safe reel-in; with ``compare_laws``
    (and no ``fastest``) the law that passes every check with the larger amplitude
    margin; otherwise the mission as given.

    Parameters
    ----------
    out : dict
        The ``design --json`` object so far (:meth:`Design.summary`, with the optional
        ``fastest`` and ``compare_laws``).

    Returns
    -------
    dict
        ``basis`` ("fastest", "fastest_p_spin", "compare_laws" or "nominal"), ``go``,
        ``law``, ``t_reel`` (s), ``c_tilde``, ``rate`` (1/s), ``amplitude``,
        ``amplitude_limit`` and ``amplitude_margin`` (rad; the worst over the start window
        for "fastest"), ``tension_min`` and ``tension_limit`` (N), ``failed`` (check
        names) and ``advice`` (text, empty on a go).

    Examples
    --------
    >>> out = {"mission": {"law": "exponential", "amplitude_limit": 0.1745,
    ...                     "tension_limit": 0.0},
    ...        "omega": 1.1568736e-3, "go": True, "t_reel": 10800.0, "c_tilde": 0.18429,
    ...        "rate": 2.132e-4, "amplitude": 0.1241, "tension_min": 3.889,
    ...        "checks": {"no_spin": True, "no_stop_slack": True}}
    >>> d = decide(out)
    >>> d["basis"], d["go"], d["law"], round(d["amplitude_margin"], 4)
    ('nominal', True, 'exponential', 0.0504)
    """
    m = out["mission"]
    limit = m["amplitude_limit"]
    orbit_rate = out["omega"]
    base = {"law": m["law"], "amplitude_limit": limit, "tension_limit": m["tension_limit"],
            "failed": [], "advice": ""}
    f = out.get("fastest")
    if f is not None:
        ok, failed, advice = _fastest_verdict(f)
        base = {**base, "failed": failed, "advice": advice}
    if f is not None and "p_spin" in f:
        return {**base, "basis": "fastest_p_spin",
                "go": f["p_spin_ci"][1] <= f["p_spin_max"] and ok,
                "t_reel": f["t_reel"], "c_tilde": f["c_tilde"], "rate": f["c"],
                "p_spin": f["p_spin"], "p_spin_max": f["p_spin_max"], "amplitude": None,
                "amplitude_margin": None, "tension_min": None}
    if f is not None:
        return {**base, "basis": "fastest", "go": ok, "t_reel": f["t_reel"],
                "c_tilde": f["c_tilde"], "rate": f["rate"], "amplitude": f["worst_amplitude"],
                "amplitude_margin": f["amplitude_margin"], "tension_min": f["tension_min"],
                "tension_margin": f["tension_min"] - m["tension_limit"],
                "angle_error": f["angle_error"]}
    laws = out.get("compare_laws")
    if laws:
        good = {k: v for k, v in laws.items() if v["go"]}
        law = (max(good, key=lambda k: good[k]["amplitude_margin"]) if good
               else m["law"])
        row = laws[law]
        return {**base, "basis": "compare_laws", "law": law, "go": bool(good),
                "t_reel": row["t_reel"], "c_tilde": row["c_tilde"],
                "rate": row["c_tilde"] * orbit_rate, "amplitude": row["amplitude"],
                "amplitude_margin": row["amplitude_margin"],
                "tension_min": row["tension_min"], "failed": row["failed"],
                "advice": "" if good else _advice(row["failed"], out)}
    failed = _failed(out["checks"])
    amp = out["amplitude"]
    return {**base, "basis": "nominal", "go": out["go"], "t_reel": out["t_reel"],
            "c_tilde": out["c_tilde"], "rate": out["rate"], "amplitude": amp,
            "amplitude_margin": None if amp is None else limit - amp,
            "tension_min": out["tension_min"], "failed": failed,
            "recommended_stop_ramp": out.get("recommended_stop_ramp"),
            "advice": _advice(failed, out)}


def band_rows(f: dict[str, Any]) -> list[dict[str, Any]]:
    """The fastest search as pass/fail rows: every feasible band (pass; the one holding
    the answer marked ``chosen``), then the first infeasible c~ above the answer (fail).

    Parameters
    ----------
    f : dict
        The ``fastest`` object of the JSON (:meth:`Fastest.summary`).

    Returns
    -------
    list of dict
        Keys of :class:`Band` (the fail row: ``c_tilde_low`` = ``c_tilde_high`` = the
        infeasible c~, the other numbers None), ``verdict`` ("pass" or "fail") and
        ``chosen``.

    Examples
    --------
    >>> band = {"c_tilde_low": 0.2, "c_tilde_high": 0.22, "open_low": False}
    >>> rows = band_rows({"bands": [band], "next_c_tilde": 0.220001})
    >>> [(r["verdict"], r["chosen"], r["c_tilde_low"]) for r in rows]
    [('pass', True, 0.2), ('fail', False, 0.220001)]
    """
    rows = [{**b, "verdict": "pass", "chosen": k == len(f["bands"]) - 1}
            for k, b in enumerate(f["bands"])]
    nxt = f.get("next_c_tilde")
    if nxt is not None and math.isfinite(nxt) and nxt < EXISTENCE_LIMIT:
        empty = {k: None for k in Band.UNITS}
        rows.append({**empty, "c_tilde_low": nxt, "c_tilde_high": nxt, "open_low": False,
                     "verdict": "fail", "chosen": False})
    return rows
