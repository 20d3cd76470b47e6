"""Figures of single runs: the phase portrait (the note's Fig. 4), reel-in-then-hold
trajectories (its Fig. 5), one simulated reel-in at a glance (phase plane, angle and tension
against time) and the tension against time of reel-in runs, slack marked."""

from __future__ import annotations

import math
from typing import Any

from tetherdyn.core.equilibria import LABELS
from tetherdyn.dynamics.portrait import PhasePortrait
from tetherdyn.dynamics.trajectory_result import SimulationResult

from ._style import (
    CYCLE,
    DOUBLE,
    OKABE_ITO,
    RATE_LABEL,
    TAU_LABEL,
    THETA_LABEL,
    TYPE_STYLE,
    WIDE,
    angle_axis,
    axes,
    figure,
    legend,
    plot_doc,
)


@plot_doc("The figure (theta in rad, theta' nondimensional).")
def plot_phase_portrait(pp: PhasePortrait, ax: Any = None) -> Any:
    """Streamlines, both nullclines, equilibria by type and sample trajectories.

    Parameters
    ----------
    pp : PhasePortrait
        What :func:`tetherdyn.dynamics.portrait.phase_portrait` computed.
    %(ax)s

    %(returns)s

    Examples
    --------
    >>> from tetherdyn.dynamics.portrait import phase_portrait
    >>> from tetherdyn.plots.runs import plot_phase_portrait
    >>> ax = plot_phase_portrait(phase_portrait(0.3, n=11)).axes[0]
    >>> [t.get_text() for t in ax.get_legend().get_texts()][:2]
    ["nullcline $x_1' = 0$", "nullcline $x_2' = 0$"]
    """
    ax = axes(ax, width=WIDE, height=3.0)
    ax.streamplot(pp.x1, pp.x2, pp.u, pp.v, color="0.75", density=1.1, linewidth=0.5,
                  arrowsize=0.6)
    ax.axhline(0.0, color=OKABE_ITO["orange"], lw=1.0, label=r"nullcline $x_1' = 0$")
    ax.plot(pp.nullcline_x1, pp.nullcline_x2, color=OKABE_ITO["green"], lw=1.0, ls="--",
            label=r"nullcline $x_2' = 0$")
    for k, (x, y) in enumerate(pp.trajectories):
        ax.plot(x, y, color=OKABE_ITO["blue"], lw=0.9, label="trajectories" if k == 0 else None)
        if x.size > 1:
            ax.plot(x[0], y[0], "o", color=OKABE_ITO["blue"], ms=2)
    for e in pp.equilibria:
        st = TYPE_STYLE[e.type]
        ax.plot(e.theta, 0.0, st["marker"], ls="none", color=st["color"], ms=7, mec="k",
                mew=0.5, label=f"{e.branch} equilibrium (\u201c{LABELS[e.branch]}\u201d): "
                f"{e.type}", zorder=5)
    if not pp.equilibria:
        ax.text(0.5, 0.93, rf"no equilibria for $|\tilde c| = {abs(pp.c):g} > 3/4$",
                transform=ax.transAxes, ha="center", fontsize=8,
                bbox={"fc": "white", "ec": "0.5", "lw": 0.5})
    ax.set_xlim(-math.pi / 2, math.pi / 2)
    ax.set_ylim(pp.x2[0], pp.x2[-1])
    angle_axis(ax.xaxis)
    ax.set_xlabel(THETA_LABEL)
    ax.set_ylabel(RATE_LABEL)
    ax.set_title(rf"Phase portrait during reel-in, $\tilde c = {pp.c:g}$")
    legend(ax)
    return ax.figure


@plot_doc("The figure, two axes.")
def plot_reel_in(runs: list[SimulationResult], fig: Any = None) -> Any:
    """Phase plane (reel-in solid, hold dashed) and theta(tau) with tau_r marked.

    Parameters
    ----------
    runs : list of SimulationResult
        Reel-in-then-hold runs (:func:`tetherdyn.dynamics.portrait.reel_in_runs`).
    %(fig)s

    %(returns)s

    Examples
    --------
    >>> from tetherdyn.dynamics.portrait import reel_in_runs
    >>> from tetherdyn.plots.runs import plot_reel_in
    >>> fig = plot_reel_in(reel_in_runs(0.3, 10.0, offsets=(0.03,), hold=2.0))
    >>> [t.get_text() for t in fig.axes[1].get_legend().get_texts()][-2:]
    ['reel-in', 'hold (length fixed)']
    """
    fig = fig or figure(DOUBLE, 2.8)
    ax_p, ax_t = fig.subplots(1, 2)
    for k, r in enumerate(runs):
        col = CYCLE[k % len(CYCLE)]
        reel, held = r.phase == 0, r.phase == 1
        lab = rf"$\theta_0 = {r.theta0:.3f}$"
        ax_p.plot(r.theta[reel], r.omega[reel], color=col, lw=1.0, label=lab)
        ax_p.plot(r.theta[held], r.omega[held], color=col, lw=0.8, ls="--")
        ax_p.plot(r.theta0, r.omega0, "o", color=col, ms=3)
        ax_t.plot(r.tau, r.theta, color=col, lw=0.9, label=lab)
    if runs:
        tau_r = runs[0].tau_reel
        ax_t.axvline(tau_r, color="0.3", ls=":", lw=0.9)
        ax_t.text(tau_r, 0.98, r" end of reel-in $\tau_r$", transform=ax_t.get_xaxis_transform(),
                  va="top", fontsize=6.5)
        ax_p.plot([], [], color="0.3", lw=1.0, label="reel-in")
        ax_p.plot([], [], color="0.3", lw=0.8, ls="--", label="hold (length fixed)")
    ax_p.plot(0, 0, "+", color="k", ms=6)
    ax_p.set_xlabel(THETA_LABEL)
    ax_p.set_ylabel(RATE_LABEL)
    angle_axis(ax_p.xaxis)
    ax_t.set_xlabel(TAU_LABEL)
    ax_t.set_ylabel(r"$\theta$ (rad)")
    angle_axis(ax_t.yaxis)
    legend(ax_t, handles=ax_p.get_legend_handles_labels()[0])
    if runs:
        r0 = runs[0]
        fig.suptitle(rf"Reel-in from near the lower equilibrium, then hold: "
                     rf"$\tilde c = {r0.c:g}$, $R = L_i/L_f = {r0.ratio:g}$", fontsize=9)
    return fig


# ---- one run at a glance ------------------------------------------------------------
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


# ---- tension against time -----------------------------------------------------------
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
    >>> from tetherdyn.plots.runs import plot_tension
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
