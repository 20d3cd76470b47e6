"""Plotting: each function takes computed results and an optional ``ax`` and returns the figure.

No integration or sweep happens here; the analysis layer computes, these functions draw.
matplotlib is imported lazily (only when a plotting function runs) and figures are built
with :class:`matplotlib.figure.Figure` directly, so no display or GUI backend is needed.
:func:`figure` makes one in the package's style (``WIDE``: the width of one axes with its
legend outside), :func:`save` saves one with TrueType fonts (never Type 3), under the
settings of :func:`settings` when it was made in another process.
"""

from ._style import WIDE, figure, save, settings
from .equilibria import plot_bifurcation, plot_discriminant, plot_eigenvalues
from .maps import plot_amplitude_map, plot_dataset, plot_map, plot_map_panels
from .model import plot_model
from .runs import plot_phase_portrait, plot_reel_in, plot_simulation, plot_tension

__all__ = [
    "WIDE",
    "figure",
    "plot_amplitude_map",
    "plot_bifurcation",
    "plot_dataset",
    "plot_discriminant",
    "plot_eigenvalues",
    "plot_map",
    "plot_map_panels",
    "plot_model",
    "plot_phase_portrait",
    "plot_reel_in",
    "plot_simulation",
    "plot_tension",
    "save",
    "settings",
]
