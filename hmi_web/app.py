"""The HMI's HTTP and WebSocket edge: sessions, CSRF, roles, and the routes of docs/hmi.md.

`create_app(hmi)` builds the FastAPI application around one Hmi (no module state, so tests build
one per case). Every refusal is {"detail": one sentence naming the tag or field}; nothing a user
sends can produce a traceback in a response.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import hmac
import logging
import math
from collections.abc import AsyncIterator, Awaitable, Callable
from pathlib import Path
from typing import Annotated, Any, Literal
from urllib.parse import urlsplit

from fastapi import Depends, FastAPI, HTTPException, Query, Request, Response, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel
from starlette.exceptions import HTTPException as StarletteHTTPException

from hmi_web.engineering import UpstreamError, forced_route, ladder_route, program_path, program_route
from hmi_web.poller import DeviceError, DevicePoller, now_ms
from hmi_web.service import Hmi, Subscriber
from hmi_web.tagdb import TagDef
from hmi_web.throttle import Refusal
from hmi_web.users import Session, UserError

log = logging.getLogger("hmi_web")
STATIC = Path(__file__).with_name("static")
COOKIE = "plclab_session"
CSRF_HEADER = "x-csrf-token"
SAFE_METHODS = ("GET", "HEAD", "OPTIONS")
WS_UNAUTHORIZED = 4401
WS_RECHECK_S = 5.0
DEFAULT_HISTORY_MS = 60_000
RIG_LIMIT = 32.767  # rad/s or N: the push registers are signed 16-bit thousandths


class LoginIn(BaseModel):
    username: str
    password: str


class ValueIn(BaseModel):
    value: Any


class SourcesIn(BaseModel):
    sources: dict[str, str]


class PushIn(BaseModel):
    what: Literal["rod", "cart"]
    size: float | None = None
    duration: float | None = None


class UserIn(BaseModel):
    username: str
    password: str
    role: str


def need(role: str) -> Callable[[Request], Awaitable[Session]]:
    """The dependency of a route for `role` and up: a session (401), the CSRF token on changes (403)."""

    async def check(request: Request) -> Session:
        session = request.app.state.hmi.users.session(request.cookies.get(COOKIE))
        if session is None:
            raise HTTPException(401, "not logged in (no valid session): log in first")
        if request.method not in SAFE_METHODS:
            given = request.headers.get(CSRF_HEADER, "")
            if not hmac.compare_digest(given.encode(), session.csrf.encode()):
                raise HTTPException(403, "missing or wrong X-CSRF-Token header; reload the page")
        if not session.allows(role):
            raise HTTPException(403, f"this needs the {role} role; {session.user} is {session.role}")
        return session

    return check


Viewer = Annotated[Session, Depends(need("viewer"))]
Operator = Annotated[Session, Depends(need("operator"))]
Engineer = Annotated[Session, Depends(need("engineer"))]
Admin = Annotated[Session, Depends(need("admin"))]


def create_app(hmi: Hmi) -> FastAPI:
    """Every route is async: the HMI's state belongs to the event loop (no route runs on a thread)."""

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        await hmi.start()
        try:
            yield
        finally:
            await hmi.stop()

    app = FastAPI(title="plclab HMI", lifespan=lifespan, docs_url=None, redoc_url=None, openapi_url=None)
    app.state.hmi = hmi
    _install_error_handlers(app)

    # ---- page and session ----------------------------------------------------------------------------

    @app.get("/", include_in_schema=False)
    def index() -> Response:
        page = STATIC / "index.html"
        if page.is_file():
            return FileResponse(page)
        return HTMLResponse("<!doctype html><title>plclab HMI</title><p>The HMI page is not installed.</p>")

    app.mount("/static", StaticFiles(directory=STATIC, check_dir=False), name="static")

    # Secure only behind a TLS proxy: over plain http:// the browser would drop the cookie.
    secure = hmi.settings.config.secure_cookie
    cookie = {"path": "/", "httponly": True, "samesite": "strict", "secure": secure}

    @app.post("/auth/login")
    async def login(body: LoginIn, request: Request, response: Response) -> dict[str, str]:
        client = request.client.host if request.client else "unknown"
        attempt = await asyncio.to_thread(hmi.throttle.begin, body.username, client)
        if isinstance(attempt, Refusal):
            raise HTTPException(429, _refused(attempt), headers={"Retry-After": str(attempt.retry_after_s)})
        session = await asyncio.to_thread(hmi.users.login, body.username, body.password)
        if session is None:
            hmi.audit.record(attempt.account, "login_failed", "session", None, {"client": client})
            policy = hmi.throttle.policy
            for kind, key in attempt.locks(policy):
                lockout = {"failures": policy.lockout_after, "minutes": policy.lockout_s / 60}
                hmi.audit.record(attempt.account, "login_locked", f"{kind} {key}", None, lockout)
            raise HTTPException(401, "wrong user name or password")
        await asyncio.to_thread(hmi.throttle.succeeded, attempt)
        hmi.audit.record(session.user, "login", "session", None, {"client": client})
        response.set_cookie(COOKIE, session.token, **cookie)
        return session.public()

    @app.post("/auth/logout")
    async def logout(session: Viewer, response: Response) -> dict[str, str]:
        hmi.users.logout(session.token)
        hmi.audit.record(session.user, "logout", "session")
        response.delete_cookie(COOKIE, **cookie)
        return {}

    @app.get("/auth/me")
    async def me(session: Viewer) -> dict[str, str]:
        return session.public()

    # ---- tags ----------------------------------------------------------------------------------------

    @app.get("/api/tags")
    async def tags(session: Viewer) -> list[dict[str, Any]]:
        out = []
        for tag in hmi.db.tags.values():
            d = tag.display
            out.append(
                {
                    "name": tag.name,
                    "type": tag.defn.type,
                    "access": tag.defn.access,
                    "unit": d.unit,
                    "description": d.description,
                    "writable": tag.defn.writable and session.allows(d.write),
                    "trend": d.trend,
                    "scale": d.scale,
                    "offset": d.offset,
                    "min": d.min,
                    "max": d.max,
                    "enum": list(d.enum) or None,
                    "device": tag.device,
                }
            )
        return out

    @app.put("/api/tags/{name}")
    async def write_tag(name: str, body: ValueIn, session: Operator) -> dict[str, Any]:
        tag = hmi.db.get(name)
        if tag is None:
            raise HTTPException(404, f"no tag {name!r}")
        if not tag.defn.writable:
            raise HTTPException(409, f"{tag.name} is read-only")
        if not session.allows(tag.display.write):
            raise HTTPException(
                403,
                f"writing {tag.name} needs the {tag.display.write} role; {session.user} is {session.role}",
            )
        try:
            raw = tag.to_raw(body.value)
        except ValueError as exc:
            raise HTTPException(422, str(exc)) from None
        old = tag.value
        poller = hmi.poller(tag.device)
        try:
            await poller.write(tag.defn.table, tag.defn.address, tag.defn.encode(raw))
        except DeviceError as exc:
            raise HTTPException(502, f"{tag.name}: {exc}") from None
        new = raw if isinstance(raw, bool) or isinstance(body.value, str) else body.value
        hmi.audit.record(session.user, "write", tag.name, old, new)
        if tag.display.pulse_ms and raw is True:
            hmi.spawn(_release_after(poller, tag.defn, tag.display.pulse_ms / 1000))
        return {"name": tag.name, "old": old, "new": new}

    @app.get("/api/mimic")
    async def mimic(_: Viewer) -> dict[str, Any]:
        return dataclasses.asdict(hmi.settings.config.mimic)

    # ---- history -------------------------------------------------------------------------------------

    @app.get("/api/history")
    async def history(
        _: Viewer,
        tags: str,
        start: Annotated[int | None, Query(alias="from")] = None,
        end: Annotated[int | None, Query(alias="to")] = None,
        max_points: int | None = None,
    ) -> dict[str, Any]:
        names = []
        for name in filter(None, (n.strip() for n in tags.split(","))):
            tag = hmi.db.get(name)
            if tag is None or not tag.display.trend:
                raise HTTPException(404, f"{name} is not a trended tag")
            names.append(tag.name)
        end = now_ms() if end is None else end
        start = end - DEFAULT_HISTORY_MS if start is None else start
        if max_points is not None and max_points < 2:
            raise HTTPException(422, "max_points must be at least 2")
        return await hmi.historian.query(names, start, end, max_points)

    # ---- alarms --------------------------------------------------------------------------------------

    @app.get("/api/alarms")
    async def alarms(_: Viewer) -> list[dict[str, Any]]:
        return hmi.alarms.active()

    @app.post("/api/alarms/{alarm_id}/ack")
    async def ack(alarm_id: int, session: Operator) -> dict[str, Any]:
        alarm = hmi.alarms.ack(alarm_id, session.user, now_ms())
        if alarm is None:
            raise HTTPException(
                404, f"no alarm {alarm_id} to acknowledge (it may be acknowledged and cleared)"
            )
        hmi.audit.record(session.user, "ack", alarm["name"], None, alarm["state"])
        hmi.publish_alarms()
        return alarm

    @app.get("/api/alarms/history")
    async def alarm_history(
        _: Viewer,
        start: Annotated[int, Query(alias="from")] = 0,
        end: Annotated[int | None, Query(alias="to")] = None,
    ) -> list[dict[str, Any]]:
        return hmi.alarms.history(start, now_ms() if end is None else end)

    @app.get("/api/alarms/history.csv")
    async def alarm_history_csv(
        _: Viewer,
        start: Annotated[int, Query(alias="from")] = 0,
        end: Annotated[int | None, Query(alias="to")] = None,
    ) -> Response:
        text = hmi.alarms.history_csv(start, now_ms() if end is None else end)
        return Response(
            text, media_type="text/csv", headers={"Content-Disposition": 'attachment; filename="alarms.csv"'}
        )

    # ---- rig -----------------------------------------------------------------------------------------

    def rig():
        if hmi.rig is None:
            raise HTTPException(503, "no rig is connected: start the HMI with --plant HOST:PORT")
        return hmi.rig

    @app.get("/api/rig/push")
    async def push_presets(_: Viewer) -> dict[str, Any]:
        return dataclasses.asdict(hmi.settings.config.push)

    @app.post("/api/rig/push")
    async def push(body: PushIn, session: Operator) -> dict[str, Any]:
        if body.size is not None and abs(body.size) > RIG_LIMIT:
            raise HTTPException(422, f"size must be within -{RIG_LIMIT}..{RIG_LIMIT}")
        if body.duration is not None and not 0.001 <= body.duration <= 65.535:
            raise HTTPException(422, "duration must be within 0.001..65.535 s")
        try:
            await rig().push(body.what, body.size, body.duration)
        except DeviceError as exc:
            raise HTTPException(502, str(exc)) from None
        new = {"size": body.size, "duration": body.duration}
        hmi.audit.record(session.user, "rig_push", body.what, None, new)
        return {"what": body.what, "size": body.size}

    @app.post("/api/rig/reset")
    async def reset(session: Operator) -> dict[str, Any]:
        try:
            await rig().reset()
        except DeviceError as exc:
            raise HTTPException(502, str(exc)) from None
        hmi.audit.record(session.user, "rig_reset", "rig")
        return {}

    # ---- PLC (engineering API) -----------------------------------------------------------------------

    async def call(method: str, path: str, body: Any = None) -> tuple[int, Any]:
        if hmi.engineering is None:
            raise HTTPException(503, "no engineering API: start the HMI with --api URL")
        try:
            reply = await hmi.engineering.call(method, path, body)
        except UpstreamError as exc:
            raise HTTPException(502, str(exc)) from None
        return reply.status, reply.body

    async def proxy(method: str, path: str, body: Any = None) -> JSONResponse:
        status, payload = await call(method, path, body)
        return JSONResponse(payload, status_code=status)

    @app.get("/api/plc/status")
    async def plc_status(_: Viewer) -> JSONResponse:
        return await proxy("GET", "/api/status")

    @app.get("/api/plc/stats")
    async def plc_stats(_: Viewer) -> JSONResponse:
        return await proxy("GET", "/api/stats")

    @app.get("/api/plc/programs")
    async def plc_programs(_: Viewer) -> JSONResponse:
        return await proxy("GET", "/api/programs")

    async def program_file(path: str) -> str:
        """A file of the project as `path` names it, dot segments resolved: 400 if it leaves the program
        files, 404 if the project has no such file; nothing else is forwarded under /api/programs/."""
        try:
            name = program_path(path)
        except ValueError as exc:
            raise HTTPException(400, str(exc)) from None
        status = hmi.api_status
        if status is None:
            code, status = await call("GET", "/api/status")
            if code != 200 or not isinstance(status, dict):
                raise HTTPException(502, "the engineering API does not list the project's program files")
        files = [str(f) for f in status.get("files", [])]
        if name not in files:
            raise HTTPException(404, f"no program file {name!r} in the project (files: {', '.join(files)})")
        return name

    @app.get("/api/plc/programs/{path:path}/ladder")  # before the route below, which would take it
    async def plc_ladder(path: str, _: Viewer, instance: str | None = None) -> JSONResponse:
        return await proxy("GET", ladder_route(await program_file(path), instance))

    @app.get("/api/plc/programs/{path:path}")
    async def plc_program(path: str, _: Viewer) -> JSONResponse:
        return await proxy("GET", program_route(await program_file(path)))

    @app.post("/api/plc/validate")
    async def plc_validate(body: SourcesIn, _: Engineer) -> JSONResponse:
        return await proxy("POST", "/api/validate", body.model_dump())

    @app.post("/api/plc/deploy")
    async def plc_deploy(body: SourcesIn, session: Engineer) -> JSONResponse:
        old = {}
        for path in body.sources:
            try:
                status, payload = await call("GET", program_route(program_path(path)))
            except ValueError:  # not a file of the project: the runtime refuses the deploy
                status, payload = 404, None
            old[path] = payload.get("text") if status == 200 and isinstance(payload, dict) else None
        status, payload = await call("POST", "/api/deploy", body.model_dump())
        ok = status == 200
        action = "deploy" if ok else "deploy_refused"
        await asyncio.to_thread(hmi.audit.record_deploy, session.user, action, old, body.sources)
        if ok:
            await hmi.reload_map()
        return JSONResponse(payload, status_code=status)

    async def plc_command(action: str, session: Session) -> JSONResponse:
        old = hmi.plc.get("state")
        status, payload = await call("POST", f"/api/plc/{action}")
        new = payload.get("state") if isinstance(payload, dict) else None
        if status == 200:
            hmi.audit.record(session.user, f"plc_{action}", "plc", old, new)
        return JSONResponse(payload, status_code=status)

    @app.post("/api/plc/run")
    async def plc_run(session: Engineer) -> JSONResponse:
        return await plc_command("run", session)

    @app.post("/api/plc/stop")
    async def plc_stop(session: Engineer) -> JSONResponse:
        return await plc_command("stop", session)

    @app.post("/api/plc/restart")
    async def plc_restart(session: Engineer) -> JSONResponse:
        return await plc_command("restart", session)

    @app.get("/api/plc/forced")
    async def plc_forced(_: Viewer) -> JSONResponse:
        return await proxy("GET", "/api/forced")

    def forced(path: str) -> str:
        try:
            return forced_route(path)
        except ValueError as exc:
            raise HTTPException(400, str(exc)) from None

    async def forced_value(path: str) -> Any:
        status, payload = await call("GET", "/api/forced")
        if status != 200 or not isinstance(payload, list):
            return None
        return next((f.get("value") for f in payload if str(f.get("path", "")).upper() == path.upper()), None)

    @app.put("/api/plc/forced/{path}")
    async def plc_force(path: str, body: ValueIn, session: Engineer) -> JSONResponse:
        old = await forced_value(path)
        status, payload = await call("PUT", forced(path), {"value": body.value})
        if status == 200:
            hmi.audit.record(session.user, "force", path, old, body.value)
        return JSONResponse(payload, status_code=status)

    @app.delete("/api/plc/forced/{path}")
    async def plc_unforce(path: str, session: Engineer) -> JSONResponse:
        old = await forced_value(path)
        status, payload = await call("DELETE", forced(path))
        if status == 200:
            hmi.audit.record(session.user, "unforce", path, old, None)
        return JSONResponse(payload, status_code=status)

    # ---- audit and users -----------------------------------------------------------------------------

    @app.get("/api/audit")
    async def audit(
        _: Engineer,
        start: Annotated[int, Query(alias="from")] = 0,
        end: Annotated[int | None, Query(alias="to")] = None,
    ) -> list[dict[str, Any]]:
        return hmi.audit.query(start, now_ms() if end is None else end)

    @app.get("/api/audit/texts/{sha256}")
    async def audit_text(sha256: str, _: Engineer) -> dict[str, str]:
        text = hmi.audit.text(sha256)
        if text is None:
            raise HTTPException(404, f"no program text with SHA-256 {sha256[:64]!r} in the audit log")
        return {"sha256": sha256.lower(), "text": text}

    @app.get("/api/users")
    async def users(_: Admin) -> list[dict[str, str]]:
        return hmi.users.list()

    @app.post("/api/users")
    async def add_user(body: UserIn, session: Admin) -> dict[str, str]:
        old = hmi.users.role_of(body.username)
        if old == "admin" and body.role != "admin" and hmi.users.admins() == 1:
            raise HTTPException(409, f"{body.username} is the last admin; make another admin first")
        try:
            await asyncio.to_thread(hmi.users.set, body.username, body.password, body.role)
        except UserError as exc:
            raise HTTPException(422, str(exc)) from None
        hmi.audit.record(session.user, "user_add", body.username, old, body.role)
        for kind, key in await asyncio.to_thread(hmi.throttle.unlock, body.username, ("account",)):
            hmi.audit.record(session.user, "login_unlocked", f"{kind} {key}")
        return {"user": body.username, "role": body.role}

    @app.delete("/api/users/{name}")
    async def delete_user(name: str, session: Admin) -> dict[str, str]:
        role = hmi.users.role_of(name)
        if role is None:
            raise HTTPException(404, f"no user {name!r}")
        if role == "admin" and hmi.users.admins() == 1:
            raise HTTPException(409, f"{name} is the last admin and cannot be deleted")
        hmi.users.delete(name)
        hmi.audit.record(session.user, "user_delete", name, role, None)
        return {}

    # ---- WebSocket -----------------------------------------------------------------------------------

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
        token = websocket.cookies.get(COOKIE)
        await websocket.accept()
        if not _same_origin(websocket) or hmi.users.session(token) is None:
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
                if hmi.users.session(token) is None:
                    await websocket.close(code=WS_UNAUTHORIZED, reason="the session ended")
                    return
                sub.event.clear()
                for message in sub.take():
                    await websocket.send_json(message)
        except (WebSocketDisconnect, RuntimeError, OSError):
            pass
        finally:
            hmi.subscribers.discard(sub)
            receiver.cancel()

    return app


async def _release_after(poller: DevicePoller, defn: TagDef, delay_s: float) -> None:
    """The end of a command pulse: the BOOL back to false (a lost link leaves it to the program)."""
    await asyncio.sleep(delay_s)
    with contextlib.suppress(DeviceError):
        await poller.write(defn.table, defn.address, defn.encode(False))


async def _drain(websocket: WebSocket) -> None:
    """Read and ignore what the client sends, to notice when it goes away."""
    with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
        while True:
            await websocket.receive_text()


def _same_origin(websocket: WebSocket) -> bool:
    """A browser names the page's origin; a page of another site must not ride on the session cookie."""
    origin = websocket.headers.get("origin")
    return origin is None or urlsplit(origin).netloc == websocket.headers.get("host")


def _refused(refusal: Refusal) -> str:
    who = "this account" if refusal.kind == "account" else "this address"
    if refusal.locked:
        minutes = math.ceil(refusal.retry_after_s / 60)
        return (
            f"too many failed log-ins: {who} is locked out for {minutes} more minute(s); "
            f"an admin can end it with plclab hmi --unlock {refusal.key}"
        )
    return f"too many failed log-ins for {who}: wait {refusal.retry_after_s} s before the next try"


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(StarletteHTTPException)
    async def http_error(_request: Request, exc: StarletteHTTPException) -> JSONResponse:
        return JSONResponse({"detail": str(exc.detail)}, status_code=exc.status_code, headers=exc.headers)

    @app.exception_handler(RequestValidationError)
    async def bad_request(_request: Request, exc: RequestValidationError) -> JSONResponse:
        error = exc.errors()[0]
        where = ".".join(str(p) for p in error.get("loc", ())[1:]) or "body"
        return JSONResponse({"detail": f"{where}: {error.get('msg', 'invalid')}"}, status_code=422)

    @app.exception_handler(Exception)
    async def crash(_request: Request, exc: Exception) -> JSONResponse:
        log.exception("unexpected error")
        return JSONResponse({"detail": "internal error of the HMI; its log says more"}, status_code=500)
