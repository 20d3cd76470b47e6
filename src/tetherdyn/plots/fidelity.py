"""Reduced against higher-fidelity models: theta(tau) overlays."""

from __future__ import annotations

from typing import Any

from tetherdyn.fidelity.runs import Trajectory

from ._style import DOUBLE, OKABE_ITO, TAU_LABEL, WIDE, angle_axis, axes, figure, legend, plot_doc


@plot_doc()
def plot_overlay(red: Trajectory, hi: Trajectory, ax: Any = None) -> Any:
    """theta(tau) of the reduced model and a higher-fidelity one, reel-in end marked.

    Parameters
    ----------
    red, hi : Trajectory
        The reduced model's run and the higher-fidelity one
        (:class:`tetherdyn.fidelity.runs.Trajectory`; tau nondimensional, theta rad).
    %(ax)s

    %(returns)s

    Examples
    --------
    The dumbbell against the inertial two-mass model over a short retrieval (a second):

    >>> from tetherdyn.fidelity import Manoeuvre
    >>> from tetherdyn.fidelity.compare import compare
    >>> from tetherdyn.plots.fidelity import plot_overlay
    >>> _, red, hi = compare(Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0,
    ...                                length_initial=20e3, ratio=2.0, c=0.5, theta0=0.1))
    >>> [t.get_text() for t in plot_overlay(red, hi).axes[0].get_legend().get_texts()]
    ['reduced (planar dumbbell)', 'inertial', 'end of reel-in']
    """
    ax = axes(ax, width=WIDE)
    ax.plot(red.tau, red.theta, color=OKABE_ITO["blue"], label=red.model)
    ax.plot(hi.tau, hi.theta, color=OKABE_ITO["vermillion"], ls="--", label=hi.model)
    ax.axvline(red.tau_reel, color="0.3", ls=":", lw=0.9, label="end of reel-in")
    ax.set_xlabel(TAU_LABEL)
    ax.set_ylabel(r"$\theta$ from the CM's local vertical (rad)")
    angle_axis(ax.yaxis)
    legend(ax)
    return ax.figure


@plot_doc("The figure, one axes per case.")
def plot_fidelity_panels(cases: list[tuple[str, Trajectory, Trajectory]], fig: Any = None
                         ) -> Any:
    """One overlay per case (e.g. tether lengths), side by side.

    Parameters
    ----------
    cases : list of (str, Trajectory, Trajectory)
        A title, the reduced run and the higher-fidelity run of each panel.
    %(fig)s

    %(returns)s

    Examples
    --------
    The comparison for two tether lengths (the reduced model's error grows with L_i):

    >>> from tetherdyn.fidelity import Manoeuvre
    >>> from tetherdyn.fidelity.compare import compare
    >>> from tetherdyn.plots.fidelity import plot_fidelity_panels
    >>> def case(length):
    ...     m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=length,
    ...                   ratio=2.0, c=0.5, theta0=0.1)
    ...     return f"{length / 1e3:g} km", *compare(m)[1:]
    >>> fig = plot_fidelity_panels([case(20e3), case(100e3)])
    >>> [ax.get_title() for ax in fig.axes]
    ['20 km', '100 km']
    """
    fig = fig or figure(DOUBLE, 2.6)
    axs = fig.subplots(1, len(cases), sharey=True, squeeze=False)[0]
    for k, (ax, (title, red, hi)) in enumerate(zip(axs, cases, strict=True)):
        plot_overlay(red, hi, ax=ax)
        ax.set_title(title, fontsize=8)
        ax.get_legend().remove()  # one legend for the panels, under them
        if k:
            ax.set_ylabel("")
    fig.legend(handles=axs[0].get_legend_handles_labels()[0], loc="outside lower center",
               ncol=3, fontsize=7, frameon=False)
    fig.suptitle("Planar dumbbell against the inertial two-mass model (Fig. 5 manoeuvre)",
                 fontsize=9)
    return fig
