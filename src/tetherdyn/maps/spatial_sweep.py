"""Sweeps of the 3-D retrieval map over R, omega0 and the out-of-plane start phi0.

A 3-D sweep is a set of theta0-c~ maps that share the (c~, theta0) grid and every setting,
one per (R, omega0, phi0) triple. As in the planar sweep (:func:`tetherdyn.maps.engines.sweep`)
a scalar R, omega0 or phi0 is an attr and an array is a dimension: the result has dims
("ratio", "omega0", "phi0", "c", "theta0") with the scalar ones left out. ``phi_rate0``
(the start d phi / d tau of every cell) is a scalar.

Each slice is computed by an existing engine, whole, one after the other:

- a slice in the plane (phi0 = 0 with phi_rate0 = 0) by the planar sweep's engine
  (:func:`tetherdyn.maps.engines.sweep` at that R and omega0), so it *equals* the planar
  sweep's slice, value for value (in the plane the 3-D verdict is the planar one: E >= 3/2
  always spins, so such a slice has no state 3);
- every other slice by the 3-D map engine (:func:`tetherdyn.maps.spatial.spatial_map` at
  that R, omega0 and phi0: the fast pass on the sphere, the accuracy pass, state 3 =
  undetermined after the hold), so it equals that map.

Engines: **local only**. The planar slices run on the planar engine's thread pool, the 3-D
slices on numba's parallel threads (both ``threads``, default all cores); the Dask engine
of the planar sweep is not offered (the 3-D engine has no chunked task form yet).

Output: in memory, a NetCDF file (.nc, computed in memory and written atomically at the
end) or a Zarr store (.zarr) written slice by slice: each finished slice is written into
the store, then its record (done flag and counts, in the store's ``tetherdyn`` group) is
written, so an interrupted run keeps every finished slice, and ``resume=True`` (same
parameters) computes only the slices not yet done. ``xarray.open_zarr`` shows the finished
slices of an incomplete store (the others hold the fill values: NaN, state -1);
``attrs["complete"]`` becomes True when the last slice is in.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from tetherdyn.core import limits

from .spatial_inputs import STATE_MEANINGS_3D, check_threads
from .spatial_sweep_slices import compute_in_memory
from .spatial_sweep_spec import COUNTS, ProgressFn, make_sweep3d, parse_angles
from .spatial_sweep_store import open_book, write_zarr
from .spec import DEFAULT_MARGIN, DEFAULT_STEP


def sweep(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, *, phi0: Any = 0.0,
          phi_rate0: float = 0.0, law: str = "exponential", hold: float | None = None,
          step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN, stop_ramp: float = 0.0,
          threads: int | None = None, out: str | os.PathLike[str] | None = None,
          resume: bool = False, force: bool = False, progress: ProgressFn | None = None,
          max_steps: float | None = limits.MAP_MAX_STEPS,
          notify: Callable[[str], None] | None = None,
          notes: Callable[[str], None] | None = None) -> Any:
    """Sweep theta0 x c~ x R x omega0 x phi0 with the 3-D dumbbell; an ``xarray.Dataset``.

    Engines: local only (threads; module docstring). Slices in the plane (phi0 = 0,
    phi_rate0 = 0) equal the planar sweep's (:func:`tetherdyn.maps.engines.sweep`), the
    others the 3-D map's (:func:`tetherdyn.maps.spatial.spatial_map`) at their phi0.

    Parameters
    ----------
    theta0, c
        Initial in-plane angles (rad) and reel rates c~ (one sign, that of ln R; none 0),
        1-D.
    ratio, omega0, phi0
        R = L_i / L_f (!= 1), the initial rate d theta / d tau and the out-of-plane start
        (rad, in [-pi/2, pi/2]): each a scalar (an attr) or a 1-D array of distinct values
        (a dimension).
    phi_rate0
        Initial d phi / d tau of every cell.
    law, stop_ramp
        Length law ("exponential" or "uniform") and smooth-stop duration (nondimensional).
    hold
        Hold after the reel-in of the 3-D cells (nondimensional; default
        :data:`tetherdyn.maps.spatial.DEFAULT_HOLD`, 20 pi), ended at the first passage.
    step, margin
        Fast-pass step and the band around E3 = 3/2 whose cells are refined.
    threads
        Local threads (None: all cores).
    out
        None (in memory), a .nc file (written at the end) or a .zarr store (written slice
        by slice; ``resume`` continues an interrupted one); checked after the inputs and
        before any work, with the memory it needs (a .zarr store: one slice) and, for .nc,
        the free space (:func:`tetherdyn.maps.outputs.check_room`), and locked while
        written (:func:`tetherdyn.maps.outputs.claim`).
    resume, force
        Continue an interrupted .zarr store / replace an existing output.
    progress
        Called as ``progress(done, total)`` in slices.
    max_steps
        Cap on the estimated work (:func:`make_sweep3d`; None: no cap).
    notify
        Called with one line before the 3-D kernels' first call in a process (a compile
        or cache load of seconds, before the first slice;
        :func:`tetherdyn.maps.spatial_engine.load_kernels`).
    notes
        Receives the output's one-line notes (a stale lock taken over, a killed run's
        leftovers removed); default ``notify`` if given, else :func:`warnings.warn`.

    Returns
    -------
    xarray.Dataset
        Dims ("ratio", "omega0", "phi0", "c", "theta0"), the scalar ones left out;
        variables energy (E3), state (int8: 0 oscillating, 1/2 spinning prograde /
        retrograde, 3 undetermined), amplitude (rad), tumbled, uncertain, phi_end (rad);
        coordinates with CF attrs (phi0 in rad and phi0_deg in degrees); the planar
        sweep's CF global attrs, the 3-D parameters and the counts.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial_sweep import sweep
    >>> ds = sweep([-1.0, 0.2, 1.2], [0.3, 0.5], [5.0, 10.0], phi0=np.radians([0, 40]))
    >>> dict(ds.sizes)
    {'ratio': 2, 'phi0': 2, 'c': 2, 'theta0': 3}
    >>> ds.phi0_deg.values.tolist(), ds.state.sel(ratio=10.0).values.tolist()
    ([0.0, 40.0], [[[1, 0, 2], [1, 1, 2]], [[1, 1, 2], [1, 1, 2]]])
    """
    threads = check_threads(threads)
    is_zarr = out is not None and str(out).lower().endswith(".zarr")
    if out is None and (resume or force):
        raise ValueError("resume and force need an output (out)")
    from .inputs import memory_cells
    from .outputs import check_out, check_room, claim, grid_bytes
    from .spatial import BYTES_PER_CELL_3D, STORED_BYTES_PER_CELL_3D

    # the inputs first: a bad one never touches ``out`` (no lock, clean-up or temporary)
    sw = make_sweep3d(theta0, c, ratio, omega0, phi0, phi_rate0=phi_rate0, law=law,
                      hold=hold, step=step, margin=margin, stop_ramp=stop_ramp,
                      max_cells=memory_cells(BYTES_PER_CELL_3D) if out is None else None,
                      max_steps=max_steps)
    if out is not None:  # then the output and the room it needs, before any work
        p = check_out(out, resume=resume, force=force)
        if is_zarr and resume and p.exists():
            open_book(p, sw)  # other parameters: refused before the lock and its clean-up
        if is_zarr:  # written slice by slice (resumable): one slice in memory at a time
            check_room(p, math.prod(sw.planar.base.shape), None,
                       what="slice of the 3-D sweep", bytes_per_cell=BYTES_PER_CELL_3D,
                       remedy="use a smaller (c, theta0) grid")
        else:
            check_room(p, math.prod(sw.shape), grid_bytes(sw.shape, STORED_BYTES_PER_CELL_3D),
                       what="NetCDF 3-D sweep", bytes_per_cell=BYTES_PER_CELL_3D,
                       remedy="write it to a .zarr store, which is written slice by slice")
    if not all(sw.in_plane(float(x)) for x in sw.phis):
        from .spatial_engine import load_kernels

        load_kernels(notify)
    if out is None:
        return compute_in_memory(sw, threads=threads, progress=progress)
    import xarray as xr

    from tetherdyn.files import atomic as io

    with claim(out, resume=resume, force=force, notify=notes or notify) as p:
        if not is_zarr:
            io.write_netcdf(compute_in_memory(sw, threads=threads, progress=progress), p)
            with xr.open_dataset(p, engine=io.NETCDF_ENGINE) as ds:
                return ds.load()
        write_zarr(sw, p, resume=resume, threads=threads, progress=progress,
                   notify=notes or notify or (lambda m: warnings.warn(m, stacklevel=2)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with xr.open_zarr(p, consolidated=True) as ds:
            return ds.load()


def summary(ds: Any, out: str) -> dict[str, Any]:
    """The figures of a 3-D sweep a user wants first, for the CLI.

    Parameters
    ----------
    ds
        A 3-D sweep (:func:`sweep`).
    out
        Where it was written.

    Returns
    -------
    dict
        out, cells, the share of each state, the counts and seconds, shape and dims.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import summary, sweep
    >>> s = summary(sweep([0.2, 1.2], [0.3], 10.0, phi0=[0.0, 0.05]), "s.nc")
    >>> s["cells"], s["oscillating_fraction"], s["dims"]
    (4, 0.5, ['phi0', 'c', 'theta0'])
    """
    state = ds["state"].values
    cells = int(state.size)
    return {"out": str(out), "cells": cells,
            **{f"{name}_fraction": float(np.sum(state == k)) / cells
               for k, name in enumerate(STATE_MEANINGS_3D.split())},
            "uncertain": int(ds["uncertain"].values.sum()),
            **{k: ds.attrs[k] for k in ("seconds", *COUNTS, "hold", "planar_slices",
                                        "recomputed_chunks") if k in ds.attrs},
            "shape": [int(x) for x in state.shape], "dims": list(ds["state"].dims)}




def run_cli(phi0_text: str, theta0: Any, c: Any, ratio: Any, omega0: Any, *, law: str,
            criterion: str, hold: float | None, stop_ramp: float, max_steps: float | None,
            out: str, resume: bool, force: bool, chunks: Any, threads: int | None,
            scheduler: str | None, workers: int | None, progress: ProgressFn | None,
            notify: Callable[[str], None] | None = None,
            notes: Callable[[str], None] | None = None) -> dict[str, Any]:
    """``tetherdyn sweep --phi0 ...``: refuse what the 3-D sweep does not take, run it,
    and return its :func:`summary`.

    Parameters
    ----------
    phi0_text
        The ``--phi0`` values (:func:`parse_angles`).
    theta0, c, ratio, omega0, law, hold, stop_ramp, max_steps, out, resume, force, threads
        As :func:`sweep`.
    criterion, chunks, scheduler, workers
        The planar sweep's options: only their defaults are accepted.
    progress
        Per-slice progress.
    notify, notes
        The line before the 3-D kernels' first call, and the output's notes
        (:func:`sweep`).

    Returns
    -------
    dict
        :func:`summary`.

    Raises
    ------
    ValueError
        For an option the 3-D sweep does not take, or bad input.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import run_cli
    >>> run_cli("0.1", [0.1], [0.3], 10.0, 0.0, law="exponential", criterion="energy",
    ...         hold=None, stop_ramp=0.0, max_steps=None, out="s.nc", resume=False,
    ...         force=False, chunks=None, threads=None, scheduler="tcp://h:1", workers=None,
    ...         progress=None)
    Traceback (most recent call last):
    ...
    ValueError: a 3-D sweep (--phi0) does not take --scheduler (it runs on local threads only)
    """
    unsupported = [name for name, on in (
        ("--criterion sign-change", criterion != "energy"),
        ("--scheduler", scheduler is not None), ("--workers", workers is not None),
        ("--chunks (one chunk per slice)", chunks is not None)) if on]
    if unsupported:
        raise ValueError(f"a 3-D sweep (--phi0) does not take {', '.join(unsupported)} (it "
                         "runs on local threads only)")
    phi0 = parse_angles("--phi0", phi0_text)
    ds = sweep(theta0, c, ratio, omega0, phi0=phi0, law=law, hold=hold, stop_ramp=stop_ramp,
               threads=threads, out=out, resume=resume, force=force, progress=progress,
               max_steps=max_steps, notify=notify, notes=notes)
    return summary(ds, out)


#: The 3-D sweep under the name the package exports (``tetherdyn.maps.sweep3d``).
sweep3d = sweep
