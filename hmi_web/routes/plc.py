"""The PLC through the engineering API: status, programs and their ladder and SFC views, validate and deploy,
run/stop/restart, forcing. The API's answers are passed through; the HMI adds roles and the audit."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse

from hmi_web.audit import Audit
from hmi_web.engineering import (
    EngineeringClient,
    forced_route,
    ladder_route,
    program_path,
    program_route,
    sfc_route,
)
from hmi_web.errors import BadPath, NotConfigured, NotFound, Unreachable
from hmi_web.models import HmiSourcesIn, HmiValueIn, problems
from hmi_web.routes.deps import AuditDep, Engineer, EngineeringDep, HmiDep, Viewer
from hmi_web.service import Hmi
from hmi_web.users import Session

router = APIRouter()


def _passed(route: str, *codes: int) -> dict[int | str, dict[str, Any]]:
    """A route's `responses`: the engineering API's answer to `route`, passed through with its status."""
    described: dict[int | str, dict[str, Any]] = {
        200: {"description": f"the engineering API's answer to {route} (docs/engineering-api.md)"}
    }
    return {**described, **problems(*codes, 502, 503)}


@dataclass(frozen=True)
class Upstream:
    """The engineering API as the routes call it: 503 without --api, 502 when it does not answer."""

    client: EngineeringClient | None

    async def call(self, method: str, path: str, body: Any = None) -> tuple[int, Any]:
        if self.client is None:
            raise NotConfigured("no engineering API: start the HMI with --api URL")
        reply = await self.client.call(method, path, body)
        return reply.status, reply.body

    async def proxy(self, method: str, path: str, body: Any = None) -> JSONResponse:
        status, payload = await self.call(method, path, body)
        return JSONResponse(payload, status_code=status)


def _upstream(engineering: EngineeringDep) -> Upstream:
    return Upstream(engineering)


Api = Annotated[Upstream, Depends(_upstream)]


@router.get("/api/plc/status", responses=_passed("GET /api/status", 401))
async def plc_status(_: Viewer, api: Api) -> JSONResponse:
    return await api.proxy("GET", "/api/status")


@router.get("/api/plc/stats", responses=_passed("GET /api/stats", 401))
async def plc_stats(_: Viewer, api: Api) -> JSONResponse:
    return await api.proxy("GET", "/api/stats")


@router.get("/api/plc/programs", responses=_passed("GET /api/programs", 401))
async def plc_programs(_: Viewer, api: Api) -> JSONResponse:
    return await api.proxy("GET", "/api/programs")


async def _program_file(path: str, hmi: Hmi, api: Upstream) -> str:
    """A file of the project as `path` names it, dot segments resolved: 400 if it leaves the program
    files, 404 if the project has no such file; nothing else is forwarded under /api/programs/."""
    name = program_path(path)
    status = hmi.api_status
    if status is None:
        code, status = await api.call("GET", "/api/status")
        if code != 200 or not isinstance(status, dict):
            raise Unreachable("the engineering API does not list the project's program files")
    files = [str(f) for f in status.get("files", [])]
    if name not in files:
        raise NotFound(f"no program file {name!r} in the project (files: {', '.join(files)})")
    return name


# Before the route below, which would take it.
@router.get(
    "/api/plc/programs/{path:path}/ladder",
    responses=_passed("GET /api/programs/{path}/ladder", 400, 401, 404, 422),
)
async def plc_ladder(
    path: str, _: Viewer, hmi: HmiDep, api: Api, instance: str | None = None
) -> JSONResponse:
    return await api.proxy("GET", ladder_route(await _program_file(path, hmi, api), instance))


@router.get(
    "/api/plc/programs/{path:path}/sfc",
    responses=_passed("GET /api/programs/{path}/sfc", 400, 401, 404, 409, 422),
)
async def plc_sfc(
    path: str, _: Viewer, hmi: HmiDep, api: Api, pou: str | None = None, instance: str | None = None
) -> JSONResponse:
    return await api.proxy("GET", sfc_route(await _program_file(path, hmi, api), pou, instance))


@router.get(
    "/api/plc/programs/{path:path}", responses=_passed("GET /api/programs/{path}", 400, 401, 404, 422)
)
async def plc_program(path: str, _: Viewer, hmi: HmiDep, api: Api) -> JSONResponse:
    return await api.proxy("GET", program_route(await _program_file(path, hmi, api)))


@router.post("/api/plc/validate", responses=_passed("POST /api/validate", 401, 403, 422))
async def plc_validate(body: HmiSourcesIn, _: Engineer, api: Api) -> JSONResponse:
    return await api.proxy("POST", "/api/validate", body.model_dump())


@router.post("/api/plc/deploy", responses=_passed("POST /api/deploy", 401, 403, 422))
async def plc_deploy(
    body: HmiSourcesIn, session: Engineer, hmi: HmiDep, audit: AuditDep, api: Api
) -> JSONResponse:
    old = {}
    for path in body.sources:
        try:
            status, payload = await api.call("GET", program_route(program_path(path)))
        except BadPath:  # not a file of the project: the runtime refuses the deploy
            status, payload = 404, None
        old[path] = payload.get("text") if status == 200 and isinstance(payload, dict) else None
    status, payload = await api.call("POST", "/api/deploy", body.model_dump())
    ok = status == 200
    action = "deploy" if ok else "deploy_refused"
    await asyncio.to_thread(audit.record_deploy, session.user, action, old, body.sources)
    if ok:
        await hmi.reload_map()
    return JSONResponse(payload, status_code=status)


async def _command(action: str, session: Session, hmi: Hmi, audit: Audit, api: Upstream) -> JSONResponse:
    old = hmi.plc.get("state")
    status, payload = await api.call("POST", f"/api/plc/{action}")
    new = payload.get("state") if isinstance(payload, dict) else None
    if status == 200:
        audit.record(session.user, f"plc_{action}", "plc", old, new)
    return JSONResponse(payload, status_code=status)


@router.post("/api/plc/run", responses=_passed("POST /api/plc/run", 401, 403))
async def plc_run(session: Engineer, hmi: HmiDep, audit: AuditDep, api: Api) -> JSONResponse:
    return await _command("run", session, hmi, audit, api)


@router.post("/api/plc/stop", responses=_passed("POST /api/plc/stop", 401, 403))
async def plc_stop(session: Engineer, hmi: HmiDep, audit: AuditDep, api: Api) -> JSONResponse:
    return await _command("stop", session, hmi, audit, api)


@router.post("/api/plc/restart", responses=_passed("POST /api/plc/restart", 401, 403))
async def plc_restart(session: Engineer, hmi: HmiDep, audit: AuditDep, api: Api) -> JSONResponse:
    return await _command("restart", session, hmi, audit, api)


@router.get("/api/plc/forced", responses=_passed("GET /api/forced", 401))
async def plc_forced(_: Viewer, api: Api) -> JSONResponse:
    return await api.proxy("GET", "/api/forced")


async def _forced_value(path: str, api: Upstream) -> Any:
    status, payload = await api.call("GET", "/api/forced")
    if status != 200 or not isinstance(payload, list):
        return None
    return next((f.get("value") for f in payload if str(f.get("path", "")).upper() == path.upper()), None)


@router.put("/api/plc/forced/{path}", responses=_passed("PUT /api/forced/{path}", 400, 401, 403, 422))
async def plc_force(
    path: str, body: HmiValueIn, session: Engineer, audit: AuditDep, api: Api
) -> JSONResponse:
    old = await _forced_value(path, api)
    status, payload = await api.call("PUT", forced_route(path), {"value": body.value})
    if status == 200:
        audit.record(session.user, "force", path, old, body.value)
    return JSONResponse(payload, status_code=status)


@router.delete("/api/plc/forced/{path}", responses=_passed("DELETE /api/forced/{path}", 400, 401, 403, 422))
async def plc_unforce(path: str, session: Engineer, audit: AuditDep, api: Api) -> JSONResponse:
    old = await _forced_value(path, api)
    status, payload = await api.call("DELETE", forced_route(path))
    if status == 200:
        audit.record(session.user, "unforce", path, old, None)
    return JSONResponse(payload, status_code=status)
