"""Fast siblings of checks that moved behind the ``slow`` marker (issue 15: a default suite
of <= 90 s), each stating the slow check it stands for.

A Dask scheduler that cannot be reached is one ValueError naming why, within the timeout.
The command's own 5 s timeout is waited out by the slow checks
(test_inputs.py::test_scheduler_that_is_not_dask_is_one_line[silent],
test_inputs.py::test_scheduler_nothing_listening); here the library's ``dask_client`` runs at
a 0.5 s timeout, which is the same code path with a smaller bound.
"""

from __future__ import annotations

import socket
import time

import pytest

from tetherdyn.maps.cluster import dask_client

#: The timeout the fast checks pass (seconds): a tenth of the command's 5 s.
FAST_TIMEOUT = 0.5
#: The most a refusal may take at FAST_TIMEOUT: the probe's bound (timeout + 1 s) plus its
#: thread's join margin (3 s), which the code documents; a loaded 2-core machine stays inside.
REFUSAL_BOUND = FAST_TIMEOUT + 1.0 + 3.0


def _refused(address: str) -> str:
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="cannot reach a Dask scheduler at tcp://") as exc:
        with dask_client(address, timeout=FAST_TIMEOUT):
            pass
    assert time.monotonic() - t0 < REFUSAL_BOUND
    message = str(exc.value)
    assert f"within {FAST_TIMEOUT:g} s" in message
    return message


def test_silent_peer_is_no_answer_quickly():
    """A peer that accepts the connection and never replies: a listening socket nobody
    accepts on (the kernel completes the TCP handshake and buffers what is sent)."""
    with socket.socket() as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen(8)
        port = srv.getsockname()[1]
        assert "(no answer)" in _refused(f"tcp://127.0.0.1:{port}")


def test_refused_port_is_named_quickly():
    """Nothing listening (a port just freed): connection refused, named as such."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    message = _refused(f"tcp://127.0.0.1:{port}")
    assert "nothing answers there" in message or "no answer" in message
