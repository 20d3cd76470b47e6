"""Shared look: sizes for a journal column, a colour-blind-safe palette, type styles."""

from __future__ import annotations

from typing import Any

#: Okabe & Ito (2008) colour-blind-safe palette.
OKABE_ITO = {
    "black": "#000000", "orange": "#E69F00", "sky": "#56B4E9", "green": "#009E73",
    "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "purple": "#CC79A7",
}
COLUMN = 3.5  # inches, one journal column
DOUBLE = 7.2  # inches, two columns

RC = {
    "font.size": 8.5, "axes.labelsize": 8.5, "axes.titlesize": 9, "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5, "ytick.labelsize": 7.5, "lines.linewidth": 1.2,
    "axes.linewidth": 0.7, "savefig.bbox": "tight", "savefig.pad_inches": 0.03,
    "mathtext.fontset": "dejavuserif", "font.family": "DejaVu Serif",
}

#: Line and marker style of each true equilibrium type.
TYPE_STYLE: dict[str, dict[str, Any]] = {
    "unstable focus": {"color": OKABE_ITO["blue"], "ls": "-", "marker": "o"},
    "stable focus": {"color": OKABE_ITO["green"], "ls": "-", "marker": "o"},
    "unstable node": {"color": OKABE_ITO["purple"], "ls": ":", "marker": "s"},
    "stable node": {"color": OKABE_ITO["sky"], "ls": ":", "marker": "s"},
    "unstable degenerate node": {"color": OKABE_ITO["purple"], "ls": "none", "marker": "P"},
    "stable degenerate node": {"color": OKABE_ITO["sky"], "ls": "none", "marker": "P"},

    "saddle": {"color": OKABE_ITO["vermillion"], "ls": "--", "marker": "X"},
    "saddle-node": {"color": OKABE_ITO["black"], "ls": "none", "marker": "D"},
    "center": {"color": OKABE_ITO["orange"], "ls": "none", "marker": "*"},
}

C_LABEL = r"nondimensional reel rate $\tilde c = c/\Omega$"
THETA_LABEL = r"angle from local vertical $\theta = x_1$ (rad)"
THETA0_LABEL = r"initial angle $\theta_0$ (rad)"
RATE_LABEL = r"rate $\theta' = x_2$ ($\mathrm{d}\theta/\mathrm{d}\tau$)"
TAU_LABEL = r"nondimensional time $\tau = \Omega t$"


def axes(ax: Any = None, *, width: float = COLUMN, height: float = 2.6) -> Any:
    """Return ``ax`` or a new axes on a new :class:`~matplotlib.figure.Figure`."""
    if ax is not None:
        return ax
    import matplotlib
    from matplotlib.figure import Figure

    matplotlib.rcParams.update(RC)
    fig = Figure(figsize=(width, height), layout="constrained")
    return fig.add_subplot()


def figure(width: float, height: float, **kw: Any) -> Any:
    """A new figure with the project's style."""
    import matplotlib
    from matplotlib.figure import Figure

    matplotlib.rcParams.update(RC)
    return Figure(figsize=(width, height), layout="constrained", **kw)


def pi_ticks(axis: Any, lo: float = -0.5, hi: float = 0.5) -> None:
    """Ticks at multiples of pi/4 between lo*pi and hi*pi on an x or y axis."""
    import math

    labels = {-2: r"$-\pi/2$", -1: r"$-\pi/4$", 0: "0", 1: r"$\pi/4$", 2: r"$\pi/2$"}
    ks = [k for k in range(-2, 3) if lo * 4 <= 2 * k <= hi * 4]
    axis.set_ticks([k * math.pi / 4 for k in ks], [labels[k] for k in ks])
