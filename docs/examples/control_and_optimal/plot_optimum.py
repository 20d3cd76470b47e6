"""
Time-optimal retrieval against the fastest exponential design
=============================================================

The shortest reel-in of any length profile for TSS-1R (25 deg amplitude limit, 1 deg start
error), found by direct collocation (CasADi + IPOPT), against the fastest exponential design
as flown: length, reel speed, tension and angle against time. The optimal profile reels in
fast while the tether is long, rides the tension limit and stops at rest (issue 26;
``tetherdyn optimize --preset tss-1r --amplitude-limit 25deg --plot opt.png``). Fewer
collocation intervals here than the command's 60, to keep the gallery fast.
"""

import math
from dataclasses import replace

from tetherdyn.mission.config import mission_from, preset
from tetherdyn.mission.optimize import exponential_profile, optimize
from tetherdyn.plots.design import plot_optimum

m = replace(mission_from(preset("tss-1r")), amplitude_limit=math.radians(25))
opt = optimize(m, math.radians(1.0), nodes=30)
print(f"optimum {opt.t_reel:.0f} s against {opt.fastest_exponential_duration:.0f} s "
      f"for the fastest exponential design as flown")
fig = plot_optimum(opt, exponential_profile(opt))
