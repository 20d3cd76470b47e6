"""
Fig. 3: the discriminant of both branches
=========================================

c~^2 - 3 cos 2 x1* on both branches (the note's Fig. 3): negative (complex eigenvalues, a
focus) on the lower branch except for ``|c~|`` > 0.7376, the root of c~^4 + 16 c~^2 - 9 = 0;
positive (real eigenvalues) on the upper branch.
"""

import numpy as np

from tetherdyn import plots
from tetherdyn.core.equilibria import branches

br = branches(np.linspace(-0.75, 0.75, 1501))
fig = plots.plot_discriminant(br)
