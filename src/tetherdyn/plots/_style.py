"""Shared look and shared words: sizes for a journal column, a colour-blind-safe palette,
type styles, the map's legend, and the numpydoc entries every plotting function repeats."""

from __future__ import annotations

import inspect
import math
import re
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from matplotlib.ticker import FuncFormatter, Locator, MaxNLocator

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
WIDE = 5.2  # inches, one axes with its legend outside, on the right
DOUBLE = 7.2  # inches, two columns

#: The font embedding of every saved figure: TrueType (Type 42), never Type 3 (which
#: journal checks reject), in the style (:data:`RC`) and forced by :func:`save`.
FONT_EMBEDDING = {"pdf.fonttype": 42, "ps.fonttype": 42}
RC = {
    "font.size": 8.5, "axes.labelsize": 8.5, "axes.titlesize": 9, "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5, "ytick.labelsize": 7.5, "lines.linewidth": 1.2,
    "axes.linewidth": 0.7, "savefig.bbox": "tight", "savefig.pad_inches": 0.03,
    "mathtext.fontset": "dejavuserif", "font.family": "DejaVu Serif", **FONT_EMBEDDING,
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
AMPLITUDE_LABEL = "libration amplitude after reel-in (rad)"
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


def save(fig: Any, target: Any, *, rc: dict[str, Any] | None = None, **kw: Any) -> None:
    """``fig.savefig(target, **kw)`` in the project's style (:data:`RC`: the tight crop,
    TrueType fonts embedded, :data:`FONT_EMBEDDING`) whatever the caller's rcParams: a PDF
    or PostScript figure holds no Type 3 font. ``rc``: the settings to save under instead
    of this process's (:func:`settings` of the process that made the figure), so a figure
    saved in another process (as ``tetherdyn figures`` does) is the same file."""
    import matplotlib

    with matplotlib.rc_context(rc), matplotlib.rc_context(RC):
        fig.savefig(target, **kw)


def settings() -> dict[str, Any]:
    """matplotlib's settings in this process (its rcParams but the backend), as
    :func:`save` takes them in another one.

    Examples
    --------
    >>> s = settings()
    >>> "backend" in s, "savefig.facecolor" in s
    (False, True)
    """
    import matplotlib

    return {k: v for k, v in matplotlib.rcParams.items() if k != "backend"}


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


#: Angle axes are in radians: ticks at multiples of pi/8 (pi/4 over a span beyond pi),
#: decimal radians on a span under 3 pi/8, where fewer than three such multiples show.
PI_STEP, PI_WIDE = 8, 4
#: Inches of axis per angle tick at most (a label such as -3π/8 is ~0.3 in wide).
TICK_ROOM = 0.38


def _pi_label(k: int, n: int) -> str:
    """k pi / n in lowest terms as mathtext, e.g. (3, 8) -> 3π/8, (-2, 8) -> -π/4."""
    import math

    if k == 0:
        return "0"
    g = math.gcd(k, n)
    k, n = k // g, n // g
    num = {1: "", -1: "-"}.get(k, str(k)) + r"\pi"
    return rf"${num}$" if n == 1 else rf"${num}/{n}$"


class AngleLocator(Locator):  # type: ignore[misc]
    """The tick locator of an angle axis in radians: multiples of pi/8 (:data:`PI_STEP`;
    pi/4 over more than a half turn) where the view spans 3 pi/8 or more, otherwise
    (fewer than three such ticks) decimal ones. Chosen from the view at draw time, so a
    later ``set_xlim`` keeps them right. A module-level class, so that a figure that uses
    it pickles (``tetherdyn figures`` draws in a second process)."""

    def __call__(self) -> Any:
        return self.tick_values(*self.axis.get_view_interval())

    def tick_values(self, vmin: float, vmax: float) -> Any:
        lo, hi = sorted((vmin, vmax))
        most = self._room()
        if hi - lo < 3 * math.pi / 8:  # fewer than three multiples of pi/8
            return MaxNLocator(min(5, most), steps=[1, 2, 2.5, 5, 10],
                               min_n_ticks=3).tick_values(lo, hi)
        for n in (PI_STEP if hi - lo <= math.pi * 1.01 else PI_WIDE, 4, 2, 1):
            k = np.arange(math.ceil(lo * n / math.pi - 1e-9),
                          math.floor(hi * n / math.pi + 1e-9) + 1)
            if k.size <= most:
                break
        return k * math.pi / n

    def _room(self) -> int:
        """Most ticks the axis holds: one per :data:`TICK_ROOM` inches of an x axis,
        half that on a y axis."""
        ax = getattr(self.axis, "axes", None)
        if ax is None:
            return 9
        box = ax.get_position(original=False)
        w, h = ax.get_figure(root=True).get_size_inches()
        if self.axis.axis_name == "x":
            return max(3, int(box.width * w / TICK_ROOM) + 1)
        return max(3, int(box.height * h / (TICK_ROOM / 2)) + 1)  # labels side by side


def angle_locator() -> Any:
    """A new :class:`AngleLocator` (one per axis, as matplotlib's locators are)."""
    return AngleLocator()


def angle_label(x: float, _pos: Any = None) -> str:
    """The tick label of angle ``x`` (rad): k pi/n for multiples of pi/8, else decimals."""
    k = x * PI_STEP / math.pi
    if abs(k - round(k)) < 1e-6 and abs(x) > 0:
        return _pi_label(round(k), PI_STEP)
    return "0" if abs(x) < 1e-12 else f"{x:.4g}".replace("-", "\u2212")


def angle_formatter() -> Any:
    """Tick labels of :func:`angle_locator` (:func:`angle_label`)."""
    return FuncFormatter(angle_label)


def angle_axis(axis: Any) -> Any:
    """Make ``axis`` (an x or y axis, or a colour bar's) an angle axis in radians: ticks
    of :func:`angle_locator` with their labels. Returns the axis.

    Examples
    --------
    >>> import math
    >>> ax = axes(width=6.0)  # room for nine ticks (a narrower axis: multiples of pi/4)
    >>> ax.set_xlim(-math.pi / 2, math.pi / 2)
    (-1.5707963267948966, 1.5707963267948966)
    >>> axis = angle_axis(ax.xaxis)
    >>> print(*[axis.get_major_formatter()(x) for x in axis.get_major_locator()()][:5])
    $-\\pi/2$ $-3\\pi/8$ $-\\pi/4$ $-\\pi/8$ 0
    """
    axis.set_major_locator(angle_locator())
    axis.set_major_formatter(angle_formatter())
    return axis


#: Keywords of every axes legend: outside the axes, to their right, so it covers no data
#: (constrained layout makes room for it).
LEGEND_OUTSIDE: dict[str, Any] = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0),
                                  "borderaxespad": 0.0, "frameon": False, "fontsize": 6.5}


def legend(ax: Any, handles: Any = None, **kw: Any) -> Any:
    """The legend of ``ax`` outside it, on the right (:data:`LEGEND_OUTSIDE`); ``handles``
    as for :meth:`matplotlib.axes.Axes.legend`, ``kw`` overrides."""
    opts = {**LEGEND_OUTSIDE, **kw}
    return ax.legend(**opts) if handles is None else ax.legend(handles=handles, **opts)


def point_handle(style: dict[str, Any], label: str, ms: float = 6.0) -> Any:
    """A legend entry that is a marker alone (an equilibrium, a start): no line, no box."""
    from matplotlib.lines import Line2D

    return Line2D([], [], ls="none", marker=style.get("marker", "o"), ms=ms,
                  color=style.get("color", "k"), mec="k", mew=0.5, label=label)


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
