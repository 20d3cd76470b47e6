"""What to fly: the one decision of a design run, the comparison of laws, and the JSON
envelope (version, echoed inputs, units) of ``tetherdyn design``.

Plain data in and out (the design's :meth:`~tetherdyn.mission.design.Design.summary` dict and SI
floats), so that the text output (:mod:`tetherdyn.reports.design_text`), the HTML report
and a notebook user read the same decision.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from tetherdyn._version import __version__
from tetherdyn.core import limits
from tetherdyn.core.equilibria import EXISTENCE_LIMIT
from tetherdyn.core.laws import LAW_NAMES

from .config import EXCLUSIVE
from .design import Band, Design, Fastest, Mission, design

#: Units of the ``dispersion`` object (and of ``fastest.dispersion`` with --p-spin-max);
#: ``*`` stands for a percentile's label.
DISPERSION_UNITS: dict[str, str] = {
    "samples": "1", "seed": "1", "sigmas.theta": "rad", "sigmas.rate": "rad/s",
    "sigmas.phi": "rad", "sigmas.phi_rate": "rad/s", "sigmas.c": "1",
    "sigmas.length_final": "1", "theta0": "rad", "omega0": "rad/s",
    **{f"{p}{s}": "1" for p in ("p_spin", "p_exceed", "p_slack", "p_undetermined")
       for s in ("", "_ci")},
    "percentiles.amplitude.*": "rad", "percentiles.amplitude_deg.*": "deg",
    "percentiles.out_of_plane_amplitude.*": "rad", "percentiles.tension_min.*": "N",
    "rechecked": "1", "tension_rechecked": "1", "failed": "1", "evaluations": "1",
    "seconds": "s",
}
#: Units of ``fastest`` with --p-spin-max (:class:`tetherdyn.dispersion.FastestPSpin`).
FASTEST_P_SPIN_UNITS: dict[str, str] = {
    "c_tilde": "1", "c": "1/s", "t_reel": "s", "p_spin_max": "1", "samples": "1",
    "p_spin": "1", "p_spin_ci": "1", "next_c_tilde": "1", "rows": "1",
    **{f"dispersion.{k}": u for k, u in DISPERSION_UNITS.items()},
}
#: Units of one law's row of ``compare_laws`` (:func:`law_row`).
LAW_ROW_UNITS: dict[str, str] = {
    "amplitude": "rad", "amplitude_margin": "rad", "tension_min": "N", "tension_max": "N",
    "t_reel": "s", "c_tilde": "1"}
#: Units of the ``decision`` object (:func:`decide`).
DECISION_UNITS: dict[str, str] = {
    "t_reel": "s", "c_tilde": "1", "rate": "1/s", "amplitude": "rad",
    "amplitude_limit": "rad", "amplitude_margin": "rad", "tension_min": "N",
    "tension_limit": "N", "p_spin": "1", "p_spin_max": "1", "angle_error": "rad",
    "recommended_stop_ramp": "s"}


def design_units() -> dict[str, str]:
    """Every numeric key of the ``design --json`` object -> its pint unit string.

    Returns
    -------
    dict
        Dotted key (list items without an index; ``*`` any child) -> pint unit string
        (``"1"`` for a pure number).

    Examples
    --------
    >>> u = design_units()
    >>> u["t_reel"], u["fastest.t_reel"], u["fastest.bands.tension_min"], u["mission.altitude"]
    ('s', 's', 'N', 'm')
    """
    fastest = {**FASTEST_P_SPIN_UNITS, **Fastest.UNITS}
    return {
        **Design.UNITS,
        **{f"fastest.{k}": u for k, u in fastest.items()},
        **{f"compare_laws.{law}.{k}": u for law in LAW_NAMES for k, u in LAW_ROW_UNITS.items()},
        **{f"dispersion.{k}": u for k, u in DISPERSION_UNITS.items()},
        **{f"decision.{k}": u for k, u in DECISION_UNITS.items()},
        **{f"inputs.layers.values.{k}": u for k, u in Mission.UNITS.items()},
        "inputs.layers.values.radius": "m", "inputs.angle_error": "rad",
        "inputs.p_spin_max": "1", "inputs.max_steps": "1",
    }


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


def _failed(checks: dict[str, bool]) -> list[str]:
    return [k for k, ok in checks.items() if not ok]


def _advice(failed: list[str], out: dict[str, Any]) -> str:
    """What to change when the nominal mission fails."""
    tips = []
    if "no_stop_slack" in failed and out.get("recommended_stop_ramp") is not None:
        tips.append("stop the reel smoothly over at least "
                    f"{out['recommended_stop_ramp']:.4g} s (--stop-ramp)")
    if failed and set(failed) - {"no_stop_slack"}:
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
    if f is not None and "p_spin" in f:
        return {**base, "basis": "fastest_p_spin", "go": f["p_spin_ci"][1] <= f["p_spin_max"],
                "t_reel": f["t_reel"], "c_tilde": f["c_tilde"], "rate": f["c"],
                "p_spin": f["p_spin"], "p_spin_max": f["p_spin_max"], "amplitude": None,
                "amplitude_margin": None, "tension_min": None}
    if f is not None:
        return {**base, "basis": "fastest", "go": True, "t_reel": f["t_reel"],
                "c_tilde": f["c_tilde"], "rate": f["rate"], "amplitude": f["worst_amplitude"],
                "amplitude_margin": f["amplitude_margin"], "tension_min": f["tension_min"],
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


def _input_value(value: Any) -> Any:
    """An input value as JSON holds it (numbers and text as they are, others as text)."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    return str(value)


def echo_inputs(layers: list[tuple[str, dict[str, Any]]]) -> dict[str, Any]:
    """The inputs as given, layer by layer, and which layer each resolved key came from.

    Parameters
    ----------
    layers : list of (str, dict)
        (layer name, its key -> value as given), lowest first (preset, config, flags).

    Returns
    -------
    dict
        ``layers``: a list of {"layer", "values"}; ``source``: key -> layer name.

    Examples
    --------
    >>> e = echo_inputs([("preset tss-1r", {"duration": "3 h", "altitude": "300 km"}),
    ...                  ("flags", {"rate": "2e-4 1/s"})])
    >>> e["source"]
    {'altitude': 'preset tss-1r', 'rate': 'flags'}
    """
    source: dict[str, str] = {}
    for where, layer in layers:
        for a, b in EXCLUSIVE:
            for x, y in ((a, b), (b, a)):
                if x in layer:
                    source.pop(y, None)
        source.update({k: where for k in layer})
    return {"layers": [{"layer": where, "values": {k: _input_value(v) for k, v in layer.items()}}
                       for where, layer in layers],
            "source": source}


def envelope(out: dict[str, Any], *, layers: list[tuple[str, dict[str, Any]]],
             preset: str | None = None, options: dict[str, Any] | None = None
             ) -> dict[str, Any]:
    """Complete the ``design --json`` object: ``tetherdyn_version``, the echoed ``inputs``
    (the preset's included, with its source), the ``decision`` (:func:`decide`) and a
    flat ``units`` map (dotted key -> pint unit string, list items without index) of its
    numeric fields. Every other key is kept as it is.

    Parameters
    ----------
    out : dict
        The JSON object so far.
    layers : list of (str, dict)
        The input layers (see :func:`echo_inputs`).
    preset : str or None
        The preset's name, if one was used.
    options : dict or None
        Other options of the run to echo (``fastest``, ``angle_error`` in rad, ...).

    Returns
    -------
    dict
        ``out``, completed (the same object).

    Examples
    --------
    >>> out = {"mission": {"law": "exponential", "amplitude_limit": 0.1745,
    ...                     "tension_limit": 0.0},
    ...        "omega": 1.1568736e-3, "go": True, "t_reel": 10800.0, "c_tilde": 0.18429,
    ...        "rate": 2.132e-4, "amplitude": 0.1241, "tension_min": 3.889,
    ...        "checks": {"no_spin": True, "no_stop_slack": True}}
    >>> e = envelope(out, layers=[("preset tss-1r", {"duration": "3 h"})], preset="tss-1r")
    >>> e["inputs"]["source"], e["inputs"]["preset_source"], e["units"]["t_reel"]
    ({'duration': 'preset tss-1r'}, 'Stone & Bonifazi, GRL 25(4) 1998', 's')
    """
    from . import unit_tables
    from .presets import PRESETS

    inputs = echo_inputs(layers)
    inputs["preset"] = preset
    if preset is not None and preset.lower() in PRESETS:
        inputs["preset_source"] = PRESETS[preset.lower()]["source"]
    inputs.update({k: _input_value(v) for k, v in (options or {}).items()})
    out["tetherdyn_version"] = __version__
    out["inputs"] = inputs
    out["decision"] = decide(out)
    out["units"] = unit_tables.unit_map(out, design_units())
    return out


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
