"""Semantic check: names, types, assignability, call parameters. Collects every error it finds.

The check runs in passes over all units together (a project may span files): nesting limits, then
every TYPE and POU name, the types, each POU's variables, each chart (check/sfc.py), each body,
the configurations. It
annotates the tree in place (`ty` on expressions, `ref` on names and calls: check/resolved.py) and
builds the `CheckedProject` model; code generation runs only when it reported nothing. Each
diagnostic carries a code (E001...), documented in docs/st-language.md.

`type_of` types one more expression in the scope of a POU of a checked project (views.flow).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial

from plc_runtime.lang import ast
from plc_runtime.lang.check import configuration, declarations, expressions, sfc, statements
from plc_runtime.lang.check.context import ERROR, Context
from plc_runtime.lang.diagnostics import Diagnostics
from plc_runtime.lang.model import CheckedProject, Var
from plc_runtime.lang.nesting import too_deep
from plc_runtime.lang.parser import parse_expression
from plc_runtime.lang.types import ArrayT, EnumT, StructT, Type

__all__ = ["ERROR", "check", "type_of"]


def check(units: list[ast.Unit], library: Mapping[str, type], diags: Diagnostics) -> CheckedProject:
    """Check all units together and return the model."""
    ctx = Context.new(library, diags)
    for unit in units:
        _limit_nesting(ctx, unit)
    for unit in units:
        for decl in unit.types:
            declarations.declare_type(ctx, decl)
        for pou in unit.pous:
            declarations.declare_pou(ctx, pou)
    for name, decl in ctx.type_decls.items():
        declarations.named_type(ctx, name, decl.span)
    for pou in ctx.pou_decls.values():
        ctx.guard(pou.span, partial(declarations.declare_vars, ctx, pou))
    for name, pou in ctx.pou_decls.items():
        if pou.sfc is not None:
            ctx.guard(pou.span, partial(sfc.chart, ctx, pou, ctx.project.pous[name]))
    for name, pou in ctx.pou_decls.items():
        ctx.guard(pou.span, partial(statements.body, ctx, ctx.project.pous[name]))
    for unit in units:
        for conf in unit.configurations:
            ctx.guard(conf.span, partial(configuration.configuration, ctx, conf))
    return ctx.project


def _limit_nesting(ctx: Context, unit: ast.Unit) -> None:
    """Refuse what nests past lang/nesting.py's limits before any recursive pass walks it: a body
    too deep is checked as empty, a declaration too deep is left out."""
    for pou in unit.pous:
        found = too_deep(pou.body)
        if found:
            ctx.error("E013", *found)
            pou.body = []
    unit.pous = [p for p in unit.pous if _shallow(ctx, (p.return_type, p.sections))]
    unit.types = [t for t in unit.types if _shallow(ctx, t)]
    unit.configurations = [c for c in unit.configurations if _shallow(ctx, c)]


def _shallow(ctx: Context, node: object) -> bool:
    found = too_deep(node)
    if found:
        ctx.error("E013", *found)
    return not found


def type_of(
    project: CheckedProject, pou: str, expr: ast.Expr | str, library: Mapping[str, type] | None = None
) -> Type:
    """The type of one expression (a node, or ST text) in the scope of POU `pou` of a checked
    project; a node is annotated for `codegen.expression`. ERROR when the expression has a mistake."""
    info = project.pous[pou.upper()]
    ctx = Context.new(library or {}, Diagnostics())
    if isinstance(expr, str):
        expr = parse_expression(expr, f"<{info.name}>", ctx.diags)
        if ctx.diags:
            return ERROR
    ctx.project, ctx.pou, ctx.scope = project, info, info.vars
    for t in _types(project):
        if isinstance(t, EnumT):
            for value_name in t.values:
                known = ctx.enum_values.setdefault(value_name, [])
                if not any(e is t for e in known):
                    known.append(t)
    t = expressions.expr(ctx, expr)
    return ERROR if ctx.diags else t


def _types(project: CheckedProject) -> list[Type]:
    """Every type the project declares or its variables use (an enumeration may be anonymous)."""
    found: list[Type] = list(project.types.values())
    variables: list[Var] = [v for p in project.pous.values() for v in p.vars.values()]
    variables += [v for c in project.configurations.values() for v in c.globals.values()]
    pending = [v.type for v in variables]
    while pending:
        t = pending.pop()
        found.append(t)
        if isinstance(t, ArrayT) and t.element is not None:
            pending.append(t.element)
        elif isinstance(t, StructT):
            pending.extend(t.fields.values())
    return found
