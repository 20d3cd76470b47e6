"""Dask clients for the Dask engine: on an existing scheduler (checked before any work) or
on a ``LocalCluster`` of worker processes started and stopped here.

Kept apart from the engines so that computing a map locally never imports ``distributed``.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator
from typing import Any

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits

#: A scheduler address: tcp:// or tls://, a host name, IPv4 or [IPv6] address, and a port.
SCHEDULER_ADDRESS = re.compile(
    r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,251}[A-Za-z0-9])?)"
    r":([0-9]{1,5})", re.ASCII)
#: Seconds to connect to a scheduler and finish Dask's handshake with it.
CONNECT_TIMEOUT = 5.0
#: Characters of a bad scheduler address quoted in the error.
ADDRESS_CHARS = 80


def connect(address: str, timeout: float = CONNECT_TIMEOUT) -> Any:
    """A Dask client on the scheduler at ``address`` (tcp://HOST:PORT or tls://HOST:PORT).

    The connection and Dask's handshake are bounded by ``timeout`` seconds (the client's
    own timeout and distributed's comm timeouts ``distributed.comm.timeouts.connect`` and
    ``.tcp``). A malformed address, or one where no Dask scheduler answers in time (nothing
    listening, an HTTP server, an echo server, a listener that never replies), is one
    :class:`ValueError`.

    Parameters
    ----------
    address : str
        tcp://HOST:PORT or tls://HOST:PORT.
    timeout : float, optional
        Seconds for the connection and the handshake.

    Returns
    -------
    distributed.Client

    Examples
    --------
    >>> connect("localhost:8786")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: malformed scheduler address 'localhost:8786'; use tcp://HOST:PORT or ...
    """
    import logging

    import dask
    from distributed import Client

    shown = _checks.shorten(address if isinstance(address, str) else repr(address),
                            ADDRESS_CHARS)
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
                timeout: float = CONNECT_TIMEOUT) -> Iterator[Any]:
    """A Dask client on ``scheduler``, or on a LocalCluster of ``workers`` processes.

    An address that is malformed or where no Dask scheduler answers within ``timeout``
    seconds is a :class:`ValueError` (see :func:`connect`), raised before anything is
    written. Every worker compiles the kernels once, when it starts.

    Parameters
    ----------
    scheduler : str, optional
        tcp://HOST:PORT of a running scheduler.
    workers : int, optional
        Worker processes of a LocalCluster started here (one thread each) and stopped on
        exit; give this or ``scheduler``.
    timeout : float, optional
        Seconds to reach ``scheduler``.

    Yields
    ------
    distributed.Client

    Examples
    --------
    >>> with dask_client():
    ...     pass
    Traceback (most recent call last):
    ...
    ValueError: give a scheduler address or a number of workers for Dask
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
