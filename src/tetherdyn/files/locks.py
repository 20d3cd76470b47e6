"""One writer per output: an exclusive lock file ``<output>.lock`` beside it.

The lock file is created atomically (``O_CREAT | O_EXCL``), at once locked with the kernel's
``flock`` (held on an open descriptor for the whole run) and then filled with the owner's
pid, host, boot id and process start time as JSON. The kernel lock is what tells a live
owner from a dead one: it is released only when the owner's process ends (or releases it),
whatever PID namespace or container the owner runs in, so two writers on the same file
system with the same host name can never both write. A lock is stale, and taken over with a
note, only when that can be proved: its kernel lock can be taken, it was written on this
host (a host name of its own: another host's lock must be deleted by hand) and, for a lock
file of a tetherdyn without the kernel lock, its pid is provably gone. A lock path that is
not a tetherdyn lock file (a folder, a link, a file of other content) is refused and never
moved or deleted.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import stat
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from .reprs import printable

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: the pid checks alone
    fcntl = None  # type: ignore[assignment]

LOCK_SUFFIX = ".lock"
#: a lock file that is still empty or unreadable after this long was left by a crash
#: between its creation and its first write (which are microseconds apart), s
UNREADABLE_STALE_AFTER = 10.0
#: attempts to take a lock that keeps being released or taken over under us
ATTEMPTS = 5
#: the largest pid a Linux kernel gives (``/proc/sys/kernel/pid_max`` is at most 2**22):
#: a lock naming a pid outside 1 .. PID_MAX names no process
PID_MAX = 1 << 22
#: characters of a lock file's field (pid, host, since) quoted in a message
FIELD_CHARS = 80
#: how every lock file tetherdyn writes begins (``json.dumps`` of :func:`_owner`)
LOCK_START = '{"pid": '


class StoreInUse(ValueError):
    """Another live process holds the output's lock (a ValueError: exit status 2).

    Parameters
    ----------
    message : str
        Who holds the lock, and what to do.

    Examples
    --------
    >>> from tetherdyn.files.locks import StoreInUse
    >>> issubclass(StoreInUse, ValueError)
    True
    """


def lock_path(path: str | os.PathLike[str]) -> Path:
    """The lock file of an output: ``<output>.lock`` beside it.

    Parameters
    ----------
    path : str or os.PathLike
        The output.

    Returns
    -------
    pathlib.Path
        Its lock file.

    Examples
    --------
    >>> from tetherdyn.files.locks import lock_path
    >>> lock_path("out/map.zarr").name
    'map.zarr.lock'
    """
    p = Path(path)
    return p.with_name(p.name + LOCK_SUFFIX)


def _boot_id() -> str | None:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return None


def _start_time(pid: int) -> int | None:
    """The process's start time in clock ticks after boot (Linux), or None if unknown."""
    try:
        stat_line = Path(f"/proc/{pid}/stat").read_text()
    except (OSError, ValueError):
        return None
    # field 22; the command name (field 2) may hold spaces, so count from its ")"
    return int(stat_line.rsplit(")", 1)[1].split()[19])


def _owner() -> dict[str, Any]:
    pid = os.getpid()
    return {"pid": pid, "host": socket.gethostname(), "boot": _boot_id(),
            "start": _start_time(pid), "flock": fcntl is not None,
            "since": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}


def _pid_alive(pid: Any) -> bool:
    """Whether a process of this pid runs here (one of another user's counts)."""
    if isinstance(pid, bool) or not isinstance(pid, int) or not 0 < pid <= PID_MAX:
        return False  # 0 and -1 are process groups to os.kill, not processes
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # alive, owned by another user
    except (OverflowError, OSError):
        return False
    return True


def _alive(info: dict[str, Any], locked: bool | None) -> bool | None:
    """True if the owner runs, False if it provably does not, None if it cannot be told.

    ``locked``: whether another open file holds the lock file's kernel lock (None: no
    kernel locks here)."""
    if locked:
        return True  # whatever its pid, host name or PID namespace
    if info.get("host") != socket.gethostname():
        return None
    if locked is False and info.get("flock") is True:
        return False  # its owner held the kernel lock for its whole run: it has ended
    boot = _boot_id()
    if boot is not None and info.get("boot") not in (None, boot):
        return False  # the machine rebooted since the lock was taken
    pid = info["pid"]
    if not _pid_alive(pid):
        return False
    start = _start_time(pid)
    if start is not None and info.get("start") not in (None, start):
        return False  # the pid was reused by a later process
    return True


def _kind(mode: int) -> str:
    return ("a folder" if stat.S_ISDIR(mode) else "a symbolic link" if stat.S_ISLNK(mode)
            else "not a regular file")


def _not_ours(lock: Path, what: str) -> ValueError:
    return ValueError(
        f"{str(lock)!r} is not a tetherdyn lock file ({what}); tetherdyn never moves or "
        "deletes it: remove or rename it yourself, or choose another output")


def try_flock(fd: int) -> bool | None:
    """Take the kernel lock on ``fd`` now if free: True if taken, False if another open
    file holds it, None if there are no kernel locks here.

    Parameters
    ----------
    fd : int
        An open file or folder.

    Returns
    -------
    bool or None

    Examples
    --------
    >>> import os, tempfile
    >>> fd = os.open(tempfile.mkdtemp(), os.O_RDONLY)
    >>> try_flock(fd)
    True
    >>> os.close(fd)
    """
    if fcntl is None:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError:
        return None  # a file system without flock: the pid checks alone
    return True


class _Found:
    """An existing lock file, opened (not followed if a link): its text, its owner (None if
    unreadable), whether another process holds its kernel lock, and its descriptor (which
    holds the kernel lock if ``locked`` is False and it was free)."""

    def __init__(self, lock: Path) -> None:
        self.fd = os.open(lock, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0)
                          | getattr(os, "O_NONBLOCK", 0))
        try:
            st = os.fstat(self.fd)
            if not stat.S_ISREG(st.st_mode):
                raise _not_ours(lock, _kind(st.st_mode))
            self.ino = (st.st_dev, st.st_ino)
            self.age = time.time() - st.st_mtime
            raw = os.read(self.fd, 1 << 16).decode("utf-8", "replace")
            self.raw, self.info = raw, _parse(raw)
            if self.info is None and raw.strip() and not raw.startswith(LOCK_START):
                raise _not_ours(lock, "its text is not a tetherdyn lock's")
            took = try_flock(self.fd)
            self.locked = None if took is None else not took
        except BaseException:
            os.close(self.fd)
            raise

    def close(self) -> None:
        os.close(self.fd)  # releases the kernel lock if this descriptor took it


def _parse(raw: str) -> dict[str, Any] | None:
    try:
        info = json.loads(raw)
    except ValueError:
        return None
    if not isinstance(info, dict) or isinstance(info.get("pid"), bool) or \
            not isinstance(info.get("pid"), int):
        return None
    return info


def _open(lock: Path) -> _Found | None:
    """The lock file found at ``lock``, or None if there is none."""
    try:
        return _Found(lock)
    except (FileNotFoundError, NotADirectoryError):
        return None  # no lock (or no folder for one: the output checks say so)
    except OSError as exc:  # a link (O_NOFOLLOW: ELOOP), a folder, or unreadable
        try:
            mode = os.lstat(lock).st_mode
        except OSError:
            return None
        if not stat.S_ISREG(mode):
            raise _not_ours(lock, _kind(mode)) from None
        raise ValueError(f"cannot read the lock file {str(lock)!r} ({exc.strerror})") from None


def _printable(value: Any) -> str:
    """A lock file's field as one line of plain text (no control characters, short)."""
    return printable(value, FIELD_CHARS)


def _describe(found: _Found) -> str | None:
    """Who holds the lock found, if a live (or unverifiable) owner does, else None."""
    info = found.info
    if info is None:
        if found.locked:
            return "a process that is starting"
        return None if found.age > UNREADABLE_STALE_AFTER else "a process that is starting"
    if _alive(info, found.locked) is False:
        return None
    return (f"pid {_printable(info['pid'])} on {_printable(info.get('host', '?'))} "
            f"(since {_printable(info.get('since', '?'))})")


def _create(lock: Path, text: str) -> int | None:
    """Create the lock file, kernel-locked and filled; its descriptor, or None if one
    exists."""
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY | getattr(os, "O_NOFOLLOW", 0),
                     0o644)
    except FileExistsError:
        return None
    try:
        try_flock(fd)  # a new file: nobody else can hold it
        os.write(fd, text.encode())
        os.fsync(fd)
    except OSError as exc:
        os.close(fd)
        lock.unlink(missing_ok=True)
        raise OSError(exc.errno, f"cannot write the lock file ({exc.strerror})",
                      str(lock)) from None
    return fd


def _same_file(lock: Path, ino: tuple[int, int]) -> bool:
    try:
        st = os.lstat(lock)
    except FileNotFoundError:
        return False
    return (st.st_dev, st.st_ino) == ino


def holder(path: str | os.PathLike[str]) -> str | None:
    """Who holds the lock on ``path`` if a live (or unverifiable) owner does, else None.

    Parameters
    ----------
    path : str or os.PathLike
        The output.

    Returns
    -------
    str or None
        A description of the holder (process id, host), or None when free.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.locks import holder
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     holder(Path(tmp) / "map.zarr") is None
    True
    """
    found = _open(lock_path(path))
    if found is None:
        return None
    try:
        return _describe(found)
    finally:
        found.close()


def _in_use(path: Path, who: str) -> StoreInUse:
    return StoreInUse(
        f"{str(path)!r} is in use by {who}: one writer per output. Wait for it to finish; "
        f"if that process is gone, delete {str(lock_path(path))!r}")


def check_free(path: str | os.PathLike[str]) -> None:
    """Raise :class:`StoreInUse` now if a live process holds ``path`` (no lock taken).

    Parameters
    ----------
    path : str or os.PathLike
        The output.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.locks import check_free
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     check_free(Path(tmp) / "map.zarr")
    """
    who = holder(path)
    if who is not None:
        raise _in_use(Path(path), who)


@contextlib.contextmanager
def exclusive(path: str | os.PathLike[str],
              notify: Callable[[str], None] | None = None) -> Iterator[Path]:
    """Hold the exclusive lock on ``path`` for the ``with`` block.

    Parameters
    ----------
    path : str or os.PathLike
        The output.
    notify : callable, optional
        ``notify(message)`` on taking over a stale lock.

    Yields
    ------
    pathlib.Path
        The lock file.

    Raises
    ------
    StoreInUse
        A live process holds the lock, or one that cannot be proved gone.
    ValueError
        The lock path is not a tetherdyn lock file (a folder, a link, other content).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.locks import exclusive, holder
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with exclusive(Path(tmp) / "map.zarr") as lock:
    ...         lock.name, holder(Path(tmp) / "map.zarr") is not None
    ('map.zarr.lock', True)
    """
    p = Path(path)
    lock = lock_path(p)
    text = json.dumps(_owner())
    for _ in range(ATTEMPTS):
        fd = _create(lock, text)
        if fd is not None:
            break
        found = _open(lock)
        if found is None:
            continue  # released meanwhile
        try:
            who = _describe(found)
            if who is not None:
                raise _in_use(p, who)
            # stale, and its kernel lock is ours now: remove it unless it was replaced
            if not _same_file(lock, found.ino):
                continue
            lock.unlink(missing_ok=True)
        finally:
            found.close()
        if notify is not None:
            info = found.info
            owner = "an unreadable lock" if info is None else \
                f"pid {_printable(info['pid'])} on {_printable(info.get('host'))}, " \
                "no longer running"
            notify(f"took over the stale lock {str(lock)!r} ({owner})")
    else:
        raise _in_use(p, "another process (the lock keeps changing)")
    assert fd is not None
    ino = os.fstat(fd)
    try:
        yield lock
    finally:
        try:
            if _same_file(lock, (ino.st_dev, ino.st_ino)):
                lock.unlink(missing_ok=True)
        finally:
            os.close(fd)  # the kernel lock ends with it
