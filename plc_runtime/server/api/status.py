"""Status and statistics: /api/status, /api/stats."""

from __future__ import annotations

from fastapi import APIRouter

from plc_runtime.engine.runtime import Runtime
from plc_runtime.engine.stats import TaskStats
from plc_runtime.server import api_models as m
from plc_runtime.server.api.deps import ProgramsDep, RuntimeDep
from plc_runtime.server.api.program_files import Programs

router = APIRouter(prefix="/api", tags=["status"])


def status_of(runtime: Runtime, programs: Programs) -> m.StatusOut:
    """The runtime's status with what a client adds to it: project, files, uptime."""
    s = runtime.status()
    extra = {
        "project": runtime.project.name,
        "files": list(programs.keys),
        "uptime_s": s["time_us"] / 1e6,
    }
    return m.StatusOut.model_validate({**s, **extra})


@router.get("/status", response_model=m.StatusOut)
def get_status(runtime: RuntimeDep, programs: ProgramsDep) -> m.StatusOut:
    """PLC state, the fault (POU, line, cause), program, tasks, devices, uptime."""
    return status_of(runtime, programs)


@router.get("/stats", response_model=dict[str, TaskStats])
def get_stats(runtime: RuntimeDep) -> dict[str, TaskStats]:
    """Per task: scan execution time and wake-up lateness (min/mean/p99/max µs), cycles, overruns."""
    return runtime.stats()
