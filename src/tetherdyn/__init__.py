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

__all__ = [
    "Equilibrium",
    "ExponentialLaw",
    "LengthLaw",
    "SimulationResult",
    "UniformLaw",
    "__version__",
    "amplitude",
    "classify",
    "energy",
    "equilibria",
    "make_law",
    "omega_nullcline",
    "rhs",
    "simulate",
    "tension",
    "theta_nullcline",
]
