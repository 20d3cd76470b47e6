"""Figures of closed-loop retrieval: the stability region of a law in its gains, a
controlled run against the open-loop one, and the oscillating fraction against a gain."""

from __future__ import annotations

from typing import Any

import numpy as np

from tetherdyn.core.control import get_controller, linearise

from ._style import angle_axis, figure, legend, save

#: Grid of the stability-region figure (points per axis).
REGION_POINTS = 61


def region_axes(control: str) -> tuple[str, str, tuple[float, float], tuple[float, float]]:
    """The two gains (or gain and c~) a law's stability region is drawn over, and ranges."""
    if get_controller(control).kind == "rate":
        return "k", "c", (-0.5, 1.5), (0.0, 0.75)
    return "a", "b", (0.0, 10.0), (-1.0, 4.0)


def plot_stability_region(control: str, gains: dict[str, float] | None = None,
                          c: float = 0.0, ax: Any = None) -> Any:
    """The least damping ratio of ``control`` linearised over two of its parameters,
    the unstable part hatched, with the closed-form boundary (a = 3 and b = 0 for a
    tension law, k = c~ for rate damping) and the given gains (at c~ = ``c``) marked."""
    xname, yname, (x0, x1), (y0, y1) = region_axes(control)
    gains = dict(gains or {})
    xs = np.linspace(x0, x1, REGION_POINTS)
    ys = np.linspace(y0, y1, REGION_POINTS)
    zeta = np.empty((ys.size, xs.size))
    for i, yv in enumerate(ys):
        for j, xv in enumerate(xs):
            if yname == "c":
                lin = linearise(control, {**gains, xname: xv}, c=yv)
            else:
                lin = linearise(control, {**gains, xname: xv, yname: yv})
            # (a tension law's region: its other gains, e.g. T~min, as given)
            zeta[i, j] = lin.damping_ratio
    if ax is None:
        fig = figure(4.2, 3.2)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    mesh = ax.pcolormesh(xs, ys, zeta, cmap="viridis", vmin=-1.0, vmax=1.0, shading="auto")
    fig.colorbar(mesh, ax=ax, label=r"least damping ratio $\zeta$")
    ax.contourf(xs, ys, zeta, levels=[-np.inf, 0.0], colors="none", hatches=["//"])
    if yname == "c":
        ax.plot([0.0, 0.75], [0.0, 0.75], "w-", lw=1.2, label=r"$k = \tilde c$ (Hurwitz)")
        ax.set_ylabel(r"reel rate $\tilde c$")
    else:
        ax.axvline(3.0, color="w", lw=1.2, label=r"$a = 3$, $b = 0$ (Routh-Hurwitz)")
        ax.axhline(0.0, color="w", lw=1.2)
        ax.set_ylabel(f"gain ${yname}$")
    if xname in gains and (yname in gains or yname == "c"):
        ax.plot([gains[xname]], [gains.get(yname, c)], "r*", ms=9, label="chosen gains")
    ax.set_xlabel(f"gain ${xname}$")
    ax.set_title(f"{control}: stability (hatched: unstable)")
    legend(ax)
    return fig


def plot_controlled_run(closed: dict[str, np.ndarray], open_loop: Any, title: str,
                        fig: Any = None) -> Any:
    """theta, L~ and T~ against tau: a controlled run's series (from
    :func:`~tetherdyn.maps.control.fly_controlled`) over an open-loop run (a
    :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult`)."""
    if fig is None:
        fig = figure(5.0, 5.6)
    axs = fig.subplots(3, 1, sharex=True)
    t_open = open_loop.tau
    rows = ((closed["theta"], open_loop.theta, r"$\theta$"),
            (closed["length"], open_loop.length, r"$\tilde L = L / L_i$"),
            (closed["tension"], open_loop.tension, r"$\tilde T = T / (\bar m \Omega^2 L_i)$"))
    for ax, (yc, yo, label) in zip(axs, rows, strict=True):
        ax.plot(t_open, yo, color="0.55", lw=1.0, label="open loop")
        ax.plot(closed["tau"], yc, color="C0", lw=1.2, label="closed loop")
        ax.set_ylabel(label)
    if np.ptp(np.concatenate([closed["theta"], open_loop.theta])) <= 2 * np.pi:
        angle_axis(axs[0].yaxis)  # pi/8 ticks; a spinning run is shown in plain rad
    axs[0].set_ylabel(r"$\theta$ (rad)")
    axs[2].axhline(0.0, color="C3", lw=0.7)
    axs[-1].set_xlabel(r"$\tau = \Omega t$ (2$\pi$ = one orbit)")
    axs[0].set_title(title)
    legend(axs[0])
    return fig


def plot_fraction_against_gain(ds: Any, ax: Any = None) -> Any:
    """The oscillating fraction of a theta0-gain map against the gain (a map of
    :func:`~tetherdyn.maps.control.control_map` with ``gain_axis``)."""
    gain = next(d for d in ds["state"].dims if d != "theta0")
    frac = (ds["state"] == 0).mean("theta0")
    if ax is None:
        fig = figure(4.0, 2.8)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    ax.plot(ds[gain].values, 100.0 * frac.values, "o-", ms=3)
    ax.set_xlabel(f"gain ${gain}$")
    ax.set_ylabel("oscillating starts (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{ds.attrs.get('control', '')}, R = {ds.attrs.get('ratio', 0):g}")
    return fig


def save_stability_region(control: str, gains: dict[str, float], c: float, path: Any,
                          fmt: str) -> None:
    """Draw :func:`plot_stability_region` and save it to ``path`` in format ``fmt``."""
    save(plot_stability_region(control, gains, c), path, format=fmt, dpi=200)
