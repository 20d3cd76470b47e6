"""
Fig. 11: the dumbbell against an inertial two-mass model
========================================================

theta(tau) of the planar dumbbell and of the inertial two-mass model (exact inverse-square
gravity, free centre of mass) on a Fig. 5 manoeuvre, for 20 km and 100 km tethers at 300 km
altitude (masses 1e5 kg and 500 kg). The dumbbell's error grows in proportion to L/r0.
"""

from tetherdyn.dynamics.portrait import reel_in_runs
from tetherdyn.fidelity import Manoeuvre
from tetherdyn.fidelity.compare import compare
from tetherdyn.plots.fidelity import plot_fidelity_panels

theta0 = reel_in_runs(0.3, 10.0)[2].theta0
cases = []
for length in (20e3, 100e3):
    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=length,
                  ratio=10.0, c=0.3, theta0=theta0)
    summary, red, hi = compare(m)
    print(f"L_i = {length / 1e3:g} km: L_i/r0 = {summary['length_over_radius']:.4f}, "
          f"largest theta difference {summary['max_theta_difference']:.2e} rad")
    cases.append((f"$L_i$ = {length / 1e3:g} km", red, hi))
fig = plot_fidelity_panels(cases)
