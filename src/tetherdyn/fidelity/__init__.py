"""Higher-fidelity models to check the planar dumbbell's predictions.

- :mod:`.inertial`: two point masses in exact inverse-square gravity (optionally J2, in the
  equatorial plane), joined by a rigid tether of prescribed length; free centre of mass;
- :mod:`.eccentric`: the reduced libration equation on an elliptic orbit, in true anomaly;
- :mod:`.elastic`: the same two masses joined by an elastic tether (axial stiffness EA,
  optional damping) that carries no compression, so slack is a real event;
- :mod:`.elastic`: that tether flying a controller of :mod:`tetherdyn.core.control`
  through a winch (a brake winch for the tension laws, a speed winch for the rate law);
- :mod:`.beads`: a lumped-mass tether (N beads, its own mass and lateral waves) reeled in
  at the station, beads absorbed at the reel (loaded on first use: numba).

All take SI inputs and report theta and theta' relative to the local vertical of the actual
centre of mass, nondimensionalised by the initial orbit's mean motion Omega0 (tau = Omega0 t),
so they compare directly with :func:`tetherdyn.simulate`.
"""

from tetherdyn._lazy import lazy_exports

from .eccentric import simulate_eccentric
from .elastic import simulate_elastic
from .inertial import simulate_inertial
from .manoeuvre import Manoeuvre
from .runs import Trajectory

__all__ = ["BeadTether", "Manoeuvre", "Trajectory", "gap_map", "simulate_beads",
           "simulate_eccentric", "simulate_elastic", "simulate_inertial"]

__getattr__, __dir__ = lazy_exports(__name__, {"BeadTether": "beads",
                                               "simulate_beads": "beads",
                                               "gap_map": "compare"})
