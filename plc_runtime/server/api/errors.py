"""The API's one table of refusals: each domain exception a route raises and the status it is
answered with, always as `{"detail": "one sentence"}` in the exception's own words."""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from pydantic import ValidationError

from plc_runtime.engine.compiling import CompileBusy
from plc_runtime.engine.runtime import RuntimeStateError
from plc_runtime.loader import UnknownVariable
from plc_runtime.server import api_models as m
from plc_runtime.server.tagmap import TagMapError
from plc_runtime.views.flow import NotLadder
from plc_runtime.views.sfc import NotChart

Responses = dict[int | str, dict[str, Any]]  # a route's `responses=` (FastAPI's own type)
NOT_FOUND: Responses = {404: {"model": m.Problem}}
BAD_VALUE: Responses = {422: {"model": m.Problem}}
REFUSED: Responses = {409: {"model": m.Problem}}
UNAUTHORIZED: Responses = {401: {"model": m.Problem}}


class UnknownName(LookupError):
    """A name in the request's path that the project has none of: a program file, a program instance."""


# The most specific class wins (Starlette looks them up along the exception's MRO): NotLadder is a
# LookupError but a wrong state (NotChart too), TagMapError a ValueError but a wrong state.
STATUS: dict[type[Exception], int] = {
    UnknownVariable: 404,
    UnknownName: 404,
    ValueError: 422,
    RuntimeStateError: 409,
    NotLadder: 409,
    NotChart: 409,
    TagMapError: 409,
    CompileBusy: 503,
}
# a compile or deploy is running: come back in a second
RETRY: dict[type[Exception], dict[str, str]] = {CompileBusy: {"Retry-After": "1"}}


async def refused(request: Request, exc: Exception) -> JSONResponse:
    """A domain exception as its status and its message."""
    kind = next(k for k in type(exc).__mro__ if k in STATUS)
    return JSONResponse({"detail": str(exc)}, status_code=STATUS[kind], headers=RETRY.get(kind))


async def bad_request(request: Request, exc: RequestValidationError) -> JSONResponse:
    """A body or parameter that does not fit the route's model: its first problem, where it is."""
    errors = exc.errors()
    first = errors[0] if errors else {"loc": (), "msg": "invalid request"}
    where = ".".join(str(p) for p in first["loc"] if p != "body") or "request body"
    more = f" (and {len(errors) - 1} more problems)" if len(errors) > 1 else ""
    return JSONResponse({"detail": f"{where}: {first['msg']}{more}"}, status_code=422)


async def internal(request: Request, exc: Exception) -> JSONResponse:
    """A bug, not a user mistake: one sentence, not a traceback, and the runtime keeps running."""
    detail = f"internal error ({type(exc).__name__}: {exc}); the runtime keeps running, see its log"
    return JSONResponse({"detail": detail}, status_code=500)


Handler = Callable[[Request, Any], Coroutine[Any, Any, Response]]
HANDLERS: dict[int | type[Exception], Handler] = {
    **dict.fromkeys(STATUS, refused),
    RequestValidationError: bad_request,
    ValidationError: internal,  # a ValueError, but of a model the API builds: its bug, not the user's
    Exception: internal,
}
