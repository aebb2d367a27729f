"""What the checker learns about a program and the code generator and loader use.

This is also the engine's view of a compiled project: every variable with its IEC type, section,
RETAIN flag and %I/%Q/%M location; the configuration's tasks and which program runs with which.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from typing import Any

from plc_runtime.lang import ast
from plc_runtime.lang.diagnostics import Span
from plc_runtime.lang.types import ArrayT, FbT, Type

_LOCATION = re.compile(r"%([IQM])([XBWDL]?)(\*|\d+(?:\.\d+)*)")
# Bits per location size prefix; "X" is one bit (%I0.0 is %IX0.0); "*" is a size still to be assigned.
SIZE_BITS = {"X": 1, "B": 8, "W": 16, "D": 32, "L": 64, "*": 0}
SIZES = tuple(size for size, bits in SIZE_BITS.items() if bits)  # the sizes a complete address has
# The first names of the runtime's read-only status tags (`_PLC.STATE`, `_TASK.<task>.CYCLES`,
# `_DEV.<device>.OK`: plc_runtime/engine/access.py), which no top-level variable may take.
STATUS_ROOTS = ("_PLC", "_TASK", "_DEV")


@dataclass(frozen=True)
class Location:
    """A direct address: area I/Q/M, size X/B/W/D/L, numeric indices.

    `%IX*` / `%Q*` (an address assigned later, as the standard allows in declarations) have no
    indices; `%Q*` also has size "*".
    """

    area: str
    size: str
    indices: tuple[int, ...]

    @classmethod
    def parse(cls, text: str) -> Location:
        m = _LOCATION.fullmatch(text.upper())
        if not m:
            raise ValueError(text)
        if m.group(3) == "*":
            return cls(m.group(1), m.group(2) or "*", ())
        return cls(m.group(1), m.group(2) or "X", tuple(int(p) for p in m.group(3).split(".")))

    @property
    def partial(self) -> bool:
        return not self.indices

    @property
    def complete(self) -> bool:
        """A whole address: byte.bit for a bit, one index for the other sizes (not %IX*, %IX0, %IW0.1)."""
        return len(self.indices) == (2 if self.size == "X" else 1)

    @property
    def bit_in_range(self) -> bool:
        """A bit address's bit number is 0..7 (any other address has none to check)."""
        return self.size != "X" or len(self.indices) < 2 or self.indices[1] <= 7

    @property
    def flat(self) -> int:
        """Element index in its area and size: bits count byte * 8 + bit, other sizes their index."""
        return self.indices[0] * 8 + self.indices[1] if self.size == "X" else self.indices[0]

    @property
    def bits(self) -> int:
        return SIZE_BITS[self.size]

    @property
    def words(self) -> int:
        """16-bit registers one element takes in a Modbus register table: 0 for a bit or a byte."""
        return self.bits // 16

    @staticmethod
    def elements(size: str, indices: int) -> int:
        """Elements of `size` addressed by indices 0..indices-1: a bit index is a byte of 8."""
        return indices * 8 if size == "X" else indices

    def __str__(self) -> str:
        size = "" if self.size == "*" else self.size
        return f"%{self.area}{size}{'.'.join(map(str, self.indices)) if self.indices else '*'}"


@dataclass
class Var:
    """A declared variable. `init` is the constant-folded initial value (None: the type's default)."""

    name: str
    type: Type
    section: str
    constant: bool
    retain: bool
    location: Location | None
    init: Any
    span: Span
    symbol: str | None = None  # the declaration's {attribute 'symbol'}: "read", "readwrite" or none


@dataclass
class PouInfo:
    name: str
    kind: str  # PROGRAM, FUNCTION_BLOCK, FUNCTION
    vars: dict[str, Var]
    return_type: Type | None
    body: list[ast.Stmt]
    span: Span
    fb_type: FbT | None = None

    @property
    def params(self) -> list[Var]:
        return [v for v in self.vars.values() if v.section in ("VAR_INPUT", "VAR_IN_OUT", "VAR_OUTPUT")]


@dataclass(frozen=True)
class TaskInfo:
    name: str
    interval_us: int | None  # None: an event (SINGLE) task or a free-running one
    priority: int
    resource: str


@dataclass(frozen=True)
class ProgramInstanceInfo:
    name: str
    type_name: str
    task: str | None
    resource: str
    retain: bool


@dataclass
class ConfigInfo:
    name: str
    globals: dict[str, Var]
    tasks: list[TaskInfo]
    programs: list[ProgramInstanceInfo]
    span: Span


@dataclass
class CheckedProject:
    """A checked set of source files."""

    pous: dict[str, PouInfo] = field(default_factory=dict)
    types: dict[str, Type] = field(default_factory=dict)
    configurations: dict[str, ConfigInfo] = field(default_factory=dict)

    def externals(self, pou: str) -> dict[str, Var]:
        """The VAR_EXTERNALs a POU needs, its own and those of the user blocks it instantiates."""
        found: dict[str, Var] = {}
        pending, seen = [pou], set()
        while pending:
            info = self.pous.get(pending.pop())
            if info is None or info.name in seen:
                continue
            seen.add(info.name)
            for v in info.vars.values():
                t = v.type.element if isinstance(v.type, ArrayT) else v.type
                if v.section == "VAR_EXTERNAL":
                    found.setdefault(v.name, v)
                elif isinstance(t, FbT) and t.cls is None:
                    pending.append(t.name)
        return found

    def standalone_globals(self, pou: str) -> dict[str, Var]:
        """The globals of a PROGRAM run on its own: its VAR_EXTERNALs, each with the initial value
        and RETAIN of the configuration's VAR_GLOBAL of that name and type (a configuration running
        the program first), so the program reads what it reads inside that configuration."""
        confs = sorted(
            self.configurations.values(), key=lambda c: all(p.type_name != pou for p in c.programs)
        )
        found = self.externals(pou)
        for name, var in found.items():
            for conf in confs:
                glob = conf.globals.get(name)
                if glob is not None and str(glob.type) == str(var.type):
                    found[name] = replace(var, init=glob.init, retain=glob.retain)
                    break
        return found
