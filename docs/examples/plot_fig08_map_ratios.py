"""
Fig. 8: the map for several length ratios
=========================================

The map of Fig. 6 for R = 2, 5, 10 and 20 side by side. The longer the reel-in, the thinner
the oscillating fingers: the share of the square that ends oscillating falls from about
0.37 at R = 2 to about 0.07 at R = 10.
"""

import numpy as np

import tetherdyn as td
from tetherdyn import plots

n = 150
th = np.linspace(-np.pi / 2, np.pi / 2, n)
cs = np.linspace(0.75 / n, 0.75, n)
maps = [td.retrieval_map(th, cs, r) for r in (2.0, 5.0, 10.0, 20.0)]
for ds in maps:
    print(f"R = {ds.attrs['ratio']:g}: oscillating share {float((ds.state == 0).mean()):.3f}")
fig = plots.plot_map_panels(maps)
