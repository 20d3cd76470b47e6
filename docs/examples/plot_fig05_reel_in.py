"""
Fig. 5: reel in, then hold
==========================

Trajectories that start at rest near the lower equilibrium, reel in at c~ = 0.3 to
R = 10, then hold the length: the phase plane (reel-in solid, hold dashed) and theta(tau)
with the end of the reel-in marked. After the reel-in they librate about the local
vertical. (The note's caption for its Fig. 5 repeats that of its Fig. 3 by mistake.)
"""

import math

from tetherdyn import plots
from tetherdyn.dynamics.portrait import reel_in_runs

runs = reel_in_runs(0.3, 10.0)
for r in runs:
    amp = "spins" if r.amplitude is None else f"{math.degrees(r.amplitude):.2f} deg"
    print(f"theta0 = {r.theta0:.4f} rad -> {r.state}, amplitude {amp}")
fig = plots.plot_reel_in(runs)
