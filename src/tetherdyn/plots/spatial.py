"""Out of the orbital plane: the amplification of a small out-of-plane start."""

from __future__ import annotations

from typing import Any

from ._style import (
    CYCLE,
    OKABE_ITO,
    WIDE,
    angle_axis,
    axes,
    cell_extent,
    legend,
    plot_doc,
    point_handle,
    state_patches,
)


@plot_doc()
def plot_amplification(amp: Any, ax: Any = None) -> Any:
    """Out-of-plane amplitude after the reel-in over phi0 against R, one line per c~,
    with the linearisation's envelope growth R (dashed).

    Parameters
    ----------
    amp : Amplification
        What :func:`tetherdyn.dynamics.amplification.amplification` computed (phi0 rad; the
        factor is the amplitude over phi0, dimensionless).
    %(ax)s

    %(returns)s

    Examples
    --------
    A hand-made result with the linear growth R (the real one takes seconds):

    >>> import math
    >>> import numpy as np
    >>> from tetherdyn.dynamics.amplification import Amplification
    >>> from tetherdyn.plots.spatial import plot_amplification
    >>> ratio = np.array([2.0, 5.0, 10.0])
    >>> amp = Amplification(c=np.array([0.3]), ratio=ratio, phi0=math.radians(1.0),
    ...                     hold=math.pi, factor=ratio[None, :],
    ...                     state=np.full((1, 3), "oscillating"), linear=ratio[None, :])
    >>> plot_amplification(amp).axes[0].get_xscale()
    'log'
    """
    ax = axes(ax, width=WIDE)
    for i, c in enumerate(amp.c):
        ax.plot(amp.ratio, amp.factor[i], marker="o", ms=3, color=CYCLE[i % len(CYCLE)],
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
    ax.set_title(rf"Out-of-plane growth from $\varphi_0$ = {amp.phi0:.4g} rad"
                 " at the lower equilibrium")
    legend(ax)
    return ax.figure


@plot_doc()
def plot_phi_map(ds: Any, theta_start: float | None = None, ax: Any = None) -> Any:
    """Draw a theta0-phi0 map: oscillating cells black, spinning white, undetermined grey.

    Parameters
    ----------
    ds : xarray.Dataset
        A map of :func:`tetherdyn.maps.spatial.phi_map` (angles in rad).
    theta_start : float, optional
        If given (rad), the recommended start (theta0, phi0) = (x1*, 0) is marked.
    %(ax)s

    %(returns)s

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial import phi_map
    >>> from tetherdyn.plots.spatial import plot_phi_map
    >>> fig = plot_phi_map(phi_map(np.linspace(0, 0.4, 5), [0.0, 0.02], 0.3, 10.0), 0.2058)
    >>> fig.axes[0].get_xlabel().endswith("(rad)"), len(fig.axes[0].images)
    (True, 1)
    """
    import numpy as np
    from matplotlib.colors import ListedColormap

    ax = axes(ax, width=WIDE, height=3.0)
    th, ph = ds["theta0"].values, ds["phi0"].values
    ext = cell_extent(th, ph)
    code = np.choose(ds["state"].values.astype(int), [0, 1, 1, 2])
    ax.imshow(code, origin="lower", extent=ext, aspect="auto", interpolation="nearest",
              cmap=ListedColormap(["black", "white", "0.6"]), vmin=0, vmax=2)
    handles = state_patches(undetermined=True)
    if theta_start is not None:
        ax.plot([theta_start], [ph[0]], marker="*", ms=9, ls="none",
                color=OKABE_ITO["orange"], mec="black", mew=0.6, clip_on=False)
        handles.append(point_handle({"marker": "*", "color": OKABE_ITO["orange"]},
                                    "recommended start (lower equilibrium)", ms=9))
    ax.set_xlim(ext[:2])
    ax.set_ylim(ext[2:])
    ax.set_xlabel(r"initial in-plane angle $\theta_0$ (rad)")
    ax.set_ylabel(r"initial out-of-plane angle $\varphi_0$ (rad)")
    angle_axis(ax.xaxis)
    angle_axis(ax.yaxis)
    osc = float(np.mean(ds["state"].values == 0))
    ax.set_title(rf"$\tilde c$ = {ds.attrs['c']:g}, $R$ = {ds.attrs['ratio']:g}: "
                 f"{100 * osc:.1f} % oscillate")
    legend(ax, handles)
    return ax.figure
