"""Map storage: Zarr stores written chunk by chunk (resumable) and NetCDF files (atomic).

A Zarr map is created with every variable's shape and chunking and ``complete = False``;
each chunk is written as it finishes, then its row of ``chunk_stats`` (done flag and the
accuracy-pass counters) is set. Zarr writes every chunk file atomically, so after Ctrl-C or
``kill -9`` the store holds whole chunks only, and ``resume=True`` computes just the chunks
not marked done. The result equals that of an uninterrupted run value for value, since every
chunk is computed the same way whatever ran before it. The final attrs (counts, seconds,
``complete = True``) are written last.

A NetCDF map is computed in memory and written to a temporary file moved into place.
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
from .maps import (
    VAR_ATTRS,
    VARIABLES,
    MapSpec,
    ProgressFn,
    compute_in_memory,
    dataset_attrs,
    memory_cells,
    run_chunks,
)

SUFFIXES = (".zarr", ".nc")
STATS = ("done", "refined", "rechecked", "changed", "evaluations", "cells", "oscillating",
         "uncertain", "tumbled")
COUNTERS = STATS[1:5]
_FILL = {"energy": np.nan, "state": -1, "amplitude": np.nan, "tumbled": False,
         "uncertain": False}
_DTYPE = {"energy": "f8", "state": "i1", "amplitude": "f8", "tumbled": "bool",
          "uncertain": "bool"}


def _json_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(attrs, default=lambda o: o.tolist()))


def check_target(path: str | os.PathLike[str], spec: MapSpec, *, resume: bool,
                 force: bool) -> Path:
    """Validate the output before any work (suffix, folder, clobber, resume, memory)."""
    p = Path(path)
    if resume and force:
        raise ValueError("--resume and --force contradict each other: choose one")
    if resume and p.suffix.lower() != ".zarr":
        raise ValueError(f"only .zarr maps can be resumed; {str(p)!r} is not a .zarr store")
    io.check_output(p, SUFFIXES, force=force or resume)
    if p.suffix.lower() == ".nc" and spec.shape[0] * spec.shape[1] > memory_cells():
        raise ValueError(
            f"a {spec.shape[0]} x {spec.shape[1]} map does not fit in memory for NetCDF; "
            "write it to a .zarr store, which streams chunk by chunk"
        )
    if resume and p.exists():
        _check_resumable(p, spec)
    return p


def _template_attrs(spec: MapSpec) -> dict[str, Any]:
    attrs = dataset_attrs(spec, {}, 0.0)
    attrs["complete"] = False
    return _json_attrs(attrs)


def _check_resumable(p: Path, spec: MapSpec) -> None:
    import zarr

    try:
        group = zarr.open_group(str(p), mode="r")
        attrs = dict(group.attrs)
        c = group["c"][:]
        th = group["theta0"][:]
    except Exception as exc:
        raise ValueError(f"{str(p)!r} is not a tetherdyn map store ({exc})") from None
    wanted = _json_attrs(spec.params())
    diff = [k for k, v in wanted.items() if attrs.get(k) != v]
    if c.shape != spec.c.shape or not np.array_equal(c, spec.c):
        diff.append("c grid")
    if th.shape != spec.theta0.shape or not np.array_equal(th, spec.theta0):
        diff.append("theta0 grid")
    if diff:
        raise ValueError(
            f"cannot resume {str(p)!r}: it was made with different {', '.join(diff)}; "
            "use the same options, or --force to start again"
        )


def _create(p: Path, spec: MapSpec) -> Any:
    import zarr

    if p.exists():
        shutil.rmtree(p)
    group = zarr.open_group(str(p), mode="w")
    for name in VARIABLES:
        arr = group.create_array(name, shape=spec.shape, chunks=spec.chunks,
                                 dtype=_DTYPE[name], fill_value=_FILL[name],
                                 dimension_names=("c", "theta0"))
        arr.attrs.update(_json_attrs(VAR_ATTRS[name]))
    for name, values in (("c", spec.c), ("theta0", spec.theta0)):
        arr = group.create_array(name, shape=values.shape, chunks=values.shape, dtype="f8",
                                 dimension_names=(name,))
        arr[:] = values
        arr.attrs.update(_json_attrs(VAR_ATTRS[name]))
    grid = spec.chunk_grid()
    group.create_array("chunk_stats", shape=(*grid, len(STATS)),
                       chunks=(min(grid[0], 64), min(grid[1], 64), len(STATS)), dtype="i8",
                       fill_value=0, dimension_names=("chunk_row", "chunk_col", "stat"))
    group.attrs.update(_template_attrs(spec))
    return group


def write_map(spec: MapSpec, path: str | os.PathLike[str], *, resume: bool = False,
              force: bool = False, workers: int | None = None,
              progress: ProgressFn | None = None) -> dict[str, Any]:
    """Compute ``spec`` into ``path`` (.zarr streamed and resumable, or .nc).

    Returns the final attrs plus ``cells`` and ``oscillating_fraction``.
    """
    import zarr

    p = check_target(path, spec, resume=resume, force=force)
    t0 = time.perf_counter()
    if p.suffix.lower() == ".nc":
        ds = compute_in_memory(spec, workers=workers, progress=progress)
        with io.atomic_path(p) as tmp:
            ds.to_netcdf(tmp, engine=io.NETCDF_ENGINE)
        return summary(ds)

    group = zarr.open_group(str(p), mode="r+") if resume and p.exists() else _create(p, spec)
    arrays = {k: group[k] for k in VARIABLES}
    stats = group["chunk_stats"]
    done = stats[..., 0][...]
    todo = [t for t in spec.chunk_slices() if not done[t[0], t[1]]]

    def consume(item: tuple[int, int, slice, slice], block: Any) -> None:
        i, j, rows, cols = item
        for k in VARIABLES:
            arrays[k][rows, cols] = getattr(block, k)
        stats[i, j, :] = [1, block.refined, block.rechecked, block.changed, block.evals,
                          block.state.size, int(np.sum(block.state == 0)),
                          int(block.uncertain.sum()), int(block.tumbled.sum())]

    run_chunks(spec, todo, consume, workers=workers, progress=progress)
    totals = dict(zip(STATS, stats[...].reshape(-1, len(STATS)).sum(axis=0), strict=True))
    counters = {k: int(totals[k]) for k in COUNTERS}
    attrs = _json_attrs(dataset_attrs(spec, counters, time.perf_counter() - t0))
    attrs["complete"] = True
    attrs["resumed"] = bool(resume and len(todo) < int(np.prod(spec.chunk_grid())))
    group.attrs.update(attrs)
    # from the per-chunk counts: a 10^8-cell store is never loaded whole
    cells = int(totals["cells"])
    return {**_summary_head(attrs, cells, int(totals["oscillating"]), int(totals["uncertain"])),
            "tumbled_fraction": int(totals["tumbled"]) / cells, "shape": list(spec.shape)}


def open_map(path: str | os.PathLike[str], *, allow_incomplete: bool = False) -> Any:
    """Open a stored map (.zarr or .nc) as an in-memory ``xarray.Dataset``."""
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
    return out


def _summary_head(attrs: dict[str, Any], cells: int, oscillating: int,
                  uncertain: int) -> dict[str, Any]:
    return {
        "cells": cells,
        "oscillating_fraction": oscillating / cells,
        "seconds": float(attrs.get("seconds", 0.0)),
        "refined": int(attrs.get("refined", 0)),
        "rechecked": int(attrs.get("rechecked", 0)),
        "changed": int(attrs.get("changed", 0)),
        "uncertain": uncertain,
        "ratio": float(attrs["ratio"]),
    }


def summary(ds: Any) -> dict[str, Any]:
    """The figures a user wants first from a map held in memory."""
    state = ds["state"].values
    head = _summary_head(ds.attrs, int(state.size), int(np.sum(state == 0)),
                         int(ds["uncertain"].values.sum()))
    return {**head, "tumbled_fraction": float(np.mean(ds["tumbled"].values)),
            "shape": [int(x) for x in state.shape]}
