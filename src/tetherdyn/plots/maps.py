"""theta0-c~ maps: the note's Fig. 6, the amplitude map and maps for several R."""

from __future__ import annotations

from typing import Any

import numpy as np

from tetherdyn.core.equilibria import branches

from ._style import (
    AMPLITUDE_LABEL,
    C_LABEL,
    COLUMN,
    DOUBLE,
    THETA0_LABEL,
    WIDE,
    angle_axis,
    axes,
    cell_extent,
    figure,
    plot_doc,
    state_patches,
)
from ._style import legend as put_legend


def _param(ds: Any, name: str) -> float:
    """A map's R or omega0: an attr of a map, a (scalar) coordinate of a sweep's slice."""
    if name in ds.coords and ds[name].size == 1:
        return float(ds[name].values)
    return float(ds.attrs[name])


def _extent(ds: Any) -> list[float]:
    return cell_extent(ds["theta0"].values, ds["c"].values)


def _edge() -> list[Any]:
    from matplotlib import patheffects

    return [patheffects.withStroke(linewidth=2.2, foreground="0.35")]


def _equilibrium_lines(ax: Any, ds: Any, legend: bool = True) -> None:
    c = np.linspace(float(ds["c"].min()), float(ds["c"].max()), 300)
    br = branches(c)
    ax.plot(br.theta["lower"], c, color="white", lw=1.2, path_effects=_edge(),
            label="lower equilibrium" if legend else None)
    ax.plot(br.theta["upper"], c, color="0.55", lw=1.2, ls="--",
            label="upper equilibrium (saddle)" if legend else None)


@plot_doc()
def plot_map(ds: Any, ax: Any = None, *, legend: bool = True) -> Any:
    """Oscillating cells black, spinning white, equilibria as lines, R in the title.

    Parameters
    ----------
    ds : xarray.Dataset
        A retrieval map (:func:`tetherdyn.retrieval_map`; theta0 rad, c~).
    %(ax)s
    legend : bool
        Draw the legend.

    %(returns)s

    Examples
    --------
    >>> import numpy as np
    >>> import tetherdyn as td
    >>> from tetherdyn.plots.maps import plot_map
    >>> ds = td.retrieval_map(np.linspace(-1.5, 1.5, 12), np.linspace(0.05, 0.7, 10), 10.0)
    >>> [t.get_text() for t in plot_map(ds).axes[0].get_legend().get_texts()][:2]
    ['oscillating', 'spinning']
    """
    from matplotlib.colors import ListedColormap

    ax = axes(ax, width=WIDE if legend else COLUMN, height=3.0)
    osc = (ds["state"].values == 0).astype(float)
    ax.imshow(osc, origin="lower", extent=_extent(ds), aspect="auto",
              cmap=ListedColormap(["white", "black"]), vmin=0, vmax=1,
              interpolation="nearest")
    _equilibrium_lines(ax, ds, legend)
    ax.set_xlim(_extent(ds)[:2])
    ax.set_ylim(_extent(ds)[2:])
    ax.set_xlabel(THETA0_LABEL)
    ax.set_ylabel(C_LABEL)
    angle_axis(ax.xaxis)
    ratio = _param(ds, "ratio")
    ax.set_title(rf"$R = L_i/L_f = {ratio:g}$, $\theta_0' = {_param(ds, 'omega0'):g}$:"
                 f" {100 * osc.mean():.1f} % oscillate")
    if legend:
        put_legend(ax, [*state_patches(), *ax.get_legend_handles_labels()[0]])
    return ax.figure


@plot_doc("The figure, with the colour bar of the amplitude (rad).")
def plot_amplitude_map(ds: Any, ax: Any = None) -> Any:
    """Final libration amplitude (rad) over the map; spinning cells masked (grey).

    Parameters
    ----------
    ds : xarray.Dataset
        A retrieval map (:func:`tetherdyn.retrieval_map`).
    %(ax)s

    %(returns)s

    Examples
    --------
    The map's axes and its colour bar:

    >>> import numpy as np
    >>> import tetherdyn as td
    >>> from tetherdyn.plots.maps import plot_amplitude_map
    >>> ds = td.retrieval_map(np.linspace(-1.5, 1.5, 12), np.linspace(0.05, 0.7, 10), 10.0)
    >>> plot_amplitude_map(ds).axes[1].get_xlabel()
    'libration amplitude after reel-in (rad)'
    """
    ax = axes(ax, width=WIDE, height=3.0)
    amp = ds["amplitude"].values
    ext = _extent(ds)
    ax.set_facecolor("0.85")
    im = ax.imshow(np.ma.masked_invalid(amp), origin="lower", extent=ext, aspect="auto",
                   cmap="cividis", vmin=0, vmax=np.pi / 2, interpolation="nearest")
    _equilibrium_lines(ax, ds)
    ax.set_xlim(ext[:2])
    ax.set_ylim(ext[2:])
    ax.set_xlabel(THETA0_LABEL)
    ax.set_ylabel(C_LABEL)
    angle_axis(ax.xaxis)
    cb = ax.figure.colorbar(im, ax=ax, shrink=0.9, location="bottom")
    cb.set_label(AMPLITUDE_LABEL)
    angle_axis(cb.ax.xaxis)
    ax.set_title(rf"Final amplitude, $R = {_param(ds, 'ratio'):g}$ (grey: spinning)")
    from matplotlib.patches import Patch

    put_legend(ax, [Patch(fc="0.85", ec="0.5", label="spinning"),
                    *ax.get_legend_handles_labels()[0]])
    return ax.figure


@plot_doc("The figure, one axes per map.")
def plot_map_panels(maps: list[Any], fig: Any = None) -> Any:
    """The map for several R side by side (shared axes).

    Parameters
    ----------
    maps : list of xarray.Dataset
        Retrieval maps on the same axes, one per R.
    %(fig)s

    %(returns)s

    Examples
    --------
    >>> import numpy as np
    >>> import tetherdyn as td
    >>> from tetherdyn.plots.maps import plot_map_panels
    >>> th, c = np.linspace(-1.5, 1.5, 12), np.linspace(0.05, 0.7, 10)
    >>> fig = plot_map_panels([td.retrieval_map(th, c, r) for r in (4.0, 10.0)])
    >>> [ax.get_title().split(":")[0] for ax in fig.axes]
    ['$R = 4$', '$R = 10$']
    """
    fig = fig or figure(DOUBLE, 2.6)
    axs = fig.subplots(1, len(maps), sharey=True, squeeze=False)[0]
    from matplotlib.lines import Line2D

    for k, (ax, ds) in enumerate(zip(axs, maps, strict=True)):
        plot_map(ds, ax=ax, legend=False)
        ax.set_title(rf"$R = {_param(ds, 'ratio'):g}$: "
                     f"{100 * float((ds['state'] == 0).mean()):.1f} %", fontsize=8)
        if k:
            ax.set_ylabel("")
    handles = [*state_patches(),
               Line2D([], [], color="white", lw=1.2, label="lower equilibrium",
                      path_effects=_edge()),
               Line2D([], [], color="0.55", lw=1.2, ls="--",
                      label="upper equilibrium (saddle)")]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=7,
               frameon=False)
    fig.suptitle(r"Initial states that end oscillating (black), by length ratio $R$",
                 fontsize=9)
    return fig


#: What ``ds.tetherdyn.plot(kind)`` draws: the end state or the final amplitude.
MAP_KINDS = ("state", "amplitude")
#: A map's own dimensions; any other dimension longer than one holds several maps.
MAP_DIMS = ("theta0", "c")


@plot_doc()
def plot_dataset(ds: Any, kind: str = "state", ax: Any = None) -> Any:
    """One map of a map or sweep Dataset: ``kind`` "state" (:func:`plot_map`) or
    "amplitude" (:func:`plot_amplitude_map`); what ``ds.tetherdyn.plot()`` gives.

    A sweep holds one map per (ratio, omega0): select one first, e.g.
    ``ds.isel(ratio=0, omega0=0).tetherdyn.plot()``.

    Parameters
    ----------
    ds : xarray.Dataset
        A retrieval map (:func:`tetherdyn.retrieval_map`), or a sweep
        (:func:`tetherdyn.sweep`) whose dimensions other than theta0 and c have length one.
    kind : {"state", "amplitude"}
        The end state of each cell, or its final libration amplitude (deg).
    %(ax)s

    %(returns)s

    Raises
    ------
    ValueError
        An unknown ``kind``, a Dataset that is not a theta0-c~ map, or one that holds
        several maps (the message says how to select one).

    Examples
    --------
    A sweep over two R, one of them plotted:

    >>> import numpy as np
    >>> import tetherdyn as td
    >>> from tetherdyn.plots.maps import plot_dataset
    >>> sw = td.sweep(np.linspace(-1.5, 1.5, 12), np.linspace(0.05, 0.7, 10), [4.0, 10.0])
    >>> plot_dataset(sw.isel(ratio=1), "amplitude").axes[0].get_title()
    'Final amplitude, $R = 10$ (grey: spinning)'
    >>> plot_dataset(sw)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: this Dataset holds 2 maps (over ratio (2)); plot one, e.g. ds.isel(ratio=0)...
    """
    if kind not in MAP_KINDS:
        raise ValueError(f"kind must be one of {', '.join(MAP_KINDS)}, got {kind!r}")
    if "state" not in ds or any(d not in ds.dims for d in MAP_DIMS):
        raise ValueError("not a tetherdyn theta0-c~ map: it needs the variable 'state' over "
                         "the dimensions theta0 and c (see tetherdyn.retrieval_map)")
    more = {d: n for d, n in ds.sizes.items() if d not in MAP_DIMS and n > 1}
    if more:
        first = ", ".join(f"{d}=0" for d in more)
        raise ValueError(f"this Dataset holds {np.prod(list(more.values()))} maps (over "
                         f"{', '.join(f'{d} ({n})' for d, n in more.items())}); plot one, "
                         f"e.g. ds.isel({first}).tetherdyn.plot()")
    one = ds.squeeze([d for d in ds.dims if d not in MAP_DIMS])
    return plot_map(one, ax=ax) if kind == "state" else plot_amplitude_map(one, ax=ax)
