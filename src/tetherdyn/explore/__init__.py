"""``tetherdyn explore``: the theta0-c~ map in the browser; click a cell, see its retrieval.

A local web app built on Panel (HoloViz) and Bokeh. It holds no physics: the map comes from
:func:`tetherdyn.retrieval_map` (or a stored map opened with :func:`tetherdyn.maps.api.open_map`),
a clicked cell from :func:`tetherdyn.simulate`, the mission marker from
:func:`tetherdyn.mission.design.design`. Every value the browser sends is validated like CLI input;
a bad one is shown in the page and the server keeps serving.

The web libraries are imported by :func:`serve` and :mod:`tetherdyn.explore.app` only, so
``import tetherdyn.explore`` stays cheap.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Callable
from typing import Any

from . import policy
from .policy import allowed_hosts, is_loopback

#: Loopback: the app serves only this machine unless another host is asked for.
DEFAULT_HOST = "127.0.0.1"
#: Bokeh's customary port.
DEFAULT_PORT = 5006


def check_address(host: str, port: int) -> tuple[str, int]:
    """Validate the address to bind; a port 0 asks the system for a free one.

    Parameters
    ----------
    host : str
        Host name or address to bind.
    port : int
        TCP port, 0 to 65535 (0: a free one).

    Returns
    -------
    host, port : (str, int)
        The address, the host stripped.

    Raises
    ------
    ValueError
        An empty host or a port out of range.

    Examples
    --------
    >>> from tetherdyn.explore import check_address
    >>> check_address(" localhost ", 0)
    ('localhost', 0)
    """
    if not isinstance(host, str) or not host.strip():
        raise ValueError(f"--host must be a host name or address, got {host!r}")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"--port must be an integer from 0 to 65535, got {port!r}")
    return host.strip(), port


def free_port(host: str = DEFAULT_HOST) -> int:
    """A port the system says is free on ``host`` now.

    Parameters
    ----------
    host : str
        The address to bind (IPv6 if it contains ":").

    Returns
    -------
    int
        A free TCP port.

    Examples
    --------
    >>> from tetherdyn.explore import free_port
    >>> 0 < free_port() < 65536
    True
    """
    import socket

    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def make_server(map_path: str | os.PathLike[str] | None = None, *, port: int = DEFAULT_PORT,
                host: str = DEFAULT_HOST, open_browser: bool = False,
                warm_controllers: bool = True) -> Any:
    """Build (not start) the Bokeh server of the explorer; the map is opened first.

    Parameters
    ----------
    map_path
        A stored map or sweep (``.zarr`` or ``.nc``) to show; None computes maps live.
    port, host
        Where to listen (port 0: a free port, see ``server.port``).
    open_browser
        Open the default browser at the app once the server runs.
    warm_controllers
        Compile the closed-loop controllers' kernels in a background thread once the
        open-loop ones are ready (a first, cold compile takes ~25 s of one core). False: they
        compile when a visitor first asks for a controlled map.

    Returns
    -------
    bokeh.server.server.Server
        Not yet started: call ``server.start()`` and run ``server.io_loop``.

    Examples
    --------
    Panel's import and the kernels' warm-up take a few seconds:

    >>> from tetherdyn.explore import make_server
    >>> server = make_server(port=0)  # doctest: +ELLIPSIS
    Launching server at http://127.0.0.1:...
    >>> server.port > 0
    True
    >>> server.stop(wait=False)
    """
    host, port = check_address(host, port)
    import panel as pn

    from . import app, inputs

    stored = None if map_path is None else inputs.load_stored(map_path)
    # The open-loop kernels before the first page; the controllers' (a cold compile takes
    # ~25 s) behind it: a visitor's first controlled map waits for numba's compile lock.
    inputs.warm_up(controllers=False)
    if warm_controllers:
        threading.Thread(target=inputs.warm_up_controllers, name="warm-up", daemon=True).start()
    if port == 0:
        port = free_port(host)
    # Only this server's own names are served, and only its own pages may open the
    # websocket (policy.refusal checks every request first; Bokeh's allowlist again).
    allowed = allowed_hosts(host, port)
    bokeh_origins = [a for a in allowed if not a.startswith("[")] or [f"localhost:{port}"]
    server = pn.serve({"explore": lambda: app.Explorer(stored).layout},
                      port=port, address=host, show=False, start=False,
                      websocket_origin=bokeh_origins,
                      title="tetherdyn explore", num_procs=1, index=None, autoreload=False)
    if hasattr(server._tornado, "_websocket_origins"):  # Bokeh's parser refuses IPv6 ones
        server._tornado._websocket_origins = set(allowed)
    policy.install(server._tornado, allowed)
    if open_browser:  # at an address the policy serves (not 0.0.0.0, IPv6 in brackets)
        from bokeh.util.browser import view

        server.io_loop.add_callback(view, page_url(host, port))
    return server


def page_url(host: str, port: int) -> str:
    """The app's address as a browser should open it: the bound host; loopback for a host
    that binds every interface (its own address, 0.0.0.0, is not served); ``localhost`` for
    IPv6 loopback (Panel 1.9 answers a Host of an IPv6 address with an error 500).

    Examples
    --------
    >>> from tetherdyn.explore import page_url
    >>> page_url("0.0.0.0", 5006), page_url("::1", 5006)
    ('http://127.0.0.1:5006/explore', 'http://localhost:5006/explore')
    """
    if policy.is_wildcard(host):
        name = "127.0.0.1"
    else:
        name = "localhost" if ":" in host and policy.is_loopback(host) else host
    return f"http://{policy.netloc(name, port)}/explore"


def _first_visit(host: str, port: int) -> None:
    """Open one session so that the first real visitor does not wait for lazy imports."""
    import urllib.request

    try:
        with urllib.request.urlopen(page_url(host, port), timeout=60) as r:
            r.read()
    except OSError:
        pass  # only a warm-up


def serve(map_path: str | os.PathLike[str] | None = None, *, port: int = DEFAULT_PORT,
          host: str = DEFAULT_HOST, open_browser: bool = True,
          echo: Callable[[str], None] | None = None, warm_controllers: bool = True) -> None:
    """Serve the explorer until interrupted (Ctrl-C stops it within a few seconds).

    ``echo`` prints the address and, for a non-loopback host, the warning that anyone who
    can reach the port is served (stderr by default).

    Parameters
    ----------
    map_path : str or os.PathLike, optional
        A stored map or sweep to show; None computes maps live.
    port : int
        TCP port (0: a free one).
    host : str
        Address to bind (loopback by default).
    open_browser : bool
        Open the default browser at the app.
    echo : callable, optional
        ``echo(text)`` for the address and warnings.
    warm_controllers : bool
        Compile the controllers' kernels in the background at start (see
        :func:`make_server`).

    Returns
    -------
    None
        After Ctrl-C.

    Examples
    --------
    Serving blocks until Ctrl-C, so this one is not run here:

    >>> from tetherdyn.explore import serve
    >>> serve(port=5006, open_browser=False)  # doctest: +SKIP
    tetherdyn explore: serving http://127.0.0.1:5006/explore (Ctrl-C stops)
    """
    say = echo or (lambda text: print(text, file=sys.stderr))
    host, port = check_address(host, port)
    if not is_loopback(host):
        say(f"warning: --host {host} serves the explorer to anyone who can reach port "
            f"{port} on this machine; it has no login. Use 127.0.0.1 to keep it local")
    server = make_server(map_path, port=port, host=host, open_browser=open_browser,
                         warm_controllers=warm_controllers)
    server.start()
    threading.Thread(target=_first_visit, args=(host, server.port), daemon=True).start()
    say(f"tetherdyn explore: serving {page_url(host, server.port)} (Ctrl-C stops)")
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop(wait=False)
        say("tetherdyn explore: stopped")
