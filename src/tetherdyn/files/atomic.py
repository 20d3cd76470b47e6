"""Files: atomic writes (time series, NetCDF, output folders).

Every file is written to a temporary sibling and moved into place with :func:`os.replace`,
so a reader never sees a half-written file and an interrupted write leaves nothing behind.
A folder of outputs (figures, a report) is built in a temporary sibling folder and moved into
place at the end (:func:`staging_dir`); a Zarr store is swapped in whole
(:func:`replace_dir`). Temporary siblings are named ``.<name>.tetherdyn-...`` so that a
later run holding the output's lock can tell its own leftovers from a user's files. A folder
is never deleted to make room for a file. The checks of an output path before any work are
in :mod:`tetherdyn.files.checks` (and importable from here, where the writers find them).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import sys
import tempfile
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .checks import SPACE_RESERVE as SPACE_RESERVE
from .checks import check_output as check_output
from .checks import check_space as check_space
from .checks import probe_writable as probe_writable
from .checks import refuse_folder
from .locks import try_flock

NETCDF_ENGINE = "h5netcdf"
#: the token in every temporary sibling's name (``.<name>.tetherdyn-<tag>-<pid>-<hex>``)
TEMP_TOKEN = "tetherdyn-"


def temp_sibling(dest: Path, tag: str) -> Path:
    """A fresh temporary name beside ``dest`` that :func:`stale_siblings` recognises.

    Parameters
    ----------
    dest : pathlib.Path
        The output the temporary stands in for.
    tag : str
        What kind of temporary (``"tmp"``, ``"old"``, ...).

    Returns
    -------
    pathlib.Path
        A hidden name in ``dest``'s folder (not created).

    Examples
    --------
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import temp_sibling
    >>> temp_sibling(Path("out/map.nc"), "tmp").name.startswith(".map.nc.tetherdyn-tmp-")
    True
    """
    return dest.with_name(f".{dest.name}.{TEMP_TOKEN}{tag}-{os.getpid()}-"
                          f"{uuid.uuid4().hex[:8]}")


def stale_siblings(dest: Path) -> list[tuple[str, Path]]:
    """(tag, path) of every temporary sibling of ``dest`` that tetherdyn named.

    Only a caller that holds ``dest``'s lock may treat them as stale: every run that
    creates one holds that lock while it exists.

    Parameters
    ----------
    dest : pathlib.Path
        The output.

    Returns
    -------
    list of (str, pathlib.Path)
        The tag and path of each temporary sibling found.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import stale_siblings, temp_sibling
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     temp_sibling(Path(tmp) / "map.nc", "tmp").touch()
    ...     [tag for tag, _ in stale_siblings(Path(tmp) / "map.nc")]
    ['tmp']
    """
    pattern = re.compile(rf"\.{re.escape(dest.name)}\.{TEMP_TOKEN}([a-z]+)-\d+-[0-9a-z_]+"
                         r"(\.tmp)?")
    parent = dest.parent
    found = []
    with contextlib.suppress(OSError):
        for q in parent.iterdir():
            m = pattern.fullmatch(q.name)
            if m:
                found.append((m.group(1), q))
    return sorted(found)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` only on success.

    Works for files and for folders (Zarr stores). On any exception the temporary is removed
    and the destination is left as it was.

    Parameters
    ----------
    path : str or os.PathLike
        The destination.

    Yields
    ------
    pathlib.Path
        The temporary to write.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import atomic_path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with atomic_path(Path(tmp) / "a.txt") as part:
    ...         _ = part.write_text("done")
    ...     sorted(p.name for p in Path(tmp).iterdir())
    ['a.txt']
    """
    dest = Path(path)
    refuse_folder(dest)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{dest.name}.{TEMP_TOKEN}file-{os.getpid()}-",
                                    suffix=".tmp", dir=dest.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    tmp.unlink()
    try:
        yield tmp
        os.replace(tmp, dest)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        raise


def write_netcdf(ds: Any, path: str | os.PathLike[str]) -> None:
    """Write ``ds`` to ``path`` atomically, checking the free space first.

    The file is made in memory and written with plain file I/O, so a full disk is one
    :class:`OSError` (the temporary removed, ``path`` untouched), never an error inside
    HDF5 (whose tracebacks and crash at exit a full disk otherwise causes).

    Parameters
    ----------
    ds : xarray.Dataset
        The data.
    path : str or os.PathLike
        The ``.nc`` file.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import xarray as xr
    >>> from tetherdyn.files.atomic import NETCDF_ENGINE, write_netcdf
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_netcdf(xr.Dataset({"x": ("i", [1.0, 2.0])}), Path(tmp) / "x.nc")
    ...     with xr.open_dataset(Path(tmp) / "x.nc", engine=NETCDF_ENGINE) as ds:
    ...         ds["x"].values.tolist()
    [1.0, 2.0]
    """
    from .jsonable import cf_booleans

    dest = Path(path)
    # CF: coordinates have no missing values, so no _FillValue on them; booleans are flags
    encoding = {name: {"_FillValue": None} for name in ds.coords}
    import dask

    # The bytes are made here, in this process: with a Dask client open (a map run with
    # --workers or --scheduler), xarray would otherwise take a cluster-wide lock named by
    # its in-memory target, which the scheduler does not know (a RuntimeError).
    with dask.config.set(scheduler="synchronous"):
        data = cf_booleans(ds).to_netcdf(engine=NETCDF_ENGINE, encoding=encoding)
    check_space(dest.parent, len(data), f"the NetCDF file {str(dest)!r}")
    try:
        with atomic_path(dest) as tmp, open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write {str(dest)!r} ({exc.strerror}); nothing was "
                      "written") from None


def write_dataset(ds: Any, path: str | os.PathLike[str]) -> None:
    """Write a Dataset whole to ``path`` atomically: NetCDF (.nc, :func:`write_netcdf`) or a
    consolidated Zarr store (.zarr), built in a temporary sibling and moved into place, so
    that on failure the old output is left as it was.

    Parameters
    ----------
    ds : xarray.Dataset
        The Dataset.
    path : str or os.PathLike
        Its path, checked and locked by the caller.

    Examples
    --------
    >>> import os, tempfile, xarray as xr
    >>> from tetherdyn.files.atomic import write_dataset
    >>> out = os.path.join(tempfile.mkdtemp(), "m.zarr")
    >>> write_dataset(xr.Dataset({"x": ("a", [1.0])}), out)
    >>> float(xr.open_zarr(out).x[0])  # consolidated: one read opens it
    1.0
    """
    import warnings

    from .jsonable import cf_booleans

    p = Path(path)
    if p.suffix.lower() == ".nc":
        write_netcdf(ds, p)
        return
    tmp = temp_sibling(p, "new")
    try:
        encoding = {name: {"_FillValue": None} for name in ds.coords}
        with warnings.catch_warnings():  # zarr: consolidated v3 metadata is not in the spec
            warnings.simplefilter("ignore")
            cf_booleans(ds).to_zarr(tmp, mode="w-", encoding=encoding, consolidated=True)
        replace_dir(tmp, p)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False if the OS
    or the file system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def replace_dir(new: Path, dest: Path) -> None:
    """Put folder ``new`` in the place of ``dest`` (which the caller may replace) and
    delete the old ``dest``.

    Atomic where the OS can exchange two paths; else ``dest`` is renamed aside, ``new``
    in, and the old one deleted (a run killed between the two renames leaves the old one
    as ``.<name>.tetherdyn-old-...``, which the next run under the lock puts back).

    Parameters
    ----------
    new : pathlib.Path
        The finished folder.
    dest : pathlib.Path
        The folder it replaces (existing).

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import replace_dir
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     new, dest = Path(tmp) / "new", Path(tmp) / "dest"
    ...     new.mkdir(); dest.mkdir(); _ = (new / "f").write_text("1")
    ...     replace_dir(new, dest)
    ...     [p.name for p in dest.iterdir()], new.exists()
    (['f'], False)
    """
    if not dest.exists():
        os.rename(new, dest)
    elif _exchange(new, dest):
        shutil.rmtree(new)
    else:
        old = temp_sibling(dest, "old")
        os.rename(dest, old)
        try:
            os.rename(new, dest)
        except BaseException:
            os.rename(old, dest)
            raise
        shutil.rmtree(old)


@contextlib.contextmanager
def staging_dir(dest: str | os.PathLike[str], *, first: str = "index.html") -> Iterator[Path]:
    """Yield an empty temporary folder beside ``dest``; on success move it into place.

    An absent or empty ``dest`` is replaced by the folder in one rename. Into a non-empty
    ``dest`` (the caller checked ``--force``) the new files move one by one, replacing
    those of the same name and leaving others: ``first`` (the index) is deleted before and
    moved in last, so an index never captions figures of another run. On any exception
    the temporary folder (and any folder made for it) is removed, ``dest`` untouched.

    Parameters
    ----------
    dest : str or os.PathLike
        The output folder.
    first : str
        The file moved in last (the index).

    Yields
    ------
    pathlib.Path
        The empty temporary folder to fill.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import staging_dir
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with staging_dir(Path(tmp) / "site") as stage:
    ...         _ = (stage / "index.html").write_text("<p>hi</p>")
    ...     [p.name for p in (Path(tmp) / "site").iterdir()]
    ['index.html']
    """
    out = Path(dest)
    if out.is_symlink():
        raise ValueError(f"{str(out)!r} is a symbolic link; tetherdyn never writes through a "
                         "link nor replaces one: give the real path")
    made = []
    parent = out.parent
    for q in reversed([parent, *parent.parents]):
        if not q.exists():
            q.mkdir()
            made.append(q)
    clean_staging(out)
    tmp = temp_sibling(out, "dir")
    fd = None
    try:
        tmp.mkdir()
        fd = os.open(tmp, os.O_RDONLY)
        try_flock(fd)  # held while this run fills it: a live run's folder is never cleaned
        yield tmp
        if out.is_dir() and not any(out.iterdir()):
            out.rmdir()
        if not out.exists():
            os.rename(tmp, out)
            return
        names = sorted(x.name for x in tmp.iterdir())
        for name in names:  # before anything moves: all or nothing
            q = out / name
            if q.is_symlink() or q.is_dir():
                raise ValueError(f"{str(q)!r} is a {'link' if q.is_symlink() else 'folder'} "
                                 "where tetherdyn writes a file; remove or rename it yourself")
        (out / first).unlink(missing_ok=True)
        for name in sorted(names, key=lambda n: n == first):
            os.replace(tmp / name, out / name)
        tmp.rmdir()
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for q in reversed(made):
            with contextlib.suppress(OSError):
                q.rmdir()
        raise
    finally:
        if fd is not None:
            os.close(fd)


def clean_staging(dest: str | os.PathLike[str]) -> list[Path]:
    """Remove the staging folders (:func:`staging_dir`) that killed runs left beside
    ``dest``: only folders tetherdyn named (``.<name>.tetherdyn-dir-...``) whose kernel lock
    is free, so no live run is filling them.

    Parameters
    ----------
    dest : str or os.PathLike
        The output folder.

    Returns
    -------
    list of pathlib.Path
        The folders removed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     left = temp_sibling(Path(tmp) / "figs", "dir")
    ...     left.mkdir()
    ...     [p == left for p in clean_staging(Path(tmp) / "figs")], left.exists()
    ([True], False)
    """
    removed = []
    for tag, q in stale_siblings(Path(dest)):
        if tag != "dir" or q.is_symlink() or not q.is_dir():
            continue
        try:
            fd = os.open(q, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        except OSError:
            continue
        try:
            if try_flock(fd) is True:
                shutil.rmtree(q, ignore_errors=True)
                removed.append(q)
        finally:
            os.close(fd)
    return removed
