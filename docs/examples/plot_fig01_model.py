"""
Fig. 1: the planar dumbbell
===========================

Two point masses m_a, m_b on a massless rigid tether of length L; theta is measured from
the local vertical, positive toward the orbital motion; the centre of mass is on a circular
orbit of rate Omega (the note's Fig. 1).
"""

from tetherdyn import plots

fig = plots.plot_model(theta=0.5)
