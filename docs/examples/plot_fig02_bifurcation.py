"""
Fig. 2: the equilibria against the reel rate
============================================

The equilibrium angle x1* = (1/2) asin(4 c~/3) (lower branch) and pi/2 - x1* (upper branch)
against c~ (the note's Fig. 2). The line style shows the true type, from the trace and
determinant of the Jacobian: the lower branch is an unstable focus for retrieval (c~ > 0), a
stable focus for deployment, a node for ``|c~|`` > 0.7376; the upper branch, which the note
calls "nodal", is a saddle for every c~. The branches merge in a saddle-node at ``|c~|`` = 3/4.
"""

import numpy as np

from tetherdyn import plots
from tetherdyn.core.equilibria import branches

br = branches(np.linspace(-0.75, 0.75, 1501))
fig = plots.plot_bifurcation(br)
