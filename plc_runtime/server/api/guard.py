"""Who may ask: the API's token (where it is kept, how a request shows it) and the Host and browser
checks `Guard` makes before any route."""

from __future__ import annotations

import ipaddress
import os
import secrets
import socket
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from fastapi.responses import JSONResponse
from starlette.datastructures import Headers, QueryParams
from starlette.types import ASGIApp, Receive, Scope, Send

from plc_runtime.statedir import API_TOKEN, open_state, write_private

TOKEN_ENV = "PLCLAB_API_TOKEN"  # when set, the token instead of the state directory's one
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")
WILDCARDS = ("0.0.0.0", "::", "")
DOCS = ("/docs", "/docs/oauth2-redirect", "/openapi.json")  # no plant data: a browser reads them freely


@dataclass(frozen=True)
class ApiToken:
    """The API's bearer token and where it is kept: `where` is printed, the value never."""

    value: str = field(repr=False)
    where: str


def load_token(state: Path) -> ApiToken:
    """$PLCLAB_API_TOKEN, else `state`/api.token, made (0600, its directory 0700) when missing or empty.

    The file is reused on later starts, so clients that read it once (the HMI, a script) keep working
    across restarts; deleting it makes a new token at the next start. Raises StateDirError (OSError).
    """
    if os.environ.get(TOKEN_ENV):
        return ApiToken(os.environ[TOKEN_ENV], f"${TOKEN_ENV}")
    path = open_state(state) / API_TOKEN
    try:
        kept = next(iter(path.read_text(encoding="utf-8").split()), "")  # its first word
    except FileNotFoundError:
        kept = ""
    except (OSError, UnicodeDecodeError) as exc:
        raise OSError(f"{path}: cannot be read ({getattr(exc, 'strerror', None) or exc})") from None
    if kept:
        return ApiToken(kept, str(path))
    token = secrets.token_urlsafe(32)
    write_private(path, token.encode() + b"\n")
    return ApiToken(token, str(path))


@dataclass(frozen=True)
class Hosts:
    """The Host header values the API answers to, so a page of another name that resolves to this
    machine (DNS rebinding) is refused: the bound address with its port, the loopback names when
    bound to loopback, and `extra` ([api] hosts); a wildcard bind (0.0.0.0, ::) also answers to
    the loopback names, this machine's host name and any IP address at its port.
    """

    names: frozenset[str]
    port: int
    any_address: bool = False

    @classmethod
    def bound(cls, host: str, port: int, extra: Iterable[str] = ()) -> Hosts:
        wildcard = host in WILDCARDS
        names = {bracket(host)} if not wildcard else {socket.gethostname().lower()}
        if wildcard or _loopback(host):
            names.update(LOOPBACK_NAMES)
        accepted = {name if name.startswith("[") else name.lower() for name in names}
        accepted = {f"{name}:{port}" for name in accepted}
        for entry in extra:
            host_part, entry_port = _split_host(entry)
            accepted.add(f"{host_part}:{entry_port if entry_port is not None else port}")
        return cls(frozenset(accepted), port, wildcard)

    def allows(self, header: str | None) -> bool:
        if not header:
            return False
        host, port = _split_host(header)
        port = 80 if port is None else port
        if f"{host}:{port}" in self.names:
            return True
        return self.any_address and port == self.port and _address(host.strip("[]")) is not None

    def refusal(self, header: str | None) -> str:
        names = ", ".join(sorted(self.names)) + (
            f", any IP address at port {self.port}" if self.any_address else ""
        )
        return (
            f"this API answers to {names}, not to the Host {header or '(none)'!r}; "
            "a name clients use to reach it goes in [api] hosts of the project file"
        )


def _split_host(text: str) -> tuple[str, int | None]:
    """`name:port`, `[v6]:port`, `name` -> (lower-case host, port or None)."""
    text = text.strip().lower()
    if text.startswith("["):
        host, _, rest = text.partition("]")
        host += "]"
        port = rest[1:] if rest.startswith(":") else ""
    else:
        host, colon, port = text.rpartition(":")
        if not colon or ":" in host:  # no port, or a bare IPv6 address
            host, port = text, ""
    return host.rstrip("."), int(port) if port.isdigit() else None


def _address(text: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        return ipaddress.ip_address(text)
    except ValueError:
        return None


def _loopback(host: str) -> bool:
    address = _address(host)
    return host.lower() == "localhost" or (address is not None and address.is_loopback)


def bracket(host: str) -> str:
    """An IPv6 address as a Host header writes it."""
    address = _address(host)
    return f"[{host}]" if address is not None and address.version == 6 else host


class Guard:
    """Before any route, HTTP or WebSocket: a Host the API does not answer to is refused (421),
    and so is a request a browser makes (an Origin header, or Sec-Fetch-Site other than "none",
    i.e. not typed in the address bar) without the token (403): a web page the user opens can
    neither read the API nor, with a `no-cors` request, change the plant. The docs are exempt."""

    def __init__(self, app: ASGIApp, hosts: Hosts, authorized: Callable[[str | None], bool]) -> None:
        self.app, self.hosts, self.authorized = app, hosts, authorized

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        headers = Headers(scope=scope)
        refused = None
        if not self.hosts.allows(headers.get("host")):
            refused = 421, self.hosts.refusal(headers.get("host"))
        elif (
            _from_browser(headers)
            and scope["path"] not in DOCS
            and not self.authorized(given_token(scope, headers))
        ):
            refused = 403, "a request from a web page needs the runtime's API token (Authorization: Bearer)"
        if refused is None:
            return await self.app(scope, receive, send)
        status, detail = refused
        if scope["type"] == "websocket" and "websocket.http.response" not in scope.get("extensions", {}):
            await send({"type": "websocket.close", "code": 1008})  # a server without denial responses: 403
        else:  # for a WebSocket, the handshake's answer (uvicorn's denial response)
            await JSONResponse({"detail": detail}, status_code=status)(scope, receive, send)


def _from_browser(headers: Headers) -> bool:
    return "origin" in headers or headers.get("sec-fetch-site", "none").lower() != "none"


def given_token(scope: Scope, headers: Headers) -> str | None:
    """The bearer token, or for a WebSocket (browsers cannot set its headers) also `?token=`."""
    given = _bearer(headers.get("authorization"))
    if given is None and scope["type"] == "websocket":
        given = QueryParams(scope.get("query_string", b"")).get("token")
    return given


def token_matches(token: str, given: str | None) -> bool:
    """Whether a request's token is the API's, compared in constant time."""
    return given is not None and secrets.compare_digest(given.encode(), token.encode())


def _bearer(header: str | None) -> str | None:
    scheme, _, credentials = (header or "").partition(" ")
    return credentials.strip() if scheme.lower() == "bearer" else None
