"""The tag list (for this session's role) and tag writes, with the release of a command pulse."""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter

from hmi_web.errors import Forbidden, NotFound, WrongState
from hmi_web.models import HmiTagOut, HmiValueIn, HmiWriteOut, problems
from hmi_web.poller import DeviceError, DevicePoller
from hmi_web.routes.deps import AuditDep, HmiDep, Operator, Viewer
from hmi_web.tagdb import DeviceTag

router = APIRouter()


@router.get("/api/tags", responses=problems(401))
async def tags(session: Viewer, hmi: HmiDep) -> list[HmiTagOut]:
    out = []
    for tag in hmi.db.tags.values():
        d = tag.display
        out.append(
            HmiTagOut(
                name=tag.name,
                type=tag.defn.type,
                access=tag.defn.access,
                unit=d.unit,
                description=d.description,
                writable=tag.defn.writable and session.allows(d.write),
                trend=d.trend,
                scale=d.scale,
                offset=d.offset,
                min=d.min,
                max=d.max,
                enum=list(d.enum) or None,
                device=tag.device,
                modbus=tag.defn.modicon,
                node_id=tag.defn.node_id,
                metric=tag.defn.metric,
            )
        )
    return out


@router.put("/api/tags/{name}", responses=problems(401, 403, 404, 409, 422, 502))
async def write_tag(
    name: str, body: HmiValueIn, session: Operator, hmi: HmiDep, audit: AuditDep
) -> HmiWriteOut:
    """Answered once the device accepted the write (the PLC applies it at its next scan)."""
    tag = hmi.db.get(name)
    if tag is None:
        raise NotFound(f"no tag {name!r}")
    if not tag.defn.writable:
        raise WrongState(f"{tag.name} is read-only")
    if not session.allows(tag.display.write):
        raise Forbidden(
            f"writing {tag.name} needs the {tag.display.write} role; {session.user} is {session.role}"
        )
    raw = tag.to_raw(body.value)
    old = tag.value
    poller = hmi.poller(tag.device)
    try:
        await poller.write(tag.defn.table, tag.defn.address, tag.defn.encode(raw))
    except DeviceError as exc:
        raise DeviceError(f"{tag.name}: {exc}") from None
    new = raw if isinstance(raw, bool) or isinstance(body.value, str) else body.value
    audit.record(session.user, "write", tag.name, old, new)
    if tag.display.pulse_ms and raw is not False and raw != 0:
        rest = False if isinstance(raw, bool) else 0
        hmi.spawn(_release_after(poller, tag.defn, tag.display.pulse_ms / 1000, rest))
    return HmiWriteOut(name=tag.name, old=old, new=new)


async def _release_after(poller: DevicePoller, defn: DeviceTag, delay_s: float, rest: bool | int) -> None:
    """The end of a pulse: a BOOL command back to false, a number (a disturbance) back to 0; a lost
    link leaves it to the program."""
    await asyncio.sleep(delay_s)
    with contextlib.suppress(DeviceError):
        await poller.write(defn.table, defn.address, defn.encode(rest))
