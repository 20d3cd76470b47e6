"""Higher-fidelity models to check the planar dumbbell's predictions.

- :mod:`.inertial`: two point masses in exact inverse-square gravity (optionally J2, in the
  equatorial plane), joined by a rigid tether of prescribed length; free centre of mass;
- :mod:`.eccentric`: the reduced libration equation on an elliptic orbit, in true anomaly;
- :mod:`.elastic`: the same two masses joined by an elastic tether (axial stiffness EA,
  optional damping) that carries no compression, so slack is a real event.

All take SI inputs and report theta and theta' relative to the local vertical of the actual
centre of mass, nondimensionalised by the initial orbit's mean motion Omega0 (tau = Omega0 t),
so they compare directly with :func:`tetherdyn.simulate`.
"""

from .eccentric import simulate_eccentric
from .elastic import simulate_elastic
from .inertial import simulate_inertial
from .manoeuvre import Manoeuvre
from .runs import Trajectory

__all__ = ["Manoeuvre", "Trajectory", "simulate_eccentric", "simulate_elastic",
           "simulate_inertial"]
