"""The engineering API over HTTP: status, statistics, programs, online change, variables, forcing, tags.

`create_app(runtime, token, hosts)` builds a FastAPI application around one Runtime (no module
state, so tests build one per runtime); `serve(runtime, token)` runs it with uvicorn on its own
thread beside the scan thread, which is how `plclab runtime` starts it, with the token
`load_token` keeps in the project's state directory. Every request passes `Guard` first (Host
header, browser origin); changes, validate and the event stream need the token. Route handlers
are plain functions that FastAPI runs on its thread pool: every Runtime method is thread-safe
and returns quickly, except deploy, which compiles first and is serialized here so two deploys
never race over the sources.
The route reference is docs/engineering-api.md; /openapi.json is generated from the models.
"""

from __future__ import annotations

import asyncio
import ipaddress
import json
import math
import os
import secrets
import socket
import threading
import time
from collections.abc import Awaitable, Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Annotated, Any

import anyio
import h11
import uvicorn
from fastapi import Depends, FastAPI, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from starlette.datastructures import Headers, QueryParams
from starlette.types import ASGIApp, Receive, Scope, Send
from uvicorn.protocols.http.h11_impl import H11Protocol

from plc_runtime import __version__
from plc_runtime.engine.compiling import CompileBusy
from plc_runtime.engine.deploys import file_name
from plc_runtime.engine.hooks import STATUS
from plc_runtime.engine.runtime import Runtime, RuntimeStateError, State
from plc_runtime.engine.stats import TaskStats
from plc_runtime.lang import ladder
from plc_runtime.lang.diagnostics import Diagnostic, format_diagnostic
from plc_runtime.loader import UnknownVariable, VarEntry, default_library
from plc_runtime.project import Endpoint
from plc_runtime.server import api_models as m
from plc_runtime.server.limits import BodyLimit
from plc_runtime.server.tagmap import TagMapError, TagSettings, tag_map, to_json
from plc_runtime.statedir import API_TOKEN, open_state, write_private
from plc_runtime.views.flow import Flow, LadderProgram, LadderViews, NotLadder, program_objects
from plc_runtime.views.render import render

TOKEN_ENV = "PLCLAB_API_TOKEN"  # when set, the token instead of the state directory's one
MAX_HEADERS = 16 * 1024  # bytes of a request's line and headers
MAX_WS_MESSAGE = 64 * 1024  # bytes of a WebSocket message from a client (the stream ignores them anyway)
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")
WILDCARDS = ("0.0.0.0", "::", "")
DOCS = ("/docs", "/docs/oauth2-redirect", "/openapi.json")  # no plant data: a browser reads them freely
EVENT_QUEUE = 256  # events held per WebSocket client before its backlog is replaced by a status snapshot
START_TIMEOUT_S = 10.0
STOP_TIMEOUT_S = 5.0

NOT_FOUND = {404: {"model": m.Problem}}
BAD_VALUE = {422: {"model": m.Problem}}
REFUSED = {409: {"model": m.Problem}}
UNAUTHORIZED = {401: {"model": m.Problem}}
BEARER = HTTPBearer(auto_error=False, description=f"the runtime's API token ({TOKEN_ENV})")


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
        names = {_bracket(host)} if not wildcard else {socket.gethostname().lower()}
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


def _bracket(host: str) -> str:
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
            and not self.authorized(_given_token(scope, headers))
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


def _given_token(scope: Scope, headers: Headers) -> str | None:
    """The bearer token, or for a WebSocket (browsers cannot set its headers) also `?token=`."""
    given = _bearer(headers.get("authorization"))
    if given is None and scope["type"] == "websocket":
        given = QueryParams(scope.get("query_string", b"")).get("token")
    return given


class Programs:
    """The program files as a client names them (relative to the project file) and their latest errors.

    The runtime keys sources by the path it read them from; clients see `main.st`, not a temp path.
    `errors` follows every deploy, from this API or from deploy-on-save, through the runtime's events.
    """

    def __init__(self, runtime: Runtime) -> None:
        base = runtime.project.path.parent
        self.keys = {file_name(key, base): key for key in runtime.sources()}
        self.names = {key: name for name, key in self.keys.items()}
        self.errors: list[Diagnostic] = []
        runtime.subscribe(self._on_event)

    def _on_event(self, event: dict) -> None:
        if event["event"] == "deploy":
            self.errors = [Diagnostic(**d) for d in event["diagnostics"]]

    def key(self, name: str) -> str:
        key = self.keys.get(name)
        if key is None:
            raise LookupError(f"no program file '{name}' in the project (files: {', '.join(self.keys)})")
        return key

    def to_runtime(self, sources: Mapping[str, str]) -> dict[str, str]:
        try:
            return {self.key(name): text for name, text in sources.items()}
        except LookupError as exc:
            raise HTTPException(422, str(exc)) from None

    def diagnostics(self, diagnostics: list[Diagnostic]) -> list[m.DiagnosticOut]:
        out = []
        for d in diagnostics:
            named = replace(d, path=self.names.get(d.path, d.path))
            out.append(m.DiagnosticOut(**vars(named), text=format_diagnostic(named)))
        return out


def create_app(runtime: Runtime, token: str, hosts: Hosts) -> FastAPI:
    """The API application for `runtime`: changes, validate and /api/events need `token`, and every
    request a Host of `hosts` (and the token, when a browser sends it)."""
    programs = Programs(runtime)
    deploying = threading.Lock()
    ladders = LadderViews(default_library())
    app = FastAPI(
        title="plclab engineering API",
        version=__version__,
        description="Status, statistics, programs and online change, variables, forcing and the tag "
        "map of a running plclab runtime (docs/engineering-api.md).",
        redoc_url=None,
    )

    if not token:
        raise ValueError("the engineering API needs a token")

    def authorized(given: str | None) -> bool:
        return given is not None and secrets.compare_digest(given.encode(), token.encode())

    def require_token(credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(BEARER)]) -> None:
        """The one place a client is let through to a state-changing route."""
        if not authorized(credentials.credentials if credentials else None):
            raise HTTPException(
                401,
                "this route needs the runtime's API token: send Authorization: Bearer <token>",
                headers={"WWW-Authenticate": "Bearer"},
            )

    changes = [Depends(require_token)]
    app.add_middleware(BodyLimit, max_bytes=runtime.project.api.max_body_kb * 1024)
    _install_error_handlers(app)
    app.add_middleware(Guard, hosts=hosts, authorized=authorized)

    def status() -> m.StatusOut:
        s = runtime.status()
        extra = {
            "project": runtime.project.name,
            "files": list(programs.keys),
            "uptime_s": s["time_us"] / 1e6,
        }
        return m.StatusOut.model_validate({**s, **extra})

    # ---- status and statistics -----------------------------------------------------------------------

    @app.get("/api/status", response_model=m.StatusOut, tags=["status"])
    def get_status() -> m.StatusOut:
        """PLC state, the fault (POU, line, cause), program, tasks, devices, uptime."""
        return status()

    @app.get("/api/stats", response_model=dict[str, TaskStats], tags=["status"])
    def get_stats() -> dict[str, TaskStats]:
        """Per task: scan execution time and wake-up lateness (min/mean/p99/max µs), cycles, overruns."""
        return runtime.stats()

    # ---- programs and online change ------------------------------------------------------------------

    @app.get("/api/programs", response_model=list[m.ProgramOut], tags=["programs"])
    def list_programs() -> list[m.ProgramOut]:
        """Every program file with its running text and the errors of a refused latest deploy."""
        return [get_program(name) for name in programs.keys]

    @app.get(
        "/api/programs/{path:path}/ladder",
        response_model=m.LadderOut,
        responses={**NOT_FOUND, **REFUSED, **BAD_VALUE},
        tags=["programs"],
    )
    def get_ladder(path: str, instance: str | None = None) -> m.LadderOut:
        """A ladder (.ld) program's rungs as SVG with the live power flow from the current values.

        Evaluated now from the variables (the scan is not involved); `instance` picks one of several
        instances of the PROGRAM (default: the first)."""
        try:
            key = programs.key(path)
        except LookupError as exc:
            raise HTTPException(404, str(exc)) from None
        loaded = runtime.loaded
        try:
            view = ladders.get(loaded.app.compiled, key)
        except NotLadder as exc:
            raise HTTPException(409, str(exc).replace(key, path)) from None
        objects = program_objects(loaded.instance, view.pou) if view.kind == "PROGRAM" else {}
        chosen = next((n for n in objects if instance is None or n == instance.strip().upper()), None)
        if instance is not None and chosen is None:
            known = ", ".join(objects) or "none"
            raise HTTPException(404, f"no running instance '{instance}' of {view.pou} (instances: {known})")
        state = view.evaluate(objects[chosen]) if chosen else None
        return m.LadderOut(
            path=path,
            pou=view.pou,
            kind=view.kind,
            instance=chosen,
            instances=list(objects),
            live=state is not None,
            detail="" if state is not None else _not_live(view),
            generation=runtime.generation,
            svg=render(view.unit, state),
            elements=[_ladder_element(k, rung, el, state) for k, rung, el in view.elements()],
        )

    @app.get(
        "/api/programs/{path:path}",
        response_model=m.ProgramOut,
        responses={**NOT_FOUND, **BAD_VALUE},
        tags=["programs"],
    )
    def get_program(path: str) -> m.ProgramOut:
        """One program file: running text and current errors."""
        try:
            key = programs.key(path)
        except LookupError as exc:
            raise HTTPException(404, str(exc)) from None
        mine = [d for d in programs.errors if d.path == key]
        return m.ProgramOut(path=path, text=runtime.sources()[key], diagnostics=programs.diagnostics(mine))

    @app.post(
        "/api/validate",
        response_model=m.ValidateOut,
        responses={**BAD_VALUE, **UNAUTHORIZED},
        dependencies=changes,
        tags=["programs"],
    )
    def validate(body: m.SourcesIn) -> m.ValidateOut:
        """Compile the given texts (other files as running) without deploying."""
        diagnostics = compiling(runtime.validate, programs.to_runtime(body.sources))
        return m.ValidateOut(ok=not diagnostics, diagnostics=programs.diagnostics(diagnostics))

    @app.post(
        "/api/deploy",
        response_model=m.DeployOut,
        responses={422: {"model": m.DeployRefused}, **UNAUTHORIZED},
        dependencies=changes,
        tags=["programs"],
    )
    def deploy(body: m.SourcesIn) -> m.DeployOut | JSONResponse:
        """Online change: compile, then swap between two scans keeping every matching variable.

        On compile errors (422) the running program is unchanged and every error is listed."""
        sources = programs.to_runtime(body.sources)
        with deploying:
            report = compiling(runtime.deploy, sources)
            generation = runtime.generation
        if not report.ok:
            diagnostics = programs.diagnostics(report.diagnostics)
            more = f" (and {len(diagnostics) - 1} more)" if len(diagnostics) > 1 else ""
            detail = f"deploy refused: {diagnostics[0].text}{more}; the running program is unchanged"
            refused = m.DeployRefused(detail=detail, diagnostics=diagnostics)
            return JSONResponse(refused.model_dump(), status_code=422)
        return m.DeployOut(
            ok=True, generation=generation, kept=report.kept, reset=report.reset, warnings=report.warnings
        )

    # ---- run / stop / restart ------------------------------------------------------------------------

    def in_fault(action: str) -> HTTPException:
        return HTTPException(
            409, f"cannot {action}: the PLC is in FAULT ({runtime.fault}); POST /api/plc/restart to leave it"
        )

    plc_routes = {"response_model": m.StatusOut, "tags": ["plc"]}
    refusable = {**REFUSED, **UNAUTHORIZED}

    @app.post("/api/plc/run", responses=refusable, dependencies=changes, **plc_routes)
    def run() -> m.StatusOut:
        """STOP → RUN (nothing to do in RUN); refused in FAULT."""
        try:
            runtime.start()
        except RuntimeStateError:
            raise in_fault("run") from None
        return status()

    @app.post("/api/plc/stop", responses=refusable, dependencies=changes, **plc_routes)
    def stop() -> m.StatusOut:
        """RUN → STOP: outputs to their safe values (nothing to do in STOP); refused in FAULT."""
        if runtime.state is State.FAULT:
            raise in_fault("stop")
        runtime.stop()
        return status()

    @app.post("/api/plc/restart", responses=UNAUTHORIZED, dependencies=changes, **plc_routes)
    def restart() -> m.StatusOut:
        """Fresh variables (RETAIN ones kept), fault cleared, statistics reset, RUN."""
        runtime.restart()
        return status()

    # ---- variables and forcing -----------------------------------------------------------------------

    @app.get("/api/variables", response_model=list[m.VariableOut], responses=BAD_VALUE, tags=["variables"])
    def list_variables(prefix: str = "") -> list[m.VariableOut]:
        """Every variable, FB members and array elements one by one, then the status tags.

        `prefix` keeps the paths that start with it (case-insensitive), e.g. `T.` or `_TASK.`."""
        wanted = _norm(prefix)
        values = runtime.read_all()
        forced = {_norm(p) for p in runtime.forced()}
        return [
            _variable(e, values[e.path], _norm(e.path) in forced)
            for e in runtime.variables()
            if _norm(e.path).startswith(wanted) and e.path in values  # a deploy may come between
        ]

    @app.get(
        "/api/variables/{path}",
        response_model=m.ValueOut,
        responses={**NOT_FOUND, **BAD_VALUE},
        tags=["variables"],
    )
    def read_variable(path: str) -> m.ValueOut:
        """A variable (composites as objects and lists), a status tag or a direct address (%QW0)."""
        with _user_errors():
            value = runtime.read(path)
        key = _norm(path)
        entry = next(
            (e for e in runtime.variables() if key in (_norm(e.path), str(e.location or "").upper())), None
        )
        return m.ValueOut(path=path, type=entry.type if entry else None, value=_json_value(value))

    @app.put(
        "/api/variables/{path}",
        status_code=202,
        response_model=m.WriteOut,
        responses={**NOT_FOUND, **BAD_VALUE, **UNAUTHORIZED},
        dependencies=changes,
        tags=["variables"],
    )
    def write_variable(path: str, body: m.ValueIn) -> m.WriteOut:
        """Type-checked now, written at the start of the next scan (202)."""
        with _user_errors():
            runtime.write(path, body.value)
        return m.WriteOut(
            path=path, value=body.value, detail=f"{path} is written at the start of the next scan"
        )

    @app.get("/api/forced", response_model=list[m.ForcedOut], tags=["variables"])
    def list_forced() -> list[m.ForcedOut]:
        return forced_list()

    @app.put(
        "/api/forced/{path}",
        response_model=list[m.ForcedOut],
        responses={**NOT_FOUND, **BAD_VALUE, **UNAUTHORIZED},
        dependencies=changes,
        tags=["variables"],
    )
    def force(path: str, body: m.ValueIn) -> list[m.ForcedOut]:
        """Hold a variable at a value, before and after the programs every scan, until released."""
        with _user_errors():
            runtime.force(path, body.value)
        return forced_list()

    @app.delete(
        "/api/forced/{path}",
        response_model=list[m.ForcedOut],
        responses={**NOT_FOUND, **BAD_VALUE, **UNAUTHORIZED},
        dependencies=changes,
        tags=["variables"],
    )
    def release(path: str) -> list[m.ForcedOut]:
        """Stop forcing a variable; the program writes it again from the next scan."""
        with _user_errors():
            runtime.release(path)
        return forced_list()

    def forced_list() -> list[m.ForcedOut]:
        return [m.ForcedOut(path=p, value=v) for p, v in runtime.forced().items()]

    # ---- tags ----------------------------------------------------------------------------------------

    @app.get("/api/tags", response_model=m.TagMapOut, responses=REFUSED, tags=["tags"])
    def get_tags() -> Response:
        """The Modbus tag map, the same document as `plclab tags --format json`."""
        settings = TagSettings.of(runtime.project.tags)
        try:
            text = to_json(tag_map(runtime.variables(), settings), settings)
        except TagMapError as exc:
            raise HTTPException(409, str(exc)) from None
        return Response(text, media_type="application/json")

    # ---- events --------------------------------------------------------------------------------------

    @app.websocket("/api/events")
    async def events(websocket: WebSocket) -> None:
        """A status snapshot, then every runtime event as one JSON text message each."""
        if not authorized(_given_token(websocket.scope, websocket.headers)):
            await websocket.close(code=1008, reason="this stream needs the runtime's API token")
            return
        await websocket.accept()
        stream = EventStream(asyncio.get_running_loop())
        unsubscribe = runtime.subscribe(stream.offer)
        try:
            await websocket.send_json(snapshot())
            await _until_either(
                partial(stream.pump, websocket, snapshot, programs), partial(_until_closed, websocket)
            )
        except* (WebSocketDisconnect, OSError):  # the client went away mid-send
            pass
        finally:
            unsubscribe()

    def snapshot() -> dict[str, Any]:
        return {"event": "status", "status": status().model_dump(mode="json")}

    return app


class EventStream:
    """One WebSocket client's events: filled from the runtime's threads, sent from the event loop.

    `offer` runs on the thread that emits (often the scan thread), so it only schedules. When a slow
    client lets EVENT_QUEUE events pile up, the backlog is dropped and replaced by one status snapshot
    carrying the count of events it stands for, so the scan never waits and the client stays correct.
    """

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        self.loop = loop
        self.queue: asyncio.Queue[dict | None] = asyncio.Queue(EVENT_QUEUE)
        self.dropped = 0

    def offer(self, event: dict) -> None:
        with suppress(RuntimeError):  # the loop has closed: the connection is ending
            self.loop.call_soon_threadsafe(self._put, event)

    def _put(self, event: dict) -> None:
        if self.queue.full():
            while not self.queue.empty():
                self.dropped += self.queue.get_nowait() is not None
            self.queue.put_nowait(None)  # stands for a fresh snapshot
        self.queue.put_nowait(event)

    async def pump(
        self, websocket: WebSocket, snapshot: Callable[[], dict[str, Any]], programs: Programs
    ) -> None:
        while True:
            event = await self.queue.get()
            if event is None:
                event, self.dropped = {**snapshot(), "dropped": self.dropped}, 0
            elif event["event"] == "deploy":
                diagnostics = [Diagnostic(**d) for d in event["diagnostics"]]
                event = {**event, "diagnostics": [d.model_dump() for d in programs.diagnostics(diagnostics)]}
            await websocket.send_text(json.dumps(_json_value(event)))


async def _until_closed(websocket: WebSocket) -> None:
    """Read (and ignore) what the client sends until it goes away."""
    while (await websocket.receive())["type"] != "websocket.disconnect":
        pass


async def _until_either(*waits: Callable[[], Awaitable[None]]) -> None:
    """Run the coroutine functions until the first one returns, then cancel the others."""
    async with anyio.create_task_group() as group:

        async def run(wait: Callable[[], Awaitable[None]]) -> None:
            await wait()
            group.cancel_scope.cancel()

        for wait in waits:
            group.start_soon(run, wait)


# ---- errors: always {"detail": "one sentence"} -------------------------------------------------------


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def bad_request(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = exc.errors()
        first = errors[0] if errors else {"loc": (), "msg": "invalid request"}
        where = ".".join(str(p) for p in first["loc"] if p != "body") or "request body"
        more = f" (and {len(errors) - 1} more problems)" if len(errors) > 1 else ""
        return JSONResponse({"detail": f"{where}: {first['msg']}{more}"}, status_code=422)

    @app.exception_handler(Exception)
    async def internal(request: Request, exc: Exception) -> JSONResponse:
        detail = f"internal error ({type(exc).__name__}: {exc}); the runtime keeps running, see its log"
        return JSONResponse({"detail": detail}, status_code=500)


@contextmanager
def _user_errors() -> Iterator[None]:
    """The runtime's refusals of a name (404) or a value (422), worded by the runtime, naming the tag."""
    try:
        yield
    except UnknownVariable as exc:
        raise HTTPException(404, str(exc)) from None
    except ValueError as exc:
        raise HTTPException(422, str(exc)) from None


def compiling(action: Callable[..., Any], sources: Mapping[str, str]) -> Any:
    """`action(sources)` (validate or deploy) without waiting for another compile: 503 if one runs."""
    try:
        return action(sources, wait=False)
    except CompileBusy as exc:
        raise HTTPException(503, str(exc), headers={"Retry-After": "1"}) from None


# ---- the live ladder view ----------------------------------------------------------------------------


def _not_live(view: LadderProgram) -> str:
    if view.kind == "PROGRAM":
        return f"PROGRAM {view.pou} has no running instance, so its rungs are drawn without power"
    return (
        f"{view.pou} is a {view.kind}: its power flow depends on the call, so its rungs are drawn "
        "without power; open the program that calls it"
    )


def _ladder_element(
    key: str, rung: int, el: ladder.Element, state: dict[str, Flow] | None
) -> m.LadderElementOut:
    flow = state.get(key) if state is not None else None
    branch = isinstance(el, ladder.Branch)
    return m.LadderElementOut(
        key=key,
        rung=rung,
        instruction="BRANCH" if branch else el.name,
        operands="" if branch else el.text,
        power_in=flow.into if flow else None,
        power_out=flow.out if flow else None,
        holds=flow.holds if flow else None,
        value=_json_value(flow.value) if flow else None,
        readout=flow.readout if flow else "",
    )


# ---- values ------------------------------------------------------------------------------------------


def _variable(entry: VarEntry, value: Any, forced: bool) -> m.VariableOut:
    return m.VariableOut(
        path=entry.path,
        type=entry.type,
        access="status" if entry.section == STATUS else entry.access,
        retain=entry.retain,
        location=str(entry.location) if entry.location else None,
        forced=forced,
        value=_json_value(value),
    )


def _json_value(value: Any) -> Any:
    """JSON has no NaN or infinity; a REAL can hold them, so they travel as "nan", "inf", "-inf"."""
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, list):
        return [_json_value(v) for v in value]
    if isinstance(value, dict):
        return {k: _json_value(v) for k, v in value.items()}
    return value


def _norm(path: str) -> str:
    """A variable path as the runtime compares it: case and spaces do not matter."""
    return "".join(path.split()).upper()


def _bearer(header: str | None) -> str | None:
    scheme, _, credentials = (header or "").partition(" ")
    return credentials.strip() if scheme.lower() == "bearer" else None


# ---- serving -----------------------------------------------------------------------------------------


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
    where = f"http://{_bracket(host)}:{bound}/api"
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
