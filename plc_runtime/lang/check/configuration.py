"""CONFIGURATION and RESOURCE: globals, tasks and program instances, and the VAR_EXTERNALs each
instance's program needs matched against the configuration's VAR_GLOBALs.
"""

from __future__ import annotations

from plc_runtime.lang import ast
from plc_runtime.lang.check import constants, declarations, expressions
from plc_runtime.lang.check.context import Context
from plc_runtime.lang.model import ConfigInfo, ProgramInstanceInfo, TaskInfo, Var
from plc_runtime.lang.types import is_kind


def configuration(ctx: Context, conf: ast.Configuration) -> None:
    if conf.name in ctx.project.configurations:
        ctx.error("E003", conf.span, f"configuration '{conf.name}' is already declared")
        return
    globals_: dict[str, Var] = {}
    ctx.scope = globals_
    ctx.pou = None
    for section in conf.globals:
        declarations.section(ctx, section, globals_, "CONFIGURATION")
    tasks: list[TaskInfo] = []
    programs: list[ProgramInstanceInfo] = []
    for res in conf.resources:
        for section in res.globals:
            declarations.section(ctx, section, globals_, "CONFIGURATION")
        for task in res.tasks:
            if any(t.name == task.name for t in tasks):
                ctx.error("E003", task.span, f"task '{task.name}' is already declared")
                continue
            tasks.append(_task(ctx, task, res.name))
    for res in conf.resources:
        for prog in res.programs:
            _program_instance(ctx, prog, res.name, tasks, programs, globals_)
    ctx.project.configurations[conf.name] = ConfigInfo(conf.name, globals_, tasks, programs, conf.span)


def _task(ctx: Context, task: ast.Task, resource: str) -> TaskInfo:
    interval = None
    if task.interval is not None:
        it = expressions.expr(ctx, task.interval)
        value = constants.value(task.interval)
        if not is_kind(it, "TIME") or not isinstance(value, int) or value <= 0:
            ctx.error(
                "E046", task.interval.span, "task INTERVAL must be a positive TIME constant, e.g. T#10ms"
            )
        else:
            interval = value
    priority = constants.integer(ctx, task.priority, "task PRIORITY") if task.priority is not None else 0
    if task.single is not None:
        expressions.expr(ctx, task.single)
    return TaskInfo(task.name, interval, priority or 0, resource)


def _program_instance(
    ctx: Context,
    prog: ast.ProgramInstance,
    resource: str,
    tasks: list[TaskInfo],
    programs: list[ProgramInstanceInfo],
    globals_: dict[str, Var],
) -> None:
    info = ctx.project.pous.get(prog.type_name)
    if info is None or info.kind != "PROGRAM":
        what = f"a {info.kind}" if info else "not declared"
        ctx.error(
            "E047",
            prog.span,
            f"program instance '{prog.name}': '{prog.type_name}' is {what}, expected a PROGRAM",
        )
        return
    if prog.task is not None and not any(t.name == prog.task for t in tasks):
        ctx.error(
            "E048",
            prog.span,
            f"program instance '{prog.name}' runs WITH task '{prog.task}', which is not declared",
        )
    if any(p.name == prog.name for p in programs) or prog.name in globals_:
        ctx.error("E003", prog.span, f"'{prog.name}' is already declared in this configuration")
        return
    declarations.top_level_name(ctx, prog.name, prog.name, prog.span)
    if prog.args:
        ctx.error(
            "E005",
            prog.args[0].span,
            "program instance parameters are not supported; connect I/O with located variables (AT %IX0.0)",
        )
    for var in ctx.project.externals(info.name).values():
        _external(ctx, var, globals_.get(var.name), info.name, prog.name)
    programs.append(ProgramInstanceInfo(prog.name, prog.type_name, prog.task, resource, prog.retain))


def _external(ctx: Context, var: Var, glob: Var | None, program: str, instance: str) -> None:
    """A VAR_EXTERNAL of a program against the configuration's VAR_GLOBAL of that name."""
    if glob is None:
        ctx.error(
            "E049",
            var.span,
            f"VAR_EXTERNAL '{var.name}' of {program} has no VAR_GLOBAL in "
            f"configuration (instance '{instance}')",
        )
    elif str(glob.type) != str(var.type):
        ctx.error(
            "E050", var.span, f"VAR_EXTERNAL '{var.name}' is {var.type} but the VAR_GLOBAL is {glob.type}"
        )
    elif glob.constant and not var.constant:
        ctx.error("E050", var.span, f"VAR_EXTERNAL '{var.name}' must be CONSTANT: its VAR_GLOBAL is")
