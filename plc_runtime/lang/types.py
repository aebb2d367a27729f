"""The IEC type model the checker and code generator share.

`str(t)` is the exact IEC spelling of a type (e.g. `ARRAY[1..3] OF REAL`); two variables whose
types print the same hold interchangeable values, which is what online change compares.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field


@dataclass(eq=False)
class Type:
    name: str

    def __str__(self) -> str:
        return self.name


UNCHECKED = Type("<unchecked>")  # the type of an expression the checker has not visited


@dataclass(eq=False)
class Elementary(Type):
    """kind: BOOL, INT (signed/unsigned integers), BIT (BYTE..LWORD), REAL, TIME, STRING."""

    kind: str
    bits: int = 0
    signed: bool = False

    @property
    def low(self) -> int:
        return -(1 << (self.bits - 1)) if self.signed else 0

    @property
    def high(self) -> int:
        return (1 << (self.bits - 1)) - 1 if self.signed else (1 << self.bits) - 1


@dataclass(eq=False)
class StringT(Type):
    length: int = 254

    def __str__(self) -> str:
        return f"STRING[{self.length}]"


@dataclass(eq=False)
class ArrayT(Type):
    dims: tuple[tuple[int, int], ...] = ()
    element: Type | None = None

    def __str__(self) -> str:
        bounds = ", ".join(f"{lo}..{hi}" for lo, hi in self.dims)
        return f"ARRAY[{bounds}] OF {self.element}"


@dataclass(eq=False)
class StructT(Type):
    """`defaults` holds the fields' declared initial values (constant-folded)."""

    fields: dict[str, Type] = field(default_factory=dict)
    defaults: dict[str, object] = field(default_factory=dict)


@dataclass(eq=False)
class EnumT(Type):
    """Values are ints at run time; `default` is the declared initial value (else the first)."""

    values: dict[str, int] = field(default_factory=dict)
    default: int | None = None

    def value_name(self, value: int) -> str:
        for name, v in self.values.items():
            if v == value:
                return name
        return str(value)


@dataclass(eq=False)
class SubrangeT(Type):
    base: Type | None = None  # an integer type (Elementary, or the subrange a subrange narrows)
    low: int = 0
    high: int = 0
    default: int | None = None  # a TYPE's initial value (`INT (0..100) := 50`); else `low`

    def __str__(self) -> str:
        return f"{self.base}({self.low}..{self.high})"


@dataclass(eq=False)
class FbT(Type):
    """A function block type, from the library (`cls` set) or from user code (`locals`: its VARs)."""

    inputs: dict[str, Type] = field(default_factory=dict)
    outputs: dict[str, Type] = field(default_factory=dict)
    inouts: dict[str, Type] = field(default_factory=dict)
    cls: type | None = None
    locals: dict[str, Type] = field(default_factory=dict)
    symbols: dict[str, str] = field(default_factory=dict)  # member -> its {attribute 'symbol'} access


def _e(name: str, kind: str, bits: int = 0, signed: bool = False) -> Elementary:
    return Elementary(name, kind, bits, signed)


ELEMENTARY: dict[str, Elementary] = {
    t.name: t
    for t in (
        _e("BOOL", "BOOL", 1),
        _e("SINT", "INT", 8, True),
        _e("INT", "INT", 16, True),
        _e("DINT", "INT", 32, True),
        _e("LINT", "INT", 64, True),
        _e("USINT", "INT", 8),
        _e("UINT", "INT", 16),
        _e("UDINT", "INT", 32),
        _e("ULINT", "INT", 64),
        _e("BYTE", "BIT", 8),
        _e("WORD", "BIT", 16),
        _e("DWORD", "BIT", 32),
        _e("LWORD", "BIT", 64),
        _e("REAL", "REAL", 32),
        _e("LREAL", "REAL", 64),
        _e("TIME", "TIME", 64, True),
        _e("LTIME", "TIME", 64, True),
        _e("DATE", "DATE", 64, True),
        _e("TOD", "TOD", 64, True),
        _e("DT", "DT", 64, True),
    )
}
BOOL, INT, DINT, LINT, REAL, LREAL, TIME = (
    ELEMENTARY[n] for n in ("BOOL", "INT", "DINT", "LINT", "REAL", "LREAL", "TIME")
)
STRING = StringT("STRING", 254)
# Untyped numeric literals take the type their context needs (IEC "ANY_INT"/"ANY_REAL" constants).
ANY_INT = _e("ANY_INT", "INT", 64, True)
ANY_REAL = _e("ANY_REAL", "REAL", 64)
ELEMENTARY["TIME_OF_DAY"], ELEMENTARY["DATE_AND_TIME"] = ELEMENTARY["TOD"], ELEMENTARY["DT"]
DATES = ("DATE", "TOD", "DT")

WIDENS_TO: dict[str, frozenset[str]] = {
    k: frozenset(v.split())
    for k, v in {
        "SINT": "INT DINT LINT REAL LREAL",
        "INT": "DINT LINT REAL LREAL",
        "DINT": "LINT LREAL",
        "USINT": "UINT UDINT ULINT INT DINT LINT REAL LREAL",
        "UINT": "UDINT ULINT DINT LINT REAL LREAL",
        "UDINT": "ULINT LINT LREAL",
        "REAL": "LREAL",
        "BYTE": "WORD DWORD LWORD",
        "WORD": "DWORD LWORD",
        "DWORD": "LWORD",
        "TIME": "LTIME",
    }.items()
}


_LIBRARY_ARRAY = re.compile(r"ARRAY\[(-?\d+)\.\.(-?\d+)\] OF (\w+)")


def library_param_type(spelling: str) -> Type | None:
    """The type a library block's `Param.type` spells: elementary, STRING or a one-dimensional
    ARRAY[lo..hi] OF elementary; None for anything else."""
    name = spelling.upper()
    if name == "STRING":
        return STRING
    match = _LIBRARY_ARRAY.fullmatch(name)
    if match is None:
        return ELEMENTARY.get(name)
    element = ELEMENTARY.get(match[3])
    lo, hi = int(match[1]), int(match[2])
    return ArrayT("ARRAY", ((lo, hi),), element) if element is not None and lo <= hi else None


def base_of(t: Type) -> Type:
    """A subrange behaves as its base type in expressions."""
    return t.base if isinstance(t, SubrangeT) and t.base is not None else t


def is_kind(t: Type, *kinds: str) -> bool:
    t = base_of(t)
    return isinstance(t, Elementary) and t.kind in kinds


def is_string(t: Type) -> bool:
    return isinstance(t, StringT)


def widens(src: Type, dst: Type) -> bool:
    """Implicit conversion allowed by IEC (widening only)."""
    src, dst = base_of(src), base_of(dst)
    if src is dst:
        return True
    if src is ANY_INT:
        return is_kind(dst, "INT", "BIT", "REAL")
    if src is ANY_REAL:
        return is_kind(dst, "REAL")
    if is_string(src) and is_string(dst):
        return True
    if isinstance(src, ArrayT) and isinstance(dst, ArrayT):
        return src.dims == dst.dims and str(src.element) == str(dst.element)
    return dst.name in WIDENS_TO.get(src.name, ()) if isinstance(src, Elementary) else False


def common(a: Type, b: Type) -> Type | None:
    """The type an operation on `a` and `b` is done in, or None when neither widens to the other."""
    a, b = base_of(a), base_of(b)
    if b is ANY_REAL:
        a, b = b, a
    if a is ANY_REAL and isinstance(b, Elementary) and b.kind == "INT":
        if b is ANY_INT:
            return ANY_REAL
        return REAL if "REAL" in WIDENS_TO.get(b.name, ()) else LREAL
    if widens(a, b):
        return b
    if widens(b, a):
        return a
    return None
