"""Trends: the historian's samples of trended tags over a time range, decimated on request."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from hmi_web.errors import BadValue, NotFound
from hmi_web.models import HistoryOut, problems
from hmi_web.poller import now_ms
from hmi_web.routes.deps import HistorianDep, HmiDep, Viewer

DEFAULT_HISTORY_MS = 60_000

router = APIRouter()


@router.get("/api/history", responses=problems(401, 404, 422))
async def history(
    _: Viewer,
    hmi: HmiDep,
    historian: HistorianDep,
    tags: str,
    start: Annotated[int | None, Query(alias="from")] = None,
    end: Annotated[int | None, Query(alias="to")] = None,
    max_points: int | None = None,
) -> HistoryOut:
    """Samples of the trended `tags` from `from` (default: `to` - 60 s) to `to` (default: now), epoch ms."""
    names = []
    for name in filter(None, (n.strip() for n in tags.split(","))):
        tag = hmi.db.get(name)
        if tag is None or not tag.display.trend:
            raise NotFound(f"{name} is not a trended tag")
        names.append(tag.name)
    end = now_ms() if end is None else end
    start = end - DEFAULT_HISTORY_MS if start is None else start
    if max_points is not None and max_points < 2:
        raise BadValue("max_points must be at least 2")
    return HistoryOut(**await historian.query(names, start, end, max_points))
