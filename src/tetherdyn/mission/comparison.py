"""The same mission flown with every length law of :data:`tetherdyn.core.laws.LAW_NAMES`
(``design --compare-laws``)."""

from __future__ import annotations

import dataclasses
from typing import Any

from tetherdyn.core import limits

#: The outcome of each law reported side by side: key -> unit (SI, angles rad).
COMPARED: dict[str, str] = {"state": "", "amplitude": "rad", "tension_min": "N",
                            "tension_max": "N", "slack": ""}


def compare_laws(mission: Any, *, max_steps: float | None = limits.SIMULATE_MAX_STEPS,
                 first: Any = None) -> dict[str, dict[str, Any]]:
    """Design ``mission`` with each length law; law -> the :data:`COMPARED` outcomes.

    Parameters
    ----------
    mission
        A :class:`~tetherdyn.mission.design.Mission`.
    max_steps
        The integrator-step cap of each design (None: no cap).
    first
        The design of ``mission`` itself if already computed (saves one run).

    Returns
    -------
    dict
        ``{law: {"state", "amplitude" (rad), "tension_min" (N), "tension_max" (N),
        "slack"}}``, ``mission.law`` first.
    """
    from tetherdyn.core.laws import LAW_NAMES
    from tetherdyn.mission.design import design

    out: dict[str, dict[str, Any]] = {}
    for law in (mission.law, *(x for x in LAW_NAMES if x != mission.law)):
        d = first if (first is not None and law == mission.law) else \
            design(dataclasses.replace(mission, law=law), max_steps=max_steps)
        out[law] = {k: getattr(d, k) for k in COMPARED}
    return out
