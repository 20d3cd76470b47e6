"""The numerical core: the planar model, length laws, equilibria, scaling and input checks.

Plain floats and NumPy only, no I/O; every other layer builds on it.
"""

from __future__ import annotations

from .equilibria import Equilibrium, equilibria, omega_nullcline, theta_nullcline
from .laws import ExponentialLaw, LengthLaw, UniformLaw, make_law
from .linear import classify
from .model import amplitude, energy, rhs, tension

__all__ = [
    "Equilibrium",
    "ExponentialLaw",
    "LengthLaw",
    "UniformLaw",
    "amplitude",
    "classify",
    "energy",
    "equilibria",
    "make_law",
    "omega_nullcline",
    "rhs",
    "tension",
    "theta_nullcline",
]
