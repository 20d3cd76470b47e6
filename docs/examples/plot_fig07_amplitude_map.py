"""
Fig. 7: the libration amplitude after the reel-in
=================================================

The final libration amplitude (deg) over the map of Fig. 6 (R = 10); spinning cells are
grey. Starting on the lower equilibrium gives amplitude x1*: the dark valley along the
white line of Fig. 6.
"""

import numpy as np

import tetherdyn as td
from tetherdyn import plots

n = 200
ds = td.retrieval_map(np.linspace(-np.pi / 2, np.pi / 2, n), np.linspace(0.75 / n, 0.75, n),
                      10.0)
fig = plots.plot_amplitude_map(ds)
