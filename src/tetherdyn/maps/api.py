"""theta0-c~ retrieval maps (the note's Fig. 6) and sweeps: the public face of the maps.

For every cell (c~, theta0) of a grid, with initial rate omega0 and length ratio R, the cell
is reeled in for tau_r = ln(R)/c~ and classified (:mod:`tetherdyn.maps.criteria`) by the
pendulum energy E at the end (model notes section 4): 0 oscillating (E < 3/2), 1 spinning
prograde, 2 spinning retrograde. The note's own test (sign changes of theta' during a hold)
is ``criterion="sign-change"``.

:func:`sweep` computes theta0 x c~ x R x omega0, :func:`retrieval_map` is its 2-D case,
:func:`open_map` reads a stored one and :func:`run_store` is what ``tetherdyn map`` and
``tetherdyn sweep`` call. How the package fits together, from the bottom:

- :mod:`tetherdyn.numerics` (below the maps): the compiled kernels (plain floats and arrays);
  ``lawcodes``: the laws by name, each one's code and parameters for them;
- ``schema``: the Dataset's variables, attrs, fills and coordinates, in one place;
- ``criteria``, ``spec``, ``inputs``: what a map is, validated once;
- ``block``: the fast and accuracy passes of one block of cells (the planar model's);
- ``models``: what a model (planar, spatial) provides, behind a short contract: its block,
  its reference, its schema (variables, state codes) and its capabilities;
- ``sinks``, ``store``, ``store_layout``: where chunks go (memory, NetCDF, Zarr);
- ``engines``, ``cluster``: local threads or Dask, writing only through a sink;
- ``outputs``: which sink writes a path, the checks before any work, locks;
- ``boundary``: class boundaries refined below the grid spacing;
- ``api``: this module.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from typing import Any

from tetherdyn._lazy import moved_names
from tetherdyn.core import limits

from .cluster import dask_client
from .engines import DaskEngine, LocalEngine, ProgressFn, run
from .inputs import (
    make_sweep,
    memory_cells,
)
from .outputs import check_target, open_map, write_map
from .sinks import MemorySink, Notify
from .spec import (
    DEFAULT_MARGIN,
    DEFAULT_STEP,
    SweepSpec,
)

#: Names this module used to re-export, each with the module that defines it: they still
#: import from here, with a DeprecationWarning, until 0.2.
MOVED = {
    **dict.fromkeys(("Block", "compute_block", "load_kernels", "reference", "warm_up"),
                    "tetherdyn.maps.block"),
    "CRITERIA": "tetherdyn.maps.criteria",
    **dict.fromkeys(("DEFAULT_SIGN_CHANGE_HOLD", "build_grid", "default_chunks", "make_spec",
                     "work_steps"), "tetherdyn.maps.inputs"),
    **dict.fromkeys(("STATE_NAMES", "VARIABLES"), "tetherdyn.maps.schema"),
    "summary": "tetherdyn.maps.sinks",
    **dict.fromkeys(("MapSpec", "SPIN_EXIT_MARGIN", "as_sweep"), "tetherdyn.maps.spec"),
}
__getattr__ = moved_names(__name__, MOVED)


def check_engine(threads: Any, scheduler: str | None, workers: int | None,
                  flag: str = "threads") -> None:
    """One engine, and a thread count in range (``flag``: its name in the message)."""
    if scheduler is not None and workers is not None:
        raise ValueError("give --scheduler or --workers, not both")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or not 1 <= threads <= limits.MAX_THREADS):
        raise ValueError(f"{flag} must be from 1 to {limits.MAX_THREADS}, got {threads!r}")


def client_of(scheduler: str | None, workers: int | None) -> Any:
    """The Dask client of ``scheduler`` or ``workers``, or a null context (local engine)."""
    if scheduler is None and workers is None:
        return contextlib.nullcontext()
    return dask_client(scheduler, workers)


def compute_in_memory(sw: SweepSpec, *, threads: int | None = None, client: Any = None,
                      progress: ProgressFn | None = None) -> Any:
    """Compute a validated sweep into memory (local threads, or Dask's ``client``).

    Parameters
    ----------
    sw : SweepSpec
    threads : int, optional
        Local engine threads (default: all cores).
    client : distributed.Client, optional
        Selects the Dask engine.
    progress : callable, optional
        Called as ``progress(chunks done, chunks)``.

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    >>> compute_in_memory(make_sweep([0.1, 1.4], [0.3], 10.0))["state"].values.tolist()
    [[0, 1]]
    """
    engine = LocalEngine(threads) if client is None else DaskEngine(client)
    return run(sw, MemorySink(), engine, progress)


def sweep(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, *, law: str = "exponential",  # noqa: PLR0913 (td.sweep: documented keyword-only options)
          criterion: str = "energy", hold: float | None = None, step: float = DEFAULT_STEP,
          margin: float = DEFAULT_MARGIN, chunks: tuple[int, int] | None = None,
          threads: int | None = None, scheduler: str | None = None,
          workers: int | None = None, out: str | os.PathLike[str] | None = None,
          resume: bool = False, force: bool = False,
          progress: ProgressFn | None = None, stop_ramp: float = 0.0,
          max_steps: float | None = limits.MAP_MAX_STEPS) -> Any:
    """Sweep theta0 x c~ x R x omega0 and return an ``xarray.Dataset``.

    Parameters
    ----------
    theta0 : array_like
        Initial angles (rad), 1-D.
    c : array_like
        Nondimensional reel rates c~ (1), all with the sign of ln R, none 0.
    ratio, omega0 : float or array_like
        R = L_i / L_f (1) and the initial rate d theta / d tau (1): scalars (attrs) or 1-D
        arrays of distinct values (dimensions).
    law : str, optional
        "exponential" (the note's) or "uniform" (:data:`~.lawcodes.LAWS`).
    criterion : str, optional
        "energy" (exact, default) or "sign-change" (:data:`~.criteria.CRITERIA`).
    hold : float, optional
        Hold of the sign-change criterion (nondimensional time tau = Omega t; default 40).
    step, margin : float, optional
        Fast-pass step (nondimensional time) and the energy margin around 3/2 inside which
        cells are refined (1).
    chunks : tuple of int, optional
        Storage chunk (rows, cols), the unit of resume.
    threads : int, optional
        Local engine threads (default: all cores).
    scheduler, workers : optional
        Run on Dask: the scheduler at ``tcp://HOST:PORT``, or a LocalCluster of
        ``workers`` processes.
    out : str or os.PathLike, optional
        Write to FILE.zarr (streamed chunk by chunk, resumable) or FILE.nc and return the
        stored Dataset.
    resume, force : bool, optional
        Continue an interrupted .zarr store; replace an existing ``out``.
    progress : callable, optional
        Called as ``progress(chunks done, chunks)``.
    stop_ramp : float, optional
        Duration D of the smooth stop (nondimensional time; 0: abrupt, the note's).
    max_steps : float or None, optional
        Cap on the estimated fast-pass work in cell-steps (:func:`work_steps`; None: no
        cap), checked before computing.

    Returns
    -------
    xarray.Dataset
        Dims (ratio, omega0 where swept, c, theta0); variables energy (1), state (int8
        codes), amplitude (rad), tumbled, uncertain; attrs with every parameter and the
        accuracy pass's counts.

    Examples
    --------
    >>> import numpy as np
    >>> ds = sweep(np.linspace(-1.5, 1.5, 7), [0.3, 0.6], [2.0, 10.0])
    >>> dict(ds.sizes)
    {'ratio': 2, 'c': 2, 'theta0': 7}
    """
    sw = make_sweep(theta0, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                    step=step, margin=margin, chunks=chunks, stop_ramp=stop_ramp,
                    max_cells=None if out is not None and str(out).endswith(".zarr")
                    else memory_cells(), max_steps=max_steps)
    check_engine(threads, scheduler, workers)
    if out is not None:
        check_target(out, sw, resume=resume, force=force)
    with client_of(scheduler, workers) as client:
        if out is None:
            return compute_in_memory(sw, threads=threads, client=client, progress=progress)
        write_map(sw, out, resume=resume, force=force, threads=threads, client=client,
                  progress=progress)
    return open_map(out)


def retrieval_map(theta0: Any, c: Any, ratio: float, omega0: float = 0.0, *,  # noqa: PLR0913 (td.retrieval_map: documented keyword-only options)
                  law: str = "exponential", criterion: str = "energy",
                  hold: float | None = None, step: float = DEFAULT_STEP,
                  margin: float = DEFAULT_MARGIN, chunks: tuple[int, int] | None = None,
                  workers: int | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  stop_ramp: float = 0.0,
                  max_steps: float | None = limits.MAP_MAX_STEPS) -> Any:
    """Compute the theta0-c~ map in memory and return an ``xarray.Dataset``.

    The two-dimensional case of :func:`sweep` (scalar ``ratio`` and ``omega0``, local
    engine): the same code computes both.

    Parameters
    ----------
    theta0 : array_like
        Initial angles (rad), 1-D.
    c : array_like
        Nondimensional reel rates c~ (1), all with the sign of ln R, none 0, 1-D.
    ratio : float
        R = L_i / L_f (1), recorded in the attrs (the map changes strongly with it).
    omega0 : float, optional
        Initial rate d theta / d tau (1) of every cell.
    law, criterion, hold, step, margin, chunks, stop_ramp, max_steps
        As for :func:`sweep`.
    workers : int, optional
        Threads (default: all cores).
    progress : callable, optional
        Called as ``progress(chunks done, chunks)``.

    Returns
    -------
    xarray.Dataset
        Dims ("c", "theta0"); variables energy (1), state (int8 codes), amplitude (rad),
        tumbled, uncertain; attrs with every parameter and the accuracy-pass counts.

    Examples
    --------
    A coarse map at R = 10: 15 rates x 41 start angles, from rest.

    >>> import numpy as np, tetherdyn as td
    >>> theta0 = np.linspace(-np.pi / 2, np.pi / 2, 41)
    >>> ds = td.retrieval_map(theta0, np.linspace(0.05, 0.75, 15), 10.0)
    >>> dict(ds.sizes), ds.attrs["ratio"]
    ({'c': 15, 'theta0': 41}, 10.0)
    >>> int((ds.state == 0).sum())  # cells that end oscillating
    35
    """
    return sweep(theta0, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                 step=step, margin=margin, chunks=chunks, threads=workers,
                 progress=progress, stop_ramp=stop_ramp, max_steps=max_steps)


def run_store(sw: SweepSpec, out: str | os.PathLike[str], *, resume: bool = False,  # noqa: PLR0913 (what map/sweep call: their options)
              force: bool = False, threads: int | None = None, scheduler: str | None = None,
              workers: int | None = None, progress: ProgressFn | None = None,
              notify: Notify | None = None) -> dict[str, Any]:
    """Validate the output, pick the engine and write a validated map or sweep to ``out``:
    what ``tetherdyn map`` and ``tetherdyn sweep`` call.

    Parameters
    ----------
    sw : SweepSpec
        From :func:`make_sweep`.
    out : str or os.PathLike
        FILE.zarr or FILE.nc.
    resume, force : bool, optional
        Continue an interrupted .zarr store; replace an existing output.
    threads : int, optional
        Local engine threads (default: all cores).
    scheduler, workers : optional
        Run on Dask: the scheduler at ``tcp://HOST:PORT`` or a LocalCluster of ``workers``
        processes (not both).
    progress : callable, optional
        Called as ``progress(chunks done, chunks)``.
    notify : callable, optional
        Receives one-line notes (see :func:`write_map`).

    Returns
    -------
    dict
        The summary of :func:`write_map`.

    Examples
    --------
    >>> import tempfile, os
    >>> out = os.path.join(tempfile.mkdtemp(), "m.zarr")
    >>> run_store(make_sweep([0.1, 1.4], [0.3], 10.0), out, threads=1)["cells"]
    2
    """
    check_engine(threads, scheduler, workers, flag="--threads")
    check_target(out, sw, resume=resume, force=force)
    with client_of(scheduler, workers) as client:
        return write_map(sw, out, resume=resume, force=force, threads=threads,
                         client=client, progress=progress, notify=notify)
