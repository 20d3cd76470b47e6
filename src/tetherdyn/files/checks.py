"""Output-path checks before any work: an allowed suffix, a writable folder, no clobber, no
folder replaced by a file, and enough free space. The commands and the writers of
:mod:`.atomic` and :mod:`.series` call them first, so that a bad output is refused before
anything is computed or written.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

#: free space kept in reserve beyond an output's estimated size (file-system metadata and
#: whatever else writes there meanwhile), bytes
SPACE_RESERVE = 1 << 20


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
        A wrong suffix, an existing output without ``force``, or a folder that cannot be
        written.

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
    if not dir_ok:
        refuse_folder(p, "output ")
    if p.exists() and not force:
        raise ValueError(f"output {str(p)!r} exists; pass --force to overwrite it")
    probe_writable(parent)
    return p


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
