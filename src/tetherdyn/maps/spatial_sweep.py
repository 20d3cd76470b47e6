"""Sweeps of the 3-D retrieval map over R, omega0 and the out-of-plane start phi0, and the
3-D theta0-c~ map (one phi0): the 3-D model on the shared map engine.

A 3-D sweep is a :class:`~tetherdyn.maps.spec.SweepSpec` whose base is a
:class:`~tetherdyn.maps.spec.SpatialSpec`
(:func:`~tetherdyn.maps.spatial_inputs.make_sweep3d`): a scalar R, omega0 or phi0 is
an attr and an array is a dimension, dims
("ratio", "omega0", "phi0", "c", "theta0") with the scalar ones left out; ``phi_rate0``
is a scalar. Everything but the block of cells is the planar map's
(:mod:`tetherdyn.maps.models`): chunks, the local engine's threads or Dask
(``scheduler``/``workers``), the sinks (memory, NetCDF written whole, Zarr streamed chunk
by chunk with a checksummed record per chunk, ``resume``), the output checks and locks.

- A slice in the plane (phi0 = 0 with phi_rate0 = 0) is computed by the planar model, so it
  *equals* the planar sweep's slice, value for value (in the plane the 3-D verdict is the
  planar one: E >= 3/2 always spins, so such a slice has no state 3; phi_end = 0);
- every other slice by the 3-D model's block
  (:func:`tetherdyn.maps.spatial_engine.compute_block`: the fast pass on the sphere, the
  accuracy pass, state 3 = undetermined after the hold).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np

from tetherdyn.core import limits

from .schema import SPATIAL_SCHEMA, STATE_MEANINGS_3D
from .spatial_inputs import COUNTS, ProgressFn, check_threads, make_sweep3d, parse_angles
from .spec import DEFAULT_MARGIN, DEFAULT_STEP


def sweep(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, *, phi0: Any = 0.0,  # noqa: PLR0913 (documented entry point; options keyword-only)
          phi_rate0: float = 0.0, law: str = "exponential", criterion: str = "energy",
          hold: float | None = None, step: float = DEFAULT_STEP,
          margin: float = DEFAULT_MARGIN, stop_ramp: float = 0.0,
          chunks: tuple[int, int] | None = None, threads: int | None = None,
          scheduler: str | None = None, workers: int | None = None,
          out: str | os.PathLike[str] | None = None, resume: bool = False,
          force: bool = False, progress: ProgressFn | None = None,
          max_steps: float | None = limits.MAP_MAX_STEPS,
          notify: Callable[[str], None] | None = None,
          notes: Callable[[str], None] | None = None) -> Any:
    """Sweep theta0 x c~ x R x omega0 x phi0 with the 3-D dumbbell; an ``xarray.Dataset``.

    Slices in the plane (phi0 = 0, phi_rate0 = 0) equal the planar sweep's
    (:func:`tetherdyn.maps.api.sweep`), the others the 3-D model's (module docstring).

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
    criterion
        "energy" (E3, and the passage in the hold) or "sign-change" (the note's: oscillating
        when theta' changes sign during the hold; every cell held, in and out of the plane).
    hold
        Hold after the reel-in of the 3-D cells (nondimensional; default
        :data:`tetherdyn.maps.spatial_inputs.DEFAULT_HOLD`, 20 pi), ended at the first passage;
        with the sign-change criterion the planar one's (default 40), ended at a turn.
    step, margin
        Fast-pass step and the band around E3 = 3/2 whose cells are refined.
    chunks
        Storage chunk (rows, cols): the unit of resume and of a Dask task (default
        :func:`tetherdyn.maps.inputs.default_chunks`).
    threads
        Local threads (None: all cores).
    scheduler, workers
        Run on Dask: the scheduler at ``tcp://HOST:PORT``, or a LocalCluster of ``workers``
        processes (the same values as the local engine's).
    out
        None (in memory), a .nc file (computed in memory, written at the end) or a .zarr
        store (streamed chunk by chunk; ``resume`` continues an interrupted one, every
        chunk marked done checked against its checksum); checked after the inputs and
        before any work (:func:`tetherdyn.maps.outputs.check_target`) and locked while
        written (:func:`tetherdyn.maps.outputs.claim`).
    resume, force
        Continue an interrupted .zarr store / replace an existing output.
    progress
        Called as ``progress(done, total)`` in chunks.
    max_steps
        Cap on the estimated work (:func:`make_sweep3d`; None: no cap).
    notify
        Called with one line before the 3-D kernels' first call in a process (a compile
        or cache load of seconds; :func:`tetherdyn.maps.spatial_engine.load_kernels`).
    notes
        Receives the output's one-line notes (a stale lock taken over, a killed run's
        leftovers removed, chunks recomputed on resume); default ``notify`` if given,
        else :func:`warnings.warn`.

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
    from . import api
    from .inputs import memory_cells
    from .outputs import check_target, open_map

    threads = check_threads(threads)
    if out is None and (resume or force):
        raise ValueError("resume and force need an output (out)")
    # the inputs first: a bad one never touches ``out`` (no lock, clean-up or temporary)
    sw = make_sweep3d(theta0, c, ratio, omega0, phi0, phi_rate0=phi_rate0, law=law,
                      criterion=criterion, hold=hold, step=step, margin=margin, stop_ramp=stop_ramp,
                      chunks=chunks, max_steps=max_steps,
                      max_cells=memory_cells(SPATIAL_SCHEMA.bytes_per_cell) if out is None
                      else None)  # a file's room: check_target's
    api.check_engine(threads, scheduler, workers)
    if out is not None:  # then the output and the room it needs, before any work
        check_target(out, sw, resume=resume, force=force)
    if not all(sw.spec(lead).in_plane for lead in np.ndindex(*sw.lead_shape)):
        from .spatial_engine import load_kernels

        load_kernels(notify)
    if out is None:
        with api.client_of(scheduler, workers) as client:
            return api.compute_in_memory(sw, threads=threads, client=client,
                                         progress=progress)
    result = api.run_store(sw, out, resume=resume, force=force, threads=threads,
                           scheduler=scheduler, workers=workers, progress=progress,
                           notify=notes or notify)
    ds = open_map(out)
    if "recomputed_chunks" in result:  # this run's, not the file's
        ds.attrs["recomputed_chunks"] = result["recomputed_chunks"]
    return ds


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
            **{k: ds.attrs[k] for k in ("seconds", *COUNTS, "hold") if k in ds.attrs},
            "planar_slices": int(ds.attrs.get("planar_slices", planar_slices(ds))),
            "shape": [int(x) for x in state.shape], "dims": list(ds["state"].dims)}


def planar_slices(ds: Any) -> int:
    """How many slices of a 3-D sweep lie in the plane (phi0 = 0, phi_rate0 = 0), computed
    by the planar model.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import planar_slices, sweep
    >>> planar_slices(sweep([0.2, 1.2], [0.3], [5.0, 10.0], phi0=[0.0, 0.05]))
    2
    """
    if float(ds.attrs.get("phi_rate0", 0.0)) != 0.0:
        return 0
    phis = ds["phi0"].values if "phi0" in ds.dims else np.array([ds.attrs["phi0"]])
    lead = [d for d in ds["state"].dims if d not in ("phi0", "c", "theta0")]
    return int(np.sum(phis == 0.0)) * int(np.prod([ds.sizes[d] for d in lead]))


def run_cli(phi0_text: str, theta0: Any, c: Any, ratio: Any, omega0: Any, *, law: str,  # noqa: PLR0913 (documented entry point; options keyword-only)
            criterion: str, hold: float | None, stop_ramp: float, max_steps: float | None,
            out: str, resume: bool, force: bool, chunks: Any, threads: int | None,
            scheduler: str | None, workers: int | None, progress: ProgressFn | None,
            notify: Callable[[str], None] | None = None,
            notes: Callable[[str], None] | None = None) -> dict[str, Any]:
    """``tetherdyn sweep --phi0 ...``: refuse what the 3-D model does not take (its
    :class:`~tetherdyn.maps.schema.Capabilities`), run it, and return its :func:`summary`.

    Parameters
    ----------
    phi0_text
        The ``--phi0`` values (:func:`parse_angles`).
    theta0, c, ratio, omega0, law, hold, stop_ramp, max_steps, out, resume, force, chunks
        As :func:`sweep`.
    threads, scheduler, workers
        As :func:`sweep`.
    criterion
        The planar sweep's option: the 3-D model takes "energy" only.
    progress
        Progress in chunks.
    notify, notes
        The line before the 3-D kernels' first call, and the output's notes
        (:func:`sweep`).

    Returns
    -------
    dict
        :func:`summary`, with ``recomputed_chunks`` for a .zarr store.

    Raises
    ------
    ValueError
        For an option the 3-D model does not take, or bad input.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import run_cli
    >>> run_cli("0.1", [0.1], [0.3], 10.0, 0.0, law="exponential", criterion="turns",
    ...         hold=None, stop_ramp=0.0, max_steps=None, out="s.nc", resume=False,
    ...         force=False, chunks=None, threads=None, scheduler=None, workers=None,
    ...         progress=None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: a 3-D sweep (--phi0) does not take --criterion turns (...)
    """
    refuse_options("a 3-D sweep (--phi0)", criterion=criterion)
    phi0 = parse_angles("--phi0", phi0_text)
    ds = sweep(theta0, c, ratio, omega0, phi0=phi0, law=law, criterion=criterion, hold=hold,
               stop_ramp=stop_ramp,
               chunks=chunks, threads=threads, scheduler=scheduler, workers=workers,
               out=out, resume=resume, force=force, progress=progress, max_steps=max_steps,
               notify=notify, notes=notes)
    return with_recomputed(summary(ds, out), ds)


def refuse_options(what: str, *, criterion: str = "energy", **given: bool) -> None:
    """Refuse the command-line options the 3-D model does not take, by its declared
    :class:`~tetherdyn.maps.schema.Capabilities` (no list written here).

    Parameters
    ----------
    what
        The map, for the message (``"a 3-D map (--phi0/--phi-rate0)"``).
    criterion
        The ``--criterion`` given.
    **given
        Further options by flag name without dashes (``resume=True``) -> whether given.

    Raises
    ------
    ValueError
        Naming every option refused and the criteria the model takes.

    Examples
    --------
    >>> refuse_options("a 3-D map", criterion="energy", resume=True)
    """
    from .models import MODELS

    caps = MODELS["spatial"].capabilities
    options = {f"--criterion {criterion}": True,
               **{f"--{k.replace('_', '-')}": on for k, on in given.items()}}
    refused = caps.refused(options)
    if refused:
        raise ValueError(f"{what} does not take {', '.join(refused)} (the 3-D model "
                         f"classifies by criterion {' or '.join(caps.criteria)})")


def with_recomputed(result: dict[str, Any], ds: Any) -> dict[str, Any]:
    """A summary with the store's ``recomputed_chunks`` (chunks that failed their checksum
    on resume) where ``ds`` says so."""
    if "recomputed_chunks" in ds.attrs:
        result["recomputed_chunks"] = int(ds.attrs["recomputed_chunks"])
    return result


#: The 3-D sweep under the name the package exports (``tetherdyn.maps.sweep3d``).
sweep3d = sweep
