"""tetherdyn: analysis and design of no-spin tethered-satellite retrieval.

The planar-dumbbell model of the engineering note "Analysis and Design for No-Spin Tethered
Satellite Retrieval", with the corrections of ``shared/docs/model-notes.md``.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .equilibria import Equilibrium, classify, equilibria, omega_nullcline, theta_nullcline
from .laws import ExponentialLaw, LengthLaw, UniformLaw, make_law
from .model import amplitude, energy, rhs, tension
from .simulation import SimulationResult, simulate

# Names whose modules import numba, zarr or xarray load on first use, so that
# ``import tetherdyn`` and the CLI's quick commands stay fast.
_LAZY = {
    "retrieval_map": "maps",
    "boundaries": "boundary",
    "open_map": "store",
    "write_map": "store",
    "sweep": "sweeps",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'tetherdyn' has no attribute {name!r}")


__all__ = [
    "Equilibrium",
    "ExponentialLaw",
    "LengthLaw",
    "SimulationResult",
    "UniformLaw",
    "__version__",
    "amplitude",
    "boundaries",
    "classify",
    "energy",
    "equilibria",
    "make_law",
    "omega_nullcline",
    "open_map",
    "retrieval_map",
    "rhs",
    "simulate",
    "sweep",
    "tension",
    "theta_nullcline",
    "write_map",
]
