"""Run, stop, restart: /api/plc/*, each answered with the status it leaves."""

from __future__ import annotations

from fastapi import APIRouter

from plc_runtime.engine.runtime import Runtime, RuntimeStateError, State
from plc_runtime.server import api_models as m
from plc_runtime.server.api.deps import CHANGES, ProgramsDep, RuntimeDep
from plc_runtime.server.api.errors import REFUSED, UNAUTHORIZED
from plc_runtime.server.api.status import status_of

router = APIRouter(prefix="/api/plc", tags=["plc"], dependencies=CHANGES)
REFUSABLE = {**REFUSED, **UNAUTHORIZED}


def in_fault(runtime: Runtime, action: str) -> RuntimeStateError:
    return RuntimeStateError(
        f"cannot {action}: the PLC is in FAULT ({runtime.fault}); POST /api/plc/restart to leave it"
    )


@router.post("/run", response_model=m.StatusOut, responses=REFUSABLE)
def run(runtime: RuntimeDep, programs: ProgramsDep) -> m.StatusOut:
    """STOP → RUN (nothing to do in RUN); refused in FAULT."""
    try:
        runtime.start()
    except RuntimeStateError:
        raise in_fault(runtime, "run") from None
    return status_of(runtime, programs)


@router.post("/stop", response_model=m.StatusOut, responses=REFUSABLE)
def stop(runtime: RuntimeDep, programs: ProgramsDep) -> m.StatusOut:
    """RUN → STOP: outputs to their safe values (nothing to do in STOP); refused in FAULT."""
    if runtime.state is State.FAULT:
        raise in_fault(runtime, "stop")
    runtime.stop()
    return status_of(runtime, programs)


@router.post("/restart", response_model=m.StatusOut, responses=UNAUTHORIZED)
def restart(runtime: RuntimeDep, programs: ProgramsDep) -> m.StatusOut:
    """Fresh variables (RETAIN ones kept), fault cleared, statistics reset, RUN."""
    runtime.restart()
    return status_of(runtime, programs)
