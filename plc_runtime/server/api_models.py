"""The engineering API's request and response bodies: the HTTP edge only, the engine never sees them.

Field descriptions and examples feed /openapi.json, which is the reference a client is generated from.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

# A variable's value as JSON: BOOL true/false, integers (TIME in µs, enumerations by value name),
# REAL/LREAL numbers ("nan", "inf", "-inf" for the non-finite ones), STRING text; composites
# (a function-block instance, an array) read as objects and lists.
Value = bool | int | float | str | list | dict | None
Scalar = bool | int | float | str


class Problem(BaseModel):
    """Every error response: one sentence saying what went wrong and what to do."""

    detail: str = Field(examples=["no variable 'SPEED' in MAIN"])


class DiagnosticOut(BaseModel):
    path: str = Field(description="program file, as listed by GET /api/programs", examples=["main.st"])
    line: int = Field(examples=[12])
    col: int = Field(examples=[10])
    severity: str = Field(examples=["error"])
    message: str = Field(examples=["expected an expression"])
    code: str = Field(
        default="", description="the kind of error, documented in docs/st-language.md", examples=["E100"]
    )
    end_line: int = Field(default=0, description="where the construct ends (0: not known)", examples=[12])
    end_col: int = Field(default=0, description="the column just after its end", examples=[13])
    text: str = Field(
        description="the diagnostic formatted as path:line:col: severity: message",
        examples=["main.st:12:10: error: expected an expression"],
    )


class DeployRefused(BaseModel):
    """A deploy or validate request whose program does not compile: nothing changed."""

    detail: str = Field(examples=["the program has 1 error; the running program is unchanged"])
    diagnostics: list[DiagnosticOut]


class FaultOut(BaseModel):
    pou: str = Field(examples=["MAIN"])
    line: int = Field(description="0 when the fault has no source line (a watchdog after the scan)")
    cause: str = Field(examples=["division by zero"])
    task: str = Field(examples=["MAIN"])
    time: float = Field(description="wall clock, seconds since the epoch")
    time_us: int = Field(description="scan clock, µs")
    message: str = Field(examples=["FAULT in MAIN line 14 (task MAIN): division by zero"])


class TaskOut(BaseModel):
    interval_us: int = Field(examples=[10000])
    watchdog_us: int = Field(examples=[100000])
    priority: int = Field(examples=[0])


class DeviceOut(BaseModel):
    """A field device's link, as its driver reports it (drivers may add fields such as address)."""

    model_config = ConfigDict(extra="allow")

    ok: bool
    state: str = Field(examples=["ok", "disconnected"])
    errors: int
    reconnects: int
    last_error: str


class BootOut(BaseModel):
    """Which program the runtime booted (docs/engine.md, "The last deploy across restarts")."""

    source: Literal["deploy", "files"] = Field(
        description="deploy: the last deploy kept in the state directory; files: the program files"
    )
    time: float | None = Field(description="when that deploy was made, seconds since the epoch")
    generation: int | None = Field(description="that deploy's generation", examples=[4])
    message: str = Field(
        examples=["the last deploy of 2026-12-16 21:50:03 (generation 4)", "the program files"]
    )


class StatusOut(BaseModel):
    state: str = Field(description="STOP, RUN or FAULT", examples=["RUN"])
    fault: FaultOut | None = Field(description="why the PLC is in FAULT; null otherwise")
    project: str = Field(examples=["silva2013"])
    program: str = Field(description="the running PROGRAM or CONFIGURATION", examples=["MAIN"])
    booted: BootOut
    files: list[str] = Field(description="the program files (GET /api/programs/{path})")
    mode: str = Field(examples=["realtime", "lockstep"])
    scheduling: str = Field(examples=["SCHED_FIFO 50", "normal"])
    uptime_s: float = Field(description="scan-clock seconds since the runtime started (virtual in lockstep)")
    generation: int = Field(
        description="program swaps (deploys, restarts) since start; a boot from the "
        "last deploy starts from its generation"
    )
    tasks: dict[str, TaskOut]
    io_task: str
    devices: dict[str, DeviceOut]
    forced: int = Field(description="how many variables are forced")
    warnings: list[str]


class ProgramOut(BaseModel):
    path: str = Field(examples=["main.st"])
    text: str = Field(description="the running text (a deploy does not write the file)")
    diagnostics: list[DiagnosticOut] = Field(
        description="errors of the latest deploy if it was refused (by the API or deploy-on-save); "
        "empty once a deploy succeeds"
    )


class SourcesIn(BaseModel):
    sources: dict[str, str] = Field(
        description="program file → new text; files not given keep their running text",
        examples=[{"main.st": "PROGRAM MAIN\nVAR n : DINT; END_VAR\nn := n + 1;\nEND_PROGRAM\n"}],
    )


class ValidateOut(BaseModel):
    ok: bool
    diagnostics: list[DiagnosticOut]


class DeployOut(BaseModel):
    ok: bool = Field(examples=[True])
    generation: int = Field(description="the new program's generation", examples=[1])
    kept: list[str] = Field(description="top-level variables that kept their value", examples=[["N", "T"]])
    reset: list[str] = Field(description="top-level variables new or changed in type", examples=[["Z"]])
    warnings: list[str] = Field(description="the runtime's notes on the new program (tasks, addresses)")
    diagnostics: list[DiagnosticOut] = Field(
        default_factory=list,
        description="the compiler's warnings (W001...: what IEC 61131-3 forbids and other runtimes accept)",
    )


class VariableOut(BaseModel):
    path: str = Field(examples=["T.ET"])
    type: str = Field(examples=["TIME"])
    access: str = Field(
        description="input, output, inout, temp, memory, global, constant, or status (read-only tags)",
        examples=["memory"],
    )
    retain: bool
    location: str | None = Field(examples=["%QW0", None])
    forced: bool
    value: Value = Field(examples=[250000])


class ValueOut(BaseModel):
    path: str = Field(examples=["T"])
    type: str | None = Field(description="null for a composite or a direct address without a variable")
    value: Value = Field(examples=[{"IN": True, "PT": 500000, "Q": False, "ET": 250000}])


class ValueIn(BaseModel):
    value: Scalar = Field(
        description="checked and converted as an ST assignment would be; TIME as 'T#250ms' or µs",
        examples=[42, True, 1.5, "T#250ms"],
    )


class WriteOut(BaseModel):
    path: str = Field(examples=["SETPOINT"])
    value: Scalar = Field(examples=[0.1])
    detail: str = Field(examples=["SETPOINT is written at the start of the next scan"])


class ForcedOut(BaseModel):
    path: str = Field(examples=["IN_CARRO"])
    value: Scalar = Field(examples=[5000])


class TagOut(BaseModel):
    name: str = Field(examples=["MOTOR"])
    type: str = Field(examples=["INT"])
    access: str = Field(examples=["rw"])
    table: str = Field(examples=["holding_register"])
    address: int = Field(examples=[0])
    modicon: str = Field(description="the one-based Modicon address", examples=["400001"])
    registers: int = Field(examples=[1])
    node_id: str = Field(
        description="the OPC UA node that holds it (docs/opcua.md)", examples=["ns=2;s=MAIN.MOTOR"]
    )
    metric: str = Field(description="its Sparkplug B metric name", examples=["MOTOR"])


class TagMapOut(BaseModel):
    """The same document as `plclab tags --format json`."""

    word_order: str = Field(examples=["high_first"])
    tags: list[TagOut]


class LadderElementOut(BaseModel):
    """One instruction or branch of the live ladder view (null: the view could not evaluate it)."""

    key: str = Field(
        description="position: rung.element, then path.element inside each branch", examples=["10.0.1.0"]
    )
    rung: int = Field(examples=[10])
    instruction: str = Field(description="XIC, OTE, TON, ..., or BRANCH", examples=["XIC"])
    operands: str = Field(examples=["Stop"])
    power_in: bool | None = Field(description="power reaching the element")
    power_out: bool | None = Field(description="power the element passes on")
    holds: bool | None = Field(description="a contact closed, a compare true; null for the others")
    value: Value = Field(
        description="a contact's bit, a coil's variable (its actual value), a MOV/CPT destination, "
        "a box's first output",
        examples=[True],
    )
    readout: str = Field(examples=["Stop = TRUE"])


class LadderOut(BaseModel):
    """A ladder program's rungs as SVG with the live power flow, and the state of every element."""

    path: str = Field(examples=["silva2013.ld"])
    pou: str = Field(examples=["SILVA2013"])
    kind: str = Field(description="PROGRAM, FUNCTION_BLOCK or FUNCTION", examples=["PROGRAM"])
    instance: str | None = Field(
        description="the program instance shown; null when not live", examples=["PENDULUM"]
    )
    instances: list[str] = Field(description="the running instances of this PROGRAM", examples=[["PENDULUM"]])
    live: bool = Field(description="the power flow is drawn (false: the rungs only, `detail` says why)")
    detail: str = Field(examples=[""])
    generation: int = Field(description="the running program's generation (successful deploys)")
    svg: str = Field(description="the diagram; energised wires and elements have the class `energised`")
    elements: list[LadderElementOut]


class SfcStepOut(BaseModel):
    """A step of the live SFC view: its box, and its flags now (null: not known)."""

    name: str = Field(examples=["FILL"])
    initial: bool = Field(description="the initial step, drawn with a double border")
    x: float
    y: float
    w: float
    h: float
    active: bool | None = Field(description="the step's X flag, read as <instance>.<STEP>.X")
    elapsed: str | None = Field(
        description="the step's T, read as <instance>.<STEP>.T", examples=["T#1s500ms"]
    )
    elapsed_us: int | None = Field(description="T in microseconds")
    detail: str = Field(description="why the flags are not known", examples=[""])


class SfcTransitionOut(BaseModel):
    """A transition: its bar's centre top and its condition as ST text."""

    index: int = Field(description="its place among the POU's transitions")
    name: str | None = Field(description="a named transition's name")
    condition: str = Field(examples=["level > 90.0"])
    priority: int | None
    sources: list[str]
    targets: list[str]
    x: float
    y: float


class SfcActionRowOut(BaseModel):
    action: str = Field(examples=["OPEN_VALVE"])
    qualifier: str = Field(examples=["L"])
    duration: str | None = Field(examples=["T#2s"])
    indicator: str | None


class SfcActionBlockOut(BaseModel):
    step: str
    x: float
    y: float
    w: float
    h: float
    rows: list[SfcActionRowOut]


class SfcBarOut(BaseModel):
    kind: str = Field(
        description="selectionDivergence, selectionConvergence, simultaneousDivergence or "
        "simultaneousConvergence (a double line)"
    )
    x: float
    y: float
    w: float


class SfcJumpOut(BaseModel):
    target: str = Field(description="the step the arrow jumps to")
    x: float
    y: float
    w: float
    h: float


class SfcOut(BaseModel):
    """One SFC chart of a program file, laid out, with its steps' flags from the current values."""

    path: str = Field(examples=["mixer.xml"])
    pou: str = Field(examples=["MIXER"])
    pous: list[str] = Field(description="the file's chart POUs (pick one with ?pou=)")
    kind: str = Field(description="PROGRAM or FUNCTION_BLOCK")
    instance: str | None = Field(description="the program instance shown; null when not live")
    instances: list[str]
    live: bool = Field(description="the flags are read (false: the chart only, `detail` says why)")
    detail: str
    generation: int
    width: float
    height: float
    steps: list[SfcStepOut]
    transitions: list[SfcTransitionOut]
    actions: list[SfcActionBlockOut]
    bars: list[SfcBarOut]
    jumps: list[SfcJumpOut]
    wires: list[list[tuple[float, float]]] = Field(description="polylines of (x, y) points")
