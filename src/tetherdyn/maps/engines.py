"""Multi-parameter sweeps (ratio x omega0 x c~ x theta0) on the local engine or on Dask.

A sweep is a set of 2-D maps that share the (c~, theta0) grid and every setting, one per
(R, omega0) pair. Scalar R or omega0 are attrs, arrays are dimensions: the result has dims
("ratio", "omega0", "c", "theta0") with the scalar ones left out, so a map
(:func:`tetherdyn.retrieval_map`) is the sweep with both scalar, computed by the same code.

Engines:

- ``local`` (default): the compiled kernels on a thread pool over this machine's cores
  (they release the GIL), chunks largest-cost first;
- ``dask``: Dask distributed, on an existing scheduler (``scheduler="tcp://host:port"``) or
  on a ``LocalCluster`` of ``workers`` processes started and stopped here. Tasks group
  chunks into about ``task_seconds`` (0.3 s) of estimated work (cost ~ cells x ln R / c~, at
  :data:`SECONDS_PER_COST` measured by ``benchmarks/sweep_scaling.py``), never one task per
  cell; the kernels are compiled once per worker by a worker plugin; with a Zarr output each
  task writes its chunks straight into the store and returns only counts, and the client
  records finished chunks. A killed worker's tasks are rerun by Dask: every chunk is
  computed the same way wherever it runs, so results equal the local engine's value for
  value.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import re
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from typing import Any

import numpy as np

from tetherdyn import __version__
from tetherdyn.core import checks as _checks
from tetherdyn.core import limits

from .api import (
    DEFAULT_STEP,
    VAR_ATTRS,
    VARIABLES,
    Block,
    MapSpec,
    compute_block,
    make_spec,
    memory_cells,
)

#: Most c~ rows in one compute block, the unit of work of the local engine's threads (a
#: storage chunk, sized for I/O, is cut into these), its fewest columns, and how many
#: blocks of equal estimated cost each thread gets over a whole job (small c~ rows cost
#: a thousand times more than large ones: without cutting them one block would hold back
#: the whole map).
BLOCK_ROWS = 8
MIN_BLOCK_COLS = 32
BLOCKS_PER_THREAD = 32
#: Target estimated work of one Dask task, s: a sweep needs several tasks per worker to
#: balance, and a task costs ~5 ms of overhead (benchmarks/sweep_scaling.py).
TASK_SECONDS = 0.1
#: Estimated seconds of one core per unit of chunk cost (cells x ln R / c~); measured on the
#: 1000 x 1000 map at R = 10 (about 2 core-seconds for 2.3e7 units).
SECONDS_PER_COST = 8.5e-8
COUNTERS = ("refined", "rechecked", "changed", "evaluations")

Lead = tuple[int, ...]
Item = tuple[Lead, int, int, slice, slice]
ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the shared 2-D settings and the swept R and omega0 values."""

    base: MapSpec
    ratios: np.ndarray
    omegas: np.ndarray
    ratio_dim: bool
    omega_dim: bool

    @property
    def lead_dims(self) -> tuple[str, ...]:
        return ("ratio",) * self.ratio_dim + ("omega0",) * self.omega_dim

    @property
    def lead_shape(self) -> tuple[int, ...]:
        return (self.ratios.size,) * self.ratio_dim + (self.omegas.size,) * self.omega_dim

    @property
    def dims(self) -> tuple[str, ...]:
        return (*self.lead_dims, "c", "theta0")

    @property
    def shape(self) -> tuple[int, ...]:
        return (*self.lead_shape, *self.base.shape)

    @property
    def chunks(self) -> tuple[int, ...]:
        return (1,) * len(self.lead_shape) + self.base.chunks

    @property
    def chunk_grid(self) -> tuple[int, ...]:
        return (*self.lead_shape, *self.base.chunk_grid())

    def spec(self, lead: Lead) -> MapSpec:
        k = 0
        ratio, omega = float(self.ratios[0]), float(self.omegas[0])
        if self.ratio_dim:
            ratio, k = float(self.ratios[lead[0]]), 1
        if self.omega_dim:
            omega = float(self.omegas[lead[k]])
        return replace(self.base, ratio=ratio, omega0=omega)

    def items(self) -> Iterator[Item]:
        for lead in np.ndindex(*self.lead_shape):
            for i, j, rows, cols in self.base.chunk_slices():
                yield tuple(int(x) for x in lead), i, j, rows, cols

    def cost(self, item: Item) -> float:
        return self.spec(item[0]).cost(item[3], item[4])

    def params(self) -> dict[str, Any]:
        """Parameters for attrs and resume checks (R and omega0 as values or lists)."""
        out = self.base.params()
        out["ratio"] = [float(x) for x in self.ratios] if self.ratio_dim else float(
            self.ratios[0])
        out["omega0"] = [float(x) for x in self.omegas] if self.omega_dim else float(
            self.omegas[0])
        return out


def _values(name: str, value: Any) -> tuple[np.ndarray, bool]:
    if np.ndim(value) == 0:
        return np.array([_checks.finite(name, value)]), False
    if np.size(value) > limits.MAX_SWEEP_VALUES:
        raise ValueError(f"{name} must have at most {limits.MAX_SWEEP_VALUES:,} values (one "
                         f"map each), got {np.size(value):,}")
    arr = _checks.finite_array(name, value)
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} values must be distinct, got {list(arr)}")
    return arr, True


def make_sweep(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, *,
               law: str = "exponential", criterion: str = "energy",
               hold: float | None = None, step: float = DEFAULT_STEP, margin: float = 1e-2,
               chunks: tuple[int, int] | None = None,
               max_cells: int | None = None, stop_ramp: float = 0.0,
               max_steps: float | None = limits.MAP_MAX_STEPS) -> SweepSpec:
    """Validate a sweep once: every (R, omega0) pair must make a valid map, and the whole
    sweep must fit the size caps and the work cap ``max_steps`` (fast-pass cell-steps, see
    :func:`work_steps`; None: no cap) of :mod:`tetherdyn.core.limits`."""
    max_steps = limits.check_cap("max_steps", max_steps)
    ratios, ratio_dim = _values("ratio", ratio)
    omegas, omega_dim = _values("omega0", omega0)
    for w in omegas:
        _checks.rate("omega0", w)
    base = None
    for r in ratios:
        spec = make_spec(theta0, c, float(r), float(omegas[0]), law=law, criterion=criterion,
                         hold=hold, step=step, margin=margin, chunks=chunks,
                         stop_ramp=stop_ramp)
        base = base or spec
    assert base is not None  # ratios is non-empty (checked above)
    sw = SweepSpec(base=base, ratios=ratios, omegas=omegas, ratio_dim=ratio_dim,
                   omega_dim=omega_dim)
    cells = float(np.prod(np.array(sw.shape, dtype=float)))
    if max_cells is not None and cells > max_cells:
        raise ValueError(
            f"a sweep of {cells:.3g} cells does not fit in memory here (at most "
            f"{max_cells:.3g}); write it to a .zarr store, which streams chunk by chunk")
    if cells > limits.MAX_CELLS:
        raise ValueError(f"a {'sweep' if sw.lead_dims else 'map'} of {cells:.3g} cells is more "
                         f"than {limits.MAX_CELLS:.3g}")
    n_chunks = float(np.prod(np.array(sw.chunk_grid, dtype=float)))
    if n_chunks > limits.MAX_CHUNKS:
        raise ValueError(f"a {'sweep' if sw.lead_dims else 'map'} of {n_chunks:.3g} chunks is "
                         f"more than {limits.MAX_CHUNKS:,}: use larger --chunks")
    limits.refuse(f"this {'sweep' if sw.lead_dims else 'map'} ({cells:.3g} cells)",
                  work_steps(sw), max_steps, "fast-pass cell-steps")
    return sw


def work_steps(sw: SweepSpec) -> float:
    """Upper estimate of the fast pass's work in cell-steps (before computing anything):
    the sum over cells of ceil(tau_r / step) steps of the reel-in, tau_r = |ln R / c~|, plus
    hold / step for the sign-change criterion. Cells that are certainly spinning stop
    early, so the real work is often less; the accuracy pass adds a few percent."""
    b = sw.base
    inv_c = float(np.sum(1.0 / np.abs(b.c)))
    logs = float(np.sum(np.abs(np.log(sw.ratios))))
    reel = logs * inv_c / b.step + sw.ratios.size * b.c.size  # + one per cell for ceil
    hold = b.hold / b.step if b.criterion == "sign-change" else 0.0
    per_theta = reel + hold * sw.ratios.size * b.c.size
    return per_theta * b.theta0.size * sw.omegas.size


# --------------------------------------------------------------------------- engines


def _blocks(sw: SweepSpec, it: Item, target: float) -> list[tuple[slice, list[slice]]]:
    """Compute blocks of a storage chunk, each of about ``target`` estimated cost or less.

    Consecutive c~ rows are grouped (at most ``BLOCK_ROWS``) while their cost stays under
    the target; a row costlier than the target on its own (small c~: a long reel-in) is cut
    into column pieces of at least ``MIN_BLOCK_COLS``, so that no single block holds the map
    back. Returns (rows, [column pieces]) per row group. ``compute_block`` gives each piece
    its theta0 halo, so the results do not depend on the split.
    """
    spec = sw.spec(it[0])
    rows, cols = it[3], it[4]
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


def run_local(sw: SweepSpec, todo: list[Item], consume: Callable[[Item, Block], None], *,
              threads: int | None = None, progress: ProgressFn | None = None) -> None:
    """Compute storage chunks on a thread pool and hand each, whole, to ``consume``.

    Storage chunks (sized for I/O) are cut into compute blocks of about the same estimated
    cost (``BLOCKS_PER_THREAD`` per thread over the whole job, see :func:`_blocks`; sized
    for load balance); chunks are taken largest estimated cost first, and the blocks of at
    most ``2 x threads`` chunks are in flight at once, so memory stays bounded. ``consume``
    runs in the calling thread (where it writes, overlapping the threads' compute) as each
    chunk completes. On an exception or KeyboardInterrupt the pending blocks are cancelled;
    finished chunks were consumed.
    """
    n = threads or os.cpu_count() or 1
    costs = {id(it): sw.cost(it) for it in todo}
    order = sorted(todo, key=lambda it: -costs[id(it)])
    target = max(sum(costs.values()) / (BLOCKS_PER_THREAD * n), 1e-300)
    done = 0
    if progress:
        progress(0, len(order))
    pool = ThreadPoolExecutor(max_workers=n)
    parts: dict[int, list[list[Block | None]]] = {}

    def start(k: int) -> dict[Any, tuple[int, int, int]]:
        it = order[k]
        spec = sw.spec(it[0])
        groups = _blocks(sw, it, target)
        parts[k] = [[None] * len(pieces) for _, pieces in groups]
        return {pool.submit(compute_block, spec, rows, c): (k, g, p)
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


def plan_tasks(sw: SweepSpec, todo: list[Item], task_seconds: float = TASK_SECONDS
               ) -> list[list[Item]]:
    """Group chunks into tasks of about ``task_seconds`` of estimated work, heaviest first.

    Consecutive chunks of one map and column block have similar cost, so they are grouped
    in that order; a chunk heavier than the target is a task of its own.
    """
    order = sorted(todo, key=lambda it: (it[0], it[2], it[1]))
    tasks: list[list[Item]] = []
    current: list[Item] = []
    load = 0.0
    for it in order:
        est = sw.cost(it) * SECONDS_PER_COST
        if current and (load + est > task_seconds or current[-1][0] != it[0]
                        or current[-1][2] != it[2]):
            tasks.append(current)
            current, load = [], 0.0
        current.append(it)
        load += est
    if current:
        tasks.append(current)
    return sorted(tasks, key=lambda t: -sum(sw.cost(it) for it in t))


def _task(sw: SweepSpec, items: list[Item], path: str | None) -> list[tuple[Item, Any]]:
    """A Dask task: compute chunks; write them into the Zarr store at ``path`` if given and
    return their counts, else return the blocks."""
    out = []
    group = None
    if path is not None:
        import zarr

        group = zarr.open_group(path, mode="r+", use_consolidated=False)
    for it in items:
        block = compute_block(sw.spec(it[0]), it[3], it[4])
        if group is not None:
            put_block(group, it, block)
            out.append((it, chunk_counts(block)))
        else:
            out.append((it, block))
    return out


def put_block(arrays: Any, it: Item, block: Block) -> None:
    """Write a chunk's variables into its region of ``arrays`` (numpy arrays or a Zarr
    group: anything indexable by variable name, then by region)."""
    region = (*it[0], it[3], it[4])
    for k in VARIABLES:
        arrays[k][region] = getattr(block, k)


def chunk_counts(block: Block, *, with_checksum: bool = True) -> list[int]:
    """Counts of one finished chunk and its checksum, in the order of ``store.STATS[1:]``
    (without the checksum when ``with_checksum`` is False: an in-memory result needs none)."""
    counts = [block.refined, block.rechecked, block.changed, block.evals,
              int(block.state.size), int(np.sum(block.state == 0)),
              int(block.uncertain.sum()), int(block.tumbled.sum())]
    if with_checksum:
        counts.append(checksum({k: getattr(block, k) for k in VARIABLES}))
    return counts


def checksum(arrays: Any) -> int:
    """BLAKE2b (8 bytes, as a signed int64) of a chunk's variables as stored: each in its
    stored dtype, C order, in the order of ``VARIABLES``."""
    import hashlib

    h = hashlib.blake2b(digest_size=8)
    for k in VARIABLES:
        h.update(np.ascontiguousarray(arrays[k], dtype=DTYPE[k]).tobytes())
    return int.from_bytes(h.digest(), "little", signed=True)


#: A scheduler address: tcp:// or tls://, a host name, IPv4 or [IPv6] address, and a port.
SCHEDULER_ADDRESS = re.compile(
    r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,251}[A-Za-z0-9])?)"
    r":([0-9]{1,5})", re.ASCII)
#: Seconds to connect to a scheduler and finish Dask's handshake with it.
CONNECT_TIMEOUT = 5.0


def connect(address: str, timeout: float = CONNECT_TIMEOUT) -> Any:
    """A Dask client on the scheduler at ``address`` (tcp://HOST:PORT or tls://HOST:PORT).

    The connection and Dask's handshake are bounded by ``timeout`` seconds (the client's
    own timeout and distributed's comm timeouts ``distributed.comm.timeouts.connect`` and
    ``.tcp``). A malformed address, or one where no Dask scheduler answers in time (nothing
    listening, an HTTP server, an echo server, a listener that never replies), is one
    :class:`ValueError`.
    """
    import logging

    import dask
    from distributed import Client

    shown = address if isinstance(address, str) and len(address) <= 80 else (
        repr(address)[:77] + "...")
    m = SCHEDULER_ADDRESS.fullmatch(address) if isinstance(address, str) else None
    if m is None or not 1 <= int(m.group(3)) <= 65535:
        raise ValueError(f"malformed scheduler address {shown!r}; use tcp://HOST:PORT or "
                         "tls://HOST:PORT (port 1-65535)")
    timeout = _checks.positive("scheduler timeout (s)", timeout)
    quiet = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    levels = [lg.level for lg in quiet]
    fail = f"cannot reach a Dask scheduler at {shown} within {timeout:g} s"
    # distributed's keep-alive timeout must be >= 11 s (it probes 10 times); the connect
    # timeout and the bounded probe below bound the handshake itself.
    config = {"distributed.comm.timeouts.connect": f"{timeout}s",
              "distributed.comm.timeouts.tcp": f"{max(11.0, 2 * timeout)}s"}
    try:
        for lg in quiet:
            lg.setLevel(logging.CRITICAL)
        with dask.config.set(config):
            kind = _probe(address, timeout)
            if kind != "Scheduler":
                raise ValueError(f"{fail} ({kind})")
            try:
                return Client(address, timeout=timeout)
            except Exception as exc:
                raise ValueError(f"{fail} ({type(exc).__name__})") from None
    finally:
        for lg, lv in zip(quiet, levels, strict=True):
            lg.setLevel(lv)


def _probe(address: str, timeout: float) -> str:
    """Ask the peer at ``address`` who it is, within ``timeout`` seconds (in a thread of
    its own, so that a peer that never answers cannot hold the caller).

    Returns "Scheduler" for a Dask scheduler, else why not, in a few words.
    """
    import asyncio
    import threading

    from distributed.comm import connect as dask_connect

    result: list[str] = []

    async def ask() -> str:
        comm = await dask_connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            reply = await comm.read()
        finally:
            comm.abort()
        if isinstance(reply, dict) and reply.get("type") == "Scheduler":
            return "Scheduler"
        return "the peer is not a Dask scheduler"

    def run() -> None:
        try:
            # a second more than distributed's own connect timeout, whose error says more
            result.append(asyncio.run(asyncio.wait_for(ask(), timeout + 1.0)))
        except TimeoutError:
            result.append("no answer")
        except OSError as exc:
            result.append(f"nothing answers there: {exc.strerror or type(exc).__name__}")
        except Exception as exc:  # what a peer that does not speak Dask's protocol causes
            result.append(f"the peer does not speak Dask's protocol: {type(exc).__name__}")

    thread = threading.Thread(target=run, name="tetherdyn-dask-probe", daemon=True)
    thread.start()
    thread.join(timeout + 3.0)
    return result[0] if result else "no answer"


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None,
                timeout: float = 5.0) -> Iterator[Any]:
    """A Dask client on ``scheduler``, or on a LocalCluster of ``workers`` processes.

    An address that is malformed or where no Dask scheduler answers within ``timeout``
    seconds is a :class:`ValueError` (see :func:`connect`), raised before anything is
    written.
    """
    import logging

    from distributed import Client, LocalCluster

    if (scheduler is None) == (workers is None):
        raise ValueError("give a scheduler address or a number of workers for Dask")
    if scheduler is not None:
        client = connect(scheduler, timeout)
        cluster = None
    else:
        n = int(workers)  # type: ignore[arg-type]
        if not 1 <= n <= limits.MAX_LOCAL_WORKERS:
            raise ValueError(f"--workers must be from 1 to {limits.MAX_LOCAL_WORKERS}, got {n}")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    try:
        from ._dask_plugin import WarmUp

        client.register_plugin(WarmUp())
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_dask(sw: SweepSpec, todo: list[Item], consume: Callable[[Item, Any], None],
             client: Any, *, path: str | None = None, progress: ProgressFn | None = None,
             task_seconds: float = 0.3) -> None:
    """Compute chunks on Dask; ``consume(item, counts or block)`` runs on the client."""
    from distributed import as_completed

    tasks = plan_tasks(sw, todo, task_seconds)
    spec_future = client.scatter(sw, broadcast=True)
    done = 0
    if progress:
        progress(0, len(todo))
    futures = [client.submit(_task, spec_future, items, path, pure=False) for items in tasks]
    try:
        for fut in as_completed(futures):
            for it, payload in fut.result():
                consume(it, payload)
                done += 1
            if progress:
                progress(done, len(todo))
    finally:
        client.cancel(futures)


# --------------------------------------------------------------------------- datasets


#: Global attributes of every map file (CF 1.10, section 2.6.2).
REFERENCES = (
    "Analysis and Design for No-Spin Tethered Satellite Retrieval (engineering note), "
    "Fig. 6 and eqs. 1-21, with the corrections of the tetherdyn model notes; "
    "S. Blanes, P.C. Moan, J. Comput. Appl. Math. 142 (2002) 313-330 (fast integrator); "
    "E. Hairer, S.P. Norsett, G. Wanner, Solving ODEs I (1993), DOP853 (reference)")


def dataset_attrs(sw: SweepSpec, counters: dict[str, int], seconds: float) -> dict[str, Any]:
    """The attrs that make a map or sweep reproducible, CF global attributes included."""
    created = datetime.now(UTC).isoformat(timespec="seconds")
    attrs: dict[str, Any] = {
        "Conventions": "CF-1.10",
        "title": "tetherdyn theta0-c~ retrieval map" + (" sweep" if sw.lead_dims else ""),
        "institution": "computed with tetherdyn",
        "source": f"tetherdyn {__version__}: planar rigid dumbbell on a circular orbit, "
                  f"{sw.base.law} length law, batch map engine",
        "history": f"{created} tetherdyn {__version__}: map computed",
        "references": REFERENCES,
        "comment": "state 0 oscillating, 1 spinning prograde, 2 spinning retrograde after "
                   "the reel-in; angles in rad, rates and durations nondimensional "
                   "(tau = Omega t)",
        "tetherdyn_version": __version__,
        "created": created,
        "fast_integrator": "conformally symplectic splitting, Blanes-Moan SRKN_6b order-4 "
                           "composition (exact drift with reel-in, kick by gravity gradient)",
        "reference_integrator": "DOP853 (compiled), rtol=ref_rtol, atol=ref_atol",
        "seconds": seconds,
    }
    params = sw.params()
    for dim in sw.lead_dims:  # swept values are coordinates, not attrs
        params.pop(dim)
    attrs.update(params)
    attrs.update(counters)
    return attrs


#: CF attributes of the swept coordinates.
RATIO_ATTRS = {"long_name": "length ratio R = L_i / L_f of the reel-in", "units": "1"}
OMEGA0_ATTRS = {"long_name": "initial rate d theta / d tau (tau = Omega t)", "units": "1"}


def coords(sw: SweepSpec) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if sw.ratio_dim:
        out["ratio"] = ("ratio", sw.ratios, RATIO_ATTRS)
    if sw.omega_dim:
        out["omega0"] = ("omega0", sw.omegas, OMEGA0_ATTRS)
    out["c"] = ("c", sw.base.c, VAR_ATTRS["c"])
    out["theta0"] = ("theta0", sw.base.theta0, VAR_ATTRS["theta0"])
    return out


def build_dataset(sw: SweepSpec, arrays: dict[str, np.ndarray], attrs: dict[str, Any]) -> Any:
    """Assemble arrays, coordinates and attrs into an ``xarray.Dataset``."""
    import xarray as xr

    from . import accessor  # noqa: F401  (registers ds.tetherdyn)

    data = {k: (sw.dims, arrays[k], VAR_ATTRS[k]) for k in VARIABLES}
    return xr.Dataset(data, coords=coords(sw), attrs=attrs)


FILL: dict[str, Any] = {"energy": np.nan, "state": -1, "amplitude": np.nan, "tumbled": False,
                        "uncertain": False}
DTYPE: dict[str, Any] = {"energy": np.float64, "state": np.int8, "amplitude": np.float64,
                         "tumbled": np.bool_, "uncertain": np.bool_}


def compute_in_memory(sw: SweepSpec, *, threads: int | None = None, client: Any = None,
                      progress: ProgressFn | None = None) -> Any:
    """Compute a whole validated sweep into memory (local threads, or Dask's ``client``)."""
    t0 = time.perf_counter()
    arrays = {k: np.full(sw.shape, FILL[k], DTYPE[k]) for k in VARIABLES}
    counters = dict.fromkeys(COUNTERS, 0)

    def consume(it: Item, block: Block) -> None:
        put_block(arrays, it, block)
        for k, v in zip(COUNTERS, chunk_counts(block, with_checksum=False)[:4], strict=True):
            counters[k] += v

    todo = list(sw.items())
    if client is None:
        run_local(sw, todo, consume, threads=threads, progress=progress)
    else:
        run_dask(sw, todo, consume, client, progress=progress)
    return build_dataset(sw, arrays, dataset_attrs(sw, counters, time.perf_counter() - t0))


def sweep(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, *, law: str = "exponential",
          criterion: str = "energy", hold: float | None = None, step: float = DEFAULT_STEP,
          margin: float = 1e-2, chunks: tuple[int, int] | None = None,
          threads: int | None = None, scheduler: str | None = None,
          workers: int | None = None, out: str | os.PathLike[str] | None = None,
          resume: bool = False, force: bool = False,
          progress: ProgressFn | None = None, stop_ramp: float = 0.0,
          max_steps: float | None = limits.MAP_MAX_STEPS) -> Any:
    """Sweep theta0 x c~ x R x omega0 and return an ``xarray.Dataset``.

    ``ratio`` and ``omega0`` are scalars (attrs) or 1-D arrays (dimensions). The local
    engine runs unless ``scheduler`` (a Dask address) or ``workers`` (a LocalCluster of that
    many processes) is given. With ``out`` (.zarr or .nc) the sweep is written there (Zarr
    streamed chunk by chunk and resumable) and the stored Dataset is returned.
    ``stop_ramp`` is the duration D of the smooth stop (:mod:`tetherdyn.core.laws`).
    ``max_steps`` caps the estimated work (:func:`work_steps`; None: no cap).
    """
    from . import store

    sw = make_sweep(theta0, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                    step=step, margin=margin, chunks=chunks, stop_ramp=stop_ramp,
                    max_cells=None if out is not None and str(out).endswith(".zarr")
                    else memory_cells(), max_steps=max_steps)
    if threads is not None and (isinstance(threads, bool) or not
                                1 <= int(threads) <= limits.MAX_THREADS):
        raise ValueError(f"threads must be from 1 to {limits.MAX_THREADS}, got {threads!r}")
    if out is not None:
        store.check_target(out, sw, resume=resume, force=force)
    use_dask = scheduler is not None or workers is not None
    with (dask_client(scheduler, workers) if use_dask else contextlib.nullcontext()) as client:
        if out is None:
            return compute_in_memory(sw, threads=threads, client=client, progress=progress)
        store.write_map(sw, out, resume=resume, force=force, threads=threads,
                        client=client, progress=progress)
    return store.open_map(out)


