"""The AST written back as Structured Text, for PLCopen XML export and import to `.st`.

Every binary and unary operation is parenthesised, so the text reads back to the same tree
whatever the precedence; names keep their spelling, literals their type.
"""

from __future__ import annotations

from plc_runtime.lang import ast, il
from plc_runtime.lang.values import format_date, format_time

INDENT = "    "


def expr(e: ast.Expr) -> str:
    if isinstance(e, ast.Literal):
        return literal(e)
    if isinstance(e, ast.Name):
        return e.spelling
    if isinstance(e, ast.Member):
        return f"{expr(e.base)}.{e.name}"
    if isinstance(e, ast.Index):
        return f"{expr(e.base)}[{', '.join(expr(i) for i in e.indices)}]"
    if isinstance(e, ast.Unary):
        return f"{e.op} ({expr(e.operand)})" if e.op == "NOT" else f"{e.op}({expr(e.operand)})"
    if isinstance(e, ast.Binary):
        return f"({expr(e.left)} {e.op} {expr(e.right)})"
    if isinstance(e, ast.Call):
        return f"{expr(e.callee)}({', '.join(arg(a) for a in e.args)})"
    if isinstance(e, ast.EnumValue):
        return f"{e.type_name}#{e.name}"
    raise TypeError(f"no ST text for {type(e).__name__}")


def arg(a: ast.Arg) -> str:
    if a.name is None:
        return expr(a.value)
    return f"{a.name} {'=>' if a.output else ':='} {expr(a.value)}"


def literal(e: ast.Literal) -> str:
    v, t = e.value, e.type_name
    if t in ("TIME", "LTIME"):
        return ("LTIME#" + format_time(int(v))[2:]) if t == "LTIME" else format_time(int(v))
    if t in ("DATE", "TOD", "DT"):
        return format_date(t, int(v))
    if isinstance(v, bool):
        text = "TRUE" if v else "FALSE"
    elif isinstance(v, str):
        text = "'" + v.replace("$", "$$").replace("'", "$'").replace("\n", "$N").replace("\t", "$T") + "'"
    else:
        text = repr(v)
    return f"{t}#{text}" if t and t != "BOOL" else text


def statements(body: list[ast.Stmt], depth: int = 0) -> list[str]:
    lines: list[str] = []
    for s in body:
        lines.extend(statement(s, depth))
    return lines


def statement(s: ast.Stmt, depth: int) -> list[str]:
    pad = INDENT * depth
    if isinstance(s, ast.Assign):
        return [f"{pad}{expr(s.target)} := {expr(s.value)};"]
    if isinstance(s, ast.CallStmt):
        return [f"{pad}{expr(s.call)};"]
    if isinstance(s, ast.If):
        lines = []
        for k, (cond, body) in enumerate(s.branches):
            lines.append(f"{pad}{'IF' if k == 0 else 'ELSIF'} {expr(cond)} THEN")
            lines += statements(body, depth + 1)
        if s.orelse:
            lines += [f"{pad}ELSE", *statements(s.orelse, depth + 1)]
        return [*lines, f"{pad}END_IF;"]
    if isinstance(s, ast.Case):
        lines = [f"{pad}CASE {expr(s.selector)} OF"]
        for labels, body in s.branches:
            text = ", ".join(expr(lb.low) + (f"..{expr(lb.high)}" if lb.high else "") for lb in labels)
            lines += [f"{pad}{INDENT}{text}:", *statements(body, depth + 2)]
        if s.orelse:
            lines += [f"{pad}ELSE", *statements(s.orelse, depth + 2)]
        return [*lines, f"{pad}END_CASE;"]
    if isinstance(s, ast.For):
        step = f" BY {expr(s.step)}" if s.step else ""
        head = f"{pad}FOR {s.var.spelling} := {expr(s.start)} TO {expr(s.stop)}{step} DO"
        return [head, *statements(s.body, depth + 1), f"{pad}END_FOR;"]
    if isinstance(s, ast.While):
        return [f"{pad}WHILE {expr(s.cond)} DO", *statements(s.body, depth + 1), f"{pad}END_WHILE;"]
    if isinstance(s, ast.Repeat):
        return [
            f"{pad}REPEAT",
            *statements(s.body, depth + 1),
            f"{pad}UNTIL {expr(s.cond)}",
            f"{pad}END_REPEAT;",
        ]
    if isinstance(s, ast.Exit | ast.Continue | ast.Return):
        return [f"{pad}{type(s).__name__.upper()};"]
    return [f"{pad};"]


def chart(sfc: ast.Sfc) -> list[str]:
    """A chart in the textual form the parser reads (IEC 61131-3 annex B): steps, transitions,
    actions, in that order."""
    lines = []
    for step in sfc.steps:
        assocs = []
        for assoc in step.actions:
            extra = [expr(assoc.duration)] if assoc.duration is not None else []
            extra += [assoc.indicator] if assoc.indicator is not None else []
            assocs.append(f"{assoc.action}({', '.join([assoc.qualifier, *extra])});")
        lines.append(f"{'INITIAL_STEP' if step.initial else 'STEP'} {step.name}: {' '.join(assocs)} END_STEP")
    for t in sfc.transitions:
        head = "TRANSITION" + (f" {t.name}" if t.name else "")
        head += f" (PRIORITY := {t.priority})" if t.priority is not None else ""
        steps = [names[0] if len(names) == 1 else f"({', '.join(names)})" for names in (t.sources, t.targets)]
        head += f" FROM {steps[0]} TO {steps[1]}"
        if t.condition is not None:
            lines.append(f"{head} := {expr(t.condition)}; END_TRANSITION")
        else:
            lines += [f"{head} :", *statements(t.body, 1), "END_TRANSITION"]
    for a in sfc.actions:
        lines += [f"ACTION {a.name}:", *statements(a.body, 1), "END_ACTION"]
    return lines


def type_spec(spec: ast.TypeSpec) -> str:
    if isinstance(spec, ast.NamedType):
        return spec.name
    if isinstance(spec, ast.StringType):
        return spec.name + (f"[{expr(spec.length)}]" if spec.length is not None else "")
    if isinstance(spec, ast.ArrayType):
        ranges = ", ".join(f"{expr(lo)}..{expr(hi)}" for lo, hi in spec.ranges)
        return f"ARRAY[{ranges}] OF {type_spec(spec.element)}"
    if isinstance(spec, ast.SubrangeType):
        return f"{spec.base.name} ({expr(spec.low)}..{expr(spec.high)})"
    if isinstance(spec, ast.EnumType):
        return "(" + ", ".join(n + (f" := {expr(v)}" if v is not None else "") for n, v in spec.values) + ")"
    fields = " ".join(declaration(d) for d in spec.fields)
    return f"STRUCT {fields} END_STRUCT"


def initializer(init: ast.Initializer) -> str:
    if isinstance(init, ast.ArrayInit):
        items = (
            initializer(v) if n == 1 and v is not None else f"{n}({'' if v is None else initializer(v)})"
            for n, v in init.items
        )
        return "[" + ", ".join(items) + "]"
    if isinstance(init, ast.StructInit):
        return "(" + ", ".join(f"{name} := {initializer(v)}" for name, v, _ in init.fields) + ")"
    return expr(init)


def declaration(d: ast.VarDecl) -> str:
    at = f" AT {d.location}" if d.location else ""
    init = f" := {initializer(d.init)}" if d.init is not None else ""
    return f"{d.spelling}{at} : {type_spec(d.type)}{init};"


def sections(secs: list[ast.VarSection], depth: int = 0) -> list[str]:
    pad = INDENT * depth
    lines = []
    for s in secs:
        qualifiers = "".join(q for q, on in ((" RETAIN", s.retain), (" CONSTANT", s.constant)) if on)
        lines += [f"{pad}{s.kind}{qualifiers}", *(f"{pad}{INDENT}{declaration(d)}" for d in s.decls)]
        lines.append(f"{pad}END_VAR")
    return lines


def unit(u: ast.Unit) -> str:
    """A whole file: types, POUs and configurations, in that order."""
    lines: list[str] = []
    if u.types:
        lines.append("TYPE")
        lines += [
            f"{INDENT}{t.name} : {type_spec(t.type)}" + (f" := {initializer(t.init)};" if t.init else ";")
            for t in u.types
        ]
        lines += ["END_TYPE", ""]
    for pou in u.pous:
        result = f" : {type_spec(pou.return_type)}" if pou.return_type is not None else ""
        if isinstance(pou, il.IlPou):  # written back as IL, which a .st file may hold
            lines += [f"{pou.kind} {pou.name}{result}", *sections(il.user_sections(pou)), pou.il.strip("\n")]
        else:
            body = chart(pou.sfc) if pou.sfc is not None else statements(pou.body, 0)
            lines += [f"{pou.kind} {pou.name}{result}", *sections(pou.sections), *body]
        lines += [f"END_{pou.kind}", ""]
    for conf in u.configurations:
        lines += [f"CONFIGURATION {conf.name}", *sections(conf.globals, 1)]
        for res in conf.resources:
            lines += [
                f"{INDENT}RESOURCE {res.name or 'RES0'} ON {res.on or 'PLC'}",
                *sections(res.globals, 2),
            ]
            for task in res.tasks:
                props: list[str] = [
                    f"{k} := {expr(v)}"
                    for k, v in (("INTERVAL", task.interval), ("PRIORITY", task.priority))
                    if v
                ]
                lines.append(f"{INDENT * 2}TASK {task.name} ({', '.join(props)});")
            for inst in res.programs:
                runs = f" WITH {inst.task}" if inst.task else ""
                lines.append(f"{INDENT * 2}PROGRAM {inst.name}{runs} : {inst.type_name};")
            lines.append(f"{INDENT}END_RESOURCE")
        lines += ["END_CONFIGURATION", ""]
    return "\n".join(lines)
