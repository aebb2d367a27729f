"""Programs and online change: /api/programs (texts, errors, the live ladder and SFC views),
/api/validate, /api/deploy."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from plc_runtime.engine.runtime import Runtime
from plc_runtime.lang import ladder
from plc_runtime.server import api_models as m
from plc_runtime.server.api.deps import CHANGES, ChartsDep, LaddersDep, ProgramsDep, RuntimeDep
from plc_runtime.server.api.errors import BAD_VALUE, NOT_FOUND, REFUSED, UNAUTHORIZED, UnknownName
from plc_runtime.server.api.program_files import Programs
from plc_runtime.server.api.values import json_value
from plc_runtime.views.flow import Flow, LadderProgram, NotLadder, program_objects
from plc_runtime.views.render import render
from plc_runtime.views.sfc import NotChart, StepState, step_states

router = APIRouter(prefix="/api", tags=["programs"])


@router.get("/programs", response_model=list[m.ProgramOut])
def list_programs(runtime: RuntimeDep, programs: ProgramsDep) -> list[m.ProgramOut]:
    """Every program file with its running text and the errors of a refused latest deploy."""
    return [_program(runtime, programs, name) for name in programs.keys]


@router.get(
    "/programs/{path:path}/ladder",
    response_model=m.LadderOut,
    responses={**NOT_FOUND, **REFUSED, **BAD_VALUE},
)
def get_ladder(
    runtime: RuntimeDep, programs: ProgramsDep, ladders: LaddersDep, path: str, instance: str | None = None
) -> m.LadderOut:
    """A ladder (.ld) program's rungs as SVG with the live power flow from the current values.

    Evaluated now from the variables (the scan is not involved); `instance` picks one of several
    instances of the PROGRAM (default: the first)."""
    key = programs.key(path)
    loaded = runtime.loaded
    try:
        view = ladders.get(loaded.app.compiled, key)
    except NotLadder as exc:
        raise NotLadder(str(exc).replace(key, path)) from None  # the file as the client names it
    objects = program_objects(loaded.instance, view.pou) if view.kind == "PROGRAM" else {}
    chosen = next((n for n in objects if instance is None or n == instance.strip().upper()), None)
    if instance is not None and chosen is None:
        known = ", ".join(objects) or "none"
        raise UnknownName(f"no running instance '{instance}' of {view.pou} (instances: {known})")
    state = view.evaluate(objects[chosen]) if chosen else None
    return m.LadderOut(
        path=path,
        pou=view.pou,
        kind=view.kind,
        instance=chosen,
        instances=list(objects),
        live=state is not None,
        detail="" if state is not None else _not_live(view),
        generation=runtime.generation,
        svg=render(view.unit, state),
        elements=[_ladder_element(k, rung, el, state) for k, rung, el in view.elements()],
    )


@router.get(
    "/programs/{path:path}/sfc",
    response_model=m.SfcOut,
    responses={**NOT_FOUND, **REFUSED, **BAD_VALUE},
)
def get_sfc(
    runtime: RuntimeDep,
    programs: ProgramsDep,
    charts: ChartsDep,
    path: str,
    pou: str | None = None,
    instance: str | None = None,
) -> m.SfcOut:
    """An SFC chart of a program file, laid out, with each step's X and T from the current values.

    Read now through the variable access as `<instance>.<STEP>.X` / `.T` (the scan is not
    involved); `pou` picks one of the file's charts (default: the first), `instance` one of several
    instances of the PROGRAM (default: the first)."""
    key = programs.key(path)
    loaded = runtime.loaded
    try:
        found = charts.get(loaded.app.compiled, key)
    except NotChart as exc:
        raise NotChart(str(exc).replace(key, path)) from None  # the file as the client names it
    names = [c.pou for c in found]
    chart = next((c for c in found if pou is None or c.pou == pou.strip().upper()), None)
    if chart is None:
        raise UnknownName(f"no SFC chart '{pou}' in {path} (charts: {', '.join(names)})")
    objects = charts.instances(loaded.app.compiled, chart, loaded.instance)
    wanted = "".join(instance.split()).upper() if instance is not None else None
    chosen = next((n for n in objects if wanted is None or n.upper() == wanted), None)
    if instance is not None and chosen is None:
        known = ", ".join(objects) or "none"
        raise UnknownName(f"no running instance '{instance}' of {chart.pou} (instances: {known})")
    states = step_states(chart, loaded.instance, chosen) if chosen else {}
    if chosen is None:
        where = (
            "has no running instance" if chart.kind == "PROGRAM" else "has no instance in the running program"
        )
        detail = f"{chart.kind} {chart.pou} {where}, so its steps are drawn without their flags"
    else:
        detail = next((s.why for s in states.values() if s.why), "")
    steps = [
        m.SfcStepOut(
            **vars(box),
            active=(st := states.get(box.name, StepState(None, None))).active,
            elapsed=st.elapsed,
            elapsed_us=st.elapsed_us,
            detail=st.why,
        )
        for box in chart.steps
    ]
    return m.SfcOut(
        path=path,
        pou=chart.pou,
        pous=names,
        kind=chart.kind,
        instance=chosen,
        instances=list(objects),
        live=chosen is not None,
        detail=detail,
        generation=runtime.generation,
        width=chart.width,
        height=chart.height,
        steps=steps,
        transitions=[m.SfcTransitionOut.model_validate(t, from_attributes=True) for t in chart.transitions],
        actions=[m.SfcActionBlockOut.model_validate(a, from_attributes=True) for a in chart.actions],
        bars=[m.SfcBarOut.model_validate(b, from_attributes=True) for b in chart.bars],
        jumps=[m.SfcJumpOut.model_validate(j, from_attributes=True) for j in chart.jumps],
        wires=chart.wires,
    )


@router.get("/programs/{path:path}", response_model=m.ProgramOut, responses={**NOT_FOUND, **BAD_VALUE})
def get_program(runtime: RuntimeDep, programs: ProgramsDep, path: str) -> m.ProgramOut:
    """One program file: running text and current errors."""
    return _program(runtime, programs, path)


@router.post(
    "/validate", response_model=m.ValidateOut, responses={**BAD_VALUE, **UNAUTHORIZED}, dependencies=CHANGES
)
def validate(runtime: RuntimeDep, programs: ProgramsDep, body: m.SourcesIn) -> m.ValidateOut:
    """Compile the given texts (other files as running) without deploying: the errors and warnings."""
    diagnostics = runtime.validate(programs.to_runtime(body.sources), wait=False)
    ok = not any(d.severity == "error" for d in diagnostics)
    return m.ValidateOut(ok=ok, diagnostics=programs.diagnostics(diagnostics))


@router.post(
    "/deploy",
    response_model=m.DeployOut,
    responses={422: {"model": m.DeployRefused}, **UNAUTHORIZED},
    dependencies=CHANGES,
)
def deploy(runtime: RuntimeDep, programs: ProgramsDep, body: m.SourcesIn) -> m.DeployOut | JSONResponse:
    """Online change: compile, then swap between two scans keeping every matching variable.

    On compile errors (422) the running program is unchanged and every error is listed; an
    accepted deploy lists the warnings it compiled with."""
    report = runtime.deploy(
        programs.to_runtime(body.sources), wait=False
    )  # the runtime's lock: one at a time
    if not report.ok:
        diagnostics = programs.diagnostics(report.diagnostics)
        first = next(d for d in diagnostics if d.severity == "error")
        more = f" (and {len(diagnostics) - 1} more)" if len(diagnostics) > 1 else ""
        detail = f"deploy refused: {first.text}{more}; the running program is unchanged"
        refused = m.DeployRefused(detail=detail, diagnostics=diagnostics)
        return JSONResponse(refused.model_dump(), status_code=422)
    return m.DeployOut(
        ok=True,
        generation=report.generation,
        kept=report.kept,
        reset=report.reset,
        warnings=report.warnings,
        diagnostics=programs.diagnostics(report.diagnostics),
    )


def _program(runtime: Runtime, programs: Programs, name: str) -> m.ProgramOut:
    key = programs.key(name)
    mine = [d for d in programs.errors if d.path == key]
    return m.ProgramOut(path=name, text=runtime.sources()[key], diagnostics=programs.diagnostics(mine))


# ---- the live ladder view ----------------------------------------------------------------------------


def _not_live(view: LadderProgram) -> str:
    if view.kind == "PROGRAM":
        return f"PROGRAM {view.pou} has no running instance, so its rungs are drawn without power"
    return (
        f"{view.pou} is a {view.kind}: its power flow depends on the call, so its rungs are drawn "
        "without power; open the program that calls it"
    )


def _ladder_element(
    key: str, rung: int, el: ladder.Element, state: dict[str, Flow] | None
) -> m.LadderElementOut:
    flow = state.get(key) if state is not None else None
    instruction, operands = ("BRANCH", "") if isinstance(el, ladder.Branch) else (el.name, el.text)
    return m.LadderElementOut(
        key=key,
        rung=rung,
        instruction=instruction,
        operands=operands,
        power_in=flow.into if flow else None,
        power_out=flow.out if flow else None,
        holds=flow.holds if flow else None,
        value=json_value(flow.value) if flow else None,
        readout=flow.readout if flow else "",
    )
