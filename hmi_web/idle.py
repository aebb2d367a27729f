"""uvicorn's h11 protocol with the keep-alive timeout also running before a connection's first request.

uvicorn starts its keep-alive timer only after a response, so a client that connects and sends
nothing, or its headers a byte at a time, would hold one of `[http] max_connections` forever. The
runtime's engineering API serves with the same rule (plc_runtime/server/api/serving.py); hmi_web
imports nothing of plc_runtime, so it has its own.
"""

from __future__ import annotations

import asyncio

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol


class IdleLimitedH11(H11Protocol):
    """Closed after `timeout_keep_alive` without a complete request, from the connection's start."""

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self.timeout_keep_alive_task = self.loop.call_later(
            self.timeout_keep_alive, self.timeout_keep_alive_handler
        )

    def data_received(self, data: bytes) -> None:
        waiting = self.timeout_keep_alive_task
        self.timeout_keep_alive_task = None  # so that the base class does not cancel it
        super().data_received(data)
        if waiting is None:
            return
        if self.conn.their_state is h11.IDLE and self.timeout_keep_alive_task is None:
            self.timeout_keep_alive_task = waiting  # the request's headers are not complete yet
        else:
            waiting.cancel()
