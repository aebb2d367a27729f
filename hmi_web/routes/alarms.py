"""The alarm list, acknowledgement, and the alarm history (JSON and CSV)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Response

from hmi_web.errors import NotFound
from hmi_web.models import AlarmEventOut, AlarmOut, problems
from hmi_web.poller import now_ms
from hmi_web.routes.deps import AlarmsDep, AuditDep, HmiDep, Operator, Viewer

router = APIRouter()


@router.get("/api/alarms", responses=problems(401))
async def alarms(_: Viewer, alarms: AlarmsDep) -> list[AlarmOut]:
    """The active or unacknowledged alarms, newest first."""
    return [AlarmOut(**a) for a in alarms.active()]


@router.post("/api/alarms/{alarm_id}/ack", responses=problems(401, 403, 404, 422))
async def ack(alarm_id: int, session: Operator, hmi: HmiDep, alarms: AlarmsDep, audit: AuditDep) -> AlarmOut:
    alarm = alarms.ack(alarm_id, session.user, now_ms())
    if alarm is None:
        raise NotFound(f"no alarm {alarm_id} to acknowledge (it may be acknowledged and cleared)")
    audit.record(session.user, "ack", alarm["name"], None, alarm["state"])
    hmi.publish_alarms()
    return AlarmOut(**alarm)


@router.get("/api/alarms/history", responses=problems(401, 422))
async def alarm_history(
    _: Viewer,
    alarms: AlarmsDep,
    start: Annotated[int, Query(alias="from")] = 0,
    end: Annotated[int | None, Query(alias="to")] = None,
) -> list[AlarmEventOut]:
    return [AlarmEventOut(**e) for e in alarms.history(start, now_ms() if end is None else end)]


@router.get(
    "/api/alarms/history.csv",
    response_class=Response,
    responses={200: {"content": {"text/csv": {}}}, **problems(401, 422)},
)
async def alarm_history_csv(
    _: Viewer,
    alarms: AlarmsDep,
    start: Annotated[int, Query(alias="from")] = 0,
    end: Annotated[int | None, Query(alias="to")] = None,
) -> Response:
    text = alarms.history_csv(start, now_ms() if end is None else end)
    return Response(
        text, media_type="text/csv", headers={"Content-Disposition": 'attachment; filename="alarms.csv"'}
    )
