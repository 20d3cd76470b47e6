"""The JSON envelope of ``tetherdyn design``: the version, the inputs echoed layer by layer
(with the preset's source), the one decision (:func:`~tetherdyn.mission.decision.decide`) and
the flat ``units`` map of every numeric field (the tables below, dotted keys).

Plain data in and out: the design's :meth:`~tetherdyn.mission.design.Design.summary` dict,
completed in place, which the text output, the HTML report and ``--json`` all read.
"""

from __future__ import annotations

from typing import Any

from tetherdyn._version import __version__
from tetherdyn.core.laws import LAW_NAMES

from .bands import Fastest
from .config import EXCLUSIVE
from .decision import decide
from .design import Design
from .spec import Mission

#: Units of the ``dispersion`` object (and of ``fastest.dispersion`` with --p-spin-max);
#: ``*`` stands for a percentile's label.
DISPERSION_UNITS: dict[str, str] = {
    "samples": "1", "seed": "1", "sigmas.theta": "rad", "sigmas.rate": "rad/s",
    "sigmas.phi": "rad", "sigmas.phi_rate": "rad/s", "sigmas.c": "1",
    "sigmas.length_final": "1", "theta0": "rad", "omega0": "rad/s",
    **{f"{p}{s}": "1" for p in ("p_spin", "p_exceed", "p_slack", "p_undetermined",
                                "p_success", "p_fail", "p_tension_max", "p_reel_speed",
                                "p_reel_accel")
       for s in ("", "_ci")},
    "stop_ramp": "s",
    "percentiles.amplitude.*": "rad", "percentiles.amplitude_deg.*": "deg",
    "percentiles.out_of_plane_amplitude.*": "rad", "percentiles.tension_min.*": "N",
    "percentiles.tension_max.*": "N", "percentiles.reel_speed_max.*": "m/s",
    "percentiles.reel_accel_max.*": "m/s**2",
    "rechecked": "1", "tension_rechecked": "1", "failed": "1", "evaluations": "1",
    "seconds": "s",
}
#: Units of ``fastest`` with --p-fail-max (:class:`tetherdyn.dispersion.FastestPFail`) or
#: the deprecated --p-spin-max (:class:`tetherdyn.dispersion.FastestPSpin`).
FASTEST_P_SPIN_UNITS: dict[str, str] = {
    "c_tilde": "1", "c": "1/s", "t_reel": "s", "p_spin_max": "1", "samples": "1",
    "p_spin": "1", "p_spin_ci": "1", "next_c_tilde": "1", "rows": "1",
    "p_fail_max": "1", "p_fail": "1", "p_fail_ci": "1", "stop_ramp": "s",
    **{f"dispersion.{k}": u for k, u in DISPERSION_UNITS.items()},
}
#: Units of one law's row of ``compare_laws`` (:func:`~tetherdyn.mission.decision.law_row`).
LAW_ROW_UNITS: dict[str, str] = {
    "amplitude": "rad", "amplitude_margin": "rad", "tension_min": "N", "tension_max": "N",
    "t_reel": "s", "c_tilde": "1"}
#: Units of the ``decision`` object (:func:`~tetherdyn.mission.decision.decide`).
DECISION_UNITS: dict[str, str] = {
    "t_reel": "s", "c_tilde": "1", "rate": "1/s", "amplitude": "rad",
    "amplitude_limit": "rad", "amplitude_margin": "rad", "tension_min": "N",
    "tension_limit": "N", "p_spin": "1", "p_spin_max": "1", "angle_error": "rad",
    "recommended_stop_ramp": "s", "stop_ramp": "s", "tension_margin": "N", "theta0": "rad",
    "theta0_window": "rad", "p_fail": "1", "p_fail_max": "1"}
#: Units of ``fastest.nominal_checks`` (:func:`~tetherdyn.mission.decision.nominal_checks`).
NOMINAL_CHECK_UNITS: dict[str, str] = {
    "t_reel": "s", "stop_ramp": "s", "amplitude": "rad", "amplitude_margin": "rad",
    "tension_min": "N", "tension_margin": "N", "recommended_stop_ramp": "s",
    **{f"with_stop_ramp.{k}": u for k, u in (
        ("t_reel", "s"), ("stop_ramp", "s"), ("amplitude", "rad"), ("amplitude_margin", "rad"),
        ("tension_min", "N"), ("tension_margin", "N"), ("recommended_stop_ramp", "s"))}}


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
        **{f"fastest.nominal_checks.{k}": u for k, u in NOMINAL_CHECK_UNITS.items()},
        **{f"compare_laws.{law}.{k}": u for law in LAW_NAMES for k, u in LAW_ROW_UNITS.items()},
        **{f"dispersion.{k}": u for k, u in DISPERSION_UNITS.items()},
        **{f"decision.{k}": u for k, u in DECISION_UNITS.items()},
        **{f"inputs.layers.values.{k}": u for k, u in Mission.UNITS.items()},
        "inputs.layers.values.radius": "m", "inputs.angle_error": "rad",
        "inputs.p_spin_max": "1", "inputs.max_steps": "1",
    }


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
    (the preset's included, with its source), the ``decision``
    (:func:`~tetherdyn.mission.decision.decide`) and a flat ``units`` map (dotted key -> pint
    unit string, list items without index) of its numeric fields. Every other key is kept
    as it is.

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
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.config import preset
    >>> given = preset("tss-1r")
    >>> out = design(Mission(**given, hold=0)).summary()
    >>> e = envelope(out, layers=[("preset tss-1r", given)], preset="tss-1r")
    >>> e["inputs"]["source"]["duration"], e["inputs"]["preset_source"], e["units"]["t_reel"]
    ('preset tss-1r', 'Stone & Bonifazi, GRL 25(4) 1998', 's')
    >>> e["decision"]["basis"], e["decision"]["go"], e["decision"]["failed"]
    ('nominal', True, [])
    """
    from . import units
    from .config import PRESETS, provenance

    inputs = echo_inputs(layers)
    inputs["preset"] = preset
    if preset is not None and preset.lower() in PRESETS:
        inputs["preset_source"] = PRESETS[preset.lower()]["source"]
        inputs["preset_assumed"] = [k for k, w in provenance(preset).items()
                                    if w == "assumed"]
    inputs.update({k: _input_value(v) for k, v in (options or {}).items()})
    out["tetherdyn_version"] = __version__
    out["inputs"] = inputs
    out["decision"] = decide(out)
    out["units"] = units.unit_map(out, design_units())
    return out
