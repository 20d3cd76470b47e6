"""
Fig. 13: the 3-D map over the in-plane and out-of-plane start angles
====================================================================

Starts (theta0, phi0) at rest that end oscillating (black), spinning (white) or undetermined
(grey) after a reel-in at c~ = 0.3 to R = 10 (the 3-D dumbbell; the phi0 = 0 row is the
planar map's). The star is the recommended start, the lower equilibrium at rest in the
plane. The out-of-plane error grows about R-fold too, so the tolerable phi0 shrinks like 1/R.
"""

import math

import numpy as np

from tetherdyn.core.equilibria import equilibria
from tetherdyn.maps.spatial import phi_map
from tetherdyn.plots.spatial import plot_phi_map

c, ratio = 0.3, 10.0
x1 = equilibria(c)[0].theta
theta0 = np.linspace(max(-math.pi / 2, x1 - 0.6), min(math.pi / 2, x1 + 0.6), 121)
phi0 = np.linspace(0.0, 2.0 / ratio, 41)
ds = phi_map(theta0, phi0, c, ratio)
print(f"{100 * float(np.mean(ds['state'].values == 0)):.1f} % oscillate, "
      f"{100 * ds.attrs['undetermined_fraction']:.2f} % undetermined")
fig = plot_phi_map(ds, x1)
