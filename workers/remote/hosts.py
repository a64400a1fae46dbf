"""Which browsers' requests a local server answers: the one owner of the Host and Origin rules that the
policy server (`pcd serve`) and the dashboard (`pcd dashboard`) both apply.

- **Host** (DNS rebinding): a page on another site that resolves its own name to this machine's address sends
  its own name as Host. A server bound to an address answers only the names of that address (and, bound to
  loopback, every loopback name); one bound to every interface, on the user's word, takes any.
- **Origin** (cross-site websockets): browsers let any page open a websocket to ``ws://127.0.0.1``, and say
  which page in ``Origin``. Programs (openpi's client, this project's) send none. A request with an Origin
  is refused unless it is listed (``pcd serve --allow-origin``).
"""

from __future__ import annotations

import ipaddress
import urllib.parse

LOOPBACK_NAMES = {"localhost", "127.0.0.1", "::1"}


def allowed_hosts(host: str) -> set[str] | None:
    """The Host names a server bound to ``host`` answers; None (any) when bound to every interface."""
    if host in ("", "0.0.0.0", "::"):
        return None
    names = {host.lower()}
    try:
        if ipaddress.ip_address(host).is_loopback:
            names |= LOOPBACK_NAMES
    except ValueError:  # a name, not an address
        if host.lower() == "localhost":
            names |= LOOPBACK_NAMES
    return names


def host_allowed(header: str | None, allowed: set[str] | None) -> bool:
    """Whether a request's Host header names this server (``allowed``: from ``allowed_hosts``)."""
    if allowed is None:
        return True
    name = urllib.parse.urlsplit("//" + (header or "")).hostname
    return name is not None and name.lower() in allowed


def origin_allowed(header: str | None, allowed: tuple[str, ...] = ()) -> bool:
    """No Origin (a program, not a page) is allowed; a page's only when its origin is listed."""
    return header is None or header.rstrip("/").lower() in {o.rstrip("/").lower() for o in allowed}
