"""Output-path checks before any work: an allowed suffix, a writable folder, no clobber, no
folder replaced by a file, and enough free space. The commands and the writers of
:mod:`.atomic` and :mod:`.series` call them first, so that a bad output is refused before
anything is computed or written.

One output policy for every kind (.nc, .csv, figures, .zarr stores, folders): an output path
that is a symbolic link is refused (tetherdyn never writes through a link, nor replaces
one), and ``force`` replaces only what tetherdyn made (:func:`made_by_tetherdyn`; a store
only if it holds nothing but its own arrays, :func:`foreign_member`).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: free space kept in reserve beyond an output's estimated size (file-system metadata and
#: whatever else writes there meanwhile), bytes
SPACE_RESERVE = 1 << 20
#: bytes read at each end of a figure for its ``Creator`` mark
MARK_SPAN = 1 << 16
#: how the first line of every CSV file tetherdyn writes begins
CSV_MARK = "# tetherdyn "


def _first_existing(p: Path) -> Path:
    q = p
    while not q.exists() and q != q.parent:
        q = q.parent
    return q


def check_output(path: str | os.PathLike[str], suffixes: Sequence[str], *,
                 force: bool = False, dir_ok: bool = False) -> Path:
    """Check an output path before any work: allowed suffix, writable folder, no clobber.

    An existing folder is never replaced by a file (``dir_ok`` for outputs that are
    folders, such as Zarr stores, whose replacement their writer checks).

    Parameters
    ----------
    path : str or os.PathLike
        The output path.
    suffixes : sequence of str
        The allowed suffixes (``".csv"``, ``".nc"``, ...).
    force : bool
        Allow replacing an existing output.
    dir_ok : bool
        The output is a folder (a Zarr store), which may exist.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        A wrong suffix, a symbolic link, an existing output without ``force`` or (with it)
        one tetherdyn did not make, or a folder that cannot be written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.checks import check_output
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     check_output(Path(tmp) / "run.csv", (".csv", ".nc")).name
    'run.csv'
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in suffixes:
        raise ValueError(
            f"output {str(p)!r} must end in one of {', '.join(suffixes)} "
            f"(got {suffix or 'no suffix'!r})"
        )
    parent = p.parent
    if not parent.is_dir():
        blocker = _first_existing(parent)
        if blocker.exists() and not blocker.is_dir():
            raise ValueError(f"cannot write {str(p)!r}: {str(blocker)!r} is a file, not a "
                             "folder")
        raise ValueError(f"output folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"output folder {str(parent)!r} is not writable")
    if p.is_symlink():
        raise ValueError(f"output {str(p)!r} is a symbolic link; tetherdyn never writes "
                         "through a link nor replaces one: give the real path")
    if not dir_ok:
        refuse_folder(p, "output ")
    if p.exists() and not force:
        raise ValueError(f"output {str(p)!r} exists; pass --force to overwrite it")
    if not dir_ok and p.is_file() and not made_by_tetherdyn(p):
        raise ValueError(f"output {str(p)!r} is a file tetherdyn did not make; --force "
                         "replaces only tetherdyn's outputs: remove or rename it yourself")
    if dir_ok and p.is_dir():  # a file in a folder's place: the folder's writer says
        member = foreign_member(p)
        if member is not None:
            raise ValueError(
                f"output {str(p)!r} holds {member!r}, which tetherdyn did not make; "
                "tetherdyn never deletes or writes beside it: move it out of the store first")
    probe_writable(parent)
    return p


def _ends(path: Path) -> bytes:
    """The first and the last :data:`MARK_SPAN` bytes of a file."""
    with open(path, "rb") as fh:
        head = fh.read(MARK_SPAN)
        size = os.fstat(fh.fileno()).st_size
        if size > 2 * MARK_SPAN:
            fh.seek(size - MARK_SPAN)
        return head + fh.read(MARK_SPAN)


def _netcdf_by_tetherdyn(path: Path) -> bool:
    try:
        import h5py
    except ImportError:  # pragma: no cover - h5netcdf needs it
        return b"tetherdyn_version" in _ends(path)
    try:
        with h5py.File(path, "r") as h:
            return "tetherdyn_version" in h.attrs
    except Exception:  # not HDF5 (or unreadable): not a NetCDF file tetherdyn wrote
        return False


def made_by_tetherdyn(path: str | os.PathLike[str]) -> bool:
    """Whether a file is one tetherdyn wrote, by the mark each of its writers puts in:
    a NetCDF file's ``tetherdyn_version`` global attribute, a CSV file's first line
    (``# tetherdyn ...``), a figure's ``Creator`` (``tetherdyn ...``) near its start or end.

    Parameters
    ----------
    path : str or os.PathLike
        An existing file.

    Returns
    -------
    bool
        False for any other file (and for one that cannot be read).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     mine, theirs = Path(tmp) / "run.csv", Path(tmp) / "thesis.csv"
    ...     _ = mine.write_text("# tetherdyn 0.1.0 simulate: R = 10\\nt,theta\\n")
    ...     _ = theirs.write_text("t,theta\\n")
    ...     made_by_tetherdyn(mine), made_by_tetherdyn(theirs)
    (True, False)
    """
    p = Path(path)
    suffix = p.suffix.lower()
    try:
        if suffix == ".nc":
            return _netcdf_by_tetherdyn(p)
        if suffix == ".csv":
            with open(p, encoding="utf-8", errors="replace") as fh:
                return fh.readline(256).startswith(CSV_MARK)
        if suffix in (".png", ".pdf", ".svg", ".html", ".oem", ".czml"):  # mark in the head
            return b"tetherdyn" in _ends(p)
    except OSError:
        return False
    return False


def _node(folder: Path) -> dict[str, Any] | None:
    """A Zarr v3 node's metadata (its ``zarr.json``), or None if there is none readable."""
    try:
        meta = json.loads((folder / "zarr.json").read_text())
    except (OSError, ValueError):
        return None
    return meta if isinstance(meta, dict) else None


def _array_shaped(folder: Path) -> bool:
    """An array whose ``zarr.json`` is lost: nothing in it but its chunks (``c``) and
    leftovers of killed writes (the resume checks then name the damaged metadata)."""
    try:
        names = [e for e in folder.iterdir()]
    except OSError:
        return False
    return bool(names) and all((e.name == "c" and e.is_dir() and not e.is_symlink())
                               or e.name.endswith(".partial") for e in names)


def foreign_member(store: str | os.PathLike[str]) -> str | None:
    """The first thing inside a tetherdyn store that tetherdyn did not put there, or None.

    A store tetherdyn made (its root ``zarr.json`` has a ``tetherdyn_store`` or
    ``tetherdyn_version`` attribute) holds Zarr nodes only: every group holds its
    ``zarr.json`` and child nodes, every array its ``zarr.json`` and its chunks (``c``);
    leftovers of killed writes (``*.partial``) count as the store's. Anything else (a
    user's ``NOTES.txt``) is foreign. A folder that is no tetherdyn store is not judged
    here (None): the store checks refuse it whole.

    Parameters
    ----------
    store : str or os.PathLike
        A folder.

    Returns
    -------
    str or None
        The foreign path, relative to ``store``.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     st = Path(tmp)
    ...     _ = (st / "zarr.json").write_text(json.dumps(
    ...         {"node_type": "group", "attributes": {"tetherdyn_store": 3}}))
    ...     _ = (st / "NOTES.txt").write_text("mine")
    ...     foreign_member(st)
    'NOTES.txt'
    """
    root = Path(store)
    meta = _node(root)
    attrs = meta.get("attributes") if meta else None
    if not isinstance(attrs, dict) or not ({"tetherdyn_store", "tetherdyn_version"} & set(attrs)):
        return None
    todo = [(root, meta)]
    while todo:
        folder, node = todo.pop()
        kind = node.get("node_type") if node else None
        try:
            entries = sorted(folder.iterdir())
        except OSError:
            continue
        for e in entries:
            if e.name == "zarr.json" or e.name.endswith(".partial"):
                continue
            if e.name == "c" and kind != "group" and e.is_dir() and not e.is_symlink():
                continue  # an array's chunks
            is_dir = e.is_dir() and not e.is_symlink()
            if is_dir and (kind is None or (e / "zarr.json").is_file() or _array_shaped(e)):
                todo.append((e, _node(e)))  # a node (if damaged, the resume checks say)
            else:
                return str(e.relative_to(root))
    return None


def refuse_folder(path: Path, what: str = "") -> None:
    """Refuse a real folder (a link to one is a file's place): tetherdyn never replaces a
    folder with a file, nor deletes one to make room.

    Parameters
    ----------
    path : pathlib.Path
        Where a file is to go.
    what : str
        The message's start (``"output "``).

    Raises
    ------
    ValueError
        ``path`` is a folder.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     refuse_folder(Path(tmp) / "free.nc")  # nothing there: no error
    """
    if path.is_dir() and not path.is_symlink():
        raise ValueError(f"{what}{str(path)!r} is a folder; tetherdyn never replaces a folder "
                         "with a file: remove or rename it yourself")


def check_space(folder: Path, needed: int, what: str) -> None:
    """Refuse now if ``folder``'s file system has less than ``needed`` bytes (+ reserve).

    Parameters
    ----------
    folder : pathlib.Path
        Where the output goes.
    needed : int
        Bytes it needs.
    what : str
        The output, for the message.

    Returns
    -------
    None

    Raises
    ------
    ValueError
        Not enough free space.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.checks import check_space
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     check_space(Path(tmp), 1000, "a small map")
    """
    free = shutil.disk_usage(folder).free
    if needed + SPACE_RESERVE > free:
        raise ValueError(
            f"{what} needs about {needed / 1e6:.3g} MB but only {free / 1e6:.3g} MB are free "
            f"in {str(folder)!r}; free some space or write elsewhere")


def probe_writable(folder: Path) -> None:
    """Create and remove a file in ``folder``: the only sure test that it is writable
    (``os.access`` says yes to root everywhere, even on read-only or pseudo file systems).

    Parameters
    ----------
    folder : pathlib.Path
        The folder to test.

    Returns
    -------
    None

    Raises
    ------
    ValueError
        ``folder`` cannot be written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.checks import probe_writable
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     probe_writable(Path(tmp))
    """
    try:
        fd, probe = tempfile.mkstemp(prefix=".tetherdyn-", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"cannot write in {str(folder)!r}: {exc.strerror}") from None
