"""The planar dumbbell in the orbital frame (the note's Fig. 1), drawn by code."""

from __future__ import annotations

import math
from typing import Any

from ._style import OKABE_ITO, axes, plot_doc


@plot_doc()
def plot_model(theta: float = 0.5, ax: Any = None) -> Any:
    """Earth direction, local vertical, orbital motion, the two end masses, L and theta.

    Parameters
    ----------
    theta : float
        The tether's angle from the local vertical drawn, rad.
    %(ax)s

    %(returns)s

    Examples
    --------
    >>> from tetherdyn.plots.model import plot_model
    >>> plot_model(0.5).axes[0].get_title()
    'Planar dumbbell in the orbital frame'
    """
    from matplotlib.patches import Arc, Circle, FancyArrowPatch, Wedge

    ax = axes(ax, height=3.2)
    R = 6.0  # drawing radius of the orbit, Earth centre at (0, -R)
    earth_r = 4.2
    ax.add_patch(Wedge((0, -R), earth_r, 50, 130, fc=OKABE_ITO["sky"], ec="k", lw=0.6,
                       alpha=0.6))
    ax.text(0, -R + earth_r - 0.55, "Earth", ha="center", fontsize=8)
    ax.add_patch(Arc((0, -R), 2 * R, 2 * R, theta1=62, theta2=118, color="0.4", lw=0.8,
                     ls="--"))
    ax.text(-2.9, -0.55, "orbit", fontsize=7, color="0.3")
    # orbital motion (toward -x here: theta is positive toward the orbital motion)
    a0, a1 = math.radians(98), math.radians(112)
    ax.add_patch(FancyArrowPatch((R * math.cos(a0), -R + R * math.sin(a0)),
                                 (R * math.cos(a1), -R + R * math.sin(a1)),
                                 connectionstyle="arc3,rad=0.08", arrowstyle="-|>",
                                 mutation_scale=9, color=OKABE_ITO["vermillion"], lw=1.0))
    ax.text(-1.75, 0.25, r"orbital motion, $\Omega$", color=OKABE_ITO["vermillion"],
            fontsize=7, ha="center")
    # local vertical through the centre of mass
    ax.plot([0, 0], [-1.4, 2.6], color="0.3", ls="-.", lw=0.8)
    ax.text(0.08, 2.45, "local vertical", fontsize=7, color="0.3")
    ax.add_patch(FancyArrowPatch((0.9, -0.3), (0.9, -1.3), arrowstyle="-|>",
                                 mutation_scale=9, color="k", lw=0.8))
    ax.text(1.0, -1.0, "toward Earth", fontsize=7)
    # the dumbbell: tether from m_b (below) to m_a (above), theta from the vertical,
    # positive toward the orbital motion (-x)
    half = 1.9
    dx, dy = -math.sin(theta) * half, math.cos(theta) * half
    ax.plot([-dx, dx], [-dy, dy], color="k", lw=1.4)
    ax.add_patch(Circle((dx, dy), 0.22, fc=OKABE_ITO["blue"], ec="k", lw=0.6, zorder=3))
    ax.add_patch(Circle((-dx, -dy), 0.15, fc=OKABE_ITO["orange"], ec="k", lw=0.6, zorder=3))
    ax.text(dx - 0.3, dy + 0.15, r"$m_a$", fontsize=9, ha="right")
    ax.text(-dx + 0.3, -dy - 0.1, r"$m_b$", fontsize=9, ha="left")
    ax.plot(0, 0, "k+", ms=7)
    ax.text(0.12, -0.35, "CM", fontsize=7)
    # L along the tether
    ox, oy = math.cos(theta) * 0.35, math.sin(theta) * 0.35
    ax.annotate("", xy=(dx + ox, dy + oy), xytext=(-dx + ox, -dy + oy),
                arrowprops={"arrowstyle": "<->", "lw": 0.7, "color": OKABE_ITO["green"]})
    ax.text(ox * 2.6 + 0.05, oy * 2.6 - 0.2, r"$L$", color=OKABE_ITO["green"], fontsize=10)
    # theta arc
    ax.add_patch(Arc((0, 0), 2.2, 2.2, theta1=90, theta2=90 + math.degrees(theta),
                     color=OKABE_ITO["purple"], lw=1.0))
    mid = math.radians(90 + math.degrees(theta) / 2)
    ax.text(1.35 * math.cos(mid), 1.35 * math.sin(mid), r"$\theta$",
            color=OKABE_ITO["purple"], fontsize=10, ha="center", va="center")
    ax.set_xlim(-3.4, 3.0)
    ax.set_ylim(-2.4, 2.9)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("Planar dumbbell in the orbital frame")
    return ax.figure
