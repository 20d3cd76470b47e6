"""
Fig. 9: the eigenvalues of both branches
========================================

Real and imaginary parts of the eigenvalues c~ +- sqrt(c~^2 - 3 cos 2x1*) on both branches:
the lower branch has real part c~ (unstable for retrieval) and a complex pair until
``|c~|`` = 0.7376; the upper branch has one positive and one negative real eigenvalue, a saddle.
"""

import numpy as np

from tetherdyn import plots
from tetherdyn.core.equilibria import branches

br = branches(np.linspace(-0.75, 0.75, 1501))
fig = plots.plot_eigenvalues(br)
