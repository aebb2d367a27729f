"""The HMI's routes, one module per resource, each an APIRouter that create_app includes."""

from __future__ import annotations

from hmi_web.routes import alarms, audit, history, page, plc, rig, session, tags, users, ws

ROUTERS = tuple(m.router for m in (page, session, tags, history, alarms, rig, plc, audit, users, ws))
