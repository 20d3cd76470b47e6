"""One simulated reel-in at a glance: phase plane, angle and tension against time."""

from __future__ import annotations

from typing import Any

from ._style import DOUBLE, figure, plot_doc
from .phase import plot_reel_in
from .tension import plot_tension


@plot_doc("The figure: two subfigures, the phase plane and theta(tau) "
          "(:func:`~tetherdyn.plots.plot_reel_in`) above the tension "
          "(:func:`~tetherdyn.plots.plot_tension`).")
def plot_simulation(result: Any, fig: Any = None) -> Any:
    """The phase plane (reel-in solid, hold dashed) and theta(tau) on top, the tension
    (slack shaded) below, of one :class:`~tetherdyn.SimulationResult`: what
    ``result.plot()`` gives.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`tetherdyn.simulate` (tau nondimensional, angles in rad).
    %(fig)s

    %(returns)s

    Examples
    --------
    >>> import tetherdyn as td
    >>> from tetherdyn.plots import plot_simulation
    >>> fig = plot_simulation(td.simulate(0.3, 10.0, 0.2, hold=5.0))
    >>> len(fig.subfigs), len(fig.axes)
    (2, 3)
    """
    fig = fig or figure(DOUBLE, 5.4)
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.0, 0.9])
    plot_reel_in([result], fig=top)
    top.suptitle(rf"Reel-in at $\tilde c = {result.c:.4g}$ to $R = {result.ratio:.4g}$ "
                 f"({result.law}), then a hold of {result.hold:.4g}: {result.state}",
                 fontsize=9)
    plot_tension([result], ax=bottom.subplots())
    return fig
