"""Calls: function block instances invoked as statements, user FUNCTIONs and standard functions.

A call is resolved to an `FbCall`, a `FunctionCall` or a `StdCall` (check/resolved.py) stored on the
node, with the arguments in the order of the formal parameters, so codegen never matches them again.
"""

from __future__ import annotations

from plc_runtime.lang import ast
from plc_runtime.lang.check import assignability, expressions
from plc_runtime.lang.check.context import ERROR, Context, describe
from plc_runtime.lang.check.resolved import FbCall, FunctionCall, OperatorCall, StdCall
from plc_runtime.lang.extensions import beremiz
from plc_runtime.lang.functions import OPERATORS, OperatorFunc, StdFunc, lookup
from plc_runtime.lang.model import PouInfo, Var
from plc_runtime.lang.types import BOOL, FbT, Type, is_kind, widens


def statement(ctx: Context, call: ast.Call) -> None:
    """A call as a statement: an FB instance (formal arguments only) or a function."""
    callee = call.callee
    if (
        isinstance(callee, ast.Name)
        and callee.name not in ctx.scope
        and not is_function_name(ctx, callee)
        and callee.name not in ctx.project.pous
        and callee.name not in ctx.enum_values
    ):
        ctx.error(
            "E002",
            call.span,
            f"'{callee.spelling}' is neither a declared function block instance nor a function",
        )
        _arguments(ctx, call)
        return
    if is_function_name(ctx, callee):
        expressions.expr(ctx, call)
        return
    callee_type = expressions.expr(ctx, callee)
    if callee_type is ERROR:
        _arguments(ctx, call)
        return
    if not isinstance(callee_type, FbT):
        ctx.error(
            "E037",
            call.span,
            f"'{describe(call.callee)}' is of type {callee_type}, not a function block "
            "instance or function; it cannot be called",
        )
        return
    call.ref = FbCall(callee_type)
    _fb_arguments(ctx, call, callee_type)


def _arguments(ctx: Context, call: ast.Call) -> None:
    """Check the arguments of a call that could not be resolved, for their own mistakes."""
    for arg in call.args:
        expressions.expr(ctx, arg.value)


def _fb_arguments(ctx: Context, call: ast.Call, fb: FbT) -> None:
    params = ", ".join([*fb.inputs, *fb.inouts, *fb.outputs])
    given: set[str] = set()
    for arg in call.args:
        if arg.name is None:
            ctx.error(
                "E038",
                arg.span,
                f"call of {fb.name} instance needs formal parameters (NAME := value or "
                f"NAME => variable); its parameters: {params}",
            )
            expressions.expr(ctx, arg.value)
            continue
        if arg.name in given:
            ctx.error("E039", arg.span, f"parameter '{arg.name}' is given twice")
        given.add(arg.name)
        if arg.output:
            _fb_output(ctx, arg, arg.name, fb, params)
        else:
            _fb_input(ctx, arg, arg.name, fb, params)


def _fb_output(ctx: Context, arg: ast.Arg, name: str, fb: FbT, params: str) -> None:
    if name not in fb.outputs:
        hint = " (it is an input: use ':=')" if name in fb.inputs else ""
        ctx.error("E040", arg.span, f"{fb.name} has no output '{name}'{hint}; its parameters: {params}")
        expressions.expr(ctx, arg.value)
        return
    tt = assignability.target(ctx, arg.value, "write output to")
    if tt is not ERROR and not widens(fb.outputs[name], tt):
        ctx.error(
            "E041", arg.value.span, f"output {name} is {fb.outputs[name]}, which cannot be stored in {tt}"
        )


def _fb_input(ctx: Context, arg: ast.Arg, name: str, fb: FbT, params: str) -> None:
    ptype = fb.inputs.get(name) or fb.inouts.get(name)
    if ptype is None:
        hint = " (it is an output: use '=>')" if name in fb.outputs else ""
        ctx.error("E040", arg.span, f"{fb.name} has no input '{name}'{hint}; its parameters: {params}")
        expressions.expr(ctx, arg.value)
        return
    if name in fb.inouts:
        assignability.target(ctx, arg.value, "pass as VAR_IN_OUT")
    vt = expressions.expr(ctx, arg.value)
    assignability.check(ctx, ptype, arg.value, vt, arg.value.span, "pass", f" as {name} of {fb.name}")


def is_function_name(ctx: Context, callee: ast.Expr) -> bool:
    if not isinstance(callee, ast.Name):
        return False
    if callee.name in ctx.scope and ctx.scope[callee.name].section != "RETURN":
        return False
    info = ctx.project.pous.get(callee.name)
    if info is not None:
        return info.kind == "FUNCTION"
    return callee.name in OPERATORS or lookup(callee.name) is not None


def visit_call(ctx: Context, call: ast.Call) -> Type:
    """A call inside an expression: a user FUNCTION or a standard function."""
    callee = call.callee
    if (
        isinstance(callee, ast.Name)
        and callee.name not in ctx.scope
        and not is_function_name(ctx, callee)
        and callee.name not in ctx.project.pous
    ):
        refusal = beremiz(callee.name, callee.spelling)
        if refusal is not None:
            ctx.error("E005", call.span, refusal)
        else:
            ctx.error("E002", call.span, f"unknown function '{callee.spelling}'")
        _arguments(ctx, call)
        return ERROR
    if not isinstance(callee, ast.Name) or not is_function_name(ctx, callee):
        t = expressions.expr(ctx, callee)
        if isinstance(t, FbT):
            ctx.error(
                "E037",
                call.span,
                f"function block instance '{describe(callee)}' cannot be called "
                "inside an expression; call it as a statement, then read its outputs "
                f"({describe(callee)}.Q)",
            )
        elif t is not ERROR:
            ctx.error("E037", call.span, f"'{describe(callee)}' is not a function")
        _arguments(ctx, call)
        return ERROR
    info = ctx.project.pous.get(callee.name)
    if info is not None and info.kind == "FUNCTION":
        return _user_call(ctx, call, info)
    op = OPERATORS.get(callee.name)
    if op is not None:
        return _operator_call(ctx, call, op)
    fn = lookup(callee.name)
    assert fn is not None
    return _std_call(ctx, call, callee.name, fn)


def _bind(
    ctx: Context, call: ast.Call, name: str, params: list[str], extensible: bool, args: list[ast.Arg]
) -> list[ast.Expr | None] | None:
    """Order the (input) arguments as the formal parameters; None after reporting a mismatch."""
    if any(a.output for a in args):
        ctx.error("E040", call.span, f"function {name} has no outputs ('=>' is for function blocks)")
        return None
    if all(a.name is None for a in args):
        if len(args) != len(params) and not (extensible and len(args) >= len(params)):
            more = " or more" if extensible else ""
            ctx.error(
                "E042",
                call.span,
                f"{name} expects {len(params)}{more} argument"
                f"{'s' if len(params) != 1 else ''}, got {len(args)}",
            )
            return None
        return [a.value for a in args]
    if any(a.name is None for a in args):
        ctx.error("E043", call.span, f"call of {name} mixes formal (NAME := value) and positional arguments")
        return None
    if extensible:  # formal inputs past the last declared one: IN3, IN4, ... in order
        given = {a.name for a in args}
        n = int(params[-1][2:]) + 1
        while f"IN{n}" in given:
            params = [*params, f"IN{n}"]
            n += 1
    values: dict[str, ast.Expr] = {}
    for a in args:
        if a.name in values:
            ctx.error("E039", a.span, f"parameter '{a.name}' is given twice")
            return None
        if a.name not in params:
            ctx.error(
                "E040", a.span, f"{name} has no parameter '{a.name}'; its parameters: {', '.join(params)}"
            )
            return None
        values[a.name] = a.value
    missing = [p for p in params if p not in values]
    if missing and not ctx.project.pous.get(name):
        ctx.error(
            "E042",
            call.span,
            f"{name} is missing argument{'s' if len(missing) > 1 else ''} {', '.join(missing)}",
        )
        return None
    return [values.get(p) for p in params]


def _user_call(ctx: Context, call: ast.Call, info: PouInfo) -> Type:
    if info is ctx.pou:
        ctx.error("E007", call.span, f"FUNCTION {info.name} calls itself; IEC 61131-3 forbids recursion")
    inputs = [v for v in info.vars.values() if v.section in ("VAR_INPUT", "VAR_IN_OUT")]
    outputs = _function_outputs(ctx, call, info)
    ordered = _bind(
        ctx, call, info.name, [v.name for v in inputs], False, [a for a in call.args if not a.output]
    )
    for a in call.args:
        if not a.output:
            expressions.expr(ctx, a.value)
    if ordered is None:
        return ERROR
    for var, value in zip(inputs, ordered, strict=True):
        if value is None:
            continue
        if var.section == "VAR_IN_OUT":
            assignability.target(ctx, value, "pass as VAR_IN_OUT")
        assignability.check(
            ctx, var.type, value, value.ty, value.span, "pass", f" as {var.name} of {info.name}"
        )
    binds_back = outputs or any(
        v.section == "VAR_IN_OUT" and e is not None for v, e in zip(inputs, ordered, strict=True)
    )
    if binds_back and call is not ctx.statement_call:
        ctx.error(
            "E044",
            call.span,
            f"a call of {info.name} with outputs or VAR_IN_OUT must be a statement of its own "
            "or the whole right-hand side of an assignment",
        )
    call.ref = FunctionCall(info, ordered, outputs)
    return info.return_type or ERROR


def _function_outputs(ctx: Context, call: ast.Call, info: PouInfo) -> list[tuple[Var, ast.Expr]]:
    """The `name => target` arguments of a user function call, each checked as a target."""
    declared = {v.name: v for v in info.vars.values() if v.section == "VAR_OUTPUT"}
    outputs: list[tuple[Var, ast.Expr]] = []
    for a in call.args:
        if not a.output:
            continue
        var = declared.get(a.name or "")
        if var is None:
            ctx.error("E040", a.span, f"{info.name} has no output '{a.name}'")
            continue
        tt = assignability.target(ctx, a.value, "write output to")
        if tt is not ERROR and not widens(var.type, tt):
            ctx.error(
                "E041", a.value.span, f"output {var.name} is {var.type}, which cannot be stored in {tt}"
            )
        outputs.append((var, a.value))
    return outputs


def _std_call(ctx: Context, call: ast.Call, name: str, fn: StdFunc) -> Type:
    _arguments(ctx, call)
    bound = _bind(ctx, call, name, list(fn.params), fn.extensible, call.args)
    if bound is None:
        return ERROR
    ordered = [e for e in bound if e is not None]  # positional, or every parameter named
    types = [e.ty for e in ordered]
    if any(t is ERROR for t in types):
        return ERROR
    resolved = fn.resolve(types)
    if isinstance(resolved, str):
        ctx.error("E045", call.span, f"{name} {resolved}")
        return ERROR
    result, param_types = resolved
    lenient = fn.lenient(types)
    if lenient is not None:
        ctx.warning(lenient[0], call.span, f"{name} {lenient[1]}")
    for e, pt in zip(ordered, param_types, strict=True):
        if not assignability.check(ctx, pt, e, e.ty, e.span, "pass", f" to {name}"):
            return ERROR
    call.ref = StdCall(fn, ordered, list(param_types))
    return result


def _operator_call(ctx: Context, call: ast.Call, op: OperatorFunc) -> Type:
    """`ADD(a, b, c)` is checked as `(a + b) + c`, `NOT(a)` as `NOT a`, over the argument nodes
    checked once each; a typed time function first requires its inputs' kinds."""
    _arguments(ctx, call)
    bound = _bind(ctx, call, op.name, list(op.params), op.extensible, call.args)
    if bound is None or any(e is None or e.ty is ERROR for e in bound):
        return ERROR
    ordered = [e for e in bound if e is not None]
    for e, param, kinds in zip(ordered, op.params, op.kinds, strict=False):
        if not is_kind(e.ty, *kinds):
            ctx.error("E045", e.span, f"{op.name} needs {' or '.join(kinds)} as {param}, got {e.ty}")
            return ERROR
    node: ast.Expr
    if op.op == "NOT":
        node = ast.Unary(call.span, "NOT", ordered[0])
        node.ty = expressions.unary(ctx, node, ordered[0].ty)
    elif op.op in expressions.COMPARISONS:  # GT(a, b, c): a > b AND b > c
        pairs: list[ast.Expr] = []
        for left, right in zip(ordered, ordered[1:], strict=False):
            pair = ast.Binary(call.span, op.op, left, right)
            pair.ty = expressions.binary(ctx, pair, left.ty, right.ty)
            if pair.ty is ERROR:
                return ERROR
            pairs.append(pair)
        node = pairs[0]
        for later in pairs[1:]:
            node = ast.Binary(call.span, "AND", node, later)
            node.ty = BOOL
    else:
        node = ordered[0]
        for right in ordered[1:]:
            left, node = node, ast.Binary(call.span, op.op, node, right)
            node.ty = expressions.binary(ctx, node, left.ty, right.ty)
            if node.ty is ERROR:
                return ERROR
    call.ref = OperatorCall(node)
    return node.ty
