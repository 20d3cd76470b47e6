"""Map files: which sink writes a path (:data:`SINKS`), the checks made before any work, and
writing and opening stored maps.

Every write holds the output's exclusive lock (:mod:`tetherdyn.files.locks`) from before it
looks at the output until it is done, so there is one writer per output, whatever the
engine. A .zarr store is streamed chunk by chunk and resumable
(:class:`~tetherdyn.maps.store.ZarrSink`); a .nc file is computed in memory and written
atomically (:class:`~tetherdyn.maps.sinks.NetCDFSink`).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.files import atomic as io
from tetherdyn.files import locks

from .block import load_kernels
from .engines import DaskEngine, LocalEngine, ProgressFn, run
from .inputs import memory_cells
from .schema import STORED_BYTES_PER_CELL
from .sinks import NetCDFSink, Notify, Sink
from .spec import MapSpec, SweepSpec, as_sweep
from .store import MARKER, ZarrSink, open_zarr
from .store_layout import check_existing, clean_stale

#: The file sinks, by suffix (the strategy table of map formats).
SINKS: dict[str, type[Sink]] = {".zarr": ZarrSink, ".nc": NetCDFSink}
SUFFIXES = tuple(SINKS)
#: The formats that can be resumed (streamed chunk by chunk).
RESUMABLE = (".zarr",)
#: bytes a NetCDF map needs beyond its variables and coordinates (HDF5 metadata and attrs;
#: a 4-cell map's file is about 40 kB), bytes
NETCDF_OVERHEAD = 256 * 1024


def netcdf_bytes(sw: SweepSpec) -> int:
    """Estimated size of a map's NetCDF file (uncompressed variables), bytes.

    Parameters
    ----------
    sw : SweepSpec

    Returns
    -------
    int

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> netcdf_bytes(make_sweep([0.1, 0.2], [0.3], 10.0)) - NETCDF_OVERHEAD  # 2 x 19 + 8 x 3
    62
    """
    return int(np.prod(sw.shape)) * STORED_BYTES_PER_CELL + 8 * sum(sw.shape) + NETCDF_OVERHEAD


def check_target(path: str | os.PathLike[str], spec: MapSpec | SweepSpec, *, resume: bool,
                 force: bool) -> Path:
    """Validate the output before any work; nothing is written.

    Checks the suffix, the folder, clobbering (``force``), the store to resume, memory and
    free space for NetCDF, and that no other process writes it.

    Parameters
    ----------
    path : str or os.PathLike
        FILE.zarr or FILE.nc.
    spec : MapSpec or SweepSpec
    resume, force : bool
        Continue an interrupted .zarr store; replace an existing output.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        What is wrong and what to do (the CLI's ``error:`` line).

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> check_target("m.txt", make_spec([0.1], [0.3], 10.0), resume=False, force=False)
    Traceback (most recent call last):
    ...
    ValueError: output 'm.txt' must end in one of .zarr, .nc (got '.txt')
    """
    sw = as_sweep(spec)
    p = Path(path)
    suffix = p.suffix.lower()
    if resume and force:
        raise ValueError("--resume and --force contradict each other: choose one")
    if resume and suffix not in RESUMABLE:
        raise ValueError(f"only .zarr maps can be resumed; {str(p)!r} is not a .zarr store")
    is_zarr = suffix == ".zarr"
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
        check_existing(p, sw, resume=resume)
    return p


def write_map(spec: MapSpec | SweepSpec, path: str | os.PathLike[str], *,
              resume: bool = False, force: bool = False, threads: int | None = None,
              client: Any = None, progress: ProgressFn | None = None,
              notify: Notify | None = None) -> dict[str, Any]:
    """Compute a map or sweep into ``path`` (.zarr streamed and resumable, or .nc).

    Parameters
    ----------
    spec : MapSpec or SweepSpec
        A validated map or sweep (:mod:`tetherdyn.maps.inputs`).
    path : str or os.PathLike
        FILE.zarr or FILE.nc.
    resume, force : bool, optional
        Continue an interrupted .zarr store; replace an existing output (swapped in only
        once complete).
    threads : int, optional
        Local engine threads (default: all cores).
    client : distributed.Client, optional
        Selects the Dask engine.
    progress : callable, optional
        Called as ``progress(chunks done, chunks)``.
    notify : callable, optional
        Receives one-line notes (a stale lock taken over, chunks recomputed after a failed
        check); default :func:`warnings.warn`.

    Returns
    -------
    dict
        The summary (:func:`~tetherdyn.maps.sinks.summary`); for a Zarr store with
        ``recomputed_chunks``, the chunks marked done whose data failed verification on
        resume.

    Examples
    --------
    >>> import tempfile, os
    >>> from tetherdyn.maps.inputs import make_spec
    >>> out = os.path.join(tempfile.mkdtemp(), "m.zarr")
    >>> write_map(make_spec([0.1, 1.4], [0.3], 10.0), out)["oscillating_fraction"]
    0.5
    """
    sw = as_sweep(spec)
    p = check_target(path, sw, resume=resume, force=force)
    if p.is_symlink():  # lock, build beside and swap the real folder, not the link
        p = Path(os.path.realpath(p))
    say = notify or (lambda m: warnings.warn(m, stacklevel=3))
    sink_class = SINKS[p.suffix.lower()]
    # start-up (the format libraries' import, the compiled kernels loaded from numba's cache)
    # is paid once per process and is not part of the map's ``seconds``
    sink_class.load()
    load_kernels(sw.base)
    engine = LocalEngine(threads) if client is None else DaskEngine(client)
    with locks.exclusive(p, say):
        clean_stale(p, say)
        sink = sink_class(p, resume=resume, notify=say)  # type: ignore[call-arg]
        return run(sw, sink, engine, progress)


def open_map(path: str | os.PathLike[str], *, allow_incomplete: bool = False) -> Any:
    """Open a stored map or sweep (.zarr or .nc) as an in-memory ``xarray.Dataset``.

    Parameters
    ----------
    path : str or os.PathLike
        A map written by :func:`write_map` (or ``tetherdyn map --out``).
    allow_incomplete : bool, optional
        Also open a .zarr store that an interrupted run left incomplete.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    ValueError
        No map there, or an incomplete one (finish it with ``--resume``).

    Examples
    --------
    >>> import tempfile, os
    >>> from tetherdyn.maps.inputs import make_spec
    >>> out = os.path.join(tempfile.mkdtemp(), "m.nc")
    >>> _ = write_map(make_spec([0.1, 1.4], [0.3], 10.0), out)
    >>> open_map(out)["state"].values.tolist()
    [[0, 1]]
    """
    import xarray as xr

    from . import accessor  # noqa: F401  (registers ds.tetherdyn)

    p = Path(path)
    if not p.exists():
        raise ValueError(f"no map at {str(p)!r}")
    if p.suffix.lower() == ".nc":
        with xr.open_dataset(p, engine=io.NETCDF_ENGINE) as ds:
            return ds.load()
    out = open_zarr(p)
    if not out.attrs.get("complete") and not allow_incomplete:
        raise ValueError(f"the map at {str(p)!r} is incomplete; finish it with --resume")
    out.attrs.pop(MARKER, None)
    return out
