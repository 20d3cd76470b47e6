"""Map and sweep storage: Zarr stores written chunk by chunk (resumable) and NetCDF files.

A Zarr store is created with every variable's shape and chunking and ``complete = False``;
each chunk is written as it finishes (by the local engine's client thread, or by the Dask
worker that computed it), then the client sets its row of ``chunk_stats`` (done flag and
counts). Zarr writes every chunk file atomically, so after Ctrl-C or ``kill -9`` the store
holds whole chunks only, and ``resume=True`` computes just the chunks not marked done. The
result equals that of an uninterrupted run value for value, since every chunk is computed
the same way whatever ran before it. The final attrs (counts, seconds, ``complete = True``)
are written last.

A NetCDF file is computed in memory and written to a temporary file moved into place.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import io
from .maps import VAR_ATTRS, VARIABLES, MapSpec, memory_cells
from .sweeps import (
    COUNTERS,
    DTYPE,
    FILL,
    SweepSpec,
    chunk_counts,
    compute_in_memory,
    coords,
    dataset_attrs,
    put_block,
    run_dask,
    run_local,
)

SUFFIXES = (".zarr", ".nc")
STATS = ("done", *COUNTERS, "cells", "oscillating", "uncertain", "tumbled")


def _json_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(attrs, default=lambda o: o.tolist()))


def as_sweep(spec: MapSpec | SweepSpec) -> SweepSpec:
    """A 2-D map spec as the sweep with scalar R and omega0."""
    if isinstance(spec, SweepSpec):
        return spec
    return SweepSpec(base=spec, ratios=np.array([spec.ratio]), omegas=np.array([spec.omega0]),
                     ratio_dim=False, omega_dim=False)


def check_target(path: str | os.PathLike[str], spec: MapSpec | SweepSpec, *, resume: bool,
                 force: bool) -> Path:
    """Validate the output before any work (suffix, folder, clobber, resume, memory)."""
    sw = as_sweep(spec)
    p = Path(path)
    if resume and force:
        raise ValueError("--resume and --force contradict each other: choose one")
    if resume and p.suffix.lower() != ".zarr":
        raise ValueError(f"only .zarr maps can be resumed; {str(p)!r} is not a .zarr store")
    io.check_output(p, SUFFIXES, force=force or resume)
    if p.suffix.lower() == ".nc" and int(np.prod(sw.shape)) > memory_cells():
        raise ValueError(
            f"a map of {int(np.prod(sw.shape)):.3g} cells does not fit in memory for "
            "NetCDF; write it to a .zarr store, which streams chunk by chunk")
    if resume and p.exists():
        _check_resumable(p, sw)
    return p


def _check_resumable(p: Path, sw: SweepSpec) -> None:
    import zarr

    try:
        group = zarr.open_group(str(p), mode="r")
        attrs = dict(group.attrs)
        stored = {k: group[k][:] for k in ("c", "theta0")}
        stored_params = attrs.get("sweep_params", {})
    except Exception as exc:
        raise ValueError(f"{str(p)!r} is not a tetherdyn map store ({exc})") from None
    wanted = _json_attrs(sw.params())
    diff = [k for k, v in wanted.items() if stored_params.get(k) != v]
    for k, v in (("c", sw.base.c), ("theta0", sw.base.theta0)):
        if stored[k].shape != v.shape or not np.array_equal(stored[k], v):
            diff.append(f"{k} grid")
    if diff:
        raise ValueError(
            f"cannot resume {str(p)!r}: it was made with different {', '.join(diff)}; "
            "use the same options, or --force to start again")


def _create(p: Path, sw: SweepSpec) -> Any:
    import zarr

    if p.exists():
        shutil.rmtree(p)
    group = zarr.open_group(str(p), mode="w")
    for name in VARIABLES:
        arr = group.create_array(name, shape=sw.shape, chunks=sw.chunks,
                                 dtype=np.dtype(DTYPE[name]), fill_value=FILL[name],
                                 dimension_names=sw.dims)
        arr.attrs.update(_json_attrs(VAR_ATTRS[name]))
    for name, (dim, values, attrs) in coords(sw).items():
        arr = group.create_array(name, shape=values.shape, chunks=values.shape, dtype="f8",
                                 dimension_names=(dim,))
        arr[:] = values
        arr.attrs.update(_json_attrs(attrs))
    grid = sw.chunk_grid
    group.create_array("chunk_stats", shape=(*grid, len(STATS)),
                       chunks=(*(min(g, 64) for g in grid), len(STATS)), dtype="i8",
                       fill_value=0,
                       dimension_names=(*(f"chunk_{d}" for d in sw.dims), "stat"))
    attrs = _json_attrs(dataset_attrs(sw, {}, 0.0))
    attrs.update(complete=False, sweep_params=_json_attrs(sw.params()))
    group.attrs.update(attrs)
    return group


def write_map(spec: MapSpec | SweepSpec, path: str | os.PathLike[str], *,
              resume: bool = False, force: bool = False, threads: int | None = None,
              client: Any = None, progress: Any = None) -> dict[str, Any]:
    """Compute a map or sweep into ``path`` (.zarr streamed and resumable, or .nc).

    ``client`` (a Dask client) selects the Dask engine, else local threads. Returns a
    summary (:func:`summary`).
    """
    import zarr

    sw = as_sweep(spec)
    p = check_target(path, sw, resume=resume, force=force)
    t0 = time.perf_counter()
    if p.suffix.lower() == ".nc":
        ds = compute_in_memory(sw, threads=threads, client=client, progress=progress)
        with io.atomic_path(p) as tmp:
            ds.to_netcdf(tmp, engine=io.NETCDF_ENGINE)
        return summary(ds)

    group = zarr.open_group(str(p), mode="r+") if resume and p.exists() else _create(p, sw)
    arrays = {k: group[k] for k in VARIABLES}
    stats = group["chunk_stats"]
    done = stats[..., 0][...]
    todo = [it for it in sw.items() if not done[(*it[0], it[1], it[2])]]

    def record(it: Any, counts: list[int]) -> None:
        stats[(*it[0], it[1], it[2])] = [1, *counts]

    if client is None:
        def consume(it: Any, block: Any) -> None:
            put_block(arrays, it, block)
            record(it, chunk_counts(block))

        run_local(sw, todo, consume, threads=threads, progress=progress)
    else:
        run_dask(sw, todo, record, client, path=str(p), progress=progress)
    totals = dict(zip(STATS, stats[...].reshape(-1, len(STATS)).sum(axis=0), strict=True))
    counters = {k: int(totals[k]) for k in COUNTERS}
    attrs = _json_attrs(dataset_attrs(sw, counters, time.perf_counter() - t0))
    attrs.update(complete=True, sweep_params=_json_attrs(sw.params()),
                 resumed=bool(resume and len(todo) < int(np.prod(sw.chunk_grid))))
    group.attrs.update(attrs)
    # from the per-chunk counts: a 10^8-cell store is never loaded whole
    cells = int(totals["cells"])
    return {**_summary_head(attrs, cells, int(totals["oscillating"]), int(totals["uncertain"])),
            "tumbled_fraction": int(totals["tumbled"]) / cells, "shape": list(sw.shape),
            "dims": list(sw.dims)}


def open_map(path: str | os.PathLike[str], *, allow_incomplete: bool = False) -> Any:
    """Open a stored map or sweep (.zarr or .nc) as an in-memory ``xarray.Dataset``."""
    import xarray as xr

    p = Path(path)
    if not p.exists():
        raise ValueError(f"no map at {str(p)!r}")
    if p.suffix.lower() == ".nc":
        with xr.open_dataset(p, engine=io.NETCDF_ENGINE) as ds:
            return ds.load()
    with xr.open_zarr(p, consolidated=False, mask_and_scale=False) as ds:
        out = ds.drop_vars("chunk_stats").load()
    if not out.attrs.get("complete") and not allow_incomplete:
        raise ValueError(f"the map at {str(p)!r} is incomplete; finish it with --resume")
    out.attrs.pop("sweep_params", None)
    return out


def _summary_head(attrs: dict[str, Any], cells: int, oscillating: int,
                  uncertain: int) -> dict[str, Any]:
    head = {
        "cells": cells,
        "oscillating_fraction": oscillating / cells,
        "seconds": float(attrs.get("seconds", 0.0)),
        "refined": int(attrs.get("refined", 0)),
        "rechecked": int(attrs.get("rechecked", 0)),
        "changed": int(attrs.get("changed", 0)),
        "uncertain": uncertain,
    }
    if "ratio" in attrs:
        head["ratio"] = attrs["ratio"]
    return head


def summary(ds: Any) -> dict[str, Any]:
    """The figures a user wants first from a map held in memory."""
    state = ds["state"].values
    head = _summary_head(ds.attrs, int(state.size), int(np.sum(state == 0)),
                         int(ds["uncertain"].values.sum()))
    return {**head, "tumbled_fraction": float(np.mean(ds["tumbled"].values)),
            "shape": [int(x) for x in state.shape], "dims": list(ds["state"].dims)}
