"""
Fig. 6: the theta0-c~ retrieval map
===================================

Which starts (theta0, at rest) end oscillating (black) or spinning (white) after a reel-in
to R = 10 (the note's Fig. 6). White line: the lower equilibrium; dashed grey: the upper one
(a saddle). The note does not state its R; the map changes strongly with it (Fig. 8). A
200 x 200 grid here; ``tetherdyn figures`` draws 600 x 600.
"""

import numpy as np

import tetherdyn as td
from tetherdyn import plots

n = 200
ds = td.retrieval_map(np.linspace(-np.pi / 2, np.pi / 2, n), np.linspace(0.75 / n, 0.75, n),
                      10.0)
print(f"oscillating share: {float((ds.state == 0).mean()):.3f}")
fig = plots.plot_map(ds)
