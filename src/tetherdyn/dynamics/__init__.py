"""Single trajectories: the planar run (:mod:`.trajectory`, its result
:mod:`.trajectory_result`), phase portraits (:mod:`.portrait`) and the 3-D dumbbell
(:mod:`.spatial`, with its result and one segment of its run)."""

from __future__ import annotations

from tetherdyn._lazy import lazy_exports

from .trajectory import simulate
from .trajectory_result import SimulationResult

# loaded on first use, so that ``import tetherdyn`` stays fast
_LAZY = {
    "PhasePortrait": "portrait",
    "phase_portrait": "portrait",
    "reel_in_runs": "portrait",
    "SpatialSimulationResult": "spatial",
    "simulate_spatial": "spatial",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY)

__all__ = ["SimulationResult", "simulate", *_LAZY]
