"""
Fig. 4: the phase portrait during the reel-in
=============================================

Streamlines of the reel-in equations at c~ = 0.3 (the note's Fig. 4), the nullclines
x2 = 0 and x2 = (3/(4 c~)) sin 2x1 - 1, the equilibria by type (the lower one an unstable
focus, the upper one a saddle), and sample trajectories from rest.
"""

from tetherdyn import plots
from tetherdyn.dynamics.portrait import phase_portrait

pp = phase_portrait(0.3)
print([e.label for e in pp.equilibria])
fig = plots.plot_phase_portrait(pp)
