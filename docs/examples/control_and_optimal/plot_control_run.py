"""
Closed loop: one retrieval, open and closed loop
================================================

theta, L~ and T~ against tau for a retrieval to R = 10 at c~ = 0.3 from 20 deg off the
vertical: the open-loop exponential law (grey) spins, the rate-damping law
L~'/L~ = -c~ + k theta' at k = 0.6 (blue), flying the same law as its command, ends
librating (issue 25; ``tetherdyn simulate ... --control rate-damping --gain k=0.6``).
"""

import math

import tetherdyn as td
from tetherdyn.maps.control import fly_controlled
from tetherdyn.plots.control import plot_controlled_run

c, ratio, theta0 = 0.3, 10.0, math.radians(20.0)
open_loop = td.simulate(c, ratio, theta0, hold=2 * math.pi)
summary, closed = fly_controlled(c, ratio, theta0, "rate-damping", {"k": 0.6}, hold=2 * math.pi)
print(f"open loop: {open_loop.state}; closed loop: energy {summary['energy']:.3f} (3/2 separates)")
fig = plot_controlled_run(closed, open_loop, "R = 10, c~ = 0.3: rate damping k = 0.6")
