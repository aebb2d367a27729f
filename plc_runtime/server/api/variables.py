"""Variables and forcing: /api/variables, /api/forced."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from plc_runtime.engine.hooks import STATUS
from plc_runtime.engine.runtime import Runtime
from plc_runtime.loader import VarEntry
from plc_runtime.server import api_models as m
from plc_runtime.server.api.deps import CHANGES, RuntimeDep
from plc_runtime.server.api.errors import BAD_VALUE, NOT_FOUND, UNAUTHORIZED
from plc_runtime.server.api.values import json_value, norm

router = APIRouter(prefix="/api", tags=["variables"])
CHANGE = {**NOT_FOUND, **BAD_VALUE, **UNAUTHORIZED}  # a change names a variable and gives a value


@router.get("/variables", response_model=list[m.VariableOut], responses=BAD_VALUE)
def list_variables(runtime: RuntimeDep, prefix: str = "") -> list[m.VariableOut]:
    """Every variable, FB members and array elements one by one, then the status tags.

    `prefix` keeps the paths that start with it (case-insensitive), e.g. `T.` or `_TASK.`."""
    wanted = norm(prefix)
    values = runtime.read_all()
    forced = {norm(p) for p in runtime.forced()}
    return [
        _variable(e, values[e.path], norm(e.path) in forced)
        for e in runtime.variables()
        if norm(e.path).startswith(wanted) and e.path in values  # a deploy may come between
    ]


@router.get("/variables/{path}", response_model=m.ValueOut, responses={**NOT_FOUND, **BAD_VALUE})
def read_variable(runtime: RuntimeDep, path: str) -> m.ValueOut:
    """A variable (composites as objects and lists), a status tag or a direct address (%QW0)."""
    value = runtime.read(path)
    key = norm(path)
    entry = next(
        (e for e in runtime.variables() if key in (norm(e.path), str(e.location or "").upper())), None
    )
    return m.ValueOut(path=path, type=entry.type if entry else None, value=json_value(value))


@router.put(
    "/variables/{path}", status_code=202, response_model=m.WriteOut, responses=CHANGE, dependencies=CHANGES
)
def write_variable(runtime: RuntimeDep, path: str, body: m.ValueIn) -> m.WriteOut:
    """Type-checked now, written at the start of the next scan (202)."""
    runtime.write(path, body.value)
    return m.WriteOut(path=path, value=body.value, detail=f"{path} is written at the start of the next scan")


@router.get("/forced", response_model=list[m.ForcedOut])
def list_forced(runtime: RuntimeDep) -> list[m.ForcedOut]:
    return _forced(runtime)


@router.put("/forced/{path}", response_model=list[m.ForcedOut], responses=CHANGE, dependencies=CHANGES)
def force(runtime: RuntimeDep, path: str, body: m.ValueIn) -> list[m.ForcedOut]:
    """Hold a variable at a value, before and after the programs every scan, until released."""
    runtime.force(path, body.value)
    return _forced(runtime)


@router.delete("/forced/{path}", response_model=list[m.ForcedOut], responses=CHANGE, dependencies=CHANGES)
def release(runtime: RuntimeDep, path: str) -> list[m.ForcedOut]:
    """Stop forcing a variable; the program writes it again from the next scan."""
    runtime.release(path)
    return _forced(runtime)


def _forced(runtime: Runtime) -> list[m.ForcedOut]:
    return [m.ForcedOut(path=p, value=v) for p, v in runtime.forced().items()]


def _variable(entry: VarEntry, value: Any, forced: bool) -> m.VariableOut:
    return m.VariableOut(
        path=entry.path,
        type=entry.type,
        access="status" if entry.section == STATUS else entry.access,
        retain=entry.retain,
        location=str(entry.location) if entry.location else None,
        forced=forced,
        value=json_value(value),
    )
