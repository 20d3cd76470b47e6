"""Map files: which sink writes a path (:data:`SINKS`), the checks made before any work, and
writing and opening stored maps.

Every map writer, planar (:func:`write_map`, NetCDF or Zarr) and 3-D (``map --phi0``,
``map --axes theta0,phi0``, ``sweep --phi0``), gets its output through :func:`claim`: the
output checks (:func:`check_out`: suffix, folder, no clobber without ``force``, a Zarr
target only where tetherdyn may write, no live writer), then the output's exclusive lock
(:mod:`tetherdyn.files.locks`), held until the writer is done, then, under the lock, the
removal of what killed runs left beside it and the checks again (another run may have
finished the output meanwhile). So there is one writer per output, whatever the engine or
the model. A .zarr store is streamed chunk by chunk and resumable
(:class:`~tetherdyn.maps.store.ZarrSink`); a .nc file is computed in memory and written
atomically (:class:`~tetherdyn.maps.sinks.NetCDFSink`).
"""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.files import atomic as io
from tetherdyn.files import locks

from .engines import DaskEngine, LocalEngine, ProgressFn, run
from .inputs import BYTES_PER_CELL, memory_cells
from .models import load_kernels
from .schema import STORED_BYTES_PER_CELL
from .sinks import NetCDFSink, Notify, Sink
from .spec import MapSpec, SweepSpec, as_sweep
from .store import ZarrSink, open_zarr
from .store_layout import MARKER, check_existing, check_replaceable, clean_stale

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
    return grid_bytes(sw.shape, sw.base.schema.stored_bytes_per_cell)


def grid_bytes(shape: tuple[int, ...], per_cell: int = STORED_BYTES_PER_CELL) -> int:
    """Estimated size of a gridded map's file (uncompressed variables, float64
    coordinates, :data:`NETCDF_OVERHEAD`), bytes.

    Parameters
    ----------
    shape : tuple of int
        The grid's shape.
    per_cell : int, optional
        Bytes of one cell over the stored variables (default: the planar map's).

    Returns
    -------
    int

    Examples
    --------
    >>> grid_bytes((2, 1), per_cell=27) - NETCDF_OVERHEAD  # 2 x 27 + 8 x 3
    78
    """
    return int(np.prod(shape)) * per_cell + 8 * sum(shape) + NETCDF_OVERHEAD


def check_room(p: Path, cells: int, nbytes: int | None, *, what: str, remedy: str,
               bytes_per_cell: int = BYTES_PER_CELL) -> None:
    """Refuse, before any work, an output held in memory whole that does not fit in memory,
    or whose file does not fit in the free space of its folder.

    Parameters
    ----------
    p : pathlib.Path
        The output (checked by :func:`check_out`).
    cells : int
        Cells held in memory at once.
    nbytes : int or None
        Estimated size of the output (:func:`grid_bytes`), bytes; None: no free-space
        check (a store streamed chunk by chunk, resumable when the disk fills).
    what : str
        The output, for the messages (``"NetCDF map"``).
    remedy : str
        What to do when it does not fit in memory.
    bytes_per_cell : int, optional
        Memory of one cell across the results and working arrays, bytes (default the
        planar map's, :data:`~tetherdyn.maps.inputs.BYTES_PER_CELL`).

    Raises
    ------
    ValueError
        Too many cells for :data:`~tetherdyn.maps.inputs.MEMORY_SHARE` of the memory
        available now, or too little free space.

    Examples
    --------
    >>> import tempfile
    >>> check_room(Path(tempfile.mkdtemp()) / "m.nc", 10**15, None, what="NetCDF map",
    ...            remedy="write it to a .zarr store")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: a NetCDF map of 1e+15 cells does not fit in memory (at most ... here); ...
    """
    limit = memory_cells(bytes_per_cell)
    if cells > limit:
        raise ValueError(f"a {what} of {cells:.3g} cells does not fit in memory (at most "
                         f"{limit:.3g} here); {remedy}")
    if nbytes is not None:
        io.check_space(p.parent, nbytes, f"the {what} {str(p)!r}")


def _check(p: Path, *, resume: bool, force: bool) -> None:
    """The output checks of :func:`check_out` but the lock's (which :func:`claim` repeats
    under the lock it holds)."""
    suffix = p.suffix.lower()
    if resume and force:
        raise ValueError("--resume and --force contradict each other: choose one")
    if resume and suffix not in RESUMABLE:
        raise ValueError(f"only .zarr maps can be resumed; {str(p)!r} is not a .zarr store")
    is_zarr = suffix == ".zarr"
    io.check_output(p, SUFFIXES, force=force or resume, dir_ok=is_zarr)
    if is_zarr:
        check_replaceable(p)


def check_out(path: str | os.PathLike[str], *, resume: bool = False,
              force: bool = False) -> Path:
    """Check a map's output before any work (no lock taken, nothing written).

    The rules of every map output: a .zarr or .nc suffix, a writable folder, an existing
    output replaced only with ``force`` (or continued with ``resume``, .zarr only), never
    a folder in place of a file, a .zarr target only where tetherdyn may write (absent, an
    empty folder, or a store tetherdyn made; never a file or another folder, even with
    ``force``), and no live process writing it.

    Parameters
    ----------
    path : str or os.PathLike
        FILE.zarr or FILE.nc.
    resume, force : bool, optional
        Continue an interrupted .zarr store; replace an existing output.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        What is wrong and what to do (the CLI's ``error:`` line);
        :class:`~tetherdyn.files.locks.StoreInUse` when another run writes it.

    Examples
    --------
    >>> check_out("m.txt")
    Traceback (most recent call last):
    ...
    ValueError: output 'm.txt' must end in one of .zarr, .nc (got '.txt')
    """
    p = Path(path)
    if p.suffix.lower() in SUFFIXES:
        # first: an output another run writes is in flux (absent yet, or half made)
        locks.check_free(p)
    _check(p, resume=resume, force=force)
    return p


@contextlib.contextmanager
def claim(path: str | os.PathLike[str], *, resume: bool = False, force: bool = False,
          notify: Notify | None = None) -> Iterator[Path]:
    """Hold a map's output for one writer: the check-and-lock path of every map writer.

    Checks the output (:func:`check_out`), takes its exclusive lock (a symbolic link's
    target's), removes what killed runs left beside it (or puts back a store a killed swap
    moved aside; :func:`~tetherdyn.maps.store_layout.clean_stale`) and checks it again
    under the lock, then yields the path to write; the lock is released when the block
    ends. Inside, the writer builds its output in a temporary sibling
    (:func:`tetherdyn.files.atomic.temp_sibling`, :func:`~tetherdyn.files.atomic.atomic_path`)
    and moves it into place.

    Parameters
    ----------
    path, resume, force
        As :func:`check_out`.
    notify : callable, optional
        Receives one-line notes (a stale lock taken over, a killed run's leftovers
        removed); default :func:`warnings.warn`.

    Yields
    ------
    pathlib.Path
        The output to write (a real path, not a symbolic link).

    Raises
    ------
    ValueError
        As :func:`check_out`; :class:`~tetherdyn.files.locks.StoreInUse` when another run
        writes it.

    Examples
    --------
    >>> import tempfile, os
    >>> out = os.path.join(tempfile.mkdtemp(), "m.nc")
    >>> with claim(out) as p:
    ...     sorted(os.listdir(p.parent))  # the lock, beside the output to write
    ['m.nc.lock']
    >>> os.listdir(p.parent)
    []
    """
    p = check_out(path, resume=resume, force=force)
    if p.is_symlink():  # lock, build beside and swap the real output, not the link
        p = Path(os.path.realpath(p))
    say = notify or (lambda m: warnings.warn(m, stacklevel=4))
    with locks.exclusive(p, say):
        clean_stale(p, say)
        _check(p, resume=resume, force=force)  # again, now that nobody else can change it
        yield p


def check_target(path: str | os.PathLike[str], spec: MapSpec | SweepSpec, *, resume: bool,
                 force: bool) -> Path:
    """Validate a planar map's output before any work; nothing is written.

    :func:`check_out`, then what a planar map needs beyond it: memory and free space for
    NetCDF, and for ``resume`` a store made with the same parameters.

    Parameters
    ----------
    path, resume, force
        As :func:`check_out`.
    spec : MapSpec or SweepSpec
        The map or sweep to write.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        As :func:`check_out`; a NetCDF map too large for memory or for the free space, or a
        store to resume made with other parameters.

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> check_target("m.nc", make_spec([0.1], [0.3], 10.0), resume=True, force=False)
    Traceback (most recent call last):
    ...
    ValueError: only .zarr maps can be resumed; 'm.nc' is not a .zarr store
    """
    sw = as_sweep(spec)
    p = check_out(path, resume=resume, force=force)
    if p.suffix.lower() != ".zarr":
        check_room(p, int(np.prod(sw.shape)), netcdf_bytes(sw), what="NetCDF map",
                   remedy="write it to a .zarr store, which streams chunk by chunk",
                   bytes_per_cell=sw.base.schema.bytes_per_cell)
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
    check_target(path, sw, resume=resume, force=force)
    say = notify or (lambda m: warnings.warn(m, stacklevel=3))
    sink_class = SINKS[Path(path).suffix.lower()]
    # start-up (the format libraries' import, the compiled kernels loaded from numba's cache)
    # is paid once per process and is not part of the map's ``seconds``
    sink_class.load()
    load_kernels(sw)
    engine = LocalEngine(threads) if client is None else DaskEngine(client)
    with claim(path, resume=resume, force=force, notify=say) as p:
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
    # A chunked store says complete = False until its last chunk is in; a store written
    # whole (a 3-D map) has no flag: it appears only once written.
    if not out.attrs.get("complete", True) and not allow_incomplete:
        raise ValueError(f"the map at {str(p)!r} is incomplete; finish it with --resume")
    out.attrs.pop(MARKER, None)
    return out
