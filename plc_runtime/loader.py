"""The public Python API: load ST files, instantiate a configuration or program, scan, read, write.

    app = load_files(["ladder_programs/silva2013_limits.st"])
    plc = app.instantiate("LIMITS")            # a PROGRAM or CONFIGURATION name
    plc.write("IN_CARRO_ANALOGICAL", 5000)
    plc.scan(time_us=0)                        # one scan with the clock at 0 µs
    plc.read("Retardo1.ET")                    # dotted names, case-insensitive

The block library defaults to `plc_runtime.stdlib.LIBRARY`; pass another mapping to replace it.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

from plc_runtime.lang.codegen import externals_name, globals_name
from plc_runtime.lang.compiler import Compiled, build, diagnose
from plc_runtime.lang.diagnostics import CompileError, Diagnostic, Span
from plc_runtime.lang.lexer import parse_duration
from plc_runtime.lang.library import ScanClock
from plc_runtime.lang.model import Location, PouInfo, TaskInfo, Var
from plc_runtime.lang.rtlib import PlcFault
from plc_runtime.lang.sfc import CHART_BLOCKS
from plc_runtime.lang.types import (
    DATES,
    ArrayT,
    Elementary,
    EnumT,
    FbT,
    StringT,
    StructT,
    SubrangeT,
    Type,
    base_of,
)
from plc_runtime.lang.values import format_date, format_time, parse_date, to_real

__all__ = [
    "Application",
    "CompileError",
    "Instance",
    "PlcFault",
    "UnknownVariable",
    "VarEntry",
    "check_files",
    "load_files",
    "load_sources",
]

_PATH_PART = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*((?:\[[^\]]*\])*)\s*")


class UnknownVariable(LookupError):
    """A dotted name that names no variable of the instance."""

    def __str__(self) -> str:
        return str(self.args[0])


def default_library() -> Mapping[str, type]:
    from plc_runtime.stdlib import LIBRARY

    return LIBRARY


def read_sources(paths: Iterable[str | Path]) -> dict[str, str]:
    """File contents by path as given; an unreadable file raises CompileError with its path."""
    sources = {}
    for p in paths:
        try:
            sources[str(p)] = Path(p).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise CompileError([Diagnostic.at(Span(str(p), 1, 1), f"cannot read file: {reason}")]) from exc
    return sources


def check_files(
    paths: Iterable[str | Path], library: Mapping[str, type] | None = None, strict: bool = False
) -> list[Diagnostic]:
    """All compile errors and warnings of the files (empty when clean; `strict`: the warnings as
    errors); an unreadable file is one error more."""
    sources: dict[str, str] = {}
    unreadable: list[Diagnostic] = []
    for p in paths:
        try:
            sources.update(read_sources([p]))
        except CompileError as err:
            unreadable.extend(err.diagnostics)
    return unreadable + diagnose(sources, library if library is not None else default_library(), strict)


def load_files(
    paths: Iterable[str | Path], library: Mapping[str, type] | None = None, strict: bool = False
) -> Application:
    return load_sources(read_sources(paths), library, strict)


def load_sources(
    sources: Mapping[str, str], library: Mapping[str, type] | None = None, strict: bool = False
) -> Application:
    """Compile sources (path → text) once; raises CompileError with every diagnostic (`strict`:
    the warnings are errors). The application keeps the warnings it compiled with."""
    return Application(build(sources, library if library is not None else default_library(), strict))


@dataclass(frozen=True)
class VarEntry:
    """One variable of an instance as the engine, tag server and retain store see it."""

    path: str
    type: str
    section: str  # VAR, VAR_INPUT, VAR_OUTPUT, VAR_IN_OUT, VAR_TEMP, VAR_GLOBAL
    constant: bool
    retain: bool
    location: Location | None
    symbol: str | None = None  # {attribute 'symbol'} of its declaration or an enclosing one

    @property
    def access(self) -> str:
        """input / output / inout / temp / memory / global, or constant."""
        if self.constant:
            return "constant"
        return {
            "VAR_INPUT": "input",
            "VAR_OUTPUT": "output",
            "VAR_IN_OUT": "inout",
            "VAR_TEMP": "temp",
            "VAR_GLOBAL": "global",
        }.get(self.section, "memory")


class Application:
    """A compiled project; `instantiate` gives independent running images of it."""

    def __init__(self, compiled: Compiled) -> None:
        self.compiled = compiled
        self.project = compiled.project

    @property
    def warnings(self) -> list[Diagnostic]:
        """What IEC 61131-3 forbids and the project does anyway (W001...), as compiled."""
        return self.compiled.warnings

    @property
    def watchdog(self):
        return self.compiled.watchdog

    @property
    def programs(self) -> list[str]:
        return [p.name for p in self.project.pous.values() if p.kind == "PROGRAM"]

    @property
    def configurations(self) -> list[str]:
        return list(self.project.configurations)

    def instantiate(self, name: str | None = None, clock: ScanClock | None = None) -> Instance:
        """A CONFIGURATION or PROGRAM by name; with no name, the only configuration, else the only program."""
        if name is None:
            candidates = self.configurations or self.programs
            if len(candidates) != 1:
                raise UnknownVariable(
                    f"name the configuration or program to run: {', '.join(candidates) or 'none'}"
                )
            name = candidates[0]
        key = name.upper()
        clock = clock or ScanClock()
        if key in self.project.configurations:
            return Instance(self, clock, configuration=key)
        pou = self.project.pous.get(key)
        if pou is None or pou.kind != "PROGRAM":
            known = ", ".join(self.configurations + self.programs) or "none"
            raise UnknownVariable(f"no PROGRAM or CONFIGURATION named '{name}' (known: {known})")
        return Instance(self, clock, program=key)


class Instance:
    """A running image: program instances, their globals and the clock that timers read."""

    def __init__(
        self, app: Application, clock: ScanClock, configuration: str | None = None, program: str | None = None
    ) -> None:
        self.app = app
        self.clock = clock
        self.watchdog = app.compiled.watchdog
        project, ns = app.project, app.compiled.namespace
        self.programs: dict[str, Any] = {}
        self._roots: dict[str, tuple[Any, Var, Type] | _ProgramType] | None = None
        self.program_types: dict[str, PouInfo] = {}
        self.program_tasks: dict[str, str | None] = {}
        if configuration is not None:
            conf = project.configurations[configuration]
            self.name = conf.name
            self.globals_vars: dict[str, Var] = dict(conf.globals)
            self.globals = ns[globals_name(conf.name)](clock)
            self.tasks: list[TaskInfo] = list(conf.tasks)
            order = {t.name: t.priority for t in conf.tasks}
            for inst in sorted(conf.programs, key=lambda p: order.get(p.task, 0) if p.task else 0):
                self.add_program(inst.name, project.pous[inst.type_name], inst.task)
            self.relative = False
        elif program is not None:
            pou = project.pous[program]
            self.name = pou.name
            self.globals_vars = project.standalone_globals(pou.name)
            self.globals = ns[externals_name(pou.name)](clock) if self.globals_vars else None
            self.tasks = []
            self.add_program(pou.name, pou, None)
            self.relative = True
        else:
            raise TypeError("an Instance is of a configuration or of a program")
        self.calls = list(self.programs.items())

    def add_program(self, name: str, pou: PouInfo, task: str | None) -> None:
        self.programs[name] = self.app.compiled.pou_class(pou.name)(self.clock, self.globals)
        self._roots = None
        self.program_types[name] = pou
        self.program_tasks[name] = task

    # ---- running ------------------------------------------------------------------------------

    def scan(self, time_us: int | None = None, task: str | None = None) -> None:
        """One scan of every program (or of one task's programs) with the clock at `time_us`.

        Any fault is a PlcFault; other Python errors inside generated code are reported as one too.
        A runaway loop ends in a PlcFault when something trips `watchdog` (the engine's ScanWatchdog
        times each scan against its budget: docs/engine.md).
        """
        if time_us is not None:
            self.clock.now_us = int(time_us)
        name = self.name
        try:
            for name, program in self.calls:
                if task is None or self.program_tasks[name] == task.upper():
                    program()
        except PlcFault:
            raise
        except RecursionError as exc:
            raise PlcFault(
                self.program_types[name].name, 0, "recursion too deep (IEC forbids recursive calls)"
            ) from exc
        except Exception as exc:  # noqa: BLE001 - the engine needs one fault type
            raise PlcFault(self.program_types[name].name, 0, f"run-time error: {exc}") from exc

    # ---- variables by dotted name -------------------------------------------------------------

    def roots(self) -> dict[str, tuple[Any, Var, Type] | _ProgramType]:
        """Top-level names: globals, then program instances (or the program's own variables).

        Made once per set of programs: the tag server resolves every exported variable by name at
        a deploy, and a rebuild per name made that quadratic (a 5,000-variable program's first
        scan stalled past its watchdog)."""
        if self._roots is None:
            self._roots = self._make_roots()
        return self._roots

    def _make_roots(self) -> dict[str, tuple[Any, Var, Type] | _ProgramType]:
        roots: dict[str, tuple[Any, Var, Type] | _ProgramType] = {}
        for v in self.globals_vars.values():
            roots[v.name] = (self.globals, v, v.type)
        for name, obj in self.programs.items():
            pou = self.program_types[name]
            if self.relative:
                for v in pou.vars.values():
                    if v.section != "VAR_EXTERNAL":
                        roots[v.name] = (obj, v, v.type)
            else:
                roots[name] = _ProgramType(pou, obj)
        return roots

    def _resolve(self, path: str) -> tuple[Any, Any, Type]:
        """(container, key, type): `container[key]` for list elements, else getattr(container, key)."""
        parts = path.split(".")
        roots = self.roots()
        holder: Any = None
        key: Any = None
        t: Type | _ProgramType
        walked = ""
        for k, part in enumerate(parts):
            m = _PATH_PART.fullmatch(part)
            if not m:
                raise UnknownVariable(
                    f"'{path}' is not a variable name (expected e.g. timer.ET, arr[3], pos.x)"
                )
            name = m.group(1).upper()
            if k == 0:
                if name not in roots:
                    raise UnknownVariable(f"no variable '{m.group(1)}' in {self.name}")
                root = roots[name]
                if isinstance(root, _ProgramType):
                    holder, key, t = root.obj, None, root
                else:
                    holder, _, t = root
                    key = name
            else:
                value = self._get(holder, key)
                members = _members(t)
                if name not in members:
                    raise UnknownVariable(f"'{walked}' has no member '{m.group(1)}'")
                holder, key, t = value, name, members[name]
            walked = f"{walked}.{m.group(1)}" if walked else m.group(1)
            for index_text in re.findall(r"\[([^\]]*)\]", m.group(2)):
                if not isinstance(t, ArrayT):
                    raise UnknownVariable(f"'{walked}' is not an array")
                indices = [p.strip() for p in index_text.split(",")]
                if len(indices) != len(t.dims):
                    raise UnknownVariable(f"'{walked}' has {len(t.dims)} dimension(s)")
                for text, (lo, hi) in zip(indices, t.dims, strict=True):
                    try:
                        i = int(text)
                    except ValueError:
                        raise UnknownVariable(f"index '{text}' of '{walked}' is not an integer") from None
                    if not lo <= i <= hi:
                        raise UnknownVariable(f"index {i} of '{walked}' is out of range {lo}..{hi}")
                    holder, key = self._get(holder, key), i - lo
                walked += f"[{index_text}]"
                t = _element(t)
        if isinstance(t, _ProgramType):
            raise UnknownVariable(f"'{path}' is a program instance; name one of its variables")
        return holder, key, t

    @staticmethod
    def _get(holder: Any, key: Any) -> Any:
        if key is None:
            return holder
        return holder[key] if isinstance(key, int) else getattr(holder, key)

    def read(self, path: str) -> Any:
        """A variable's value as Python bool/int/float/str (TIME as int µs, enums by value name)."""
        holder, key, t = self._resolve(path)
        return to_python(self._get(holder, key), t)

    def read_text(self, path: str) -> Any:
        """Like `read`, with TIME values as IEC literals ("T#1s500ms"); for printing and JSON."""
        holder, key, t = self._resolve(path)
        return to_python(self._get(holder, key), t, time_text=True)

    def write(self, path: str, value: Any) -> None:
        """Set a variable; the value is checked and converted as an assignment in ST would be."""
        holder, key, t = self._resolve(path)
        converted = from_python(value, t, path)
        if isinstance(key, int):
            holder[key] = converted
        else:
            setattr(holder, key, converted)

    def type_of(self, path: str) -> Type:
        """A variable's IEC type (UnknownVariable for a name of none)."""
        return self._resolve(path)[2]

    def is_constant(self, path: str) -> bool:
        """Whether the variable a dotted path starts in is a CONSTANT (a global, or a program's own)."""
        parts = [p.split("[", 1)[0].strip().upper() for p in path.split(".")]
        var = self.globals_vars.get(parts[0])
        if var is None and self.relative:
            var = next(iter(self.program_types.values())).vars.get(parts[0])
        elif var is None and parts[0] in self.program_types and len(parts) > 1:
            var = self.program_types[parts[0]].vars.get(parts[1])
        return bool(var is not None and var.constant)

    def getter(self, path: str) -> Callable[[], Any]:
        """A reader of one elementary variable's stored value, resolved once: what a scan-rate
        copy calls (UnknownVariable for a composite: name one of its elements)."""
        holder, key = self._elementary(path)
        return partial(holder.__getitem__, key) if isinstance(key, int) else partial(getattr, holder, key)

    def setter(self, path: str) -> Callable[[Any], None]:
        """A writer of one elementary variable's stored value, resolved once; it stores what it is
        given, so convert the value first (`from_python`, as `write` does)."""
        holder, key = self._elementary(path)
        if isinstance(key, int):
            return partial(holder.__setitem__, key)
        return partial(setattr, holder, key)

    def _elementary(self, path: str) -> tuple[Any, Any]:
        holder, key, t = self._resolve(path)
        if key is None or isinstance(t, ArrayT | StructT | FbT):
            raise UnknownVariable(f"{path} is not an elementary variable; name one of its elements")
        return holder, key

    def variables(self) -> list[VarEntry]:
        """Every variable: dotted path incl. FB members and array elements, type, section, location."""
        entries: list[VarEntry] = []
        for name, root in self.roots().items():
            if isinstance(root, _ProgramType):
                for v in root.pou.vars.values():
                    if v.section != "VAR_EXTERNAL":
                        entries.extend(_entries(f"{name}.{v.name}", v.type, v, v.section))
            else:
                _, var, t = root
                entries.extend(_entries(name, t, var, var.section))
        return entries


@dataclass
class _ProgramType:
    """A program instance inside a configuration, as the first part of a dotted name."""

    pou: PouInfo
    obj: Any


def _element(t: ArrayT) -> Type:
    """An array's element type, which the checker resolves for every array it accepts."""
    if t.element is None:
        raise TypeError(f"{t} has no resolved element type")
    return t.element


def _members(t: Type | _ProgramType) -> dict[str, Type]:
    if isinstance(t, _ProgramType):
        return {v.name: v.type for v in t.pou.vars.values() if v.section != "VAR_EXTERNAL"}
    if isinstance(t, StructT):
        return t.fields
    if isinstance(t, FbT):
        return {**t.inputs, **t.inouts, **t.outputs, **t.locals}
    return {}


def _entries(path: str, t: Type, var: Var, section: str, symbol: str | None = None) -> Iterator[VarEntry]:
    """The leaves of `var` under `path`; `symbol` is the nearest symbol attribute (a member's own, or
    the one on the declaration of the instance that holds it)."""
    symbol = symbol or var.symbol
    if isinstance(t, ArrayT):
        yield from _array_entries(path, t, t.dims, [], var, section, symbol)
    elif isinstance(t, StructT | FbT):
        if isinstance(t, FbT) and t.cls in CHART_BLOCKS:  # a chart restarts at its initial step
            var = replace(var, retain=False)
        own = t.symbols if isinstance(t, FbT) else {}
        for name, ft in _members(t).items():
            yield from _entries(f"{path}.{name}", ft, var, section, own.get(name, symbol))
    else:
        yield VarEntry(path, str(t), section, var.constant, var.retain, var.location, symbol)


def _array_entries(
    path: str, t: ArrayT, dims, prefix: list[int], var: Var, section: str, symbol: str | None
) -> Iterator[VarEntry]:
    (lo, hi), rest = dims[0], dims[1:]
    for i in range(lo, hi + 1):
        if rest:
            yield from _array_entries(path, t, rest, [*prefix, i], var, section, symbol)
        else:
            yield from _entries(
                f"{path}[{', '.join(map(str, [*prefix, i]))}]", _element(t), var, section, symbol
            )


def to_python(value: Any, t: Type, time_text: bool = False) -> Any:
    """A stored value as plain Python; composites become lists and dicts."""
    if isinstance(t, ArrayT):
        # ARRAY[a..b, c..d] is held as nested lists: a row is the array of the remaining dimensions
        inner = _element(t) if len(t.dims) <= 1 else replace(t, dims=t.dims[1:])
        return [to_python(v, inner, time_text) for v in value]
    if isinstance(t, StructT | FbT):
        return {name: to_python(getattr(value, name), ft, time_text) for name, ft in _members(t).items()}
    if isinstance(t, EnumT):
        return t.value_name(value)
    base = base_of(t)
    if isinstance(base, Elementary) and base.kind == "TIME" and time_text:
        return format_time(value)
    if isinstance(base, Elementary) and base.kind in DATES and time_text:
        return format_date(base.kind, value)
    if isinstance(base, Elementary) and base.kind == "REAL":
        return float(value)  # generated code may hold an exactly-converted integer in an LREAL
    return value


def from_python(value: Any, t: Type, path: str) -> Any:
    """Check and convert a Python value for a variable of type `t`; ValueError names the problem."""
    base = base_of(t)
    if isinstance(t, EnumT):
        if isinstance(value, str) and value.upper() in t.values:
            return t.values[value.upper()]
        if isinstance(value, int) and value in t.values.values():
            return value
        raise ValueError(f"{path} is a {t}: expected one of {', '.join(t.values)}, got {value!r}")
    if isinstance(t, StringT):
        if not isinstance(value, str):
            raise ValueError(f"{path} is a STRING: expected a string, got {value!r}")
        return value[: t.length]
    if not isinstance(base, Elementary):
        raise ValueError(f"{path} is a {t}: write its elements or fields one by one")
    if base.kind == "BOOL":
        if isinstance(value, bool) or value in (0, 1):
            return bool(value)
        raise ValueError(f"{path} is a BOOL: expected true/false, got {value!r}")
    if base.kind == "TIME":
        if isinstance(value, str):
            text = value.strip()
            body = text.split("#", 1)[1] if "#" in text else text
            us = parse_duration(body)
            if us is None:
                raise ValueError(f"{path} is a TIME: expected a literal such as T#1s500ms, got {value!r}")
            return us
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ValueError(
            f"{path} is a TIME: expected a literal such as 'T#250ms' or integer µs, got {value!r}"
        )
    if base.kind in DATES:
        if isinstance(value, str):
            us = parse_date(base.kind, value.strip().split("#", 1)[-1])
            if us is None:
                example = format_date(base.kind, 0)
                raise ValueError(f"{path} is a {t}: expected a literal such as {example}, got {value!r}")
            return us
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ValueError(f"{path} is a {t}: expected a literal or integer µs, got {value!r}")
    if base.kind == "REAL":
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{path} is a {t}: expected a number, got {value!r}")
        return to_real(float(value)) if base.bits == 32 else float(value)
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ValueError(f"{path} is a {t}: expected an integer, got {value!r}")
    low, high = (t.low, t.high) if isinstance(t, SubrangeT) else (base.low, base.high)
    if not low <= value <= high:
        raise ValueError(f"{path} is a {t}: {value} is out of range {low}..{high}")
    return value
