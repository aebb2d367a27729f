"""What a route needs from its app, as dependencies: the runtime and the per-app services that
create_app keeps on app.state, and the token check of every route that changes something."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, HTTPException
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from starlette.requests import HTTPConnection

from plc_runtime.engine.runtime import Runtime
from plc_runtime.server.api.guard import TOKEN_ENV, token_matches
from plc_runtime.server.api.program_files import Programs
from plc_runtime.views.flow import LadderViews
from plc_runtime.views.sfc import ChartViews

BEARER = HTTPBearer(auto_error=False, description=f"the runtime's API token ({TOKEN_ENV})")


# async: reading app.state needs no trip to the thread pool (HTTPConnection: HTTP and WebSocket alike)
async def get_runtime(conn: HTTPConnection) -> Runtime:
    return conn.app.state.runtime


async def get_programs(conn: HTTPConnection) -> Programs:
    return conn.app.state.programs


async def get_ladders(conn: HTTPConnection) -> LadderViews:
    return conn.app.state.ladders


async def get_charts(conn: HTTPConnection) -> ChartViews:
    return conn.app.state.charts


async def get_token(conn: HTTPConnection) -> str:
    return conn.app.state.token


RuntimeDep = Annotated[Runtime, Depends(get_runtime)]
ProgramsDep = Annotated[Programs, Depends(get_programs)]
LaddersDep = Annotated[LadderViews, Depends(get_ladders)]
ChartsDep = Annotated[ChartViews, Depends(get_charts)]
TokenDep = Annotated[str, Depends(get_token)]


def require_token(
    token: TokenDep, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(BEARER)]
) -> None:
    """The one place a client is let through to a state-changing route."""
    if not token_matches(token, credentials.credentials if credentials else None):
        raise HTTPException(
            401,
            "this route needs the runtime's API token: send Authorization: Bearer <token>",
            headers={"WWW-Authenticate": "Bearer"},
        )


CHANGES = [Depends(require_token)]  # the dependencies of every route that changes the plant
