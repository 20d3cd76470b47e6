"""The explorer's server policy: which addresses it answers to and which requests it refuses.

One check, :func:`refusal`, runs before Bokeh sees any request (:func:`install` puts it in
front of the Tornado application), so a page, its scripts and the websocket pass the same
rules:

- **Host** (DNS rebinding): the ``Host`` header must name the bound address or one of its
  names (:func:`allowed_hosts`); ``Host: evil.example:PORT`` is refused even when
  ``evil.example`` resolves to this machine.
- **Origin** (cross-site websocket): a websocket's ``Origin`` must be one of the same names;
  a page of another origin cannot open the session.
- **Fetch metadata** (cross-site GET): a request another site's page makes for an image, a
  script or a frame (``Sec-Fetch-Site`` cross-site or same-site, not a top-level navigation)
  is refused, so an ``<img src=".../explore?...">`` builds no session. A link another site
  gives still opens the page, as the address bar does.

Every response also tells the browser not to frame the page, not to guess content types and
not to send the permalink on as a referrer (:data:`SECURITY_HEADERS`).

No web library is imported here at module level (Tornado only inside :func:`install`).
"""

from __future__ import annotations

import ipaddress
import socket
from collections.abc import Iterable, Mapping
from typing import Any
from urllib.parse import urlsplit

#: Headers on every response: no framing by any page (a frame of the app would run it with
#: the app's own origin), no content sniffing, no referrer (the address holds the view).
SECURITY_HEADERS = {
    "X-Frame-Options": "DENY",
    "Content-Security-Policy": "frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}
#: Values of ``Sec-Fetch-Site`` of a request the app's own page (or the address bar) makes.
OWN_FETCH_SITES = ("same-origin", "none")


def _address(host: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        return ipaddress.ip_address(host.strip().strip("[]"))
    except ValueError:
        return None


def is_loopback(host: str) -> bool:
    """True for addresses only this machine can reach.

    Parameters
    ----------
    host : str
        A host name or address.

    Returns
    -------
    bool
        True for 127.0.0.0/8, ::1 and ``localhost``; an address is parsed, never matched
        by its first characters ("127.evil.example" is a name, not loopback).

    Examples
    --------
    >>> from tetherdyn.explore.policy import is_loopback
    >>> is_loopback("127.0.0.2"), is_loopback("::1"), is_loopback("127.evil.example")
    (True, True, False)
    """
    ip = _address(host)
    return host.strip().lower() == "localhost" if ip is None else ip.is_loopback


def is_wildcard(host: str) -> bool:
    """True for an address that binds every interface (0.0.0.0, ::, "").

    Examples
    --------
    >>> from tetherdyn.explore.policy import is_wildcard
    >>> is_wildcard("0.0.0.0"), is_wildcard("::"), is_wildcard("127.0.0.1")
    (True, True, False)
    """
    ip = _address(host)
    return not host.strip() or (ip is not None and ip.is_unspecified)


def netloc(name: str, port: int) -> str:
    """``name:port`` as a browser sends it in ``Host`` and ``Origin`` (lower case, an IPv6
    address in brackets, no trailing dot).

    Examples
    --------
    >>> from tetherdyn.explore.policy import netloc
    >>> netloc("LocalHost.", 5006), netloc("::1", 5006)
    ('localhost:5006', '[::1]:5006')
    """
    ip = _address(name)
    if ip is None:
        return f"{name.strip().lower().rstrip('.')}:{port}"
    return f"[{ip}]:{port}" if ip.version == 6 else f"{ip}:{port}"


def _resolved(name: str) -> set[str]:
    """The addresses ``name`` resolves to here (none if it does not)."""
    try:
        return {str(info[4][0]).split("%")[0] for info in socket.getaddrinfo(name, None)}
    except (OSError, UnicodeError):
        return set()


def _interface_addresses() -> set[str]:
    """This machine's own addresses (Linux: IPv4 by ioctl, IPv6 from /proc); none elsewhere."""
    found: set[str] = set()
    try:
        import fcntl
        import struct

        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for _, name in socket.if_nameindex():
                try:
                    packed = fcntl.ioctl(s.fileno(), 0x8915,  # SIOCGIFADDR
                                         struct.pack("256s", name[:15].encode()))
                    found.add(socket.inet_ntoa(packed[20:24]))
                except OSError:
                    continue
    except (ImportError, OSError, AttributeError):
        pass
    try:
        with open("/proc/net/if_inet6", encoding="ascii") as f:
            for line in f:
                raw = line.split()[0]
                found.add(str(ipaddress.IPv6Address(int(raw, 16))))
    except (OSError, ValueError, IndexError):
        pass
    return found


def allowed_hosts(host: str, port: int) -> list[str]:
    """The ``Host`` (and websocket ``Origin``) values the server answers to.

    Bound to loopback: that address and ``localhost``. Bound to a name or address: it and
    the addresses it resolves to. Bound to every interface (0.0.0.0, ::): this machine's
    names (host name, fully qualified name), its addresses and loopback. Never a wildcard.

    Parameters
    ----------
    host : str
        The address bound (``--host``).
    port : int
        The port bound.

    Returns
    -------
    list of str
        ``name:port`` values (:func:`netloc`), sorted.

    Examples
    --------
    >>> from tetherdyn.explore.policy import allowed_hosts
    >>> allowed_hosts("127.0.0.1", 5006)
    ['127.0.0.1:5006', 'localhost:5006']
    """
    names = {host}
    if is_loopback(host):
        names.add("localhost")
        if host.strip().lower() == "localhost":
            names |= {"127.0.0.1", "::1"}
    elif is_wildcard(host):
        names = {"localhost", "127.0.0.1", "::1", socket.gethostname(), socket.getfqdn()}
        names |= _interface_addresses()
        for name in list(names):
            names |= _resolved(name)
        names.discard("")
        names = {n for n in names if not is_wildcard(n)}
    elif _address(host) is None:
        names |= _resolved(host)
    return sorted({netloc(n, port) for n in names})


def _same(value: str, allowed: Iterable[str]) -> bool:
    value = value.strip().lower()
    if value.endswith("]") or not value.rpartition(":")[2].isdigit():
        value += ":80"  # no port: HTTP's default
    name, _, port = value.rpartition(":")
    return f"{name.rstrip('.')}:{port}" in allowed


def refusal(headers: Mapping[str, str], allowed: Iterable[str]) -> str | None:
    """Why a request is refused (:mod:`this module's <tetherdyn.explore.policy>` rules), or
    None to serve it.

    Parameters
    ----------
    headers : mapping of str to str
        The request's headers (case-insensitive keys, as Tornado's).
    allowed : iterable of str
        :func:`allowed_hosts`.

    Returns
    -------
    str or None
        One line for the refusal's body, or None.

    Examples
    --------
    >>> from tetherdyn.explore.policy import refusal
    >>> ok = ["127.0.0.1:5006", "localhost:5006"]
    >>> refusal({"Host": "127.0.0.1:5006"}, ok) is None
    True
    >>> refusal({"Host": "evil.example:5006"}, ok)
    "the Host 'evil.example:5006' is not this server's address"
    >>> refusal({"Host": "localhost:5006", "Sec-Fetch-Site": "cross-site",
    ...          "Sec-Fetch-Mode": "no-cors", "Sec-Fetch-Dest": "image"}, ok)
    'a cross-site image request is not served'
    """
    allowed = set(allowed)
    host = headers.get("Host", "")
    if not _same(host, allowed):
        return f"the Host {host[:100]!r} is not this server's address"
    if headers.get("Upgrade", "").lower() == "websocket":
        origin = urlsplit(headers.get("Origin", "")).netloc
        if not origin or not _same(origin, allowed):
            return (f"a websocket from the origin {headers.get('Origin', '')[:100]!r} "
                    "is not served")
    site = headers.get("Sec-Fetch-Site")
    if site is None or site in OWN_FETCH_SITES:
        return None  # the app's own page, the address bar, or a client without the header
    if headers.get("Sec-Fetch-Mode") == "navigate" and headers.get("Sec-Fetch-Dest") == "document":
        return None  # a link followed from another site: a page like the address bar's
    return f"a {site[:20]} {headers.get('Sec-Fetch-Dest', 'unknown')[:20]} request is not served"


def install(app: Any, allowed: Iterable[str]) -> None:
    """Put :func:`refusal` in front of a Tornado application (403 with one line) and
    :data:`SECURITY_HEADERS` on its responses.

    Parameters
    ----------
    app : tornado.web.Application
        The Bokeh server's application (``server._tornado``).
    allowed : iterable of str
        :func:`allowed_hosts`.

    Returns
    -------
    None
    """
    from tornado import web

    allowed = sorted(set(allowed))

    class Refused(web.RequestHandler):
        def initialize(self, reason: str) -> None:
            self.reason = reason

        def prepare(self) -> None:
            self.set_status(403)
            self.set_header("Content-Type", "text/plain; charset=utf-8")
            self.finish(f"refused: {self.reason}\n")

    class Headers(web.OutputTransform):
        def transform_first_chunk(self, status_code: int, headers: Any, chunk: bytes,
                                  finishing: bool) -> tuple[int, Any, bytes]:
            for key, value in SECURITY_HEADERS.items():
                headers[key] = value
            return status_code, headers, chunk

    app.transforms.append(Headers)
    find = app.find_handler

    def find_handler(request: Any, **kwargs: Any) -> Any:
        reason = refusal(request.headers, allowed)
        if reason is not None:
            return app.get_handler_delegate(request, Refused, {"reason": reason})
        return find(request, **kwargs)

    app.find_handler = find_handler
