"""What the runtime tells its subscribers: one frozen dataclass per kind of event.

`Runtime.subscribe(callback)` calls `callback(event)` with one of the classes of `RuntimeEvent`, from
the thread where it happens (often the scan thread). Where an event leaves the process (the
engineering API's /api/events WebSocket), `event_json` is the one function that turns it into
JSON: `{"event": <kind>, ...}` with the fields named as below.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from enum import StrEnum
from typing import Any

from plc_runtime.lang.diagnostics import Diagnostic


class State(StrEnum):
    STOP = "STOP"
    RUN = "RUN"
    FAULT = "FAULT"


@dataclass(frozen=True)
class Fault:
    """Why the PLC is in FAULT. `time` is the wall clock (epoch s); `time_us` the scan clock."""

    pou: str
    line: int
    cause: str
    task: str
    time: float
    time_us: int

    def __str__(self) -> str:
        where = f"{self.pou} line {self.line}" if self.line else self.pou
        return f"FAULT in {where} (task {self.task}): {self.cause}"

    def as_json(self) -> dict[str, Any]:
        """Its fields and `message` (the sentence above), as status() and the fault event give it."""
        return {**asdict(self), "message": str(self)}


@dataclass(frozen=True)
class DeployReport:
    ok: bool
    diagnostics: list[Diagnostic] = field(default_factory=list)  # refused: errors, warnings; else warnings
    kept: list[str] = field(default_factory=list)
    reset: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    generation: int = 0  # the program generation running after it, read under the deploy lock


@dataclass(frozen=True)
class StateChanged:
    state: State


@dataclass(frozen=True)
class Faulted:
    fault: Fault


@dataclass(frozen=True)
class DeployFinished:
    """A deploy's outcome, accepted or refused (the report `Runtime.deploy` returned)."""

    report: DeployReport


@dataclass(frozen=True)
class DeviceChanged:
    """A device went up or down; `status` as Driver.status() gives it (ok, state, errors, ...)."""

    device: str
    status: dict[str, Any]


@dataclass(frozen=True)
class RetainProblems:
    """RETAIN values that could not be restored at open, each as one sentence."""

    problems: list[str]


@dataclass(frozen=True)
class Forced:
    path: str
    value: Any


@dataclass(frozen=True)
class Released:
    path: str


@dataclass(frozen=True)
class WriteRefused:
    """A queued or tag-server write that could not be applied at the scan (the reason in `message`)."""

    path: str
    message: str


RuntimeEvent = (
    StateChanged
    | Faulted
    | DeployFinished
    | DeviceChanged
    | RetainProblems
    | Forced
    | Released
    | WriteRefused
)


def event_json(event: RuntimeEvent) -> dict[str, Any]:
    """The event as the API's event stream sends it (and as it always has: tests pin the shape)."""
    match event:
        case StateChanged(state):
            return {"event": "state", "state": state.value}
        case Faulted(fault):
            return {"event": "fault", "fault": fault.as_json()}
        case DeployFinished(report):
            return {"event": "deploy", "ok": report.ok, "kept": report.kept, "reset": report.reset,
                    "warnings": report.warnings,
                    "diagnostics": [asdict(d) for d in report.diagnostics]}  # fmt: skip
        case DeviceChanged(device, status):
            return {"event": "device", "device": device, **status}
        case RetainProblems(problems):
            return {"event": "retain", "problems": problems}
        case Forced(path, value):
            return {"event": "force", "path": path, "value": value}
        case Released(path):
            return {"event": "release", "path": path}
        case WriteRefused(path, message):
            return {"event": "write_refused", "path": path, "message": message}
