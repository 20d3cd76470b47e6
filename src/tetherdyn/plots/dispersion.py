"""Figures of a Monte Carlo dispersion: histograms of the outcomes, the starts on the map."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn.mission.units import format_quantity

from ._style import AMPLITUDE_LABEL, OKABE_ITO, WIDE, angle_axis, figure, legend, plot_doc

#: Histogram bins of the dispersion figures.
BINS = 60
#: Most sampled starts of each outcome drawn on the map (oscillating ones: every k-th).
MAX_STARTS_DRAWN = 4000


@plot_doc("The figure, two axes.")
def plot_dispersion_histograms(r: Any, amplitude_limit: float, tension_limit: float,
                               fig: Any = None) -> Any:
    """Histograms of the final libration amplitude (rad; the spinning share written in the
    panel) and of the least tension (N), with the limits, the samples that fail a check
    stacked in vermillion over those that pass, for a
    :class:`tetherdyn.mission.dispersion_result.Dispersion` that kept its per-sample outcomes.

    Parameters
    ----------
    r : Dispersion
        A dispersion run (:func:`tetherdyn.mission.dispersion.dispersion`).
    amplitude_limit : float
        The amplitude limit drawn, rad.
    tension_limit : float
        The least tension allowed drawn, N.
    %(fig)s

    %(returns)s

    Examples
    --------
    Fifty samples of the TSS-1R preset with a 0.01 rad spread of the start angle:

    >>> import math
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.dispersion import Sigmas, dispersion
    >>> from tetherdyn.mission.config import preset
    >>> from tetherdyn.plots.dispersion import plot_dispersion_histograms
    >>> r = dispersion(Mission(**preset("tss-1r")), 50, Sigmas(theta=0.01), seed=1)
    >>> fig = plot_dispersion_histograms(r, math.radians(10.0), 0.0)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['samples', 'samples']
    """
    out = r.outcomes
    fig = fig or figure(WIDE, 4.0)
    ax_a, ax_t = fig.subplots(2, 1)
    fail = failing(r, amplitude_limit)
    colours, labels = [OKABE_ITO["blue"], OKABE_ITO["vermillion"]], ["passes", "fails a check"]
    finite = np.isfinite(out.amplitude)
    ax_a.hist([out.amplitude[finite & ~fail], out.amplitude[finite & fail]], bins=BINS,
              range=(0.0, math.pi / 2), stacked=True, color=colours, label=labels)
    ax_a.axvline(amplitude_limit, color="k", ls="--", lw=0.9,
                 label=f"limit {format_quantity(amplitude_limit, 'rad')}")
    angle_axis(ax_a.xaxis)
    ax_a.text(0.98, 0.62, f"spinning: {r.p_spin:.3g} of {r.samples}\n"
                          f"95 %: [{r.p_spin_ci[0]:.3g}, {r.p_spin_ci[1]:.3g}]",
              transform=ax_a.transAxes, ha="right", va="top", fontsize=6.5)
    ax_a.set_xlabel(AMPLITUDE_LABEL)
    ax_a.set_ylabel("samples")
    legend(ax_a)
    if r.p_slack is not None:
        t = out.tension_min * r.tension_scale
        ax_t.hist([t[~fail], t[fail]], bins=BINS, stacked=True, color=colours, label=labels)
        ax_t.axvline(tension_limit, color="k", ls="--", lw=0.9,
                     label=f"limit {tension_limit:g} N; P(slack) = {r.p_slack:.3g}")
        ax_t.set_xlabel("least tension over the reel-in and hold (N)")
    else:  # 3-D: no tension; the out-of-plane amplitude instead
        phi = out.out_of_plane_amplitude
        ok = np.isfinite(phi)
        ax_t.hist([phi[ok & ~fail], phi[ok & fail]], bins=BINS, stacked=True, color=colours,
                  label=labels)
        ax_t.plot([], [], ls="none", label=f"undetermined: {r.p_undetermined:.3g}")
        ax_t.set_xlabel("out-of-plane amplitude after the reel-in (rad)")
        angle_axis(ax_t.xaxis)
    ax_t.set_ylabel("samples")
    legend(ax_t)
    ax_a.set_title(f"Dispersion: {r.samples} samples, seed {r.seed}")
    return fig


@plot_doc()
def plot_dispersion_starts(ds: Any, d: Any, r: Any, ax: Any = None) -> Any:
    """The design map (at the nominal R; best a local one over
    :func:`tetherdyn.mission.dispersion.start_grid`) with the sampled starts (theta0, c~) marked by
    outcome: passes every check, fails one though it librates (amplitude, slack, a reel
    limit: :func:`failing`), or spins; each sample has its own R when L_f is dispersed,
    which the map cannot show.

    Parameters
    ----------
    ds : xarray.Dataset
        A retrieval map at the nominal R (e.g. over :func:`start_grid`).
    d : Design
        The mission design.
    r : Dispersion
        The dispersion run.
    %(ax)s

    %(returns)s

    Examples
    --------
    The starts of fifty samples of the TSS-1R preset on a local map around them:

    >>> import tetherdyn as td
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.dispersion import Sigmas, dispersion
    >>> from tetherdyn.mission.config import preset
    >>> from tetherdyn.plots.dispersion import plot_dispersion_starts, start_grid
    >>> m = Mission(**preset("tss-1r"), amplitude_limit="10 deg")
    >>> d, r = design(m), dispersion(m, 50, Sigmas(theta=0.01), seed=1)
    >>> th, c = start_grid(r, 20)
    >>> ax = plot_dispersion_starts(td.retrieval_map(th, c, d.ratio), d, r).axes[0]
    >>> [t.get_text() for t in ax.get_legend().get_texts()][-3:]
    ['sample: passes', 'sample: fails a check, librates', 'sample: spins']
    """
    from .design import plot_design_map

    fig = plot_design_map(ds, d, ax=ax)
    ax = fig.axes[0]
    s, out = r.data, r.outcomes
    k = max(1, s.theta0.size // MAX_STARTS_DRAWN)
    fail = failing(r, d.mission.amplitude_limit)
    ok = np.flatnonzero(~fail)[::k]
    bad = np.flatnonzero(fail & ~out.spin)[:MAX_STARTS_DRAWN]
    spin = np.flatnonzero(out.spin)[:MAX_STARTS_DRAWN]
    th, ct = s.theta0, s.c_tilde
    ax.plot(th[ok], ct[ok], ".", ms=1.5, color=OKABE_ITO["sky"], label="sample: passes",
            zorder=1.5)
    ax.plot(th[bad], ct[bad], "x", ms=2.5, mew=0.6, color=OKABE_ITO["purple"],
            label="sample: fails a check, librates", zorder=1.6)
    ax.plot(th[spin], ct[spin], ".", ms=2.5, color=OKABE_ITO["vermillion"],
            label="sample: spins", zorder=1.7)
    handles = list(ax.get_legend().legend_handles) + ax.get_lines()[-3:]
    legend(ax, handles)
    x0, x1, y0, y1 = _window(th, ct)
    ax.set_xlim(max(x0, float(ds["theta0"].min())), min(x1, float(ds["theta0"].max())))
    ax.set_ylim(max(y0, float(ds["c"].min())), min(y1, float(ds["c"].max())))
    ax.set_title(f"sampled starts (failing: all; passing: every {k}), map at the "
                 f"nominal R = {d.ratio:g}", fontsize=7.5)
    return fig


def failing(r: Any, amplitude_limit: float) -> np.ndarray:
    """Per sample of dispersion ``r``: True where it fails a check (the run's own verdict,
    ``r.success``; in 3-D, which has no tension, a spin or an amplitude beyond the limit).

    Parameters
    ----------
    r : Dispersion
        A dispersion run that kept its per-sample outcomes.
    amplitude_limit : float
        The amplitude limit, rad (read in 3-D only).

    Returns
    -------
    numpy.ndarray
        One bool per sample.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> out = SimpleNamespace(spin=np.array([False, True, False]),
    ...                       amplitude=np.array([0.1, np.inf, 0.5]))
    >>> failing(SimpleNamespace(success=None, outcomes=out), 0.3).tolist()
    [False, True, True]
    """
    if r.success is not None:
        return ~np.asarray(r.success, bool)
    out = r.outcomes
    return np.asarray(out.spin, bool) | ~(out.amplitude <= amplitude_limit)


def _window(th: np.ndarray, ct: np.ndarray) -> tuple[float, float, float, float]:
    """(theta0 lo, hi, c~ lo, hi) around sampled starts: their range plus a margin."""
    pad = max(0.5 * float(np.ptp(th)), 0.02)
    cpad = max(0.5 * float(np.ptp(ct)), 0.01)
    return (max(-math.pi / 2, float(th.min()) - pad), min(math.pi / 2, float(th.max()) + pad),
            max(1e-3, float(ct.min()) - cpad), min(0.75, float(ct.max()) + cpad))


def start_grid(r: Any, points: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(theta0, c~) axes of a local map around a dispersion's sampled starts.

    Parameters
    ----------
    r : Dispersion
        The dispersion run.
    points : int
        Points along each axis.

    Returns
    -------
    theta0, c : numpy.ndarray
        The axes (theta0 in rad, c~ nondimensional).

    Examples
    --------
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.dispersion import Sigmas, dispersion
    >>> from tetherdyn.mission.config import preset
    >>> from tetherdyn.plots.dispersion import start_grid
    >>> r = dispersion(Mission(**preset("tss-1r")), 50, Sigmas(theta=0.01, c=0.02), seed=1)
    >>> th, c = start_grid(r, 20)
    >>> th.shape, c.shape
    ((20,), (20,))
    """
    x0, x1, y0, y1 = _window(r.data.theta0, r.data.c_tilde)
    return np.linspace(x0, x1, points), np.linspace(y0, y1, points)
