"""Where the engines put finished chunks: sinks, strategy objects with one small interface.

An engine (:mod:`tetherdyn.maps.engines`) never knows the format it writes: it calls, in
this order,

1. ``todo = sink.open(sw)``: prepare the output; the chunks still to compute;
2. ``sink.write_block(chunk, block)`` for each finished chunk, one at a time, in the
   engine's client thread; or, for a chunk a Dask worker wrote itself through
   ``sink.remote`` (a picklable region writer, or None where the sink has none),
   ``sink.record(chunk, counts)``;
3. ``result = sink.commit(seconds)`` once every chunk is in;
4. ``sink.close(error)`` on a failure, to undo what a half-made output must not keep.

The sinks: :class:`MemorySink` (an ``xarray.Dataset``), :class:`NetCDFSink` (computed in
memory, then written atomically) and :class:`~tetherdyn.maps.store.ZarrSink` (streamed,
resumable), chosen by suffix in :data:`tetherdyn.maps.outputs.SINKS`. A new format is a new
sink class and a row in that table.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.core.model import OSCILLATING
from tetherdyn.files import atomic as io

from .block import Block, ChunkCounts, put_block
from .schema import COUNTERS, build_dataset, empty_arrays, global_attrs, state_counters
from .spec import Chunk, SweepSpec

Notify = Callable[[str], None]


class Sink:
    """The interface of a sink (see the module docstring); the base writes nothing.

    Attributes
    ----------
    remote : object or None
        A picklable writer with ``open() -> arrays`` and ``write(arrays, chunk, block) ->
        ChunkCounts`` that a Dask worker writes through, or None: the worker returns the
        block and the client calls :meth:`write_block`.

    Examples
    --------
    >>> sink = MemorySink()
    >>> isinstance(sink, Sink) and sink.remote is None
    True
    """

    remote: Any = None

    @staticmethod
    def load() -> None:
        """Import the format library (start-up, not part of a map's seconds)."""

    def open(self, sw: SweepSpec) -> list[Chunk]:
        """Prepare the output of ``sw``; returns the chunks still to compute."""
        raise NotImplementedError

    def write_block(self, item: Chunk, block: Block) -> None:
        """Store one finished chunk."""
        raise NotImplementedError

    def record(self, item: Chunk, counts: ChunkCounts) -> None:
        """Account for a chunk that a worker wrote through :attr:`remote`."""
        raise NotImplementedError

    def commit(self, seconds: float) -> Any:
        """Complete the output after the last chunk (``seconds`` of compute); the result."""
        raise NotImplementedError

    def close(self, error: BaseException | None = None) -> None:
        """Clean up after ``error`` (None: nothing to undo); may raise a clearer error."""


class MemorySink(Sink):
    """A map or sweep held in memory; :meth:`commit` returns its ``xarray.Dataset``.

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> from tetherdyn.maps.engines import LocalEngine, run
    >>> ds = run(make_sweep([0.1, 1.4], [0.3], 10.0), MemorySink(), LocalEngine(1))
    >>> ds["state"].values.tolist(), ds.attrs["refined"]  # both cells next to a change
    ([[0, 1]], 2)
    """

    def open(self, sw: SweepSpec) -> list[Chunk]:
        """Every variable at its fill value; every chunk is to compute."""
        self.sw = sw
        self.arrays = empty_arrays(sw.shape, sw.base.schema)
        self.totals = ChunkCounts()
        return list(sw.items())

    def write_block(self, item: Chunk, block: Block) -> None:
        """Copy a chunk into the arrays and add its counts."""
        put_block(self.arrays, item, block)
        self.totals += block.counts(with_checksum=False)

    def commit(self, seconds: float) -> Any:
        """The Dataset, with the totals of :data:`~.schema.COUNTERS` in its attrs."""
        counters = {k: getattr(self.totals, k) for k in COUNTERS}
        counters.update(state_counters(self.sw.base.schema, self.arrays["state"]))
        return build_dataset(self.sw, self.arrays, global_attrs(self.sw, counters, seconds))


class NetCDFSink(MemorySink):
    """A NetCDF-4 file: the map computed in memory, then written to a temporary file moved
    into place (after a check of the free space); :meth:`commit` returns its summary.

    Parameters
    ----------
    path : pathlib.Path
        The file (its lock held by the caller).
    **_
        The options of other file sinks (``resume``, ``notify``), unused here.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> from tetherdyn.maps.engines import LocalEngine, run
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "m.nc"
    >>> run(make_sweep([0.1, 1.4], [0.3], 10.0), NetCDFSink(p), LocalEngine(1))["cells"]
    2
    """

    def __init__(self, path: Path, **_: Any) -> None:
        self.path = Path(path)

    def commit(self, seconds: float) -> dict[str, Any]:
        """Write the file; the summary of the map (:func:`summary`)."""
        ds = super().commit(seconds)
        io.write_netcdf(ds, self.path)
        return summary(ds)


def summary_of_counts(attrs: dict[str, Any], totals: ChunkCounts) -> dict[str, Any]:
    """The first figures of a map from its attrs and its counts.

    Parameters
    ----------
    attrs : dict
        The map's attrs (seconds, counters, R where it is scalar).
    totals : ChunkCounts
        Its cells and their counts.

    Returns
    -------
    dict
        cells, oscillating_fraction, seconds (s), refined, rechecked, changed, uncertain,
        ratio (where scalar) and tumbled_fraction.

    Examples
    --------
    >>> summary_of_counts({"seconds": 1.0}, ChunkCounts(cells=4, oscillating=1))["cells"]
    4
    """
    cells = totals.cells
    head = {
        "cells": cells,
        "oscillating_fraction": totals.oscillating / cells,
        "seconds": float(attrs.get("seconds", 0.0)),
        "refined": int(attrs.get("refined", 0)),
        "rechecked": int(attrs.get("rechecked", 0)),
        "changed": int(attrs.get("changed", 0)),
        "uncertain": totals.uncertain,
    }
    if "ratio" in attrs:
        head["ratio"] = attrs["ratio"]
    head["tumbled_fraction"] = totals.tumbled / cells
    return head


def summary(ds: Any) -> dict[str, Any]:
    """The figures a user wants first from a map or sweep held in memory.

    Parameters
    ----------
    ds : xarray.Dataset
        A map or sweep.

    Returns
    -------
    dict
        :func:`summary_of_counts`, then shape and dims.

    Examples
    --------
    >>> import tetherdyn as td
    >>> s = summary(td.retrieval_map([0.1, 1.4], [0.3], 10.0))
    >>> s["cells"], s["oscillating_fraction"], s["dims"]
    (2, 0.5, ['c', 'theta0'])
    """
    state = ds["state"].values
    totals = ChunkCounts(cells=int(state.size), oscillating=int(np.sum(state == OSCILLATING)),
                         uncertain=int(ds["uncertain"].values.sum()),
                         tumbled=int(ds["tumbled"].values.sum()))
    return {**summary_of_counts(ds.attrs, totals), "shape": [int(x) for x in state.shape],
            "dims": list(ds["state"].dims)}
