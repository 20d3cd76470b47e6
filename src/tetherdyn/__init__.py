"""tetherdyn: analysis and design of no-spin tethered-satellite retrieval.

The planar-dumbbell model of the engineering note "Analysis and Design for No-Spin Tethered
Satellite Retrieval", with the corrections derived on the documentation's Theory page
(``docs/theory.md``). ``import tetherdyn as td`` gives the API a user needs, by task (the
API reference is ordered the same way): simulate a run (:func:`simulate`), equilibria
(:func:`equilibria`), maps (:func:`retrieval_map`, :func:`sweep`, :func:`boundaries`),
design and decision (:class:`Mission`, :func:`design`, :func:`fastest`), dispersions
(:func:`dispersion`, :class:`Sigmas`), files (:func:`open_map`, :func:`write_map`) and
figures (:mod:`plots`).
"""

from __future__ import annotations

from tetherdyn._lazy import install_moved_modules, lazy_exports

from ._version import __version__
from .core.equilibria import Equilibrium, equilibria, omega_nullcline, theta_nullcline
from .core.laws import (
    ExponentialLaw,
    LengthLaw,
    UniformLaw,
    make_law,
    register_law,
    unregister_law,
)
from .core.linear import classify
from .core.model import amplitude, energy, rhs, tension
from .dynamics.trajectory import simulate
from .dynamics.trajectory_result import SimulationResult

# Names whose modules import numba, zarr or xarray load on first use, so that
# ``import tetherdyn`` and the CLI's quick commands stay fast.
_LAZY = {
    "retrieval_map": "maps.api",
    "boundaries": "maps.boundary",
    "open_map": "maps.outputs",
    "write_map": "maps.outputs",
    "sweep": "maps.api",
    "Mission": "mission.spec",
    "Design": "mission.design",
    "design": "mission.design",
    "fastest": "mission.search",
    "dispersion": "mission.dispersion",
    "Sigmas": "mission.dispersion",
    "plots": "plots",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY)
install_moved_modules()

__all__ = [
    "Design",
    "Equilibrium",
    "ExponentialLaw",
    "LengthLaw",
    "Mission",
    "Sigmas",
    "SimulationResult",
    "UniformLaw",
    "__version__",
    "amplitude",
    "boundaries",
    "classify",
    "design",
    "dispersion",
    "energy",
    "equilibria",
    "fastest",
    "make_law",
    "omega_nullcline",
    "open_map",
    "plots",
    "register_law",
    "retrieval_map",
    "rhs",
    "simulate",
    "sweep",
    "tension",
    "theta_nullcline",
    "unregister_law",
    "write_map",
]
