"""Single trajectories: the planar run (:mod:`.trajectory`), phase portraits
(:mod:`.portrait`) and the 3-D dumbbell (:mod:`.spatial`)."""

from __future__ import annotations

from .trajectory import SimulationResult, simulate

# loaded on first use, so that ``import tetherdyn`` stays fast
_LAZY = {
    "PhasePortrait": "portrait",
    "phase_portrait": "portrait",
    "reel_in_runs": "portrait",
    "SpatialSimulationResult": "spatial",
    "simulate_spatial": "spatial",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["SimulationResult", "simulate", *_LAZY]
