"""
Closed loop: the stability region of a feedback law
===================================================

The least damping ratio of Rupp's tension law T~ = a (L~ - L~c) + b L~' + 3 L~c,
linearised about station-keeping at the vertical, over its gains a and b (hatched:
unstable). Its characteristic polynomial s^4 + b s^3 + (a+4) s^2 + 3b s + 3(a-3) is stable
exactly when a > 3 and b > 0 (issue 25; ``tetherdyn control --law rupp --out region.png``).
"""

from tetherdyn.core.control import linearise
from tetherdyn.plots.control import plot_stability_region

print(linearise("rupp", {"a": 4, "b": 1}))
fig = plot_stability_region("rupp", {"a": 4, "b": 1})
