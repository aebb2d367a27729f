"""Declarations and types: TYPE, POU and variable declarations, the types they name, and initial values.

`named_type` resolves a type name on first use (so TYPEs may be declared in any order and a cycle
is reported once); `type_spec` turns a type as written into a `types.Type`; `section` declares one
VAR ... END_VAR block's variables into a scope, with their locations and folded initial values.
"""

from __future__ import annotations

import re
from dataclasses import replace
from typing import Any

from plc_runtime.lang import ast
from plc_runtime.lang.check import assignability, constants, expressions
from plc_runtime.lang.check.context import ERROR, Context
from plc_runtime.lang.diagnostics import Span
from plc_runtime.lang.extensions import beremiz
from plc_runtime.lang.functions import lookup
from plc_runtime.lang.model import STATUS_ROOTS, Location, PouInfo, Var
from plc_runtime.lang.types import (
    BOOL,
    ELEMENTARY,
    STRING,
    ArrayT,
    Elementary,
    EnumT,
    FbT,
    StringT,
    StructT,
    SubrangeT,
    Type,
    base_of,
    is_kind,
    library_param_type,
)

_LOCATION_HOLDS = {
    1: "BOOL",
    8: "SINT, USINT or BYTE",
    16: "INT, UINT or WORD",
    32: "DINT, UDINT, DWORD or REAL",
    64: "LINT, ULINT, LWORD or LREAL",
}


_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def identifier(ctx: Context, spelling: str, span: Span) -> None:
    """Refuse a declared name that is not an IEC 61131-3 identifier (6.1.2: letters, digits and
    single underscores): the generated Python keeps every such name as it is, and only those."""
    if not _IDENTIFIER.fullmatch(spelling):
        ctx.error("E101", span, f"'{spelling}' is not a name: use letters, digits and '_', not a digit first")
    elif "__" in spelling:
        ctx.error(
            "E101",
            span,
            f"'{spelling}' has two underscores in a row, which IEC 61131-3 does not allow in a name "
            f"(e.g. '{re.sub('_+', '_', spelling).strip('_') or 'x'}')",
        )


def top_level_name(ctx: Context, name: str, spelling: str, span: Span) -> None:
    """Refuse a top-level name (a global, a program's variable, a program instance) that the
    runtime's status tags start with: `_plc.STATE` would read the PLC's state, not the variable."""
    if name in STATUS_ROOTS:
        ctx.error(
            "E101",
            span,
            f"'{spelling}' is the runtime's name for its status tags (_PLC.STATE, _TASK.<task>.CYCLES, "
            "_DEV.<device>.OK); give the variable another name",
        )


def declare_type(ctx: Context, decl: ast.TypeDecl) -> None:
    identifier(ctx, decl.name, decl.span)
    if decl.name in ctx.type_decls or decl.name in ELEMENTARY:
        ctx.error("E003", decl.span, f"type '{decl.name}' is already declared")
        return
    ctx.type_decls[decl.name] = decl


def declare_pou(ctx: Context, pou: ast.Pou) -> None:
    identifier(ctx, pou.name, pou.span)
    if pou.name in ctx.pou_decls:
        first = ctx.pou_decls[pou.name].span
        ctx.error("E003", pou.span, f"'{pou.name}' is already declared (at {first.path}:{first.line})")
        return
    if pou.name in ctx.library or pou.name in ctx.type_decls or lookup(pou.name) is not None:
        ctx.error("E003", pou.span, f"'{pou.name}' is already the name of a standard type, function or block")
        return
    ctx.pou_decls[pou.name] = pou
    fb = FbT(pou.name) if pou.kind == "FUNCTION_BLOCK" else None
    ctx.project.pous[pou.name] = PouInfo(pou.name, pou.kind, {}, None, pou.body, pou.span, fb)


# ---- types ------------------------------------------------------------------------------------


def named_type(ctx: Context, name: str, span: Span) -> Type:
    if name in ELEMENTARY:
        return ELEMENTARY[name]
    if name in ("STRING", "WSTRING"):
        return STRING
    if name in ctx.project.types:
        return ctx.project.types[name]
    if name in ctx.type_decls:
        return _declared_type(ctx, name, span)
    info = ctx.project.pous.get(name)
    if info is not None and info.fb_type is not None:
        return info.fb_type
    if name in ctx.library:
        return library_fb(ctx, name)
    if info is not None:
        ctx.error("E006", span, f"'{name}' is a {info.kind}, not a type")
    elif name in ("WCHAR", "CHAR", "LDATE", "LTOD", "LDT"):
        ctx.error("E005", span, f"type {name} is not supported")
    elif (refusal := beremiz(name, name)) is not None:
        ctx.error("E005", span, refusal)
    else:
        ctx.error("E004", span, f"unknown type '{name}'")
    return ERROR


def _declared_type(ctx: Context, name: str, span: Span) -> Type:
    if name in ctx.resolving:
        ctx.error("E007", span, f"type '{name}' is defined in terms of itself")
        return ERROR
    ctx.resolving.add(name)
    decl = ctx.type_decls[name]
    t = type_spec(ctx, decl.type, name)
    ctx.resolving.discard(name)
    if decl.init is not None and t is not ERROR:
        t = _with_default(ctx, t, decl)
    ctx.project.types[name] = t
    return t


def _with_default(ctx: Context, t: Type, decl: ast.TypeDecl) -> Type:
    """A TYPE's initial value: an enumeration's or a subrange's default, or a structure's field
    defaults (`STRUCT ... END_STRUCT := (a := 1)`, over the fields' own); other types do not
    support one."""
    if not isinstance(t, EnumT | StructT | SubrangeT):
        ctx.error(
            "E008",
            decl.span,
            "an initial value in a TYPE declaration is supported for enumerations, subranges and "
            "structures only (give the variables of this type their own initial values)",
        )
        return t
    assert decl.init is not None
    value = init_value(ctx, decl.init, t, decl.span)
    if isinstance(t, SubrangeT) and isinstance(value, int):
        t = replace(t, default=value)
    elif isinstance(t, EnumT) and isinstance(value, int):
        t.default = value
    elif isinstance(t, StructT) and isinstance(value, dict):
        if not isinstance(decl.type, ast.StructType):  # `Here : Point := (...)`: Point keeps its own
            t = replace(t, name=decl.name, defaults=dict(t.defaults))
        t.defaults.update({k: v for k, v in value.items() if v is not None})
    return t


def library_fb(ctx: Context, name: str) -> FbT:
    cached = ctx.project.types.get(name)
    if isinstance(cached, FbT):
        return cached
    cls = ctx.library[name]

    def params(group: str) -> dict[str, Type]:
        return {p.name.upper(): library_param_type(p.type) or ERROR for p in getattr(cls, group, ())}

    fb = FbT(name, params("INPUTS"), params("OUTPUTS"), {}, cls)
    ctx.project.types[name] = fb
    return fb


def type_spec(ctx: Context, spec: ast.TypeSpec, name: str | None = None) -> Type:
    """The type a declaration writes; `name` is the TYPE being declared, if any."""
    if isinstance(spec, ast.NamedType):
        return named_type(ctx, spec.name, spec.span)
    return _SPECS[type(spec)](ctx, spec, name)


def _string_type(ctx: Context, spec: ast.StringType, name: str | None) -> Type:
    if spec.length is None:
        return STRING
    n = constants.integer(ctx, spec.length, "string length")
    return StringT("STRING", n) if n is not None and n > 0 else STRING


def _array_type(ctx: Context, spec: ast.ArrayType, name: str | None) -> Type:
    dims = []
    for lo_e, hi_e in spec.ranges:
        lo = constants.integer(ctx, lo_e, "array bound")
        hi = constants.integer(ctx, hi_e, "array bound")
        if lo is None or hi is None:
            return ERROR
        if lo > hi:
            ctx.error(
                "E012",
                lo_e.span,
                f"array bounds {lo}..{hi} are empty (the lower bound must not exceed the upper)",
            )
            return ERROR
        dims.append((lo, hi))
    element = type_spec(ctx, spec.element)
    if element is ERROR:
        return ERROR
    return ArrayT("ARRAY", tuple(dims), element)


def _subrange_type(ctx: Context, spec: ast.SubrangeType, name: str | None) -> Type:
    base = named_type(ctx, spec.base.name, spec.base.span)
    if not is_kind(base, "INT"):
        ctx.error("E012", spec.span, f"a subrange needs an integer base type, not {base}")
        return ERROR
    lo = constants.integer(ctx, spec.low, "subrange bound")
    hi = constants.integer(ctx, spec.high, "subrange bound")
    if lo is None or hi is None:
        return ERROR
    return SubrangeT(name or f"{base}({lo}..{hi})", base, lo, hi)


def _enum_type(ctx: Context, spec: ast.EnumType, name: str | None) -> Type:
    values: dict[str, int] = {}
    nxt = 0
    for value_name, expr in spec.values:
        if expr is not None:
            v = constants.integer(ctx, expr, "enumeration value")
            nxt = v if v is not None else nxt
        identifier(ctx, value_name, spec.span)
        if value_name in values:
            ctx.error("E003", spec.span, f"enumeration value '{value_name}' appears twice")
        values[value_name] = nxt
        nxt += 1
    enum = EnumT(name or "(" + ", ".join(values) + ")", values)
    for value_name in values:
        ctx.enum_values.setdefault(value_name, []).append(enum)
    return enum


def _struct_type(ctx: Context, spec: ast.StructType, name: str | None) -> Type:
    fields: dict[str, Type] = {}
    struct = StructT(name or "STRUCT", fields)
    for decl in spec.fields:
        identifier(ctx, decl.spelling, decl.span)
        if decl.name in fields:
            ctx.error("E003", decl.span, f"field '{decl.spelling}' is declared twice")
            continue
        ftype = type_spec(ctx, decl.type)
        fields[decl.name] = ftype
        if decl.init is not None and ftype is not ERROR:
            struct.defaults[decl.name] = init_value(ctx, decl.init, ftype, decl.span)
    return struct


_SPECS: dict[type, Any] = {
    ast.StringType: _string_type,
    ast.ArrayType: _array_type,
    ast.SubrangeType: _subrange_type,
    ast.EnumType: _enum_type,
    ast.StructType: _struct_type,
}

# ---- variables ------------------------------------------------------------------------------


def declare_vars(ctx: Context, pou: ast.Pou) -> None:
    """The POU's variables (and a FUNCTION's return value) into its PouInfo, and its block type."""
    info = ctx.project.pous[pou.name]
    ctx.pou = info
    ctx.scope = info.vars
    if pou.return_type is not None:
        info.return_type = type_spec(ctx, pou.return_type)
        info.vars[pou.name] = Var(pou.name, info.return_type, "RETURN", False, False, None, None, pou.span)
    for section_ in pou.sections:
        section(ctx, section_, info.vars, pou.kind)
    fb = info.fb_type
    if fb is None:
        return
    groups = {"VAR_INPUT": fb.inputs, "VAR_OUTPUT": fb.outputs, "VAR_IN_OUT": fb.inouts, "VAR": fb.locals}
    for v in info.vars.values():
        group = groups.get(v.section)
        if group is not None:
            group[v.name] = v.type
            if v.symbol is not None:
                fb.symbols[v.name] = v.symbol
    if _contains(ctx, fb, fb, set()):
        ctx.error("E007", pou.span, f"function block {pou.name} contains an instance of itself")


def _contains(ctx: Context, outer: FbT, target: FbT, seen: set[str]) -> bool:
    info = ctx.project.pous.get(outer.name)
    if info is None or outer.name in seen:
        return False
    seen.add(outer.name)
    for v in info.vars.values():
        t = v.type.element if isinstance(v.type, ArrayT) else v.type
        if isinstance(t, FbT) and (t is target or _contains(ctx, t, target, seen)):
            return True
    return False


def section(ctx: Context, section: ast.VarSection, into: dict[str, Var], pou_kind: str) -> None:
    kind = section.kind
    if pou_kind == "FUNCTION" and kind == "VAR_EXTERNAL":
        ctx.error("E005", section.span, "VAR_EXTERNAL in a FUNCTION is not supported (use a FUNCTION_BLOCK)")
        return
    if kind == "VAR_GLOBAL" and pou_kind != "CONFIGURATION":
        ctx.error(
            "E011",
            section.span,
            "VAR_GLOBAL belongs in a CONFIGURATION or RESOURCE; in a POU use VAR_EXTERNAL",
        )
        return
    for decl in section.decls:
        identifier(ctx, decl.spelling, decl.span)
        if pou_kind in ("PROGRAM", "CONFIGURATION"):
            top_level_name(ctx, decl.name, decl.spelling, decl.span)
        if decl.name in into:
            first = into[decl.name].span
            ctx.error(
                "E003",
                decl.span,
                f"'{decl.spelling}' is already declared in this "
                f"{pou_kind.lower().replace('_', ' ')} (first at line {first.line})",
            )
            continue
        into[decl.name] = _variable(ctx, section, decl, pou_kind)


def _variable(ctx: Context, section: ast.VarSection, decl: ast.VarDecl, pou_kind: str) -> Var:
    kind = section.kind
    t = type_spec(ctx, decl.type)
    if pou_kind == "FUNCTION" and isinstance(t, FbT):
        ctx.error(
            "E011",
            decl.span,
            f"function block instance '{decl.spelling}' cannot be declared in a FUNCTION "
            "(IEC 61131-3 forbids it; use a FUNCTION_BLOCK)",
        )
    location = _location(ctx, decl, decl.location, t, pou_kind) if decl.location else None
    init = None
    if decl.init is not None and t is not ERROR:
        if kind == "VAR_EXTERNAL":
            ctx.error("E011", decl.span, "a VAR_EXTERNAL takes its initial value from its VAR_GLOBAL")
        else:
            init = init_value(ctx, decl.init, t, decl.span)
    elif section.constant and kind != "VAR_EXTERNAL":
        ctx.error("E010", decl.span, f"constant '{decl.spelling}' needs an initial value")
    return Var(decl.name, t, kind, section.constant, section.retain, location, init, decl.span, decl.symbol)


def _location(ctx: Context, decl: ast.VarDecl, text: str, t: Type, pou_kind: str) -> Location | None:
    loc = Location.parse(text)
    if pou_kind in ("FUNCTION_BLOCK", "FUNCTION") and not loc.partial:
        ctx.error(
            "E011",
            decl.span,
            f"located variables (AT {text}) are not allowed in a "
            f"{pou_kind.replace('_', ' ')}; declare them in the PROGRAM or as VAR_GLOBAL",
        )
        return None
    if loc.size == "*":
        return loc
    bits = loc.bits
    base = base_of(t)
    ok = bits == 1 and base is BOOL
    ok = ok or (isinstance(base, Elementary) and base.kind in ("INT", "BIT", "REAL") and base.bits == bits)
    if t is not ERROR and not ok:
        ctx.error(
            "E014", decl.span, f"{loc} is a {bits}-bit location: it holds {_LOCATION_HOLDS[bits]}, not {t}"
        )
    if loc.partial:
        return loc
    if loc.size == "X" and not loc.complete:
        ctx.error("E015", decl.span, f"bit address {text} needs a byte and a bit number, e.g. %IX0.3")
    elif not loc.bit_in_range:
        ctx.error("E015", decl.span, f"bit number {loc.indices[1]} in {text} is out of range 0..7")
    return loc


def init_value(ctx: Context, init: ast.Initializer, t: Type, span: Span) -> Any:
    """The constant-folded initial value: a flat list for an array, a dict for a structure."""
    if isinstance(init, ast.ArrayInit):
        return _array_init(ctx, init, t)
    if isinstance(init, ast.StructInit):
        return _struct_init(ctx, init, t)
    bit = init.value if isinstance(init, ast.Literal) and type(init.value) is int else None
    if bit in (0, 1) and is_kind(t, "BOOL"):  # IEC 61131-3: 0 and 1 are Boolean literals
        return bool(bit)
    vt = expressions.expr(ctx, init)
    assignability.check(ctx, t, init, vt, init.span, "initialise")
    value = constants.value(init)
    if value is constants.NOCONST:
        ctx.error("E009", init.span, "an initial value must be a constant expression")
        return None
    if is_kind(t, "REAL"):
        return float(value)
    return value


def _array_init(ctx: Context, init: ast.ArrayInit, t: Type) -> list[Any] | None:
    if not isinstance(t, ArrayT):
        ctx.error("E008", init.span, f"an array initial value '[...]' cannot initialise a {t}")
        return None
    assert t.element is not None
    size = 1
    for lo, hi in t.dims:
        size *= hi - lo + 1
    values: list[Any] = []
    for count, item in init.items:
        value = init_value(ctx, item, t.element, init.span) if item is not None else None
        values.extend([value] * count)
    if len(values) > size:
        ctx.error(
            "E008", init.span, f"too many initial values: {len(values)} for an array of {size} elements"
        )
        values = values[:size]
    return values + [None] * (size - len(values))


def _struct_init(ctx: Context, init: ast.StructInit, t: Type) -> dict[str, Any] | None:
    if not isinstance(t, StructT):
        ctx.error("E008", init.span, f"a structure initial value '(...)' cannot initialise a {t}")
        return None
    result = {}
    for name, item, fspan in init.fields:
        if name not in t.fields:
            ctx.error("E019", fspan, f"structure {t} has no field '{name}'")
            continue
        result[name] = init_value(ctx, item, t.fields[name], fspan)
    return result
