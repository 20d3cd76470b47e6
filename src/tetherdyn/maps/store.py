"""The Zarr sink: map and sweep stores written chunk by chunk, resumable. The only module of
the maps that imports zarr.

A new store is created with every variable's shape and chunking and ``complete = False`` in
a temporary sibling folder and renamed into place, so a store either does not exist or is
resumable. Each chunk is written as it finishes (by the local engine's client thread, or by
the Dask worker that computed it, through :class:`ZarrRegions`), then the client writes that
chunk's own record of ``chunk_stats`` (done flag, :class:`~.block.ChunkCounts`, a BLAKE2b
checksum of its data): one Zarr chunk per record, so no two writes ever share a file. Zarr
writes every file atomically, so after Ctrl-C, ``kill -9`` or a full disk the store holds
whole chunks only, and a resume checks every chunk marked done against its checksum,
recomputes those that fail (and says how many) and computes just the rest. The result
equals that of an uninterrupted run value for value, since every chunk is computed the same
way whatever ran before it. The final attrs (counts, seconds, ``complete = True``) are
written last, then the metadata is consolidated.

Replacing an existing store (``--force``) builds the new one in a temporary sibling and
swaps it in only when it is complete: until then, whatever happens, the old store is as it
was. Only a folder that tetherdyn made (its metadata says so, or it holds nothing but a
store's members) is ever replaced. The layout checks (what a folder is, whether it can be
resumed) are in :mod:`tetherdyn.maps.store_layout`.
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.files import atomic as io
from tetherdyn.files.jsonable import json_attrs

from .block import Block, ChunkCounts, put_block
from .schema import (
    COUNTERS,
    STATE_NAMES,
    STORED_DTYPE,
    VARIABLES,
    aux_coords,
    checksum,
    coords,
    global_attrs,
    state_counters,
)
from .sinks import Notify, Sink, summary_of_counts
from .spec import Chunk, SweepSpec
from .store_layout import (
    BOOK,
    LAYOUT,
    MARKER,
    STATS,
    STATS_ARRAY,
    check_existing,
    read_stats,
    store_kind,
)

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
    schema = sw.base.schema
    # coordinates that are not a dimension (phi0_deg), named by each variable as CF says
    aux = " ".join(aux_coords(sw))
    for name in schema.variables:
        # booleans as CF flags, int8 0/1, with xarray's marker to read them back as booleans
        stored = STORED_DTYPE.get(name, schema.dtype[name])
        marker = {"dtype": "bool"} if schema.dtype[name] is np.bool_ else {}
        group.create_array(name, shape=sw.shape, chunks=sw.chunks, dtype=np.dtype(stored),
                           fill_value=np.dtype(stored).type(schema.fill[name]),
                           compressors=_compressors(name), dimension_names=sw.dims,
                           attributes=json_attrs({**schema.var_attrs[name], **marker,
                                                  **({"coordinates": aux} if aux else {})}))
    for name, (dim, values, attrs) in coords(sw).items():
        arr = group.create_array(name, shape=values.shape, chunks=values.shape, dtype="f8",
                                 dimension_names=(dim,),
                                 attributes=json_attrs(attrs))
        arr[:] = values
    grid = sw.chunk_grid
    book = group.create_group(BOOK, attributes={
        "description": "tetherdyn's bookkeeping: one record per finished chunk (done flag, "
                       "counts, checksum) and the parameters a resume must match",
        "sweep_params": json_attrs(sw.params())})
    # one record per Zarr chunk: each finished chunk writes its own file, never a shared one
    book.create_array("chunk_stats", shape=(*grid, len(STATS)),
                      chunks=(*(1 for _ in grid), len(STATS)), dtype="i8", fill_value=0,
                      dimension_names=(*(f"chunk_{d}" for d in sw.dims), "stat"),
                      attributes={"stat": list(STATS)})
    attrs = json_attrs(global_attrs(sw, {}, 0.0))
    attrs.update(complete=False)
    attrs[MARKER] = LAYOUT
    group.attrs.update(attrs)


def _consolidate(p: Path) -> None:
    """Consolidate a finished store's metadata (one read opens it; no xarray warning)."""
    import zarr

    with warnings.catch_warnings():  # zarr says consolidated v3 metadata is not in the spec
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(str(p))


def _verify(arrays: dict[str, Any], sw: SweepSpec, records: np.ndarray) -> list[Chunk]:
    """Chunks marked done whose data is missing, damaged or not what was recorded.

    Reads one band of chunk rows at a time (a chunk at a time where a band cannot be read).
    """
    failed = []
    schema = sw.base.schema
    names = schema.variables
    bands: dict[tuple[Any, ...], list[Chunk]] = {}
    for it in sw.items():
        if records[it.key][0]:
            bands.setdefault((it.lead, it.i), []).append(it)
    for (lead, _), items in bands.items():
        rows = items[0].rows
        try:
            band = {k: arrays[k][(*lead, rows, slice(None))] for k in names}
        except Exception:
            band = None
        for it in items:
            try:
                data = ({k: band[k][:, it.cols] for k in names} if band is not None else
                        {k: arrays[k][it.region] for k in names})
                ok = checksum(data, schema) == records[it.key][-1]
            except Exception:
                ok = False
            if not ok:
                failed.append(it)
    return failed


class ZarrRegions:
    """What a Dask worker writes through: a store's variables, by chunk region.

    Picklable (it holds only the path); :meth:`open` opens the store in the worker.

    Parameters
    ----------
    path : str
        The store (absolute path).
    variables : tuple of str, optional
        Its variables (default the planar map's).

    Examples
    --------
    >>> ZarrRegions("/tmp/m.zarr").path
    '/tmp/m.zarr'
    """

    def __init__(self, path: str, variables: tuple[str, ...] = VARIABLES) -> None:
        self.path = path
        self.variables = tuple(variables)

    def open(self) -> dict[str, Any]:
        """The store's variables (Zarr arrays), opened for writing."""
        import zarr

        group = zarr.open_group(self.path, mode="r+", use_consolidated=False)
        return {k: group[k] for k in self.variables}

    @staticmethod
    def write(arrays: dict[str, Any], item: Chunk, block: Block) -> ChunkCounts:
        """Write a chunk into its region; its counts and checksum for the client's record."""
        put_block(arrays, item, block)
        return block.counts()


class ZarrSink(Sink):
    """A Zarr store written chunk by chunk (see the module docstring).

    Parameters
    ----------
    path : pathlib.Path
        The store (a real path, not a symbolic link; its lock held by the caller).
    resume : bool, optional
        Continue the store at ``path`` (else create it, or build a replacement beside it).
    notify : callable, optional
        Receives one-line notes (chunks recomputed after a failed check).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> from tetherdyn.maps.engines import LocalEngine, run
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "m.zarr"
    >>> result = run(make_sweep([0.1, 1.4], [0.3], 10.0), ZarrSink(p), LocalEngine(1))
    >>> result["cells"], result["recomputed_chunks"]
    (2, 0)
    """

    def __init__(self, path: Path, *, resume: bool = False,
                 notify: Notify | None = None) -> None:
        self.path = Path(path)
        self.resume = resume
        self.notify = notify or (lambda m: warnings.warn(m, stacklevel=3))
        self.remote: ZarrRegions | None = None
        self._finished = 0

    @staticmethod
    def load() -> None:
        """Import zarr (start-up, paid once per process, not part of a map's seconds)."""
        import zarr  # noqa: F401

    def open(self, sw: SweepSpec) -> list[Chunk]:
        """Create (or reopen) the store; the chunks not yet done, or done but damaged."""
        import zarr

        p = self.path
        check_existing(p, sw, resume=self.resume)  # again, now that nobody else can change it
        kind = store_kind(p)
        self.sw = sw
        self.swap = kind in ("tetherdyn", "damaged") and not self.resume
        self.fresh = kind in ("absent", "empty")
        self.target = io.temp_sibling(p, "build") if self.swap else p
        if self.swap or self.fresh:
            tmp = io.temp_sibling(p, "new") if self.fresh else self.target
            try:
                _create(tmp, sw)
                if self.fresh:
                    os.rename(tmp, p)  # onto nothing, or onto an empty folder
            except BaseException as exc:
                shutil.rmtree(tmp, ignore_errors=True)
                if isinstance(exc, OSError) and self.fresh:
                    raise OSError(exc.errno, f"{exc.strerror or exc} while creating "
                                  f"{str(p)!r}; nothing was written") from exc
                raise
        if self.resume and not self.fresh:  # what writes cut short by a kill left inside
            for q in p.rglob("*.partial"):
                q.unlink(missing_ok=True)
        group = zarr.open_group(str(self.target), mode="r+", use_consolidated=False)
        self.group = group
        self.arrays = {k: group[k] for k in sw.base.schema.variables}
        self.stats = group[STATS_ARRAY]
        # every record, kept up to date in memory: a new store has none to read (reading the
        # 25,000 empty records of a 10^8-cell store takes seconds)
        new = self.swap or self.fresh
        self.records = (np.zeros(self.stats.shape, np.int64) if new
                        else read_stats(self.stats, sw.chunk_grid))
        self.failed = _verify(self.arrays, sw, self.records) if self.resume and not new else []
        # a complete store resumed keeps its seconds of computing and adds this run's
        # (an interrupted run records none)
        self.prior_seconds = 0.0
        if self.resume and not new and group.attrs.get("complete") is True:
            prior = group.attrs.get("seconds", 0.0)
            if isinstance(prior, (int, float)) and 0.0 <= prior < float("inf"):
                self.prior_seconds = float(prior)
        if self.failed:
            done = int(self.records[..., 0].astype(bool).sum())
            self.notify(f"{len(self.failed)} of {done} chunk(s) marked done in {str(p)!r} "
                        "failed verification (missing or damaged data) and are recomputed")
        bad = {it.key for it in self.failed}
        todo = [it for it in sw.items() if not self.records[it.key][0] or it.key in bad]
        self.resumed = bool(self.resume and len(todo) < sw.n_chunks)
        self.remote = ZarrRegions(os.path.abspath(self.target), sw.base.schema.variables)
        return todo

    def write_block(self, item: Chunk, block: Block) -> None:
        """Write a finished chunk's data, then its record."""
        put_block(self.arrays, item, block)
        self.record(item, block.counts())

    def record(self, item: Chunk, counts: ChunkCounts) -> None:
        """Mark a chunk done with its counts and checksum (its data already written)."""
        self.stats[item.key] = self.records[item.key] = [1, *counts.record()]
        self._finished += 1

    def commit(self, seconds: float) -> dict[str, Any]:
        """Write the final attrs, consolidate, swap a replacement in; returns the summary
        (from the chunk records: a 10^8-cell store is never loaded whole)."""
        totals = ChunkCounts.from_record(
            self.records.reshape(-1, len(STATS))[:, 1:].sum(axis=0))
        counters = {k: getattr(totals, k) for k in COUNTERS}
        if self.sw.base.schema.state_names != STATE_NAMES:  # read once, a byte a cell
            counters.update(state_counters(self.sw.base.schema, self.arrays["state"][...]))
        attrs = json_attrs(global_attrs(self.sw, counters,
                                        getattr(self, "prior_seconds", 0.0) + seconds))
        attrs.update(complete=True, resumed=self.resumed)
        attrs[MARKER] = LAYOUT
        self.group.attrs.update(attrs)
        _consolidate(self.target)
        if self.swap:
            io.replace_dir(self.target, self.path)
        return {**summary_of_counts(attrs, totals), "shape": list(self.sw.shape),
                "dims": list(self.sw.dims), "recomputed_chunks": len(self.failed)}

    def close(self, error: BaseException | None = None) -> None:
        """After a failure: drop a half-built replacement (the old store is untouched) or
        a fresh store with nothing in it; an OSError gets a message that says what to do."""
        if error is None:
            return
        p = self.path
        swap = getattr(self, "swap", False)
        if swap:
            shutil.rmtree(self.target, ignore_errors=True)
        elif getattr(self, "fresh", False) and self._finished == 0:
            shutil.rmtree(p, ignore_errors=True)
        if isinstance(error, OSError) and not swap and p.exists():
            raise OSError(error.errno, f"{error.strerror or error} while writing {str(p)!r}; "
                          "the store is kept: fix the cause, then rerun with --resume") from error
        if isinstance(error, OSError) and swap:
            raise OSError(error.errno, f"{error.strerror or error} while building the new "
                          f"{str(p)!r}; the old store is unchanged") from error


def open_zarr(p: Path) -> Any:
    """A stored map's Dataset, loaded into memory, and whether it is complete.

    Parameters
    ----------
    p : pathlib.Path
        A store.

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> from tetherdyn.maps.engines import LocalEngine, run
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "m.zarr"
    >>> _ = run(make_sweep([0.1, 1.4], [0.3], 10.0), ZarrSink(p), LocalEngine(1))
    >>> open_zarr(p)["state"].values.tolist()
    [[0, 1]]
    """
    import json

    import xarray as xr

    consolidated = "consolidated_metadata" in json.loads((p / "zarr.json").read_text())
    with xr.open_zarr(p, consolidated=consolidated, mask_and_scale=False) as ds:
        out = ds.load()
    return out
