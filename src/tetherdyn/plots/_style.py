"""Shared look and shared words: sizes for a journal column, a colour-blind-safe palette,
type styles, the map's legend, and the numpydoc entries every plotting function repeats."""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

#: Okabe & Ito (2008) colour-blind-safe palette.
OKABE_ITO = {
    "black": "#000000", "orange": "#E69F00", "sky": "#56B4E9", "green": "#009E73",
    "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "purple": "#CC79A7",
}
#: Line colours of runs drawn side by side (blue, vermillion, green, purple, orange, sky),
#: in the order they are taken.
CYCLE = tuple(OKABE_ITO[k] for k in ("blue", "vermillion", "green", "purple", "orange", "sky"))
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
    return ax if ax is not None else figure(width, height).add_subplot()


def figure(width: float, height: float, **kw: Any) -> Any:
    """A new figure (inches) with the project's style, constrained layout unless ``kw``
    gives another ``layout``."""
    import matplotlib
    from matplotlib.figure import Figure

    matplotlib.rcParams.update(RC)
    return Figure(figsize=(width, height), **{"layout": "constrained", **kw})


def cell_extent(x: Any, y: Any) -> list[float]:
    """``imshow`` extent [x lo, x hi, y lo, y hi] of a grid whose points are cell centres
    (half a step beyond the first and last point; a lone point gets a zero-width cell)."""
    dx = (x[-1] - x[0]) / max(1, x.size - 1) / 2
    dy = (y[-1] - y[0]) / max(1, y.size - 1) / 2
    return [x[0] - dx, x[-1] + dx, y[0] - dy, y[-1] + dy]


def state_patches(undetermined: bool = False) -> list[Any]:
    """Legend patches of a map's cells: oscillating black, spinning white (and
    undetermined grey)."""
    from matplotlib.patches import Patch

    cells = [("black", "oscillating"), ("white", "spinning")]
    if undetermined:
        cells.append(("0.6", "undetermined"))
    return [Patch(fc=fc, ec="0.5", label=label) for fc, label in cells]


def pi_ticks(axis: Any, lo: float = -0.5, hi: float = 0.5) -> None:
    """Ticks at multiples of pi/4 between lo*pi and hi*pi on an x or y axis."""
    import math

    labels = {-2: r"$-\pi/2$", -1: r"$-\pi/4$", 0: "0", 1: r"$\pi/4$", 2: r"$\pi/2$"}
    ks = [k for k in range(-2, 3) if lo * 4 <= 2 * k <= hi * 4]
    axis.set_ticks([k * math.pi / 4 for k in ks], [labels[k] for k in ks])


#: numpydoc entries that every plotting function shares (the contract of
#: :mod:`tetherdyn.plots`: an optional ``ax`` or ``fig`` to draw in, the figure returned),
#: written once here and put in place of ``%(ax)s``, ``%(fig)s`` and ``%(returns)s`` lines of a
#: docstring by :func:`plot_doc`, as seaborn's ``DocstringComponents`` and matplotlib's
#: ``_docstring.interpd`` do.
DOC_ENTRIES = {
    "ax": "ax : matplotlib.axes.Axes, optional\n    Where to draw; a new figure by default.",
    "fig": "fig : matplotlib.figure.Figure, optional\n    Where to draw; a new figure by default.",
}
#: The Returns section of a plotting function; ``{}`` is what the figure holds.
RETURNS = "Returns\n-------\nmatplotlib.figure.Figure\n    {}"
_ENTRY = re.compile(r"^( *)%\((\w+)\)s$", re.MULTILINE)


def plot_doc(returns: str = "The figure.") -> Callable[[F], F]:
    """Fill the shared entries of a plotting function's docstring.

    Parameters
    ----------
    returns : str
        What the returned figure holds, for the Returns section.

    Returns
    -------
    callable
        A decorator that replaces each line ``%(ax)s``, ``%(fig)s`` or ``%(returns)s`` of
        the function's docstring (alone on its line, at any indent) by the entry of
        :data:`DOC_ENTRIES` or the Returns section, and returns the function itself.

    Examples
    --------
    >>> @plot_doc("The figure, two axes.")
    ... def f(fig=None):
    ...     '''Draw.
    ...
    ...     Parameters
    ...     ----------
    ...     %(fig)s
    ...
    ...     %(returns)s
    ...     '''
    >>> print(f.__doc__)
    Draw.
    <BLANKLINE>
    Parameters
    ----------
    fig : matplotlib.figure.Figure, optional
        Where to draw; a new figure by default.
    <BLANKLINE>
    Returns
    -------
    matplotlib.figure.Figure
        The figure, two axes.
    """
    entries = {**DOC_ENTRIES, "returns": RETURNS.format(returns)}

    def fill(f: F) -> F:
        def put(m: re.Match[str]) -> str:
            if m[2] not in entries:
                raise ValueError(f"{f.__qualname__}: no shared docstring entry %({m[2]})s; "
                                 f"known: {', '.join(sorted(entries))}")
            return "\n".join(m[1] + ln if ln else ln for ln in entries[m[2]].split("\n"))

        f.__doc__ = _ENTRY.sub(put, inspect.cleandoc(f.__doc__ or ""))
        return f

    return fill
