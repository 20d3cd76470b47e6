"""
Fig. 12: out-of-plane amplification by the reel-in
==================================================

The out-of-plane amplitude (the largest abs(phi) over a hold of pi after the reel-in) over the
start phi0, for starts at rest on the lower equilibrium, against R for several c~ (the 3-D
dumbbell). Dashed: the linearisation phi'' - 2 c~ phi' + (1 + 3 cos^2 x1*) phi = 0, whose
envelope grows by exp(c~ tau_r) = R whatever c~ is.
"""

import numpy as np

from tetherdyn.dynamics.amplification import amplification
from tetherdyn.plots.spatial import plot_amplification

amp = amplification([0.1, 0.3, 0.5, 0.7], [2.0, 5.0, 10.0, 20.0])
print(f"phi0 = {amp.phi0:.4g} rad; largest factor measured {float(np.nanmax(amp.factor)):.1f}")
fig = plot_amplification(amp)
