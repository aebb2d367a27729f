"""The application: one Runtime's routers, its services on app.state, the exception table, the guards."""

from __future__ import annotations

from functools import partial

from fastapi import FastAPI

from plc_runtime import __version__
from plc_runtime.engine.runtime import Runtime
from plc_runtime.loader import default_library
from plc_runtime.server.api import events, plc, programs, status, tags, variables
from plc_runtime.server.api.errors import HANDLERS
from plc_runtime.server.api.guard import Guard, Hosts, token_matches
from plc_runtime.server.api.program_files import Programs
from plc_runtime.server.limits import BodyLimit
from plc_runtime.views.flow import LadderViews
from plc_runtime.views.sfc import ChartViews

ROUTERS = (status.router, programs.router, plc.router, variables.router, tags.router, events.router)


def create_app(runtime: Runtime, token: str, hosts: Hosts) -> FastAPI:
    """The API application for `runtime`: changes, validate and /api/events need `token`, and every
    request a Host of `hosts` (and the token, when a browser sends it)."""
    if not token:
        raise ValueError("the engineering API needs a token")
    app = FastAPI(
        title="plclab engineering API",
        version=__version__,
        description="Status, statistics, programs and online change, variables, forcing and the tag "
        "map of a running plclab runtime (docs/engineering-api.md).",
        redoc_url=None,
        exception_handlers=HANDLERS,
    )
    app.state.runtime = runtime
    app.state.programs = Programs(runtime)
    app.state.ladders = LadderViews(default_library())
    app.state.charts = ChartViews()
    app.state.token = token
    for router in ROUTERS:
        app.include_router(router)
    app.add_middleware(BodyLimit, max_bytes=runtime.project.api.max_body_kb * 1024)
    app.add_middleware(Guard, hosts=hosts, authorized=partial(token_matches, token))
    return app
