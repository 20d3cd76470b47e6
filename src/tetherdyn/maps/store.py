"""Map and sweep storage: Zarr stores written chunk by chunk (resumable) and NetCDF files.

Every write holds the output's exclusive lock (:mod:`tetherdyn.files.locks`) from before it looks
at the output until it is done, so there is one writer per store, whatever the engine.

A new Zarr store is created with every variable's shape and chunking and
``complete = False`` in a temporary sibling folder and renamed into place, so a store either
does not exist or is resumable. Each chunk is written as it finishes (by the local engine's
client thread, or by the Dask worker that computed it), then the client writes that chunk's
own record of ``chunk_stats`` (done flag, counts, a BLAKE2b checksum of its data): one Zarr
chunk per record, so no two writes ever share a file. Zarr writes every file atomically, so
after Ctrl-C, ``kill -9`` or a full disk the store holds whole chunks only, and
``resume=True`` checks every chunk marked done against its checksum, recomputes those that
fail (and says how many) and computes just the rest. The result equals that of an
uninterrupted run value for value, since every chunk is computed the same way whatever ran
before it. The final attrs (counts, seconds, ``complete = True``) are written last.

``force=True`` on an existing store builds the new one in a temporary sibling and swaps it
in only when it is complete: until then, whatever happens, the old store is as it was. Only
a folder that tetherdyn made (its metadata says so, or it holds nothing but a store's
members) is ever replaced.

A NetCDF file is computed in memory and written to a temporary file moved into place, after
a check of the free space.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.files import atomic as io
from tetherdyn.files import locks

from .api import VAR_ATTRS, VARIABLES, MapSpec, load_kernels, memory_cells
from .engines import (
    COUNTERS,
    DTYPE,
    FILL,
    SweepSpec,
    checksum,
    chunk_counts,
    compute_in_memory,
    coords,
    dataset_attrs,
    put_block,
    run_dask,
    run_local,
)

SUFFIXES = (".zarr", ".nc")
STATS = ("done", *COUNTERS, "cells", "oscillating", "uncertain", "tumbled", "checksum")
#: the root attr that marks a folder as a tetherdyn store, and the store layout's version
#: (2: one chunk_stats record per Zarr chunk, with a checksum; 3: the bookkeeping in its own
#: group, consolidated metadata once complete)
MARKER, LAYOUT = "tetherdyn_store", 3
#: the group that holds a store's bookkeeping (chunk records, the parameters to resume
#: with), out of the Dataset that ``xarray.open_zarr`` shows
BOOK = "tetherdyn"
STATS_ARRAY = f"{BOOK}/chunk_stats"
#: names a store's folder may hold (its arrays and metadata)
MEMBERS = frozenset({"zarr.json", *VARIABLES, "c", "theta0", "ratio", "omega0", BOOK})
#: bytes a NetCDF map needs beyond its variables and coordinates (HDF5 metadata and attrs;
#: a 4-cell map's file is about 40 kB), bytes
NETCDF_OVERHEAD = 256 * 1024

Notify = Callable[[str], None]


def _json_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(attrs, default=lambda o: o.tolist()))


def as_sweep(spec: MapSpec | SweepSpec) -> SweepSpec:
    """A 2-D map spec as the sweep with scalar R and omega0."""
    if isinstance(spec, SweepSpec):
        return spec
    return SweepSpec(base=spec, ratios=np.array([spec.ratio]), omegas=np.array([spec.omega0]),
                     ratio_dim=False, omega_dim=False)


def store_kind(p: Path) -> str:
    """What is at ``p``: "absent", "empty" (folder), "tetherdyn" (a store tetherdyn made),
    "damaged" (a folder of nothing but store members whose root metadata is unreadable),
    "file" or "foreign" (a folder tetherdyn did not make)."""
    if not p.exists():
        return "absent"
    if not p.is_dir():
        return "file"
    entries = {e.name for e in p.iterdir() if not e.name.endswith(".partial")}
    if not entries:
        return "empty"
    try:
        attrs = json.loads((p / "zarr.json").read_text()).get("attributes", {})
        if attrs.get(MARKER) or ("tetherdyn_version" in attrs and "sweep_params" in attrs):
            return "tetherdyn"
    except (OSError, ValueError, AttributeError):
        pass
    if entries <= MEMBERS and any((p / e / "zarr.json").exists() for e in entries):
        return "damaged"
    return "foreign"


def netcdf_bytes(sw: SweepSpec) -> int:
    """Estimated size of a map's NetCDF file (uncompressed variables), bytes."""
    cells = int(np.prod(sw.shape))
    per_cell = sum(np.dtype(DTYPE[k]).itemsize for k in VARIABLES)
    return cells * per_cell + 8 * sum(sw.shape) + NETCDF_OVERHEAD


def check_target(path: str | os.PathLike[str], spec: MapSpec | SweepSpec, *, resume: bool,
                 force: bool) -> Path:
    """Validate the output before any work (suffix, folder, clobber, resume, memory, space,
    lock); nothing is written."""
    sw = as_sweep(spec)
    p = Path(path)
    if resume and force:
        raise ValueError("--resume and --force contradict each other: choose one")
    if resume and p.suffix.lower() != ".zarr":
        raise ValueError(f"only .zarr maps can be resumed; {str(p)!r} is not a .zarr store")
    is_zarr = p.suffix.lower() == ".zarr"
    io.check_output(p, SUFFIXES, force=force or resume, dir_ok=is_zarr)
    locks.check_free(p)  # a store another process writes is in flux: say so first
    if not is_zarr:
        if int(np.prod(sw.shape)) > memory_cells():
            raise ValueError(
                f"a map of {int(np.prod(sw.shape)):.3g} cells does not fit in memory for "
                "NetCDF; write it to a .zarr store, which streams chunk by chunk")
        io.check_space(p.parent if str(p.parent) else Path("."), netcdf_bytes(sw),
                       f"the NetCDF map {str(p)!r}")
    else:
        _check_existing(p, sw, resume=resume)
    return p


def _check_existing(p: Path, sw: SweepSpec, *, resume: bool) -> None:
    """An existing .zarr target must be one that tetherdyn may resume or replace."""
    kind = store_kind(p)
    if kind == "file":
        raise ValueError(f"{str(p)!r} is a file, not a Zarr store (a folder); tetherdyn "
                         "never replaces it: remove or rename it yourself")
    if kind == "foreign":
        raise ValueError(
            f"{str(p)!r} is a folder that tetherdyn did not make (no tetherdyn metadata in "
            "its zarr.json); tetherdyn never deletes or writes into it: remove or rename it "
            "yourself, or choose another --out")
    if resume and kind in ("tetherdyn", "damaged"):
        _check_resumable(p, sw)


def _damaged(p: Path, what: str, exc: BaseException | None = None) -> ValueError:
    why = f" ({type(exc).__name__}: {exc})" if exc is not None else ""
    return ValueError(f"cannot resume {str(p)!r}: {what} is damaged or missing{why}; use "
                      "--force to start again")


def _check_resumable(p: Path, sw: SweepSpec) -> None:
    import zarr

    root = p / "zarr.json"
    try:
        attrs = json.loads(root.read_text())["attributes"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise _damaged(p, str(root), exc) from None
    if attrs.get(MARKER) != LAYOUT:
        raise ValueError(f"cannot resume {str(p)!r}: it was made by an older tetherdyn "
                         f"(store layout {attrs.get(MARKER)}, this one writes {LAYOUT}); use "
                         "--force to start again")
    group = zarr.open_group(str(p), mode="r", use_consolidated=False)
    stored = {}
    for name in (*VARIABLES, *coords(sw), STATS_ARRAY):
        try:
            arr = group[name]
        except Exception as exc:
            raise _damaged(p, str(p / name / "zarr.json"), exc) from None
        want_shape = {**{k: sw.shape for k in VARIABLES},
                      STATS_ARRAY: (*sw.chunk_grid, len(STATS))}.get(name)
        if want_shape is not None and tuple(arr.shape) != tuple(want_shape):
            raise _damaged(p, str(p / name / "zarr.json"),
                           ValueError(f"shape {arr.shape}, expected {want_shape}"))
        if name in coords(sw):
            try:
                stored[name] = arr[:]
            except Exception as exc:
                raise _damaged(p, f"the coordinate array {str(p / name)!r}", exc) from None
    wanted = _json_attrs(sw.params())
    try:
        stored_params = dict(group[BOOK].attrs).get("sweep_params", {})
    except Exception as exc:
        raise _damaged(p, str(p / BOOK / "zarr.json"), exc) from None
    diff = [k for k, v in wanted.items() if stored_params.get(k) != v]
    for k, v in (("c", sw.base.c), ("theta0", sw.base.theta0)):
        if stored[k].shape != v.shape or not np.array_equal(stored[k], v):
            diff.append(f"{k} grid")
    if diff:
        raise ValueError(
            f"cannot resume {str(p)!r}: it was made with different {', '.join(diff)}; "
            "use the same options, or --force to start again")


#: Zstandard level of the map's variables: level 1 shrinks the one-byte flags 20-100 times
#: for a fraction of the default level's CPU time, which the writes otherwise take from the
#: compute threads.
ZSTD_LEVEL = 1


def _compressors(name: str) -> Any:
    """Compressors of a stored variable (Zstandard, fast level; see ``ZSTD_LEVEL``)."""
    from zarr.codecs import ZstdCodec

    return (ZstdCodec(level=ZSTD_LEVEL),)


def _create(p: Path, sw: SweepSpec) -> None:
    """Write a new, empty store's metadata and coordinates at ``p`` (which must not exist)."""
    import zarr

    group = zarr.open_group(str(p), mode="w-")
    for name in VARIABLES:
        group.create_array(name, shape=sw.shape, chunks=sw.chunks,
                           dtype=np.dtype(DTYPE[name]), fill_value=FILL[name],
                           compressors=_compressors(name), dimension_names=sw.dims,
                           attributes=_json_attrs(VAR_ATTRS[name]))
    for name, (dim, values, attrs) in coords(sw).items():
        arr = group.create_array(name, shape=values.shape, chunks=values.shape, dtype="f8",
                                 dimension_names=(dim,), attributes=_json_attrs(attrs))
        arr[:] = values
    grid = sw.chunk_grid
    book = group.create_group(BOOK, attributes={
        "description": "tetherdyn's bookkeeping: one record per finished chunk (done flag, "
                       "counts, checksum) and the parameters a resume must match",
        "sweep_params": _json_attrs(sw.params())})
    # one record per Zarr chunk: each finished chunk writes its own file, never a shared one
    book.create_array("chunk_stats", shape=(*grid, len(STATS)),
                      chunks=(*(1 for _ in grid), len(STATS)), dtype="i8", fill_value=0,
                      dimension_names=(*(f"chunk_{d}" for d in sw.dims), "stat"),
                      attributes={"stat": list(STATS)})
    attrs = _json_attrs(dataset_attrs(sw, {}, 0.0))
    attrs.update(complete=False)
    attrs[MARKER] = LAYOUT
    group.attrs.update(attrs)


def _consolidate(p: Path) -> None:
    """Consolidate a finished store's metadata (one read opens it; no xarray warning)."""
    import zarr

    with warnings.catch_warnings():  # zarr says consolidated v3 metadata is not in the spec
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(str(p))


def _clean_stale(p: Path, notify: Notify) -> None:
    """Remove (or, for a swap cut short, put back) what killed runs left beside ``p``.

    Only called with ``p``'s lock held: every run that makes such a sibling holds it, so
    each one found is from a run that is gone.
    """
    for tag, q in io.stale_siblings(p):
        if tag == "old" and not p.exists() and store_kind(q) in ("tetherdyn", "damaged"):
            os.rename(q, p)
            notify(f"put back {str(p)!r}, which a run killed during its swap had moved "
                   f"aside to {q.name!r}")
        elif q.is_dir() and not q.is_symlink():
            if store_kind(q) in ("tetherdyn", "damaged", "empty"):
                shutil.rmtree(q, ignore_errors=True)
                notify(f"removed {q.name!r}, left beside {str(p)!r} by a killed run")
        else:
            q.unlink(missing_ok=True)


def _read_stats(stats: Any, sw: SweepSpec) -> np.ndarray:
    """All chunk records; a record that cannot be read counts as not done."""
    try:
        return np.asarray(stats[...])
    except Exception:
        out = np.zeros(stats.shape, np.int64)
        for idx in np.ndindex(*sw.chunk_grid):
            with contextlib.suppress(Exception):
                out[idx] = stats[idx]
        return out


def _verify(arrays: dict[str, Any], sw: SweepSpec, records: np.ndarray) -> list[Any]:
    """Chunks marked done whose data is missing, damaged or not what was recorded.

    Reads one band of chunk rows at a time (a chunk at a time where a band cannot be read).
    """
    failed = []
    bands: dict[tuple[Any, ...], list[Any]] = {}
    for it in sw.items():
        if records[(*it[0], it[1], it[2])][0]:
            bands.setdefault((it[0], it[1]), []).append(it)
    for (lead, _), items in bands.items():
        rows = items[0][3]
        try:
            band = {k: arrays[k][(*lead, rows, slice(None))] for k in VARIABLES}
        except Exception:
            band = None
        for it in items:
            try:
                data = ({k: band[k][:, it[4]] for k in VARIABLES} if band is not None else
                        {k: arrays[k][(*lead, it[3], it[4])] for k in VARIABLES})
                ok = checksum(data) == records[(*lead, it[1], it[2])][-1]
            except Exception:
                ok = False
            if not ok:
                failed.append(it)
    return failed


def write_map(spec: MapSpec | SweepSpec, path: str | os.PathLike[str], *,
              resume: bool = False, force: bool = False, threads: int | None = None,
              client: Any = None, progress: Any = None,
              notify: Notify | None = None) -> dict[str, Any]:
    """Compute a map or sweep into ``path`` (.zarr streamed and resumable, or .nc).

    ``client`` (a Dask client) selects the Dask engine, else local threads. ``notify``
    receives one-line notes (a stale lock taken over, chunks recomputed after a failed
    check; default: :func:`warnings.warn`). Returns a summary (:func:`summary`); for a
    Zarr store it includes ``recomputed_chunks``, the chunks marked done whose data failed
    verification on resume.
    """
    sw = as_sweep(spec)
    p = check_target(path, sw, resume=resume, force=force)
    if p.is_symlink():  # lock, build beside and swap the real folder, not the link
        p = Path(os.path.realpath(p))
    say = notify or (lambda m: warnings.warn(m, stacklevel=3))
    # start-up (the format libraries' import, the compiled kernels loaded from numba's cache)
    # is paid once per process and is not part of the map's ``seconds``
    import zarr  # noqa: F401

    load_kernels(sw.base)
    t0 = time.perf_counter()
    with locks.exclusive(p, say):
        _clean_stale(p, say)
        if p.suffix.lower() == ".nc":
            ds = compute_in_memory(sw, threads=threads, client=client, progress=progress)
            io.write_netcdf(ds, p)
            return summary(ds)
        _check_existing(p, sw, resume=resume)  # again, now that nobody else can change it
        return _write_zarr(sw, p, resume=resume, threads=threads, client=client,
                           progress=progress, notify=say, t0=t0)


def _write_zarr(sw: SweepSpec, p: Path, *, resume: bool, threads: int | None, client: Any,
                progress: Any, notify: Notify, t0: float) -> dict[str, Any]:
    import zarr

    kind = store_kind(p)
    swap = kind in ("tetherdyn", "damaged") and not resume
    fresh = kind in ("absent", "empty")
    target = io.temp_sibling(p, "build") if swap else p
    if swap or fresh:
        tmp = io.temp_sibling(p, "new") if fresh else target
        try:
            _create(tmp, sw)
            if fresh:
                os.rename(tmp, p)  # onto nothing, or onto an empty folder
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    if resume and not fresh:  # what writes cut short by a kill left inside the store
        for q in p.rglob("*.partial"):
            q.unlink(missing_ok=True)
    group = zarr.open_group(str(target), mode="r+", use_consolidated=False)
    arrays = {k: group[k] for k in VARIABLES}
    stats = group[STATS_ARRAY]
    # every record, kept up to date in memory: a new store has none to read (reading the
    # 25,000 empty records of a 10^8-cell store takes seconds)
    records = (np.zeros(stats.shape, np.int64) if swap or fresh else _read_stats(stats, sw))
    failed = _verify(arrays, sw, records) if resume and not fresh else []
    if failed:
        notify(f"{len(failed)} of {int(records[..., 0].astype(bool).sum())} chunk(s) marked "
               f"done in {str(p)!r} failed verification (missing or damaged data) and are "
               "recomputed")
    bad = {(*it[0], it[1], it[2]) for it in failed}
    todo = [it for it in sw.items()
            if not records[(*it[0], it[1], it[2])][0] or (*it[0], it[1], it[2]) in bad]
    finished = 0

    def record(it: Any, counts: list[int]) -> None:
        nonlocal finished
        stats[(*it[0], it[1], it[2])] = records[(*it[0], it[1], it[2])] = [1, *counts]
        finished += 1

    try:
        if client is None:
            def consume(it: Any, block: Any) -> None:
                put_block(arrays, it, block)
                record(it, chunk_counts(block))

            run_local(sw, todo, consume, threads=threads, progress=progress)
        else:
            run_dask(sw, todo, record, client, path=os.path.abspath(target),
                     progress=progress)
        totals = dict(zip(STATS[:-1], records.reshape(-1, len(STATS))[:, :-1].sum(axis=0),
                          strict=True))
        counters = {k: int(totals[k]) for k in COUNTERS}
        attrs = _json_attrs(dataset_attrs(sw, counters, time.perf_counter() - t0))
        attrs.update(complete=True,
                     resumed=bool(resume and len(todo) < int(np.prod(sw.chunk_grid))))
        attrs[MARKER] = LAYOUT
        group.attrs.update(attrs)
        _consolidate(target)
        if swap:
            io.replace_dir(target, p)
    except BaseException as exc:
        if swap:  # the old store is untouched; the half-made new one is worth nothing
            shutil.rmtree(target, ignore_errors=True)
        elif fresh and finished == 0:
            shutil.rmtree(p, ignore_errors=True)
        if isinstance(exc, OSError) and not swap and p.exists():
            raise OSError(exc.errno, f"{exc.strerror or exc} while writing {str(p)!r}; the "
                          "store is kept: fix the cause, then rerun with --resume") from exc
        if isinstance(exc, OSError) and swap:
            raise OSError(exc.errno, f"{exc.strerror or exc} while building the new "
                          f"{str(p)!r}; the old store is unchanged") from exc
        raise
    # from the per-chunk counts: a 10^8-cell store is never loaded whole
    cells = int(totals["cells"])
    return {**_summary_head(attrs, cells, int(totals["oscillating"]), int(totals["uncertain"])),
            "tumbled_fraction": int(totals["tumbled"]) / cells, "shape": list(sw.shape),
            "dims": list(sw.dims), "recomputed_chunks": len(failed)}


def open_map(path: str | os.PathLike[str], *, allow_incomplete: bool = False) -> Any:
    """Open a stored map or sweep (.zarr or .nc) as an in-memory ``xarray.Dataset``."""
    import xarray as xr

    from . import accessor  # noqa: F401  (registers ds.tetherdyn)

    p = Path(path)
    if not p.exists():
        raise ValueError(f"no map at {str(p)!r}")
    if p.suffix.lower() == ".nc":
        with xr.open_dataset(p, engine=io.NETCDF_ENGINE) as ds:
            return ds.load()
    consolidated = "consolidated_metadata" in json.loads((p / "zarr.json").read_text())
    with xr.open_zarr(p, consolidated=consolidated, mask_and_scale=False) as ds:
        out = ds.load()
    if not out.attrs.get("complete") and not allow_incomplete:
        raise ValueError(f"the map at {str(p)!r} is incomplete; finish it with --resume")
    out.attrs.pop(MARKER, None)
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
