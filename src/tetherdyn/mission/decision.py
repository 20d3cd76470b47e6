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

from .bands import Band
from .design import Design, design
from .spec import Mission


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
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> d = design(Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...                    length_initial="20 km", length_final="2 km", duration="3 h",
    ...                    stop_ramp="100 s", hold=0))
    >>> row = law_row(d)
    >>> row["go"], row["failed"], round(row["amplitude_margin"], 4)
    (True, [], 1.4834)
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
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> d = design(Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...                    length_initial="20 km", length_final="10 km", duration="1 h",
    ...                    amplitude_limit="20deg", stop_ramp="100 s", hold=0))
    >>> {law: (row["go"], row["failed"]) for law, row in compare_laws(d).items()}
    {'exponential': (True, []), 'uniform': (True, [])}
    """
    m = nominal.mission
    other = "uniform" if m.law == "exponential" else "exponential"
    second = design(replace(m, law=other), angle_error=nominal.angle_error,
                    max_steps=max_steps)
    return {x.mission.law: law_row(x) for x in (nominal, second)}


def _check_row(d: Design, angle_error: float | None) -> dict[str, Any]:
    """The checks of one design, for :func:`nominal_checks`."""
    m = d.mission
    w = d.theta0_window
    covers = None if angle_error is None else bool(
        w is not None and w[0] <= d.theta0 - angle_error and w[1] >= d.theta0 + angle_error)
    return {"t_reel": d.t_reel, "stop_ramp": d.stop_ramp, "go": d.go,
            "failed": _failed(d.checks), "checks": dict(d.checks), "amplitude": d.amplitude,
            "amplitude_margin": None if d.amplitude is None
            else m.amplitude_limit - d.amplitude,
            "tension_min": d.tension_min, "tension_margin": d.tension_min - m.tension_limit,
            "recommended_stop_ramp": d.recommended_stop_ramp,
            "window_covers_angle_error": covers}


def nominal_checks(mission: Mission, t_reel: float, *, angle_error: float | None = None,
                   stop_ramp: float | str | None = None, max_steps: float | None = None,
                   at: Design | None = None) -> dict[str, Any]:
    """The nominal design's checks at a duration chosen by a fastest search.

    The fastest search tests each rate with the design's own plan, so the design at its
    answer (``t_reel``, with the answer's ``stop_ramp``) passes every check; this row says
    so, for the JSON (``fastest.nominal_checks``) and the report.

    Parameters
    ----------
    mission : Mission
        The mission (its duration/rate replaced by ``t_reel``).
    t_reel : float
        The chosen reel-in time, s.
    angle_error : float or None
        The start error the search tolerated, rad.
    stop_ramp : float, "auto" or None
        The stop ramp to fly (s, or "auto"); None: the mission's.
    max_steps : float or None
        Cap on the integrator steps of each trajectory.
    at : Design or None
        That design, if already computed.

    Returns
    -------
    dict
        ``t_reel`` (s), ``stop_ramp`` (s), ``go``, ``failed``, ``checks``, ``amplitude``
        and ``amplitude_margin`` (rad), ``tension_min`` and ``tension_margin`` (N, over the
        limit), ``recommended_stop_ramp`` (s), ``window_covers_angle_error`` and
        ``with_stop_ramp`` (None: kept for readers of the old object).
    """
    if at is None:
        kw = {} if max_steps is None else {"max_steps": max_steps}
        m = replace(mission, duration=t_reel, rate=None)
        if stop_ramp is not None:
            m = replace(m, stop_ramp=stop_ramp)
        at = design(m, angle_error=angle_error, **kw)
    return {**_check_row(at, angle_error), "with_stop_ramp": None}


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
    if "no_stop_slack" in failed and rec is not None and flown == 0.0:
        tips[-1] = (f"the abrupt stop needs a push the tether cannot give: stop the reel "
                    f"smoothly, over at least {rec:.4g} s (--stop-ramp auto, the default, "
                    "designs the stop)")
    stop = short_ramp or "no_stop_slack" in failed
    rest = set(failed) - {"no_stop_slack"} - (tension if stop else set())
    if "window_covers_angle_error" in rest:
        tips.append("the start window is narrower than twice the start error: slow the "
                    "reel-in, or search the fastest duration that tolerates it with --fastest")
        rest -= {"window_covers_angle_error", "amplitude_within_limit", "no_spin"}
    if rest:
        tips.append("slow the reel-in or search a safe duration with --fastest")
    return "; ".join(tips)


def decide(out: dict[str, Any]) -> dict[str, Any]:
    """The one decision of a design run: which plan to fly (law, duration, start, stop),
    whether it is GO, its margins and, if not, what to change.

    The plan is the design of ``out`` itself: with ``--fastest`` the design rendered is the
    fastest answer's (its duration and stop), so the decision, the checks, the results and
    the figures are of the same plan. ``basis`` says why that plan: "fastest" (or
    "fastest_p_fail" / "fastest_p_spin" with a dispersion target), "compare_laws" (the law
    that passes every check with the larger amplitude margin) or "nominal" (the mission as
    given). Every renderer (text, JSON, report, explorer) shows this dict; none decides.

    Parameters
    ----------
    out : dict
        The ``design --json`` object so far (:meth:`Design.summary`, with the optional
        ``fastest`` and ``compare_laws``).

    Returns
    -------
    dict
        ``basis``, ``go``, ``law``, ``t_reel`` (s), ``c_tilde``, ``rate`` (1/s),
        ``stop_ramp`` (s) and ``stop_ramp_designed``, ``theta0`` (rad) and
        ``theta0_window`` (rad), ``angle_error`` (rad), ``amplitude``, ``amplitude_limit``
        and ``amplitude_margin`` (rad), ``tension_min``, ``tension_limit`` and
        ``tension_margin`` (N), ``checks``, ``failed`` (check names) and ``advice`` (text,
        empty on a GO).

    Examples
    --------
    >>> out = {"mission": {"law": "exponential", "amplitude_limit": 0.1745,
    ...                     "tension_limit": 0.0},
    ...        "go": True, "t_reel": 10800.0, "c_tilde": 0.18429, "rate": 2.132e-4,
    ...        "amplitude": 0.1241, "tension_min": 3.889, "stop_ramp": 93.7,
    ...        "checks": {"no_spin": True, "no_stop_slack": True}}
    >>> d = decide(out)
    >>> d["basis"], d["go"], d["law"], round(d["amplitude_margin"], 4), d["stop_ramp"]
    ('nominal', True, 'exponential', 0.0504, 93.7)
    """
    m = out["mission"]
    limit = m["amplitude_limit"]
    f = out.get("fastest")
    laws = out.get("compare_laws")
    if f is not None and ("p_fail" in f or "p_spin" in f):
        basis = "fastest_p_fail" if "p_fail" in f else "fastest_p_spin"
    elif f is not None:
        basis = "fastest"
    elif laws:
        basis = "compare_laws"
    else:
        basis = "nominal"
    law, row = m["law"], out
    if basis == "compare_laws":
        good = {k: v for k, v in laws.items() if v["go"]}
        law = max(good, key=lambda k: good[k]["amplitude_margin"]) if good else m["law"]
        row = laws[law]
    failed = _failed(out["checks"]) if row is out else list(row["failed"])
    go = bool(row["go"])
    amp = row["amplitude"]
    t_min = row["tension_min"]
    if basis == "fastest":  # the margins at the edge of feasibility: the window's worst
        amp, t_min = f["worst_amplitude"], f["tension_min"]
    base = {
        "basis": basis, "go": go, "law": law, "t_reel": row["t_reel"],
        "c_tilde": row["c_tilde"], "rate": row["c_tilde"] * out["orbit_rate"]
        if row is not out else out["rate"],
        "stop_ramp": out.get("stop_ramp"), "stop_ramp_designed": out.get("stop_ramp_designed"),
        "theta0": out.get("theta0"), "theta0_window": out.get("theta0_window"),
        "angle_error": f["angle_error"] if basis == "fastest" else out.get("angle_error"),
        "amplitude": amp, "amplitude_limit": limit,
        "amplitude_margin": None if amp is None else limit - amp,
        "tension_min": t_min, "tension_limit": m["tension_limit"],
        "tension_margin": t_min - m["tension_limit"],
        "checks": dict(out["checks"]) if row is out else None,
        "failed": failed, "recommended_stop_ramp": out.get("recommended_stop_ramp"),
        "advice": "" if go else _advice(failed, out),
    }
    if basis in ("fastest_p_fail", "fastest_p_spin"):
        key = "p_fail" if basis == "fastest_p_fail" else "p_spin"
        base.update({key: f[key], f"{key}_max": f[f"{key}_max"],
                     "go": go and f[f"{key}_ci"][1] <= f[f"{key}_max"]})
    return base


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
