"""Bifurcation, discriminant and eigenvalue plots (the note's Figs. 2 and 3, and more)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn.core.equilibria import FOCUS_NODE_C, LABELS, Branches

from ._style import (
    C_LABEL,
    OKABE_ITO,
    TYPE_STYLE,
    WIDE,
    angle_axis,
    axes,
    figure,
    legend,
    plot_doc,
)


def _runs(kinds: list[str]) -> list[tuple[int, int, str]]:
    """Maximal index runs [i, j) of one equal, non-empty type."""
    out, start = [], 0
    for i in range(1, len(kinds) + 1):
        if i == len(kinds) or kinds[i] != kinds[start]:
            if kinds[start]:
                out.append((start, i, kinds[start]))
            start = i
    return out


@plot_doc("The figure (x1 in rad against c~).")
def plot_bifurcation(br: Branches, ax: Any = None) -> Any:
    """Equilibrium angle x1 against c~ for both branches, line style by true type.

    Parameters
    ----------
    br : Branches
        Both equilibrium branches over c~ (:func:`tetherdyn.core.equilibria.branches`).
    %(ax)s

    %(returns)s

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.core.equilibria import branches
    >>> from tetherdyn.plots.equilibria import plot_bifurcation
    >>> fig = plot_bifurcation(branches(np.linspace(0.0, 0.75, 31)))
    >>> fig.axes[0].get_title()
    'Equilibria of the reel-in equations'
    """
    ax = axes(ax, width=WIDE)
    seen: set[str] = set()
    point_types = ("center", "saddle-node")  # isolated points, drawn as markers below
    for branch in ("lower", "upper"):
        kinds = list(br.type[branch])
        # the upper branch jumps from -pi/2 to +pi/2 (one configuration) at c~ = 0: break it
        kinds = [k if not (branch == "upper" and c == 0.0) else "" for k, c in
                 zip(kinds, br.c, strict=True)]
        sign = np.sign(br.c)
        for i, j, kind in _runs([f"{k}|{s}" if k else "" for k, s in zip(kinds, sign,
                                                                         strict=True)]):
            kind = kind.split("|")[0]
            if kind in point_types or j - i < 2:
                continue
            st = TYPE_STYLE[kind]
            label = f"{branch} (\u201c{LABELS[branch]}\u201d): {kind}"
            ax.plot(br.c[i:j], br.theta[branch][i:j], color=st["color"], ls=st["ls"],
                    label=None if label in seen else label)
            seen.add(label)
    st = TYPE_STYLE["center"]
    ax.plot([0.0], [0.0], st["marker"], color=st["color"], ms=7, mec="k", mew=0.4,
            label=r"lower at $\tilde c = 0$: center")
    for sgn in (-1, 1):
        ax.plot([sgn * 0.75], [sgn * math.pi / 4], **{k: v for k, v in
                TYPE_STYLE["saddle-node"].items() if k != "ls"}, ls="none", ms=4,
                label="saddle-node ($|\\tilde c| = 3/4$)" if sgn > 0 else None)
    ax.axvline(0.0, color="0.8", lw=0.6, zorder=0)
    ax.set_xlabel(C_LABEL)
    ax.set_ylabel(r"equilibrium angle $x_1^*$ (rad)")
    ax.set_xlim(-0.8, 0.8)
    ax.set_ylim(-math.pi / 2, math.pi / 2)
    angle_axis(ax.yaxis)
    legend(ax)
    ax.set_title("Equilibria of the reel-in equations")
    return ax.figure


@plot_doc("The figure (the discriminant in 1/tau^2 against c~).")
def plot_discriminant(br: Branches, ax: Any = None) -> Any:
    """Discriminant c~^2 - 3 cos 2 x1 of both branches, with the focus/node transition.

    Parameters
    ----------
    br : Branches
        Both equilibrium branches over c~.
    %(ax)s

    %(returns)s

    Examples
    --------
    One line per branch, the focus/node transition at +-c~ marked:

    >>> import numpy as np
    >>> from tetherdyn.core.equilibria import branches
    >>> from tetherdyn.plots.equilibria import plot_discriminant
    >>> ax = plot_discriminant(branches(np.linspace(0.0, 0.75, 31))).axes[0]
    >>> len(ax.get_lines())
    5
    """
    ax = axes(ax, width=WIDE)
    colors = {"lower": OKABE_ITO["blue"], "upper": OKABE_ITO["vermillion"]}
    styles = {"lower": "-", "upper": "--"}
    for b in ("lower", "upper"):
        ax.plot(br.c, br.discriminant[b], color=colors[b], ls=styles[b],
                label=f"{b} (\u201c{LABELS[b]}\u201d)")
    ax.axhline(0.0, color="0.3", lw=0.7)
    for sgn in (-1, 1):
        ax.axvline(sgn * FOCUS_NODE_C, color=OKABE_ITO["green"], lw=0.8, ls=":",
                   label=(rf"focus$\to$node, $|\tilde c| = {FOCUS_NODE_C:.4f}$"
                          if sgn > 0 else None))
    ax.set_xlabel(C_LABEL)
    ax.set_ylabel(r"discriminant $\tilde c^2 - 3\cos 2x_1^*$")
    ax.set_xlim(-0.8, 0.8)
    ax.text(0.5, 0.3, "below 0: complex eigenvalues (focus)", transform=ax.transAxes,
            fontsize=6.5, color="0.3", ha="center")
    legend(ax)
    ax.set_title("Discriminant of the linearisation")
    return ax.figure


@plot_doc("The figure, two axes (eigenvalues in 1/tau against c~).")
def plot_eigenvalues(br: Branches, fig: Any = None) -> Any:
    """Real and imaginary parts of both eigenvalues of both branches against c~.

    Parameters
    ----------
    br : Branches
        Both equilibrium branches over c~.
    %(fig)s

    %(returns)s

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.core.equilibria import branches
    >>> from tetherdyn.plots.equilibria import plot_eigenvalues
    >>> fig = plot_eigenvalues(branches(np.linspace(0.0, 0.75, 31)))
    >>> len(fig.axes), fig.axes[0].get_shared_x_axes().joined(*fig.axes)
    (2, True)
    """
    fig = fig or figure(WIDE, 4.0)
    ax_re, ax_im = fig.subplots(2, 1, sharex=True)
    colors = {"lower": OKABE_ITO["blue"], "upper": OKABE_ITO["vermillion"]}
    for b in ("lower", "upper"):
        ev = br.eigenvalues[b]
        for k, ls in ((0, "-"), (1, "--")):
            label = f"{b} (\u201c{LABELS[b]}\u201d), $\\lambda_{k + 1}$"
            ax_re.plot(br.c, ev[:, k].real, color=colors[b], ls=ls, label=label)
            ax_im.plot(br.c, ev[:, k].imag, color=colors[b], ls=ls, label=label)
    for ax in (ax_re, ax_im):
        ax.axhline(0.0, color="0.6", lw=0.6)
    ax_re.set_ylabel(r"$\mathrm{Re}\,\lambda$")
    ax_im.set_ylabel(r"$\mathrm{Im}\,\lambda$")
    ax_im.set_xlabel(C_LABEL)
    legend(ax_re)
    ax_re.set_title(r"Eigenvalues $\tilde c \pm \sqrt{\tilde c^2 - 3\cos 2x_1^*}$")
    return fig
