"""The checks of a POU written in SFC, then its lowering to statements (lang/sfc.py).

Runs after the POU's variables are declared and before its body is checked: it declares the
chart's steps and actions as block instances, checks what only a chart has (one initial step,
names, the steps transitions name, conditions, qualifiers and durations, what an association
names, no writes to the chart's own flags), warns of steps no transition can reach, and sets the
POU's body to the lowered chart, which the statement pass then checks as any body.
"""

from __future__ import annotations

from collections.abc import Iterator

from plc_runtime.lang import ast, sfc
from plc_runtime.lang.check import expressions
from plc_runtime.lang.check.constants import NOCONST, value
from plc_runtime.lang.check.context import ERROR, Context, typename
from plc_runtime.lang.diagnostics import Span
from plc_runtime.lang.model import PouInfo
from plc_runtime.lang.nesting import too_deep
from plc_runtime.lang.types import is_kind


def chart(ctx: Context, pou: ast.Pou, info: PouInfo) -> None:
    chart_ = pou.sfc
    assert chart_ is not None
    ctx.pou, ctx.scope, ctx.loops = info, info.vars, 0
    errors = len(ctx.diags.errors)
    if pou.kind == "FUNCTION":
        ctx.error(
            "E130",
            pou.span,
            f"FUNCTION {pou.name} cannot be written in SFC (a PROGRAM or FUNCTION_BLOCK can)",
        )
        return
    _limit_nesting(ctx, chart_)
    initial = [s for s in chart_.steps if s.initial]
    if not initial:
        ctx.error("E130", chart_.span, f"the chart of {pou.name} has no INITIAL_STEP (it needs exactly one)")
    for extra in initial[1:]:
        ctx.error(
            "E130",
            extra.span,
            f"a second INITIAL_STEP '{extra.name}' (the chart's initial step is "
            f"'{initial[0].name}', line {initial[0].span.line}; a chart has exactly one)",
        )
    _names(ctx, chart_, info)
    steps = {s.name for s in chart_.steps}
    for t in chart_.transitions:
        for name in [*t.sources, *t.targets]:
            if name not in steps:
                ctx.error(
                    "E132", t.span, f"the transition names step '{name}', which the chart does not declare"
                )
    bool_actions = _associations(ctx, chart_, info)
    named = steps | {a.name for a in chart_.actions} | {t.name for t in chart_.transitions if t.name}
    for v in sfc.chart_vars(chart_, bool_actions):
        if v.name in info.vars:
            if v.name not in named:  # a name the chart makes for itself (the others are told above)
                ctx.error(
                    "E131",
                    info.vars[v.name].span,
                    f"variable '{v.name}' has the name the chart of {pou.name} gives its own "
                    f"{'action control block' if v.name.endswith('__ACTION') else 'transition flag'}",
                )
            continue
        info.vars[v.name] = v
        if info.fb_type is not None and v.section == "VAR":
            info.fb_type.locals[v.name] = v.type
    for t in chart_.transitions:
        if t.condition is not None:
            ct = expressions.expr(ctx, t.condition)
            if ct is not ERROR and not is_kind(ct, "BOOL"):
                ctx.error(
                    "E133", t.condition.span, f"a transition condition must be BOOL, got {typename(ct)}"
                )
    if len(ctx.diags.errors) == errors:  # a chart with wrong names would warn of its mistakes again
        _unused(ctx, chart_, initial[0])
    _no_writes(ctx, pou, chart_, bool_actions)
    if len(ctx.diags.errors) == errors:
        info.body = pou.body + sfc.lower(chart_, bool_actions)
    else:  # not generated: the statements are still checked for their own mistakes
        info.body = pou.body + [s for a in chart_.actions for s in a.body]
        info.body += [s for t in chart_.transitions for s in t.body]


def _limit_nesting(ctx: Context, chart_: ast.Sfc) -> None:
    elements: list[ast.Action | ast.Transition] = [*chart_.actions, *chart_.transitions]
    for element in elements:
        found = too_deep(element.body)
        if found:
            ctx.error("E013", *found)
            element.body = []


def _names(ctx: Context, chart_: ast.Sfc, info: PouInfo) -> None:
    """Each step, action and named transition is named once, and by no variable of the POU."""
    seen: dict[str, tuple[str, Span]] = {}
    named: list[tuple[str, str, Span]] = [("step", s.name, s.span) for s in chart_.steps]
    named += [("action", a.name, a.span) for a in chart_.actions]
    named += [("transition", t.name, t.span) for t in chart_.transitions if t.name is not None]
    for what, name, span in named:
        if name in info.vars:
            first = info.vars[name].span
            ctx.error(
                "E131", span, f"{what} '{name}' has the name of a variable of {info.name} (line {first.line})"
            )
        elif name in seen:
            other, first = seen[name]
            ctx.error("E131", span, f"{what} '{name}' has the name of the {other} at line {first.line}")
        else:
            seen[name] = (what, span)


def _associations(ctx: Context, chart_: ast.Sfc, info: PouInfo) -> list[str]:
    """Check each step's action associations; the Boolean variables used as actions, in order."""
    actions = {a.name for a in chart_.actions}
    bool_actions: list[str] = []
    durations: dict[tuple[str, str], tuple[object, ast.ActionAssociation]] = {}
    for step in chart_.steps:
        for assoc in step.actions:
            _qualifier(ctx, assoc, durations)
            if assoc.action in actions:
                pass
            elif _bool_variable(info, assoc.action, writable=True):
                if assoc.action not in bool_actions:
                    bool_actions.append(assoc.action)
            else:
                ctx.error(
                    "E135",
                    assoc.span,
                    f"'{assoc.action}' in step {step.name} is neither an ACTION of the chart nor a BOOL "
                    "variable it can set",
                )
            if assoc.indicator is not None and not _bool_variable(info, assoc.indicator, writable=False):
                ctx.error("E135", assoc.span, f"the indicator '{assoc.indicator}' is not a BOOL variable")
    return bool_actions


def _qualifier(
    ctx: Context,
    assoc: ast.ActionAssociation,
    durations: dict[tuple[str, str], tuple[object, ast.ActionAssociation]],
) -> None:
    q = assoc.qualifier
    if q not in sfc.QUALIFIERS:
        ctx.error(
            "E134",
            assoc.span,
            f"unknown action qualifier '{q}' (expected N, R, S, L, D, P, P0, P1, SD, DS or SL)",
        )
        return
    if q in sfc.TIMED_QUALIFIERS and assoc.duration is None:
        ctx.error("E134", assoc.span, f"qualifier {q} needs a duration: {assoc.action}({q}, T#2s)")
        return
    if q not in sfc.TIMED_QUALIFIERS and assoc.duration is not None:
        ctx.error("E134", assoc.duration.span, f"qualifier {q} takes no duration (L, D, SD, DS and SL do)")
        return
    if assoc.duration is None:
        return
    dt = expressions.expr(ctx, assoc.duration)
    if dt is not ERROR and not is_kind(dt, "TIME"):
        ctx.error("E134", assoc.duration.span, f"the duration of {q} must be a TIME, got {typename(dt)}")
        return
    key = (assoc.action, q)
    written = value(assoc.duration)
    if written is NOCONST:
        written = _written(assoc.duration)
    if key in durations and durations[key][0] != written:
        first = durations[key][1]
        ctx.error(
            "E134",
            assoc.duration.span,
            f"action {assoc.action} has another {q} duration at line {first.span.line}: "
            "one action has one duration per qualifier",
        )
    durations.setdefault(key, (written, assoc))


def _written(e: ast.Expr) -> str:
    """A non-constant duration as compared between associations: the variable it names."""
    return e.name if isinstance(e, ast.Name) else f"<expression at {e.span.line}:{e.span.col}>"


def _bool_variable(info: PouInfo, name: str, writable: bool) -> bool:
    v = info.vars.get(name)
    if v is None or not is_kind(v.type, "BOOL"):
        return False
    return not writable or not (v.constant or v.section == "VAR_INPUT")


def _unused(ctx: Context, chart_: ast.Sfc, initial: ast.Step) -> None:
    """Warn of steps no sequence of transitions from the initial step can activate, and of actions
    no step names."""
    named = {assoc.action for s in chart_.steps for assoc in s.actions}
    for a in chart_.actions:
        if a.name not in named:
            ctx.warning("W011", a.span, f"action {a.name} is named by no step: it never runs")
    reached = {initial.name}
    grew = True
    while grew:
        grew = False
        for t in chart_.transitions:
            if set(t.sources) <= reached and not set(t.targets) <= reached:
                reached |= set(t.targets)
                grew = True
    for s in chart_.steps:
        if s.name not in reached:
            ctx.warning(
                "W010", s.span, f"step {s.name} cannot be reached from the initial step {initial.name}"
            )


def _no_writes(ctx: Context, pou: ast.Pou, chart_: ast.Sfc, bool_actions: list[str]) -> None:
    """The chart alone sets its steps' X and T and its actions' Q and A, and calls their blocks."""
    blocks = {s.name for s in chart_.steps} | {a.name for a in chart_.actions}
    blocks |= {sfc.control_name(n) for n in bool_actions}
    bodies = [pou.body, *(a.body for a in chart_.actions), *(t.body for t in chart_.transitions)]
    for body in bodies:
        for target, called in _targets(body):
            root = target
            while isinstance(root, ast.Member | ast.Index):
                root = root.base
            if not isinstance(root, ast.Name) or root.name not in blocks or root is target and not called:
                continue
            step = root.name in {s.name for s in chart_.steps}
            flags = " and ".join(sfc.FLAGS["SFC_STEP" if step else "SFC_ACTION"])
            ctx.error(
                "E136",
                target.span,
                f"{root.spelling} is {'a step' if step else 'an action'} of the chart, which alone "
                f"{'calls it' if called else 'sets its flags'}: a program reads its {flags} and writes none",
            )


def _targets(body: list[ast.Stmt]) -> Iterator[tuple[ast.Expr, bool]]:
    """What the statements write (target, False) and the blocks they call (callee, True)."""
    for s in body:
        if isinstance(s, ast.Assign):
            yield s.target, False
        elif isinstance(s, ast.CallStmt):
            yield s.call.callee, True
            yield from ((a.value, False) for a in s.call.args if a.output)
        elif isinstance(s, ast.If | ast.Case):
            for _, branch in s.branches:
                yield from _targets(branch)
            yield from _targets(s.orelse)
        elif isinstance(s, ast.For):
            yield s.var, False
            yield from _targets(s.body)
        elif isinstance(s, ast.While | ast.Repeat):
            yield from _targets(s.body)
