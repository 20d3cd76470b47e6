"""The 3-D sweep's slices: each computed whole by an existing engine, and the Dataset.

A slice in the plane (phi0 = 0 with phi_rate0 = 0) is the planar sweep's, every other one the
3-D map's (:mod:`tetherdyn.maps.spatial_sweep`, module docstring); :func:`compute_in_memory`
gathers them into the ``xarray.Dataset`` with the planar sweep's coordinates and CF attrs.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .schema import COMMENT_3D, CRITERION_3D, FAST_INTEGRATOR_3D, VARIABLES, source_3d
from .schema import coords as _planar_coords
from .schema import global_attrs as dataset_attrs
from .spatial_engine import numba_threads
from .spatial_sweep_spec import (
    COUNTS,
    DTYPE_3D,
    FILL_3D,
    PHI0_ATTRS,
    PHI0_DEG_ATTRS,
    VAR_ATTRS_3D,
    VARIABLES_3D,
    ProgressFn,
    Sweep3D,
)


def compute_slice(sw: Sweep3D, ratio: float, omega0: float, phi0: float, *,
                  threads: int | None = None) -> dict[str, Any]:
    """One slice of a 3-D sweep: its (c, theta0) arrays of :data:`VARIABLES_3D` and counts.

    Parameters
    ----------
    sw
        The validated sweep (:func:`make_sweep3d`).
    ratio, omega0, phi0
        The slice's R, omega0 and phi0 (rad).
    threads
        Local threads (None: all cores).

    Returns
    -------
    dict
        Arrays energy, state, amplitude, tumbled, uncertain, phi_end and the counts of
        :data:`COUNTS`: by the planar engine in the plane, by the 3-D map engine otherwise
        (module docstring).

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep_slices import compute_slice
    >>> from tetherdyn.maps.spatial_sweep_spec import make_sweep3d
    >>> sw = make_sweep3d([0.2, 1.2], [0.3], 10.0, phi0=0.05)
    >>> compute_slice(sw, 10.0, 0.0, 0.05)["state"].tolist()
    [[0, 2]]
    """
    b = sw.planar.base
    kw = {"law": b.law, "step": b.step, "margin": b.margin, "stop_ramp": b.stop_ramp}
    if sw.in_plane(phi0):
        from .api import sweep as planar_sweep

        ds = planar_sweep(b.theta0, b.c, ratio, omega0, threads=threads, max_steps=None, **kw)
        out = {k: ds[k].values for k in VARIABLES}
        out["phi_end"] = np.zeros(b.shape)
        out.update({k: int(ds.attrs[k]) for k in COUNTS})
        return out
    from .spatial import spatial_map

    with numba_threads(threads):
        ds = spatial_map(b.theta0, b.c, ratio, phi0, sw.phi_rate0, omega0, hold=sw.hold,
                         max_steps=None, **kw)  # the sweep's work is checked whole
    out = {k: ds[k].values for k in VARIABLES_3D}
    out.update({k: int(ds.attrs[k]) for k in COUNTS})
    return out


def sweep_coords(sw: Sweep3D) -> dict[str, Any]:
    """The planar sweep's coordinates with phi0 (rad, and phi0_deg) before the map's."""
    planar = _planar_coords(sw.planar)
    out = {k: v for k, v in planar.items() if k in ("ratio", "omega0")}
    if sw.phi_dim:
        out["phi0"] = ("phi0", sw.phis, PHI0_ATTRS)
        out["phi0_deg"] = ("phi0", np.degrees(sw.phis), PHI0_DEG_ATTRS)
    out.update({k: v for k, v in planar.items() if k not in out})
    return out


def sweep_attrs(sw: Sweep3D, counts: dict[str, int], seconds: float,
           undetermined: float) -> dict[str, Any]:
    """The planar sweep's CF global attributes, for the 3-D model."""
    attrs = dataset_attrs(sw.planar, counts, seconds)
    has_lead = bool(sw.lead_dims)
    attrs.update({
        "title": "tetherdyn theta0-c~ retrieval map" + (" sweep" if has_lead else "")
                 + " (3-D dumbbell)",
        "source": f"{attrs['source'].split(':')[0]}: "
                  + source_3d(sw.planar.base.law, "3-D map engine (slices in the plane by "
                              "the planar engine)"),
        "comment": COMMENT_3D,
        "fast_integrator": FAST_INTEGRATOR_3D,
        "model": "3-D dumbbell (unit vector); slices in the plane by the planar engine",
        "criterion": CRITERION_3D,
        "hold": sw.hold, "phi_rate0": sw.phi_rate0,
        "planar_slices": int(sum(sw.in_plane(float(p)) for p in sw.phis)
                             * math.prod(sw.planar.lead_shape)),
        "undetermined_fraction": undetermined,
    })
    if not sw.phi_dim:
        attrs["phi0"] = float(sw.phis[0])
    return attrs


def sweep_dataset(sw: Sweep3D, arrays: dict[str, Any], attrs: dict[str, Any]) -> Any:
    import xarray as xr

    data = {k: (sw.dims, arrays[k], VAR_ATTRS_3D[k]) for k in VARIABLES_3D}
    return xr.Dataset(data, coords=sweep_coords(sw), attrs=attrs)


def compute_in_memory(sw: Sweep3D, *, threads: int | None = None,
                      progress: ProgressFn | None = None) -> Any:
    """Compute every slice into memory and return the ``xarray.Dataset``.

    Parameters
    ----------
    sw
        The validated sweep.
    threads
        Local threads (None: all cores).
    progress
        Called as ``progress(done, total)`` in slices, before the first and after each.

    Returns
    -------
    xarray.Dataset
        As :func:`sweep`.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep_slices import compute_in_memory
    >>> from tetherdyn.maps.spatial_sweep_spec import make_sweep3d
    >>> ds = compute_in_memory(make_sweep3d([0.2, 1.2], [0.3], 10.0, phi0=[0.0, 0.05]))
    >>> ds.state.values.tolist()
    [[[0, 2]], [[0, 2]]]
    """
    t0 = time.perf_counter()
    arrays = {k: np.full(sw.shape, FILL_3D[k], DTYPE_3D[k]) for k in VARIABLES_3D}
    counts = dict.fromkeys(COUNTS, 0)
    total = math.prod(sw.lead_shape)
    if progress:
        progress(0, total)
    for done, (lead, r, w, phi) in enumerate(sw.slices(), start=1):
        s = compute_slice(sw, r, w, phi, threads=threads)
        for k in VARIABLES_3D:
            arrays[k][lead] = s[k]
        for k in COUNTS:
            counts[k] += s[k]
        if progress:
            progress(done, total)
    undetermined = float(np.mean(arrays["state"] == 3))
    attrs = sweep_attrs(sw, counts, time.perf_counter() - t0, undetermined)
    return sweep_dataset(sw, arrays, attrs)


