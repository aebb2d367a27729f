"""The audit log, and the program texts its deploy entries name by SHA-256 (engineer and up)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from hmi_web.errors import NotFound
from hmi_web.models import AuditOut, AuditTextOut, problems
from hmi_web.poller import now_ms
from hmi_web.routes.deps import AuditDep, Engineer

router = APIRouter()


@router.get("/api/audit", responses=problems(401, 403, 422))
async def audit_log(
    _: Engineer,
    audit: AuditDep,
    start: Annotated[int, Query(alias="from")] = 0,
    end: Annotated[int | None, Query(alias="to")] = None,
) -> list[AuditOut]:
    """The entries from `from` to `to` (epoch ms), newest first."""
    return [AuditOut(**e) for e in audit.query(start, now_ms() if end is None else end)]


@router.get("/api/audit/texts/{sha256}", responses=problems(401, 403, 404, 422))
async def audit_text(sha256: str, _: Engineer, audit: AuditDep) -> AuditTextOut:
    text = audit.text(sha256)
    if text is None:
        raise NotFound(f"no program text with SHA-256 {sha256[:64]!r} in the audit log")
    return AuditTextOut(sha256=sha256.lower(), text=text)
