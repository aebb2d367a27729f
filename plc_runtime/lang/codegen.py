"""Python code generation from a checked project.

Each PROGRAM and FUNCTION_BLOCK becomes a class `fb_<NAME>` following the library protocol
(`Cls(clock, globals)`, set inputs, call, read outputs); each FUNCTION a function `fn_<NAME>`; each
structure a class `st_<NAME>`. Generated names are lower-case-prefixed and user names upper-case,
so they never collide. Inside a body, the POU's own variables are Python locals, loaded at entry and
stored back on exit (also on a fault). Integer results are wrapped only where the value is used by
something other than `+ - *` (modular arithmetic makes deferred wrapping exact); REAL values are
rounded to binary32 on every store through a one-element float array.
"""

from __future__ import annotations

from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from plc_runtime.lang import ast
from plc_runtime.lang.check.resolved import EnumMember, FbCall, FunctionCall, OperatorCall, StdCall
from plc_runtime.lang.diagnostics import Span
from plc_runtime.lang.functions import coerce, is_simple, wrap
from plc_runtime.lang.model import CheckedProject, PouInfo, Var
from plc_runtime.lang.types import (
    ANY_INT,
    ANY_REAL,
    BOOL,
    REAL,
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
)
from plc_runtime.lang.values import DAY_US, to_real


def class_name(pou: str) -> str:
    return f"fb_{pou}"


def globals_name(configuration: str) -> str:
    return f"gl_{configuration}"


def externals_name(program: str) -> str:
    """Globals for a PROGRAM run on its own: one per VAR_EXTERNAL it (or a block it uses) declares."""
    return f"gx_{program}"


def function_name(pou: str) -> str:
    return f"fn_{pou}"


def library_name(block: str) -> str:
    return f"lib_{block}"


def _int_types(t: Type) -> bool:
    t = base_of(t)
    return isinstance(t, Elementary) and t.kind in ("INT", "BIT") and t is not ANY_INT


def scalar_default(t: Type) -> Any:
    """The IEC initial value of a scalar type without an explicit one."""
    if isinstance(t, SubrangeT):
        return t.low if t.default is None else t.default
    if isinstance(t, EnumT):
        return t.default if t.default is not None else next(iter(t.values.values()))
    if isinstance(t, StringT):
        return ""
    if is_kind(t, "BOOL"):
        return False
    if is_kind(t, "REAL"):
        return 0.0
    return 0


@dataclass
class _Loop:
    before_continue: list[str] = field(default_factory=list)


class _Emitter:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.depth = 0

    def line(self, text: str) -> None:
        self.lines.append("    " * self.depth + text)

    @contextmanager
    def block(self, head: str):
        self.line(head)
        self.depth += 1
        mark = len(self.lines)
        yield
        if len(self.lines) == mark:
            self.line("pass")
        self.depth -= 1


def generate(project: CheckedProject) -> tuple[str, list[tuple[int, Span]]]:
    """The Python source of a whole project, and where each statement's code begins in it (line,
    statement), so that an error of Python's compile() can be told at the statement; the code runs
    in a namespace holding `runtime.NAMESPACE`, the watchdog as `_wd` and each library block as
    `lib_<NAME>` (see `compiler.build`)."""
    gen = _Generator(project)
    return gen.module(), gen.starts


def expression(project: CheckedProject, pou: PouInfo, expr: ast.Expr) -> str:
    """The Python source of one checked expression of `pou`, reading its variables on `self`:
    for a view that evaluates operands between scans (views.flow) with the scan's own semantics."""
    gen = _Generator(project)
    gen.pou = pou
    return gen.value(expr)


class _Generator:
    def __init__(self, project: CheckedProject) -> None:
        self.project = project
        self.out = _Emitter()
        self.structs: dict[int, tuple[str, StructT]] = {}
        self.temp = 0
        self.pou: PouInfo | None = None
        self.locals: set[str] = set()
        self.loops: list[_Loop] = []
        self.real_store = "_to_real"
        self.starts: list[tuple[int, Span]] = []  # (line of the module, statement) once generated
        self._marks: list[tuple[int, Span]] = []  # (index in the body's lines, statement)

    @property
    def current(self) -> PouInfo:
        """The POU whose code is being generated."""
        assert self.pou is not None
        return self.pou

    # ---- module -------------------------------------------------------------------------------

    def module(self) -> str:
        body = _Emitter()
        self.out = body
        for info in self.project.pous.values():
            if info.kind == "FUNCTION":
                self.function(info)
            else:
                self.pou_class(info)
            externals = list(self.project.standalone_globals(info.name).values())
            if externals and info.kind == "PROGRAM":
                self.globals_class(externals_name(info.name), externals)
        for conf in self.project.configurations.values():
            self.globals_class(globals_name(conf.name), list(conf.globals.values()))
        structs = _Emitter()
        self.out = structs
        emitted: set[int] = set()
        while len(emitted) < len(self.structs):
            for key, (name, st) in list(self.structs.items()):
                if key not in emitted:
                    emitted.add(key)
                    self.struct_class(name, st)
        self.starts = [(len(structs.lines) + index + 1, span) for index, span in self._marks]
        return "\n".join(structs.lines + body.lines) + "\n"

    def globals_class(self, name: str, variables: list[Var]) -> None:
        """The object holding VAR_GLOBALs; programs reach it as `self._g`."""
        out = self.out
        with out.block(f"class {name}:"):
            out.line(f"__slots__ = ('_f', {', '.join(repr(v.name) for v in variables)})")
            with out.block("def __init__(self, clock):"):
                out.line("self._f = _real_cell()")
                for v in variables:
                    out.line(f"self.{v.name} = {self.default(v.type, v.init, 'clock', 'self')}")
        out.line("")

    def struct_name(self, st: StructT) -> str:
        entry = self.structs.get(id(st))
        if entry is None:
            base = st.name if st.name != "STRUCT" else f"ANON{len(self.structs)}"
            entry = (f"st_{base}", st)
            self.structs[id(st)] = entry
        return entry[0]

    def struct_class(self, name: str, st: StructT) -> None:
        out = self.out
        with out.block(f"class {name}:"):
            out.line(f"__slots__ = {tuple(st.fields)!r}")
            with out.block("def __init__(self, clock=None, g=None, **init):"):
                for fname, ftype in st.fields.items():
                    default = self.default(ftype, st.defaults.get(fname), "clock", "g")
                    out.line(f"self.{fname} = init['{fname}'] if '{fname}' in init else {default}")

    # ---- initial values -----------------------------------------------------------------------

    def default(self, t: Type, init: Any, clock: str, g: str) -> str:
        """Python expression building the initial value of a variable of type `t`."""
        if isinstance(t, FbT):
            if t.cls is not None:
                return f"{library_name(t.name)}({clock})"
            return f"{class_name(t.name)}({clock}, {g})"
        if isinstance(t, StructT):
            args = ", ".join(
                f"{k}={self.default(t.fields[k], v, clock, g)}"
                for k, v in (init or {}).items()
                if v is not None
            )
            return f"{self.struct_name(t)}({clock}, {g}{', ' + args if args else ''})"
        if isinstance(t, ArrayT):
            flat = list(init) if init is not None else None
            return self.array_default(t, _element(t), t.dims, flat, clock, g)
        value = scalar_default(t) if init is None else init
        if isinstance(value, bool) and is_kind(t, "INT", "BIT"):  # BOOL stored in an integer (W002)
            value = int(value)
        elif t is REAL or base_of(t) is REAL:
            value = to_real(float(value))
        elif is_kind(t, "REAL"):
            value = float(value)
        return repr(value)

    def array_default(
        self,
        t: ArrayT,
        element: Type,
        dims: tuple[tuple[int, int], ...],
        flat: list[Any] | None,
        clock: str,
        g: str,
    ) -> str:
        (lo, hi), rest = dims[0], dims[1:]
        n = hi - lo + 1
        stride = 1
        for a, b in rest:
            stride *= b - a + 1
        if flat is None or all(v is None for v in flat):
            inner = (
                self.array_default(t, element, rest, None, clock, g)
                if rest
                else self.default(element, None, clock, g)
            )
            composite = rest or isinstance(element, FbT | StructT | ArrayT)
            return f"[{inner} for _ in range({n})]" if composite else f"[{inner}] * {n}"
        parts = []
        for k in range(n):
            chunk = flat[k * stride : (k + 1) * stride]
            if rest:
                parts.append(self.array_default(t, element, rest, chunk, clock, g))
            else:
                parts.append(self.default(element, chunk[0], clock, g))
        return "[" + ", ".join(parts) + "]"

    # ---- POUs ---------------------------------------------------------------------------------

    def own_vars(self, info: PouInfo) -> list[Var]:
        return [v for v in info.vars.values() if v.section not in ("VAR_EXTERNAL", "RETURN")]

    def pou_class(self, info: PouInfo) -> None:
        self.pou = info
        out = self.out
        own = self.own_vars(info)
        with out.block(f"class {class_name(info.name)}:"):
            names = ", ".join(repr(v.name) for v in own)
            out.line(f"__slots__ = ('_clock', '_g', '_f', {names})")
            with out.block("def __init__(self, clock, g=None):"):
                out.line("self._clock = clock")
                out.line("self._g = g")
                out.line("self._f = _real_cell()")
                for v in own:
                    out.line(f"self.{v.name} = {self.default(v.type, v.init, 'clock', 'g')}")
            with out.block("def __call__(self):"):
                self.call_method(info, own)
        out.line("")

    def call_method(self, info: PouInfo, own: list[Var]) -> None:
        """The body of `__call__`: the variables it uses more than once as Python locals, loaded at
        entry and stored back on exit (in a `finally`, so a fault keeps what was computed)."""
        out = self.out
        self.real_store = "cell"
        used, stored = _names_used(info.body)
        # A local pays off when the variable is written or read more than once.
        self.locals = {
            v.name
            for v in own
            if (v.name in stored or used[v.name] > 1 or v.section == "VAR_TEMP") and not _inlined(v)
        }
        body = _Emitter()
        body.depth = out.depth + (1 if any(v.name in stored and v.section != "VAR_TEMP" for v in own) else 0)
        self.out = body
        self.statements(info.body)
        self.out = out
        if any("_f[0]" in text for text in body.lines):
            out.line("_f = self._f")
        if any(v.section == "VAR_EXTERNAL" and v.name in used for v in info.vars.values()):
            out.line("_g = self._g")
        for v in own:
            if v.name not in self.locals:
                continue
            if v.section == "VAR_TEMP":
                out.line(f"{v.name} = {self.default(v.type, v.init, 'self._clock', 'self._g')}")
            else:
                out.line(f"{v.name} = self.{v.name}")
        back = [v.name for v in own if v.name in stored and v.section != "VAR_TEMP"]
        if back:
            with out.block("try:"):
                out.lines.extend(body.lines)
            with out.block("finally:"):
                for name in back:
                    out.line(f"self.{name} = {name}")
        else:
            out.lines.extend(body.lines)

    def function(self, info: PouInfo) -> None:
        self.pou = info
        self.real_store = "_to_real"
        out = self.out
        inputs = [v for v in info.vars.values() if v.section in ("VAR_INPUT", "VAR_IN_OUT")]
        params = ", ".join(
            f"{v.name}=None"
            if isinstance(v.type, ArrayT | StructT)
            else f"{v.name}={self.default(v.type, v.init, 'None', 'None')}"
            for v in inputs
        )
        self.locals = set(info.vars)
        with out.block(f"def {function_name(info.name)}({params}):"):
            for v in inputs:
                if isinstance(v.type, ArrayT | StructT) and v.section == "VAR_IN_OUT":
                    continue  # passed by reference
                if isinstance(v.type, ArrayT | StructT):
                    out.line(
                        f"{v.name} = {self.default(v.type, v.init, 'None', 'None')} if {v.name} is None "
                        f"else _deepcopy({v.name})"
                    )
                elif base_of(v.type) is REAL:
                    out.line(f"{v.name} = _to_real({v.name})")
            for v in info.vars.values():
                if v.section not in ("VAR_INPUT", "VAR_IN_OUT"):
                    out.line(f"{v.name} = {self.default(v.type, v.init, 'None', 'None')}")
            self.statements(info.body)
            out.line(f"return {_returned(info)}")
        out.line("")

    # ---- statements ---------------------------------------------------------------------------

    def tmp(self) -> str:
        self.temp += 1
        return f"_t{self.temp}"

    def statements(self, body: list[ast.Stmt]) -> None:
        for s in body:
            self.statement(s)

    def statement(self, s: ast.Stmt) -> None:
        self._marks.append((len(self.out.lines), s.span))
        getattr(self, _STATEMENTS[type(s)])(s)

    def assign(self, s: ast.Assign) -> None:
        if _binds_back(s.value):
            result = self.function_call(s.value)
            self.store_raw(s.target, f"{result}[0]", s.value.ty)
        else:
            self.store(s.target, s.value)

    def call_statement(self, s: ast.CallStmt) -> None:
        if isinstance(s.call.ref, FbCall):
            self.fb_call(s.call, s.call.ref)
        elif _binds_back(s.call):
            self.function_call(s.call)
        else:
            self.out.line(self.value(s.call))

    def if_(self, s: ast.If) -> None:
        for k, (cond, body) in enumerate(s.branches):
            with self.out.block(f"{'if' if k == 0 else 'elif'} {self.value(cond)}:"):
                self.statements(body)
        if s.orelse:
            with self.out.block("else:"):
                self.statements(s.orelse)

    def while_(self, s: ast.While) -> None:
        self.loops.append(_Loop())
        with self.out.block(f"while {self.value(s.cond)}:"):
            self.watchdog(s, "WHILE loop")
            self.statements(s.body)
        self.loops.pop()

    def repeat(self, s: ast.Repeat) -> None:
        out = self.out
        until = self.value(s.cond)
        self.loops.append(_Loop([f"if {until}:", "    break"]))
        with out.block("while True:"):
            self.watchdog(s, "REPEAT loop")
            self.statements(s.body)
            with out.block(f"if {until}:"):
                out.line("break")
        self.loops.pop()

    def exit(self, s: ast.Exit) -> None:
        self.out.line("break")

    def continue_(self, s: ast.Continue) -> None:
        for text in self.loops[-1].before_continue:
            self.out.line(text)
        self.out.line("continue")

    def return_(self, s: ast.Return) -> None:
        pou = self.current
        self.out.line(f"return {_returned(pou)}" if pou.kind == "FUNCTION" else "return")

    def empty(self, s: ast.Empty) -> None:
        """Nothing to run."""

    def watchdog(self, s: ast.Stmt, what: str) -> None:
        with self.out.block("if _wd.tripped:"):
            self.out.line(
                f"_wd.fault({self.current.name!r}, {s.span.line}, {what + ' at line ' + str(s.span.line)!r})"
            )

    def case(self, s: ast.Case) -> None:
        sel = self.value(s.selector)
        if not is_simple(sel):
            name = self.tmp()
            self.out.line(f"{name} = {sel}")
            sel = name
        first = True
        for labels, body in s.branches:
            singles = [self.value(lb.low) for lb in labels if lb.high is None]
            tests = [f"{self.value(lb.low)} <= {sel} <= {self.value(lb.high)}" for lb in labels if lb.high]
            if len(singles) == 1:
                tests.insert(0, f"{sel} == {singles[0]}")
            elif singles:
                tests.insert(0, f"{sel} in ({', '.join(singles)})")
            with self.out.block(f"{'if' if first else 'elif'} {' or '.join(tests)}:"):
                self.statements(body)
            first = False
        if s.orelse:
            if first:
                self.statements(s.orelse)
            else:
                with self.out.block("else:"):
                    self.statements(s.orelse)

    def for_(self, s: ast.For) -> None:
        out = self.out
        var = self.ref_code(s.var)
        start = self.clean_as(s.start, s.var.ty)
        stop = self.clean_as(s.stop, s.var.ty)
        step = self.clean_as(s.step, s.var.ty) if s.step is not None else "1"
        step_const = _int_literal(step)
        if not is_simple(stop):
            name = self.tmp()
            out.line(f"{name} = {stop}")
            stop = name
        if step_const is None:
            name = self.tmp()
            out.line(f"{name} = {step}")
            step = name
            cond = f"({var} <= {stop}) if {step} > 0 else ({var} >= {stop})"
        else:
            cond = f"{var} {'<=' if step_const > 0 else '>='} {stop}"
        out.line(f"{var} = {start}")
        increment = f"{var} += {step}" if step_const is None or step_const > 0 else f"{var} -= {-step_const}"
        self.loops.append(_Loop([increment]))
        with out.block(f"while {cond}:"):
            self.watchdog(s, "FOR loop")
            self.statements(s.body)
            out.line(increment)
        self.loops.pop()

    def function_call(self, call: ast.Expr) -> str:
        """A user function call whose outputs and VAR_IN_OUTs are stored back; returns the temporary
        holding the result tuple (the function's value first)."""
        ref = call.ref
        assert isinstance(ref, FunctionCall)
        info = ref.info
        result = self.tmp()
        self.out.line(f"{result} = {self.call_code(ref)}")
        extras = _extra_results(info)
        inputs = [v for v in info.vars.values() if v.section in ("VAR_INPUT", "VAR_IN_OUT")]
        targets: list[tuple[Var, ast.Expr | None]] = [*ref.outputs, *zip(inputs, ref.ordered, strict=True)]
        for var, target in targets:
            if target is not None and var in extras:
                self.store_raw(target, f"{result}[{extras.index(var) + 1}]", var.type)
        return result

    def fb_call(self, call: ast.Call, ref: FbCall) -> None:
        fb = ref.fb
        inst = self.ref_code(call.callee)
        if not is_simple(inst) or "[" in inst:
            name = self.tmp()
            self.out.line(f"{name} = {inst}")
            inst = name
        outputs: list[tuple[str, ast.Arg]] = []
        inouts: list[tuple[str, ast.Arg]] = []
        for arg in call.args:
            name = arg.name or ""  # the checker accepts formal arguments only
            if arg.output:
                outputs.append((name, arg))
                continue
            self.assign_code(f"{inst}.{name}", fb.inputs.get(name) or fb.inouts[name], arg.value)
            if name in fb.inouts:
                inouts.append((name, arg))
        self.out.line(f"{inst}()")
        for name, arg in inouts:
            self.out.line(f"{self.ref_code(arg.value)} = {inst}.{name}")
        for name, arg in outputs:
            self.store_raw(arg.value, f"{inst}.{name}", fb.outputs[name])

    # ---- stores -------------------------------------------------------------------------------

    def store(self, target: ast.Expr, value: ast.Expr) -> None:
        if isinstance(target, ast.Member) and target.name.isdigit():
            base = self.ref_code(target.base)
            bit = 1 << int(target.name)
            self.out.line(f"{base} = ({base} | {bit:#x}) if {self.value(value)} else ({base} & ~{bit:#x})")
            return
        self.assign_code(self.ref_code(target), target.ty, value)

    def assign_code(self, dest: str, t: Type, value: ast.Expr) -> None:
        """`dest := value` where dest has type t: wrap, round, copy or range-check as the type needs."""
        out = self.out
        if isinstance(value, ast.Literal) and not isinstance(t, SubrangeT | StringT):
            out.line(f"{dest} = {self.default(t, value.value, 'None', 'None')}")
            return
        code = self.clean_as(value, t)
        self.store_code(dest, t, code, _exact_real(value), value.span.line)

    def store_raw(self, target: ast.Expr, code: str, src: Type) -> None:
        """Store an already-clean value of type `src` (an FB output) into a target expression."""
        self.store_code(
            self.ref_code(target), target.ty, coerce(code, src, target.ty), False, target.span.line
        )

    def store_code(self, dest: str, t: Type, code: str, stored_real: bool, line: int) -> None:
        """Emit `dest = code`; `stored_real` says code reads a REAL variable (already binary32)."""
        out = self.out
        if base_of(t) is REAL and not stored_real:
            if self.real_store == "cell":
                out.line(f"_f[0] = {code}")
                out.line(f"{dest} = _f[0]")
            else:
                out.line(f"{dest} = _to_real({code})")
        elif isinstance(t, SubrangeT):
            name = self.tmp()
            out.line(f"{name} = {code}")
            with out.block(f"if not {t.low} <= {name} <= {t.high}:"):
                out.line(f"_range_fault({self.current.name!r}, {line}, {name}, {t.low}, {t.high})")
            out.line(f"{dest} = {name}")
        elif isinstance(t, StringT) and t.length < 254:
            out.line(f"{dest} = ({code})[:{t.length}]")
        elif isinstance(t, ArrayT | StructT):
            out.line(f"{dest} = _deepcopy({code})")
        else:
            out.line(f"{dest} = {code}")

    def ref_code(self, e: ast.Expr) -> str:
        """Code naming a storage location (usable on both sides of `=`)."""
        if isinstance(e, ast.Name):
            var = e.ref
            assert isinstance(var, Var)
            if var.section == "VAR_EXTERNAL":
                return f"_g.{var.name}"
            if var.name in self.locals:
                return var.name
            return f"self.{var.name}"
        if isinstance(e, ast.Member):
            return f"{self.ref_code(e.base)}.{e.name}"
        assert isinstance(e, ast.Index)
        base = self.ref_code(e.base)
        arr = e.base.ty
        assert isinstance(arr, ArrayT)
        for index, (lo, hi) in zip(e.indices, arr.dims, strict=True):
            base += f"[{self.index_code(index, lo, hi)}]"
        return base

    def index_code(self, index: ast.Expr, lo: int, hi: int) -> str:
        code = self.value(index)
        k = _int_literal(code)
        if k is not None:
            return str(k - lo)
        offset = code if lo == 0 else f"{code} - {lo}" if lo > 0 else f"{code} + {-lo}"
        fault = f"_index_fault({self.current.name!r}, {index.span.line}, {code}, {lo}, {hi})"
        if is_simple(code):
            return f"{offset} if {lo} <= {code} <= {hi} else {fault}"
        return f"_ix({code}, {lo}, {hi}, {self.current.name!r}, {index.span.line})"

    # ---- expressions --------------------------------------------------------------------------

    def value(self, e: ast.Expr) -> str:
        """Clean code for an expression: integers in range of their type."""
        code, dirty = self.expr(e)
        return wrap(code, e.ty) if dirty else code

    def clean_as(self, e: ast.Expr, t: Type) -> str:
        """Clean code converted implicitly to type `t`."""
        if isinstance(e, ast.Literal) and e.ty is ANY_REAL and base_of(t) is REAL:
            return repr(to_real(float(e.value)))
        if e.ty is ANY_INT and _int_types(t) and not isinstance(e, ast.Literal):
            return wrap(self.value(e), t)  # e.g. MAX(70000, 1): not range-checked when compiled
        return coerce(self.value(e), e.ty, t)

    def operand(self, e: ast.Expr, result: Type) -> tuple[str, bool]:
        if isinstance(e, ast.Literal) and e.ty is ANY_REAL and base_of(result) is REAL:
            return repr(to_real(float(e.value))), False
        code, dirty = self.expr(e)
        if dirty and base_of(e.ty) is not base_of(result):
            return wrap(code, e.ty), False
        return code, dirty

    def expr(self, e: ast.Expr) -> tuple[str, bool]:
        """(code, dirty): dirty code may hold an integer outside its type's range."""
        result: tuple[str, bool] = getattr(self, _EXPRESSIONS[type(e)])(e)
        return result

    def literal(self, e: ast.Literal) -> tuple[str, bool]:
        return _constant(repr(e.value)), False

    def enum_value(self, e: ast.EnumValue) -> tuple[str, bool]:
        assert isinstance(e.ref, EnumMember)
        return repr(e.ref.value), False

    def name(self, e: ast.Name) -> tuple[str, bool]:
        ref = e.ref
        if isinstance(ref, EnumMember):
            return repr(ref.value), False
        assert isinstance(ref, Var)
        if _inlined(ref):
            return _constant(self.default(ref.type, ref.init, "None", "None")), False
        return self.ref_code(e), False

    def member(self, e: ast.Member) -> tuple[str, bool]:
        if isinstance(e.ref, EnumMember):
            return repr(e.ref.value), False
        if e.name.isdigit():
            return f"(({self.value(e.base)} >> {e.name}) & 1 == 1)", False
        return self.ref_code(e), False

    def index(self, e: ast.Index) -> tuple[str, bool]:
        return self.ref_code(e), False

    def unary(self, e: ast.Unary) -> tuple[str, bool]:
        t = base_of(e.ty)
        if e.op == "NOT":
            if t is BOOL:
                return f"(not {self.value(e.operand)})", False
            code, dirty = self.operand(e.operand, t)
            if t is ANY_INT:
                return f"(~{code})", False
            return f"({code} ^ {(1 << _bits(t)) - 1:#x})", dirty
        code, dirty = self.operand(e.operand, t)
        if e.op == "+":
            return code, dirty
        return f"(-{code})", _int_types(t)

    def binary(self, e: ast.Binary) -> tuple[str, bool]:
        op, t = e.op, base_of(e.ty)
        if op in ("AND", "OR", "XOR"):
            return self.logic(e, t)
        if op in ("=", "<>", "<", ">", "<=", ">="):
            a, b = self.value(e.left), self.value(e.right)
            return f"({a} {'==' if op == '=' else '!=' if op == '<>' else op} {b})", False
        if op in ("+", "-") or (op == "*" and not is_kind(t, "TIME")):
            return self.modular(e, t)
        a, b = self.value(e.left), self.value(e.right)
        if is_kind(t, "TIME"):
            return self.time_scaled(e, a, b), False
        if op == "**":
            k = _int_literal(b)
            return (f"({a} ** {b})" if k is not None and k >= 0 else f"_expt({a}, {b})"), False
        if op == "MOD":
            return f"_imod({a}, {b}, {self.current.name!r}, {e.span.line})", False
        return self.division(e, t, a, b)

    def logic(self, e: ast.Binary, t: Type) -> tuple[str, bool]:
        """AND, OR, XOR: Python's on BOOL, bitwise on bit strings."""
        op = e.op
        if t is BOOL:
            a, b = self.value(e.left), self.value(e.right)
            return (f"({a} != {b})" if op == "XOR" else f"({a} {op.lower()} {b})"), False
        (a, da), (b, db) = self.operand(e.left, t), self.operand(e.right, t)
        return f"({a} {'&' if op == 'AND' else '|' if op == 'OR' else '^'} {b})", da or db

    def modular(self, e: ast.Binary, t: Type) -> tuple[str, bool]:
        """`+ - *`, whose integer results may stay dirty (modular arithmetic wraps exactly later)."""
        op = e.op
        (a, _), (b, _) = self.operand(e.left, t), self.operand(e.right, t)
        x, y = _number_literal(a), _number_literal(b)
        if x is not None and y is not None and is_kind(t, "REAL"):
            return _constant(repr(x + y if op == "+" else x - y if op == "-" else x * y)), False
        if is_kind(t, "TOD"):
            return f"(({a} {op} {b}) % {DAY_US})", False
        return f"({a} {op} {b})", _int_types(t)

    def time_scaled(self, e: ast.Binary, a: str, b: str) -> str:
        """TIME * number and TIME / number (rounded to whole microseconds when a REAL takes part)."""
        if e.op == "*":
            real = is_kind(e.left.ty, "REAL") or is_kind(e.right.ty, "REAL")
            return f"_round({a} * {b})" if real else f"({a} * {b})"
        if is_kind(e.right.ty, "REAL"):
            return f"_round(_fdiv({a}, {b}))"
        return f"_idiv({a}, {b}, {self.current.name!r}, {e.span.line})"

    def division(self, e: ast.Binary, t: Type, a: str, b: str) -> tuple[str, bool]:
        if is_kind(t, "REAL"):
            x = _number_literal(b)
            if x is not None and x != 0:
                return f"({a} / {b})", False
            return f"_fdiv({a}, {b})", False
        k = _int_literal(b)
        if k is not None and k > 0 and is_simple(a):
            return f"({a} // {k} if {a} >= 0 else -(-{a} // {k}))", False
        signed = isinstance(t, Elementary) and t.signed and t is not ANY_INT
        return f"_idiv({a}, {b}, {self.current.name!r}, {e.span.line})", signed and (k is None or k == -1)

    def call(self, call: ast.Call) -> tuple[str, bool]:
        ref = call.ref
        if isinstance(ref, FunctionCall):
            code = self.call_code(ref)
            return (f"{code}[0]" if _extra_results(ref.info) else code), False
        if isinstance(ref, OperatorCall):
            return self.expr(ref.expr)
        assert isinstance(ref, StdCall)
        codes = [self.clean_as(a, pt) for a, pt in zip(ref.ordered, ref.param_types, strict=True)]
        return ref.fn.emit(codes, ref.param_types, call.ty), False

    def call_code(self, ref: FunctionCall) -> str:
        """`fn_NAME(args)` for a user function call (positional when every input is given)."""
        inputs = [v for v in ref.info.vars.values() if v.section in ("VAR_INPUT", "VAR_IN_OUT")]
        given = list(zip(inputs, ref.ordered, strict=True))
        if all(a is not None for _, a in given):
            args = [self.clean_as(a, v.type) for v, a in given if a is not None]
        else:
            args = [f"{v.name}={self.clean_as(a, v.type)}" for v, a in given if a is not None]
        return f"{function_name(ref.info.name)}({', '.join(args)})"


def _extra_results(info: PouInfo) -> list[Var]:
    """What a FUNCTION returns besides its value: VAR_OUTPUTs, then scalar VAR_IN_OUTs (copied back;
    arrays and structs are passed by reference)."""
    outputs = [v for v in info.vars.values() if v.section == "VAR_OUTPUT"]
    inouts = [
        v
        for v in info.vars.values()
        if v.section == "VAR_IN_OUT" and not isinstance(v.type, ArrayT | StructT)
    ]
    return outputs + inouts


def _returned(info: PouInfo) -> str:
    extras = _extra_results(info)
    return f"({', '.join([info.name, *(v.name for v in extras)])})" if extras else info.name


def _binds_back(e: ast.Expr) -> bool:
    """A user function call that has outputs or VAR_IN_OUTs to store after it returns."""
    return isinstance(e.ref, FunctionCall) and bool(_extra_results(e.ref.info))


def _constant(text: str) -> str:
    """A literal's code, parenthesised when negative (so `- -1` cannot happen)."""
    return f"({text})" if text.startswith("-") else text


def _exact_real(e: ast.Expr) -> bool:
    """The expression's value is already a binary32 number: a REAL variable or constant, or a
    selection (LIMIT, MIN, MAX, SEL, MOVE) or negation of such values."""
    if base_of(e.ty) is not REAL and e.ty is not ANY_REAL:
        return is_kind(e.ty, "INT", "BIT") and _bits(e.ty) <= 24 if e.ty is not ANY_INT else False
    if isinstance(e, ast.Literal):
        return True
    if isinstance(e, ast.Name | ast.Member | ast.Index):
        return base_of(e.ty) is REAL or (
            isinstance(e, ast.Name) and isinstance(e.ref, Var) and _inlined(e.ref)
        )
    if isinstance(e, ast.Unary):
        return _exact_real(e.operand)
    if isinstance(e.ref, StdCall):
        return e.ref.fn.name in ("LIMIT", "MIN", "MAX", "SEL", "MOVE") and all(
            _exact_real(a) for a in e.ref.ordered if base_of(a.ty) is not BOOL
        )
    return False


def _element(t: ArrayT) -> Type:
    assert t.element is not None  # the checker gives every array its element type
    return t.element


def _bits(t: Type) -> int:
    """The width of an integer or bit-string type (or of the one a subrange narrows)."""
    base = base_of(t)
    assert isinstance(base, Elementary)
    return base.bits


def _inlined(var: Var) -> bool:
    """A scalar CONSTANT with a value: generated code uses the literal instead of the variable."""
    return var.constant and var.init is not None and not isinstance(var.type, ArrayT | StructT | FbT)


def _int_literal(code: str) -> int | None:
    try:
        return int(code.strip("()"))
    except ValueError:
        return None


def _number_literal(code: str) -> float | None:
    try:
        return float(code.strip("()"))
    except ValueError:
        return None


def _names_used(body: list[ast.Stmt]) -> tuple[Counter[str], set[str]]:
    """How often a body names each root variable (a use inside a loop counts as many) and the
    names it rebinds (assigns as a whole)."""
    counter = _NameCounter()
    counter.visit(body)
    return counter.used, counter.stored


class _NameCounter:
    """The walk of `_names_used`: a `visit_<kind>` per node class that needs one; any other node
    is walked through its fields."""

    def __init__(self) -> None:
        self.used: Counter[str] = Counter()
        self.stored: set[str] = set()
        self.depth = 0

    def visit(self, node: object, target: bool = False) -> None:
        name = _COUNTED.get(type(node))
        if name is not None:
            getattr(self, name)(node, target)
        elif isinstance(node, list | tuple):
            for item in node:
                self.visit(item, target)
        elif hasattr(node, "__dataclass_fields__"):
            for field_name in node.__dataclass_fields__:
                if field_name not in ("span", "ty", "ref"):
                    self.visit(getattr(node, field_name))

    def visit_name(self, node: ast.Name, target: bool) -> None:
        self.used[node.name] += 1 + 99 * self.depth
        if target:
            self.stored.add(node.name)

    def visit_member(self, node: ast.Member, target: bool) -> None:
        self.visit(node.base, target and node.name.isdigit())

    def visit_index(self, node: ast.Index, target: bool) -> None:
        self.visit(node.base)
        self.visit(node.indices)

    def visit_assign(self, node: ast.Assign, target: bool) -> None:
        self.visit(node.target, True)
        self.visit(node.value)

    def visit_for(self, node: ast.For, target: bool) -> None:
        self.visit(node.var, True)
        self.depth += 1
        self.visit([node.start, node.stop, node.step, *node.body])
        self.depth -= 1

    def visit_loop(self, node: ast.While | ast.Repeat, target: bool) -> None:
        self.depth += 1
        self.visit(node.cond)
        self.visit(node.body)
        self.depth -= 1

    def visit_arg(self, node: ast.Arg, target: bool) -> None:
        self.visit(node.value, node.output)

    def visit_case_label(self, node: ast.CaseLabel, target: bool) -> None:
        self.visit(node.low)
        self.visit(node.high)

    def visit_call(self, node: ast.Call, target: bool) -> None:
        self.visit(node.callee)
        ref = node.ref
        if isinstance(ref, FbCall):  # the instance is named once per argument
            root = node.callee
            while isinstance(root, ast.Member | ast.Index):
                root = root.base
            if isinstance(root, ast.Name):
                self.used[root.name] += len(node.args)
        for a in node.args:
            self.visit(a)
            if isinstance(ref, FbCall) and a.name in ref.fb.inouts:
                self.visit(a.value, True)
        if isinstance(ref, FunctionCall):  # scalar VAR_IN_OUTs are stored back
            params = [v for v in ref.info.vars.values() if v.section in ("VAR_INPUT", "VAR_IN_OUT")]
            for var in _extra_results(ref.info):
                if var in params and ref.ordered[params.index(var)] is not None:
                    self.visit(ref.ordered[params.index(var)], True)


_COUNTED = {
    ast.Name: "visit_name",
    ast.Member: "visit_member",
    ast.Index: "visit_index",
    ast.Assign: "visit_assign",
    ast.For: "visit_for",
    ast.While: "visit_loop",
    ast.Repeat: "visit_loop",
    ast.Arg: "visit_arg",
    ast.CaseLabel: "visit_case_label",
    ast.Call: "visit_call",
}
_STATEMENTS = {
    ast.Assign: "assign",
    ast.CallStmt: "call_statement",
    ast.If: "if_",
    ast.Case: "case",
    ast.For: "for_",
    ast.While: "while_",
    ast.Repeat: "repeat",
    ast.Exit: "exit",
    ast.Continue: "continue_",
    ast.Return: "return_",
    ast.Empty: "empty",
}
_EXPRESSIONS = {
    ast.Literal: "literal",
    ast.EnumValue: "enum_value",
    ast.Name: "name",
    ast.Member: "member",
    ast.Index: "index",
    ast.Unary: "unary",
    ast.Binary: "binary",
    ast.Call: "call",
}
