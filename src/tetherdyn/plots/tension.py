"""Tension against time for reel-in runs, slack marked."""

from __future__ import annotations

from typing import Any

from tetherdyn.dynamics.trajectory_result import SimulationResult

from ._style import CYCLE, OKABE_ITO, TAU_LABEL, WIDE, axes, legend, plot_doc

#: How many colours of the cycle the tension lines take in turn (the first five, as they
#: always have; the phase and out-of-plane figures take all six).
TENSION_COLOURS = 5


@plot_doc()
def plot_tension(runs: list[SimulationResult], ax: Any = None) -> Any:
    """Nondimensional tension T/(m_bar Omega^2 L_i) against tau; slack intervals shaded.

    Parameters
    ----------
    runs : list of SimulationResult
        Runs of :func:`tetherdyn.simulate`.
    %(ax)s

    %(returns)s

    Examples
    --------
    A run near the lower equilibrium, stopped smoothly, stays taut; stopped abruptly it
    goes slack at the stop (a push, model notes section 8):

    >>> import tetherdyn as td
    >>> from tetherdyn.plots.tension import plot_tension
    >>> ax = plot_tension([td.simulate(0.3, 10.0, 0.2, hold=5.0, stop_ramp=1.0)]).axes[0]
    >>> ax.texts[0].get_text()
    'no slack'
    >>> ax = plot_tension([td.simulate(0.3, 10.0, 0.2, hold=5.0)]).axes[0]
    >>> ax.texts[0].get_text()
    'slack at the stop: a push (1 of 1 runs; an abrupt stop)'
    """
    ax = axes(ax, width=WIDE)
    colors = CYCLE[:TENSION_COLOURS]
    slack_label = "slack (tension <= 0)"
    for k, r in enumerate(runs):
        ax.plot(r.tau, r.tension, color=colors[k % len(colors)], lw=0.9,
                label=rf"$\theta_0 = {r.theta0:.3f}$")
        for a, b in r.slack_intervals:
            ax.axvspan(a, b, color=OKABE_ITO["vermillion"], alpha=0.2, lw=0,
                       label=slack_label)
            slack_label = None  # type: ignore[assignment]
    if runs:
        ax.axvline(runs[0].tau_reel, color="0.3", ls=":", lw=0.9, label=r"end of reel-in")
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_xlabel(TAU_LABEL)
    ax.set_ylabel(r"tension $T/(\bar m\,\Omega^2 L_i)$")
    pushes = [r for r in runs if getattr(r, "stop_slack", False)]
    if runs and not any(r.slack for r in runs):
        ax.text(0.98, 0.95, "no slack", transform=ax.transAxes, ha="right", va="top",
                fontsize=7)
    elif pushes:  # slack with no interval to shade: the abrupt stop's push, at its instant
        ax.text(0.98, 0.95, f"slack at the stop: a push ({len(pushes)} of {len(runs)} "
                "runs; an abrupt stop)", transform=ax.transAxes, ha="right", va="top",
                fontsize=7)
    legend(ax)
    ax.set_title("Tether tension during reel-in and hold")
    return ax.figure
