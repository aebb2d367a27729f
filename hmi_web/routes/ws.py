"""The WebSocket /ws: a snapshot, then the batches of changes (hmi_web.service), while its session lasts."""

from __future__ import annotations

import asyncio
import contextlib
from urllib.parse import urlsplit

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from hmi_web.routes.deps import COOKIE, HmiDep, UsersDep
from hmi_web.service import Subscriber

WS_UNAUTHORIZED = 4401
WS_RECHECK_S = 5.0

router = APIRouter()


@router.websocket("/ws")
async def ws(websocket: WebSocket, hmi: HmiDep, users: UsersDep) -> None:
    token = websocket.cookies.get(COOKIE)
    await websocket.accept()
    if not _same_origin(websocket) or users.session(token) is None:
        await websocket.close(code=WS_UNAUTHORIZED, reason="log in first")
        return
    sub = Subscriber()
    hmi.subscribers.add(sub)
    receiver = asyncio.create_task(_drain(websocket))
    try:
        await websocket.send_json(hmi.snapshot())
        while not receiver.done():
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(sub.event.wait(), WS_RECHECK_S)
            if users.session(token) is None:
                await websocket.close(code=WS_UNAUTHORIZED, reason="the session ended")
                return
            sub.event.clear()
            for text in sub.take():
                await websocket.send_text(text)
    except (WebSocketDisconnect, RuntimeError, OSError):
        pass
    finally:
        hmi.subscribers.discard(sub)
        receiver.cancel()


async def _drain(websocket: WebSocket) -> None:
    """Read and ignore what the client sends, to notice when it goes away."""
    with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
        while True:
            await websocket.receive_text()


def _same_origin(websocket: WebSocket) -> bool:
    """A browser names the page's origin; a page of another site must not ride on the session cookie."""
    origin = websocket.headers.get("origin")
    return origin is None or urlsplit(origin).netloc == websocket.headers.get("host")
