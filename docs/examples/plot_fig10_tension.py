"""
Fig. 10: the tension of the Fig. 5 runs
=======================================

The nondimensional tension T / (m_bar Omega^2 L_i) against tau for the runs of Fig. 5. It
drops by R at the stop of the reel (the length, and so the tension scale, is L_i / R after
it); the minimum is exact (:mod:`tetherdyn.core.slack`), not sampled.
"""

from tetherdyn import plots
from tetherdyn.dynamics.portrait import reel_in_runs

runs = reel_in_runs(0.3, 10.0)
print(f"least tension {min(r.tension_min for r in runs):.4f}; "
      f"slack: {any(r.slack for r in runs)}")
fig = plots.plot_tension(runs)
