"""Out of the orbital plane: the amplification of a small out-of-plane start."""

from __future__ import annotations

from typing import Any

from ._style import OKABE_ITO, axes


def plot_amplification(amp: Any, ax: Any = None) -> Any:
    """Out-of-plane amplitude after the reel-in over phi0 against R, one line per c~,
    with the linearisation's envelope growth R (dashed).

    Parameters
    ----------
    amp : Amplification
        What :func:`tetherdyn.dynamics.spatial.amplification` computed (phi0 rad; the
        factor is the amplitude over phi0, dimensionless).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure by default.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Examples
    --------
    A hand-made result with the linear growth R (the real one takes seconds):

    >>> import math
    >>> import numpy as np
    >>> import matplotlib.pyplot as plt
    >>> from tetherdyn.dynamics.spatial import Amplification
    >>> from tetherdyn.plots.spatial import plot_amplification
    >>> ratio = np.array([2.0, 5.0, 10.0])
    >>> amp = Amplification(c=np.array([0.3]), ratio=ratio, phi0=math.radians(1.0),
    ...                     hold=math.pi, factor=ratio[None, :],
    ...                     state=np.full((1, 3), "oscillating"), linear=ratio[None, :])
    >>> fig = plot_amplification(amp)
    >>> plt.close(fig)
    """
    import numpy as np

    ax = axes(ax)
    colors = [OKABE_ITO[k] for k in ("blue", "vermillion", "green", "purple", "orange",
                                     "sky")]
    for i, c in enumerate(amp.c):
        ax.plot(amp.ratio, amp.factor[i], marker="o", ms=3, color=colors[i % len(colors)],
                label=rf"$\tilde c$ = {c:g}")
    ax.plot(amp.ratio, amp.ratio, color="0.3", ls="--", lw=0.9,
            label=r"linearisation: $e^{\tilde c\,\tau_r} = R$")
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(ScalarFormatter())
        axis.set_minor_formatter(NullFormatter())
    ax.set_xticks(amp.ratio, [f"{r:g}" for r in amp.ratio])
    ax.set_yticks(amp.ratio, [f"{r:g}" for r in amp.ratio])
    ax.set_xlabel(r"length ratio $R = L_i/L_f$")
    ax.set_ylabel(r"out-of-plane amplitude / $\varphi_0$")
    ax.set_title(rf"Out-of-plane growth from $\varphi_0$ = {np.degrees(amp.phi0):g}$^\circ$"
                 " at the lower equilibrium")
    ax.legend(fontsize=6, frameon=False)
    return ax.figure
