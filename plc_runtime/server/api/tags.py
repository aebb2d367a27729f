"""The Modbus tag map: /api/tags."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response

from plc_runtime.server import api_models as m
from plc_runtime.server.api.deps import RuntimeDep
from plc_runtime.server.api.errors import REFUSED
from plc_runtime.server.tagmap import TagSettings, tag_map, to_json

router = APIRouter(prefix="/api", tags=["tags"])


@router.get("/tags", response_model=m.TagMapOut, responses=REFUSED)
def get_tags(runtime: RuntimeDep) -> Response:
    """The Modbus tag map, the same document as `plclab tags --format json`."""
    settings = TagSettings.of(runtime.project.tags)
    text = to_json(tag_map(runtime.variables(), settings, runtime.program), settings)
    return Response(text, media_type="application/json")
