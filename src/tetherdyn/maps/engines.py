"""The engines that compute a sweep's chunks and hand them to a sink: local threads or Dask.

- :class:`LocalEngine` (default): the compiled kernels on a thread pool over this machine's
  cores (they release the GIL), chunks largest-cost first;
- :class:`DaskEngine`: Dask distributed, on a client from
  :func:`tetherdyn.maps.cluster.dask_client`. Tasks group chunks into about
  ``task_seconds`` of estimated work (cost ~ cells x ln R / c~, at
  :data:`SECONDS_PER_COST` measured by ``benchmarks/sweep_scaling.py``), never one task per
  cell; the kernels are compiled once
  per worker by a worker plugin; where the sink has a region writer (``sink.remote``: a
  Zarr store) each task writes its chunks straight into the output and returns only
  counts, and the client records finished chunks. A killed worker's tasks are rerun by
  Dask: every chunk is computed the same way wherever it runs, so results equal the local
  engine's value for value.

Both write only through the sink interface (:mod:`tetherdyn.maps.sinks`): no engine knows
a file format. :func:`run` is the whole job: open the sink, run the engine, commit.
"""

from __future__ import annotations

import itertools
import math
import os
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from typing import Any

import numpy as np

from .block import Block
from .models import compute
from .sinks import Sink
from .spec import Chunk, SweepSpec

#: Most c~ rows in one compute block, the unit of work of the local engine's threads (a
#: storage chunk, sized for I/O, is cut into these), its fewest columns, and how many
#: blocks of equal estimated cost each thread gets over a whole job (small c~ rows cost
#: a thousand times more than large ones: without cutting them one block would hold back
#: the whole map).
BLOCK_ROWS = 8
MIN_BLOCK_COLS = 32
BLOCKS_PER_THREAD = 32
#: Target estimated work of one Dask task, s: a sweep needs several tasks per worker to
#: balance, and a task costs ~5 ms of overhead (benchmarks/sweep_scaling.py). A job too
#: small for :data:`TASKS_PER_SLOT` tasks of that size per worker thread gets smaller
#: tasks, down to :data:`MIN_TASK_SECONDS` (3 tasks of 0.3 s on 2 workers finish in the
#: time of 2: an efficiency of 75 % at best).
TASK_SECONDS = 0.3
TASKS_PER_SLOT = 4
MIN_TASK_SECONDS = 0.04
#: Estimated seconds of one core per unit of chunk cost (cells x ln R / c~); measured on the
#: 1000 x 1000 map at R = 10 (about 2 core-seconds for 2.3e7 units).
SECONDS_PER_COST = 8.5e-8
#: Smallest target cost of a compute block (a job of no cost still needs a positive one).
MIN_TARGET = 1e-300

ProgressFn = Callable[[int, int], None]

def _blocks(sw: SweepSpec, it: Chunk, target: float) -> list[tuple[slice, list[slice]]]:
    """Compute blocks of a storage chunk, each of about ``target`` estimated cost or less.

    Consecutive c~ rows are grouped (at most ``BLOCK_ROWS``) while their cost stays under
    the target; a row costlier than the target on its own (small c~: a long reel-in) is cut
    into column pieces of at least ``MIN_BLOCK_COLS``, so that no single block holds the map
    back. Returns (rows, [column pieces]) per row group. ``compute_block`` gives each piece
    its theta0 halo, so the results do not depend on the split.
    """
    spec = sw.spec(it.lead)
    rows, cols = it.rows, it.cols
    n_cols = cols.stop - cols.start
    out: list[tuple[slice, list[slice]]] = []
    start, load = rows.start, 0.0
    for r in range(rows.start, rows.stop):
        row = spec.cost(slice(r, r + 1), cols)
        if row > target:
            if r > start:
                out.append((slice(start, r), [cols]))
            k = max(1, min(math.ceil(row / target), n_cols // MIN_BLOCK_COLS))
            edges = np.linspace(cols.start, cols.stop, k + 1).round().astype(int)
            out.append((slice(r, r + 1), [slice(int(a), int(b))
                                          for a, b in itertools.pairwise(edges)]))
            start, load = r + 1, 0.0
            continue
        if r > start and (load + row > target or r - start >= BLOCK_ROWS):
            out.append((slice(start, r), [cols]))
            start, load = r, 0.0
        load += row
    if start < rows.stop:
        out.append((slice(start, rows.stop), [cols]))
    return out


def run_local(sw: SweepSpec, todo: list[Chunk], consume: Callable[[Chunk, Block], None], *,
              threads: int | None = None, progress: ProgressFn | None = None) -> None:
    """Compute storage chunks on a thread pool and hand each, whole, to ``consume``
    (the local engine's loop; :class:`LocalEngine` runs it with ``sink.write_block``).

    Storage chunks (sized for I/O) are cut into compute blocks of about the same estimated
    cost (``BLOCKS_PER_THREAD`` per thread over the whole job, see :func:`_blocks`; sized
    for load balance); chunks are taken largest estimated cost first, and the blocks of at
    most ``2 x threads`` chunks are in flight at once, so memory stays bounded. ``consume``
    runs in the calling thread (where it writes, overlapping the threads' compute) as each
    chunk completes. On an exception or KeyboardInterrupt the pending blocks are cancelled;
    finished chunks were consumed.

    Parameters
    ----------
    sw : SweepSpec
    todo : list of Chunk
        The chunks to compute.
    consume : callable
        ``consume(chunk, block)``, e.g. a sink's ``write_block``.
    threads : int, optional
        Threads (default: all cores).
    progress : callable, optional
        Called as ``progress(chunks done, chunks)``.

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> sw = make_sweep([0.1, 1.4], [0.3, 0.6], 10.0, chunks=(1, 2))
    >>> got = []
    >>> run_local(sw, list(sw.items()), lambda ch, b: got.append(ch.i), threads=1)
    >>> sorted(got)
    [0, 1]
    """
    n = threads or os.cpu_count() or 1
    costs = {id(it): sw.cost(it) for it in todo}
    order = sorted(todo, key=lambda it: -costs[id(it)])
    target = max(sum(costs.values()) / (BLOCKS_PER_THREAD * n), MIN_TARGET)
    done = 0
    if progress:
        progress(0, len(order))
    pool = ThreadPoolExecutor(max_workers=n)
    parts: dict[int, list[list[Block | None]]] = {}

    def start(k: int) -> dict[Any, tuple[int, int, int]]:
        it = order[k]
        spec = sw.spec(it.lead)
        groups = _blocks(sw, it, target)
        parts[k] = [[None] * len(pieces) for _, pieces in groups]
        return {pool.submit(compute, spec, rows, c): (k, g, p)
                for g, (rows, pieces) in enumerate(groups) for p, c in enumerate(pieces)}

    try:
        futures: dict[Any, tuple[int, int, int]] = {}
        nxt = 0
        while nxt < len(order) and len(parts) < 2 * n:
            futures.update(start(nxt))
            nxt += 1
        while futures:
            finished, _ = wait(futures, return_when=FIRST_COMPLETED)
            for fut in finished:
                k, g, p = futures.pop(fut)
                parts[k][g][p] = fut.result()
                if any(x is None for grp in parts[k] for x in grp):
                    continue
                groups = parts.pop(k)
                rows = [Block.stack(grp, axis=1) for grp in groups]  # type: ignore[arg-type]
                block = Block.stack(rows)
                consume(order[k], block)
                done += 1
                if progress:
                    progress(done, len(order))
                if nxt < len(order):
                    futures.update(start(nxt))
                    nxt += 1
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def plan_tasks(sw: SweepSpec, todo: list[Chunk], task_seconds: float = TASK_SECONDS,
               slots: int = 1) -> list[list[Chunk]]:
    """Group chunks into tasks of about ``task_seconds`` of estimated work (less when the
    job is too small to give each of ``slots`` worker threads :data:`TASKS_PER_SLOT` such
    tasks, but not under :data:`MIN_TASK_SECONDS`), heaviest first.

    Consecutive chunks of one map and column block have similar cost, so they are grouped
    in that order; a chunk heavier than the target is a task of its own.

    Parameters
    ----------
    sw : SweepSpec
    todo : list of Chunk
        The chunks to compute.
    task_seconds : float, optional
        Target estimated work of one task, s (at :data:`SECONDS_PER_COST`).
    slots : int, optional
        Worker threads the tasks are shared among.

    Returns
    -------
    list of list of Chunk
        The tasks, largest estimated cost first.

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> sw = make_sweep([0.1, 0.2], [0.3, 0.6], 10.0, chunks=(1, 2))
    >>> [len(t) for t in plan_tasks(sw, list(sw.items()), 1.0)]  # one cheap task
    [2]
    """
    order = sorted(todo, key=lambda it: (it.lead, it.j, it.i))
    costs = {id(it): sw.cost(it) for it in order}  # each chunk's estimate, once
    total = sum(costs.values()) * SECONDS_PER_COST
    task_seconds = min(task_seconds, max(MIN_TASK_SECONDS,
                                         total / (TASKS_PER_SLOT * max(1, slots))))
    tasks: list[list[Chunk]] = []
    current: list[Chunk] = []
    load = 0.0
    for it in order:
        est = costs[id(it)] * SECONDS_PER_COST
        if current and (load + est > task_seconds or current[-1].lead != it.lead
                        or current[-1].j != it.j):
            tasks.append(current)
            current, load = [], 0.0
        current.append(it)
        load += est
    if current:
        tasks.append(current)
    return sorted(tasks, key=lambda t: -sum(costs[id(it)] for it in t))




def _task(sw: SweepSpec, items: list[Chunk], writer: Any) -> list[tuple[Chunk, Any]]:
    """A Dask task: compute chunks; write them through ``writer`` (the sink's region
    writer) and return their counts, or, without one, return the blocks."""
    out = []
    arrays = writer.open() if writer is not None else None
    for it in items:
        block = compute(sw.spec(it.lead), it.rows, it.cols)
        out.append((it, writer.write(arrays, it, block) if writer is not None else block))
    return out


class LocalEngine:
    """The compiled kernels on a thread pool of this machine (:func:`run_local`).

    Parameters
    ----------
    threads : int, optional
        Threads (default: all cores).

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> from tetherdyn.maps.sinks import MemorySink
    >>> run(make_sweep([0.1, 1.4], [0.3], 10.0), MemorySink(), LocalEngine(2)).sizes["theta0"]
    2
    """

    def __init__(self, threads: int | None = None) -> None:
        self.threads = threads

    def run(self, sw: SweepSpec, todo: list[Chunk], sink: Sink,
            progress: ProgressFn | None = None) -> None:
        """Compute the chunks ``todo`` and write each through ``sink.write_block``."""
        run_local(sw, todo, sink.write_block, threads=self.threads, progress=progress)


class ClusterLost(ValueError):
    """The Dask cluster lost the work: its workers died or left, so the scheduler killed or
    forgot a task (a :class:`ValueError`: the CLI prints one ``error:`` line, exit 2). The
    chunks finished before are kept where the output keeps them (a .zarr store).

    Parameters
    ----------
    done, total : int
        Chunks finished, and of the run.
    cause : BaseException
        What Dask raised (``KilledWorker``, ``FutureCancelledError``).

    Examples
    --------
    >>> print(ClusterLost(3, 40, RuntimeError("x")))  # doctest: +NORMALIZE_WHITESPACE
    the Dask cluster lost the work after 3 of 40 chunks (RuntimeError: its workers died or
    left); a .zarr store keeps the finished chunks: start workers and run again with --resume
    """

    def __init__(self, done: int, total: int, cause: BaseException) -> None:
        super().__init__(f"the Dask cluster lost the work after {done} of {total} chunks "
                         f"({type(cause).__name__}: its workers died or left); a .zarr "
                         "store keeps the finished chunks: start workers and run again "
                         "with --resume")


class DaskEngine:
    """Dask distributed (see the module docstring).

    Parameters
    ----------
    client : distributed.Client
        A client, e.g. from :func:`tetherdyn.maps.cluster.dask_client`.
    task_seconds : float, optional
        Target estimated work of one task, s (:func:`plan_tasks`).

    Examples
    --------
    >>> DaskEngine(client=None).task_seconds
    0.3
    """

    def __init__(self, client: Any, task_seconds: float = TASK_SECONDS) -> None:
        self.client = client
        self.task_seconds = task_seconds

    def run(self, sw: SweepSpec, todo: list[Chunk], sink: Sink,
            progress: ProgressFn | None = None) -> None:
        """Compute the chunks ``todo`` on Dask; each task writes through ``sink.remote``
        where the sink has one (then the client calls ``sink.record``), else the client
        writes the returned blocks through ``sink.write_block``."""
        from distributed import as_completed
        from distributed.client import FutureCancelledError
        from distributed.scheduler import KilledWorker

        client = self.client
        tasks = plan_tasks(sw, todo, self.task_seconds,
                           sum(client.nthreads().values()) or 1)
        spec_future = client.scatter(sw, broadcast=True)
        writer = sink.remote
        done = 0
        if progress:
            progress(0, len(todo))
        futures = [client.submit(_task, spec_future, items, writer, pure=False)
                   for items in tasks]
        try:
            for fut in as_completed(futures):
                try:
                    finished = fut.result()
                except (FutureCancelledError, KilledWorker) as exc:
                    raise ClusterLost(done, len(todo), exc) from None
                for it, payload in finished:
                    if writer is None:
                        sink.write_block(it, payload)
                    else:
                        sink.record(it, payload)
                    done += 1
                if progress:
                    progress(done, len(todo))
        finally:
            client.cancel(futures)


def run(sw: SweepSpec, sink: Sink, engine: LocalEngine | DaskEngine | None = None,
        progress: ProgressFn | None = None) -> Any:
    """Compute a validated sweep into ``sink`` with ``engine``; the sink's result.

    Parameters
    ----------
    sw : SweepSpec
        The sweep (:func:`tetherdyn.maps.inputs.make_sweep`).
    sink : Sink
        Where the chunks go (:mod:`tetherdyn.maps.sinks`).
    engine : LocalEngine or DaskEngine, optional
        Default: ``LocalEngine()`` on all cores.
    progress : callable, optional
        Called as ``progress(chunks done, chunks)``.

    Returns
    -------
    object
        ``sink.commit(seconds)``: a Dataset for a :class:`~.sinks.MemorySink`, a summary
        dict for a file.

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> from tetherdyn.maps.sinks import MemorySink
    >>> ds = run(make_sweep([0.1, 1.4], [0.3], [5.0, 10.0]), MemorySink())
    >>> ds["state"].dims
    ('ratio', 'c', 'theta0')
    """
    engine = engine if engine is not None else LocalEngine()
    todo = sink.open(sw)
    t0 = time.perf_counter()  # seconds of computing: a resumed store's checks are not
    try:
        engine.run(sw, todo, sink, progress)
        result = sink.commit(time.perf_counter() - t0)
    except BaseException as exc:
        sink.close(exc)
        raise
    sink.close(None)
    return result
