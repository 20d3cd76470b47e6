"""One writer per output: an exclusive lock file ``<output>.lock`` beside it.

The lock file is created atomically (``O_CREAT | O_EXCL``) and holds the owner's pid, host,
boot id and process start time as JSON. A lock whose owner is provably gone (same host, and
the pid is no longer alive, or now belongs to a process started later, or the machine has
rebooted since) is stale: it is taken over, with a note. A live owner, or one on another
host (which cannot be checked from here), is a :class:`StoreInUse` error naming the pid and
host. The lock is held for a whole run, and released only by the process that holds it.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

LOCK_SUFFIX = ".lock"
#: a lock file that is still empty or unreadable after this long was left by a crash
#: between its creation and its first write (which are microseconds apart), s
UNREADABLE_STALE_AFTER = 10.0
#: attempts to take a lock that keeps being released or taken over under us
ATTEMPTS = 5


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
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    # field 22; the command name (field 2) may hold spaces, so count from its ")"
    return int(stat.rsplit(")", 1)[1].split()[19])


def _owner() -> dict[str, Any]:
    pid = os.getpid()
    return {"pid": pid, "host": socket.gethostname(), "boot": _boot_id(),
            "start": _start_time(pid),
            "since": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}


def _alive(info: dict[str, Any]) -> bool | None:
    """True if the owner runs, False if it provably does not, None if it cannot be told."""
    if info.get("host") != socket.gethostname():
        return None
    boot = _boot_id()
    if boot is not None and info.get("boot") not in (None, boot):
        return False  # the machine rebooted since the lock was taken
    pid = int(info["pid"])
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # alive, owned by another user
    start = _start_time(pid)
    if start is not None and info.get("start") not in (None, start):
        return False  # the pid was reused by a later process
    return True


def _read(lock: Path) -> tuple[str, dict[str, Any] | None] | None:
    """(raw text, parsed owner or None if unreadable), or None if there is no lock."""
    try:
        raw = lock.read_text()
    except FileNotFoundError:
        return None
    except OSError:
        return "", None
    try:
        info = json.loads(raw)
        int(info["pid"])
        return raw, info
    except (ValueError, KeyError, TypeError):
        return raw, None


def _create(lock: Path, text: str) -> bool:
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    try:
        os.write(fd, text.encode())
        os.fsync(fd)
    except OSError as exc:
        os.close(fd)
        lock.unlink(missing_ok=True)
        raise OSError(exc.errno, f"cannot write the lock file ({exc.strerror})",
                      str(lock)) from None
    os.close(fd)
    return True


def _take_over(lock: Path, seen: str) -> bool:
    """Remove a stale lock whose text was ``seen``, unless another process replaced it."""
    grave = lock.with_name(f".{lock.name}.stale-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        os.rename(lock, grave)
    except FileNotFoundError:
        return False
    try:
        if grave.read_text() != seen:  # a live owner took it over first: give it back
            with contextlib.suppress(FileExistsError):
                os.link(grave, lock)
            return False
        return True
    finally:
        grave.unlink(missing_ok=True)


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
    lock = lock_path(path)
    found = _read(lock)
    if found is None:
        return None
    info = found[1]
    if info is None:
        try:
            age = time.time() - lock.stat().st_mtime
        except OSError:
            return None
        return None if age > UNREADABLE_STALE_AFTER else "a process that is starting"
    if _alive(info) is False:
        return None
    return f"pid {info['pid']} on {info.get('host', '?')} (since {info.get('since', '?')})"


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
        A live process holds the lock.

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
        if _create(lock, text):
            break
        found = _read(lock)
        if found is None:
            continue  # released meanwhile
        raw, info = found
        who = holder(p)
        if who is not None:
            raise _in_use(p, who)
        if _take_over(lock, raw) and notify is not None:
            owner = "an unreadable lock" if info is None else \
                f"pid {info['pid']} on {info.get('host')}, no longer running"
            notify(f"took over the stale lock {str(lock)!r} ({owner})")
    else:
        raise _in_use(p, "another process (the lock keeps changing)")
    try:
        yield lock
    finally:
        found = _read(lock)
        if found is not None and found[0] == text:
            lock.unlink(missing_ok=True)
