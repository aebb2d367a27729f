"""The API served with uvicorn on its own thread beside the scan thread, as `plclab runtime` runs it."""

from __future__ import annotations

import asyncio
import os
import socket
import threading
import time
from collections.abc import Callable

import h11
import uvicorn
from uvicorn.protocols.http.h11_impl import H11Protocol

from plc_runtime.engine.runtime import Runtime
from plc_runtime.project import Endpoint
from plc_runtime.server.api.app import create_app
from plc_runtime.server.api.guard import ApiToken, Hosts, bracket

MAX_HEADERS = 16 * 1024  # bytes of a request's line and headers
MAX_WS_MESSAGE = 64 * 1024  # bytes of a WebSocket message from a client (the stream ignores them anyway)
START_TIMEOUT_S = 10.0
STOP_TIMEOUT_S = 5.0


def serve(runtime: Runtime, token: ApiToken, endpoint: Endpoint | None = None) -> Callable[[], None]:
    """Serve the API on a thread until the returned function is called; port 0 picks a free one.

    `endpoint` defaults to the project's [api] (address, hosts, connection limit, idle timeout).
    The socket is bound here, so a busy port is one OSError sentence for the caller (plclab runtime
    prints it and exits 1) instead of uvicorn exiting a thread. Signals stay with the caller:
    uvicorn installs no handlers off the main thread.
    """
    api = endpoint or runtime.project.api
    host, port = api.host, api.port
    try:
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0][0]
        sock = socket.create_server((host, port), family=family)
        # asyncio sets TCP_NODELAY only on sockets made with proto IPPROTO_TCP, which create_server's
        # are not: without it each answer's body waited for the client's delayed ACK (40 ms)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    except OSError as exc:
        # create_server appends the address to strerror; a resolver error's errno is negative
        reason = os.strerror(exc.errno) if exc.errno and exc.errno > 0 else exc.strerror or str(exc)
        raise OSError(f"API: cannot listen on {host}:{port} ({reason})") from None
    bound = sock.getsockname()[1]
    config = uvicorn.Config(
        create_app(runtime, token.value, Hosts.bound(host, bound, api.hosts)),
        log_level="warning",
        lifespan="off",
        timeout_graceful_shutdown=1,
        http=_IdleLimitedH11,
        limit_concurrency=api.max_connections + 1,  # uvicorn counts the asking connection too
        timeout_keep_alive=api.idle_timeout_s,  # type: ignore[arg-type]  # uvicorn takes a float
        h11_max_incomplete_event_size=MAX_HEADERS,
        ws_max_size=MAX_WS_MESSAGE,
        proxy_headers=False,  # nothing stands in front: X-Forwarded-* are a client's word, not a proxy's
        server_header=False,
    )
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, name="plc-api", daemon=True)
    thread.start()
    deadline = time.monotonic() + START_TIMEOUT_S
    while not server.started and thread.is_alive() and time.monotonic() < deadline:
        time.sleep(0.01)
    if not server.started:
        server.should_exit = True
        sock.close()
        raise OSError(f"API: the server on {host}:{port} did not start")
    where = f"http://{bracket(host)}:{bound}/api"
    print(f"runtime: engineering API on {where} (token in {token.where}; /openapi.json)", flush=True)

    def close() -> None:
        server.should_exit = True
        thread.join(STOP_TIMEOUT_S)
        sock.close()

    return close


class _IdleLimitedH11(H11Protocol):
    """uvicorn's h11 protocol with its keep-alive timeout also running from the connection's start
    until a request's headers are complete: a client that connects and sends nothing, or its
    headers a byte at a time, is closed after idle_timeout_s instead of holding one of the
    max_connections forever."""

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self.timeout_keep_alive_task = self.loop.call_later(
            self.timeout_keep_alive, self.timeout_keep_alive_handler
        )

    def data_received(self, data: bytes) -> None:
        waiting = self.timeout_keep_alive_task
        self.timeout_keep_alive_task = None  # so that the base class does not cancel it
        super().data_received(data)
        if waiting is not None:
            if self.conn.their_state is h11.IDLE and self.timeout_keep_alive_task is None:
                self.timeout_keep_alive_task = waiting  # the request's headers are not complete yet
            else:
                waiting.cancel()
