"""
Closed loop: the share of starts that librate, against the gain
===============================================================

A theta0-k map of the rate-damping law at R = 10 and c~ = 0.3 (theta0 over (-pi/2, pi/2),
a coarse grid here), reduced to the share of starts that end librating at each gain k. At
k = 0 the law is the open-loop exponential law; above k = c~ it damps the libration
(issue 25; ``tetherdyn map --control rate-damping --axes theta0,k``).
"""

import math

import numpy as np

from tetherdyn.maps.control import control_map
from tetherdyn.plots.control import plot_fraction_against_gain

theta0 = np.linspace(-math.pi / 2, math.pi / 2, 47)[1:-1]
ds = control_map(theta0, 0.3, 10.0, "rate-damping", gain_axis="k",
                 gain_values=np.linspace(0.0, 1.5, 11))
print(f"{ds['state'].size} cells")
fig = plot_fraction_against_gain(ds)
