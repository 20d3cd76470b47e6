"""The time-optimal reel-in against the fastest exponential design: length, reel speed,
tension and angle against time (:func:`plot_optimum`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ._style import angle_axis, figure, legend, plot_doc, save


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
    """:func:`plot_optimum` saved to ``path`` (TrueType fonts embedded, as every figure)."""
    save(plot_optimum(opt, exponential), path)
