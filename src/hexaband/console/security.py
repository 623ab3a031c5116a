"""Who may talk to the console: the Host and Origin it accepts, and its token.

A browser attaches ``Origin`` to every websocket handshake; a page from another site that opens a
websocket to the console carries its own origin and is refused, so no other web page can send
commands. The accepted origins are a fixed list built from the bound address and port (not the
request's ``Host`` header), and plain HTTP requests must name one of those hosts too, so a DNS-
rebinding page (a foreign name resolving to 127.0.0.1) is refused as well. A random token (or the
one given) must come with every request, on every address as Jupyter asks for one, since any local
user can reach a loopback port: ``?token=`` on the page and the websocket URL, the cookie the page
sets, or an ``Authorization: token …`` header. ``no_token`` opts out, on loopback only.
"""

from __future__ import annotations

import ipaddress
import secrets
import socket
from dataclasses import dataclass, field
from typing import Mapping
from urllib.parse import urlsplit

from ..errors import InputError
from ..link.server import bind_warning

__all__ = ["AccessPolicy", "is_loopback", "given_token"]

_LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")
_WILDCARDS = ("", "0.0.0.0", "::")


def _machine_names() -> set[str]:
    """This machine's host name and its addresses (for a console bound to all interfaces)."""
    name = socket.gethostname()
    try:
        _, aliases, addresses = socket.gethostbyname_ex(name)
    except OSError:
        aliases, addresses = [], []
    return {name, *aliases, *addresses, *_LOOPBACK_NAMES}


def is_loopback(host: str) -> bool:
    """True when ``host`` resolves only to loopback addresses (reachable from this machine only)."""
    return bind_warning(host) is None


def _host_literal(host: str) -> str:
    try:
        return f"[{host}]" if ipaddress.ip_address(host).version == 6 else host
    except ValueError:
        return host


@dataclass
class AccessPolicy:
    """The console's own origins and its token.

    Parameters
    ----------
    host : str
        The address the console is bound to.
    port : int
        The port it is bound to (the real one, after binding port 0).
    token : str, optional
        Required token; generated when not given.
    extra_hosts : tuple of str
        More host names under which the console is served (a DNS name of this machine).
    no_token : bool
        Require no token (loopback only: refused with InputError on any other address).
    """

    host: str
    port: int
    token: str | None = None
    extra_hosts: tuple[str, ...] = ()
    no_token: bool = False
    loopback: bool = field(init=False)

    def __post_init__(self) -> None:
        self.loopback = is_loopback(self.host)
        if self.no_token:
            if not self.loopback:
                raise InputError(f"no token on {self.host}: the console is reachable from other machines there; "
                                 "--no-token is for loopback (127.0.0.1) only")
            if self.token:
                raise InputError("a token and no token at once: give --token or --no-token")
            return
        if not self.token:
            self.token = secrets.token_urlsafe(24)
        if self.token is not None and len(self.token) < 16:
            raise InputError(f"token of {len(self.token)} characters: give at least 16")

    @property
    def hosts(self) -> set[str]:
        """``host:port`` values accepted in ``Host`` and in the ``Origin``'s authority."""
        names = set(_LOOPBACK_NAMES) if self.loopback else set()
        if self.host in _WILDCARDS:
            names.update(_machine_names())
        else:
            names.add(_host_literal(self.host))
        names.update(_host_literal(h) for h in self.extra_hosts)
        return {f"{n}:{self.port}" for n in names}

    @property
    def origins(self) -> set[str]:
        """Accepted ``Origin`` header values (``http://host:port``)."""
        return {f"http://{h}" for h in self.hosts}

    def host_problem(self, host_header: str | None) -> str | None:
        """Why a request's ``Host`` is refused, or None."""
        if host_header is None or host_header.lower() not in self.hosts:
            return f"Host {host_header!r} is not this console's ({', '.join(sorted(self.hosts))})"
        return None

    def origin_problem(self, origin: str | None) -> str | None:
        """Why a websocket's ``Origin`` is refused, or None (it must be one of :attr:`origins`)."""
        if not origin:
            return "no Origin header: only the console's own page may open its websocket"
        parts = urlsplit(origin.lower())
        if f"{parts.scheme}://{parts.netloc}" not in self.origins or parts.path not in ("", "/"):
            return f"Origin {origin!r} is not the console's own"
        return None

    def token_problem(self, given: str | None) -> str | None:
        """Why a request's token is refused, or None (always None when no token is required)."""
        if self.token is None:
            return None
        if not given or not secrets.compare_digest(given.encode(), self.token.encode()):
            return ("missing or wrong token: open the URL with ?token=... that the console printed, or send "
                    "'Authorization: token ...'")
        return None

    def url(self, path: str = "/") -> str:
        """The console's URL for people, with the token when one is required."""
        name = _host_literal(self.host) if self.host not in _WILDCARDS else socket.gethostname()
        query = f"?token={self.token}" if self.token else ""
        return f"http://{name}:{self.port}{path}{query}"


def given_token(query: Mapping[str, str], headers: Mapping[str, str], cookies: Mapping[str, str] | None = None,
                cookie: str = "") -> str | None:
    """The token a request brings: ``?token=``, an ``Authorization: token …`` header, or the page's cookie."""
    if query.get("token"):
        return query["token"]
    scheme, _, value = (headers.get("authorization") or "").partition(" ")
    if scheme.lower() == "token" and value.strip():
        return value.strip()
    return (cookies or {}).get(cookie) if cookie else None
