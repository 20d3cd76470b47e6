"""Figures of a mission design: histories, the map with the mission marked, the window; and
the time-optimal reel-in against the fastest exponential design: length, reel speed,
tension and angle against time (:func:`plot_optimum`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn.core import scaling
from tetherdyn.core.model import amplitude
from tetherdyn.mission.design import Design
from tetherdyn.mission.units import format_quantity

from ._style import (
    AMPLITUDE_LABEL,
    OKABE_ITO,
    THETA0_LABEL,
    WIDE,
    angle_axis,
    axes,
    figure,
    legend,
    plot_doc,
    point_handle,
    save,
)
from .maps import plot_map

#: Half-width of the zoom on the stop of the reel, in units of the stop ramp (at least
#: ``STOP_ZOOM_MIN`` seconds), so the ramp's tension is visible against a reel of hours.
STOP_ZOOM_RAMPS = 3.0
STOP_ZOOM_MIN = 300.0


@plot_doc("The figure, three axes: theta, tension, the tension through the stop.")
def plot_history(d: Design, fig: Any = None) -> Any:
    """theta (rad) and tension (N) against time (min), reel-in end and slack marked, and
    the tension through the stop of the reel (the smooth stop ramp, or the abrupt stop's
    push) zoomed.

    Parameters
    ----------
    d : Design
        A mission design (:func:`tetherdyn.mission.design.design`; SI units).
    %(fig)s

    %(returns)s

    Examples
    --------
    The TSS-1R preset retrieved in 3 h (a design takes about a second):

    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.config import preset
    >>> from tetherdyn.plots.design import plot_history
    >>> d = design(Mission(**preset("tss-1r"), amplitude_limit="10 deg"))
    >>> [ax.get_xlabel() for ax in plot_history(d).axes]
    ['', 'time since start of reel-in (min)', 'time from the stop of the reel (s)']
    """
    sim = d.simulation
    fig = fig or figure(WIDE, 4.8)
    ax_th, ax_t, ax_z = fig.subplots(3, 1, gridspec_kw={"height_ratios": [1, 1, 1]})
    t_s = sim.tau / d.orbit_rate
    t_min = t_s / 60.0
    scale = scaling.tension_scale(d.reduced_mass, d.orbit_rate, d.mission.length_initial)
    ax_th.plot(t_min, sim.theta, color=OKABE_ITO["blue"])
    t_stop = sim.tau_reel / d.orbit_rate
    ramp = d.stop_ramp
    ax_t.sharex(ax_th)
    ax_t.plot(t_min, sim.tension * scale, color=OKABE_ITO["vermillion"])
    for ax in (ax_th, ax_t):
        ax.axvline(t_stop / 60.0, color="0.3", ls=":", lw=0.9)
    for a, b in d.slack_intervals:
        ax_t.axvspan(a / 60, b / 60, color=OKABE_ITO["vermillion"], alpha=0.2, lw=0)
    ax_t.axhline(d.mission.tension_limit, color="0.4", lw=0.7, ls="--",
                 label=f"tension limit {d.mission.tension_limit:g} N")
    half = max(STOP_ZOOM_MIN, STOP_ZOOM_RAMPS * ramp)
    near = (t_s >= t_stop - ramp - half) & (t_s <= t_stop + half)
    ax_z.plot(t_s[near] - t_stop, sim.tension[near] * scale, color=OKABE_ITO["vermillion"])
    ax_z.axhline(d.mission.tension_limit, color="0.4", lw=0.7, ls="--")
    if ramp > 0:
        ax_z.axvspan(-ramp, 0.0, color=OKABE_ITO["green"], alpha=0.2, lw=0,
                     label=f"stop ramp {ramp:.4g} s")
    else:
        ax_z.axvline(0.0, color=OKABE_ITO["purple"], lw=1.2,
                     label=f"abrupt stop: impulse {d.stop_impulse:.3g} N s"
                           + (" (a push: slack)" if d.stop_slack else ""))
    ax_z.set_xlabel("time from the stop of the reel (s)")
    ax_z.set_ylabel("tension (N)")
    legend(ax_z)
    ax_th.set_ylabel(r"$\theta$ (rad)")
    angle_axis(ax_th.yaxis)
    ax_t.set_ylabel("tension (N)")
    ax_t.set_xlabel("time since start of reel-in (min)")
    legend(ax_t)
    ends = f"reel-in ends at {t_stop / 60:.1f} min (dotted)"
    ax_th.set_title(f"{d.mission.name}: {ends}" if d.mission.name else ends[0].upper()
                    + ends[1:], parse_math=False)  # the user's name: literal text
    return fig


@plot_doc()
def plot_design_map(ds: Any, d: Design, ax: Any = None) -> Any:
    """The theta0-c~ map at the mission's R with its c~ and start marked.

    Parameters
    ----------
    ds : xarray.Dataset
        A retrieval map at the mission's R (:func:`tetherdyn.retrieval_map`).
    d : Design
        The mission design.
    %(ax)s

    %(returns)s

    Examples
    --------
    A coarse map at the TSS-1R preset's R, the mission's c~ and start added to the legend:

    >>> import numpy as np
    >>> import tetherdyn as td
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.config import preset
    >>> from tetherdyn.plots.design import plot_design_map
    >>> d = design(Mission(**preset("tss-1r"), amplitude_limit="10 deg"))
    >>> ds = td.retrieval_map(np.linspace(-1.5, 1.5, 12), np.linspace(0.05, 0.7, 10), d.ratio)
    >>> legend = plot_design_map(ds, d).axes[0].get_legend()
    >>> [t.get_text() for t in legend.get_texts()][-1]
    'mission start'
    """
    fig = plot_map(ds, ax=ax)
    ax = fig.axes[0]
    handles = list(ax.get_legend().legend_handles)
    ax.axhline(d.c_tilde, color=OKABE_ITO["orange"], lw=0.9, ls="-.",
               label=rf"mission $\tilde c = {d.c_tilde:.4g}$")
    ax.plot(d.theta0, d.c_tilde, "*", ms=10, color=OKABE_ITO["orange"], mec="k", mew=0.5,
            label="mission start")
    legend(ax, [*handles, ax.get_lines()[-2],
                point_handle({"marker": "*", "color": OKABE_ITO["orange"]}, "mission start",
                             ms=9)])
    return fig


@plot_doc()
def plot_window(d: Design, ax: Any = None) -> Any:
    """Final amplitude against start angle around the chosen start, limit and window (rad).

    Parameters
    ----------
    d : Design
        The mission design (its start window, angles in rad, drawn in deg).
    %(ax)s

    %(returns)s

    Examples
    --------
    The amplitude limit of the TSS-1R preset's design, drawn as a line at 10 deg:

    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.config import preset
    >>> from tetherdyn.plots.design import plot_window
    >>> fig = plot_window(design(Mission(**preset("tss-1r"), amplitude_limit="10 deg")))
    >>> fig.axes[0].get_legend().get_texts()[1].get_text()
    'limit 0.1745 rad (10°)'
    """
    ax = axes(ax, width=WIDE)
    th, e = d.window_theta, d.window_energy
    ax.plot(th, amplitude(e), color=OKABE_ITO["blue"], label="final amplitude")
    lim = d.mission.amplitude_limit
    ax.axhline(lim, color=OKABE_ITO["vermillion"], ls="--", lw=0.9,
               label=f"limit {format_quantity(lim, 'rad')}")
    if d.theta0_window is not None:
        a, b = d.theta0_window
        ax.axvspan(a, b, color=OKABE_ITO["green"], alpha=0.2, lw=0,
                   label=f"window {a:.4f} .. {b:.4f} rad")
    ax.axvline(d.theta0, color="k", lw=0.8, label="chosen start")
    ax.set_xlabel(THETA0_LABEL)
    ax.set_ylabel(AMPLITUDE_LABEL)
    ax.set_ylim(0, math.pi / 2 * 95 / 90)
    angle_axis(ax.xaxis)
    angle_axis(ax.yaxis)
    legend(ax)
    ax.set_title("Sensitivity to the start angle (gaps: spinning)")
    return ax.figure


# ---- the time-optimal reel-in -------------------------------------------------------
@plot_doc("The figure: length (km), reel speed (m/s), tension (N) and angle (rad) against "
          "time (min), the optimum and the exponential design.")
def plot_optimum(opt: Any, exponential: dict[str, np.ndarray], fig: Any = None) -> Any:
    """The optimal profile (:class:`tetherdyn.mission.optimize.Optimum`) beside the fastest
    exponential design (``exponential``: :func:`tetherdyn.mission.optimize.exponential_profile`
    arrays ``time`` s, ``length`` m, ``speed`` m/s, ``tension`` N, ``theta`` rad), each
    duration in the legend.

    Parameters
    ----------
    opt : Optimum
        The optimum.
    exponential : dict of numpy.ndarray
        The exponential design's series.
    %(fig)s

    %(returns)s

    Examples
    --------
    The fields it draws, on made-up series (a real one: ``tetherdyn optimize --plot F``):

    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from tetherdyn.plots.design import plot_optimum
    >>> t = np.linspace(0.0, 3600.0, 50)
    >>> run = {"time": t, "length": 20e3 - 5.0 * t, "speed": -5.0 + 0 * t,
    ...        "tension": 10.0 + 0 * t, "theta": 0.1 * np.sin(t / 600.0)}
    >>> opt = SimpleNamespace(**run, t_reel=3600.0, fastest_exponential_duration=4000.0,
    ...                       mission=SimpleNamespace(tension_limit=1.0))
    >>> len(plot_optimum(opt, run).axes)
    4
    """
    fig = fig if fig is not None else figure(6.8, 5.2)
    axs = fig.subplots(2, 2, sharex=True)
    t_opt = opt.time / 60.0
    t_exp = exponential["time"] / 60.0
    lab_opt = f"time-optimal, {opt.t_reel / 60.0:.1f} min"
    lab_exp = f"fastest exponential, {opt.fastest_exponential_duration / 60.0:.1f} min"
    series = (("length", 1e-3, "length (km)"), ("speed", 1.0, "reel speed dL/dt (m/s)"),
              ("tension", 1.0, "tension (N)"), ("theta", 1.0, "angle θ (rad)"))
    for ax, (key, k, label) in zip(axs.ravel(), series, strict=True):
        ax.plot(t_exp, exponential[key] * k, color="0.5", lw=1.0, label=lab_exp)
        ax.plot(t_opt, getattr(opt, key) * k, color="C0", lw=1.4, label=lab_opt)
        ax.set_ylabel(label)
    axs[1, 0].axhline(opt.mission.tension_limit, color="C3", lw=0.8, ls="--",
                      label="tension limit")
    angle_axis(axs[1, 1].yaxis)
    for ax in axs[1]:
        ax.set_xlabel("time (min)")
    legend(axs[0, 1])
    fig.suptitle("Time-optimal retrieval against the fastest exponential design", fontsize=8)
    return fig


def save_optimum(opt: Any, exponential: dict[str, np.ndarray], path: Any) -> None:
    """:func:`plot_optimum` saved to ``path`` (TrueType fonts embedded, as every figure).

    Parameters
    ----------
    opt : Optimum
        The optimum.
    exponential : dict of numpy.ndarray
        The exponential design's series.
    path : str or os.PathLike
        The file; its suffix names the format (``.png``, ``.pdf``, ``.svg``, as matplotlib).

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from tetherdyn.plots.design import save_optimum
    >>> t = np.linspace(0.0, 3600.0, 50)
    >>> run = {"time": t, "length": 20e3 - 5.0 * t, "speed": -5.0 + 0 * t,
    ...        "tension": 10.0 + 0 * t, "theta": 0.1 * np.sin(t / 600.0)}
    >>> opt = SimpleNamespace(**run, t_reel=3600.0, fastest_exponential_duration=4000.0,
    ...                       mission=SimpleNamespace(tension_limit=1.0))
    >>> path = os.path.join(tempfile.mkdtemp(), "optimum.png")
    >>> save_optimum(opt, run, path)
    >>> os.path.getsize(path) > 0
    True
    """
    save(plot_optimum(opt, exponential), path)
