"""Jobs on a thread pool, or inline for one worker: the one helper the compiled runs share.

The numba kernels release the GIL, so their jobs run on threads. One worker (or fewer than
two jobs) runs them in the calling thread, with no pool at all: the explorer's background
warm-up relies on that, as the interpreter's exit joins every pool's threads.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")
R = TypeVar("R")


def map_threads(fn: Callable[[T], R], jobs: Iterable[T], threads: int) -> list[R]:
    """``fn(job)`` for every job, in order, on ``threads`` threads; inline for one.

    Parameters
    ----------
    fn : callable
        The job's work (a compiled kernel's call, which releases the GIL).
    jobs : iterable
        The jobs' arguments.
    threads : int
        Threads of the pool; 1 or less (or fewer than two jobs): the calling thread, no pool.

    Returns
    -------
    list
        ``fn``'s results, in the order of ``jobs``.

    Examples
    --------
    >>> map_threads(lambda k: k * k, range(4), 2)
    [0, 1, 4, 9]
    >>> import threading
    >>> map_threads(lambda _: threading.current_thread().name, [0], 4) == [
    ...     threading.current_thread().name]
    True
    """
    items = list(jobs)
    if threads <= 1 or len(items) < 2:
        return [fn(item) for item in items]
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(fn, items))
