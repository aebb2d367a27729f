"""The IEC standard functions: their signatures (for the checker) and inline Python (for codegen).

Each function resolves its argument types to a result type and the types the arguments are
converted to; `emit` then builds one Python expression from the converted argument code.
Conversions between elementary types live here too, since `*_TO_*` and implicit widening share them.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace

from plc_runtime.lang.types import (
    ANY_INT,
    ANY_REAL,
    DATES,
    DINT,
    ELEMENTARY,
    INT,
    LREAL,
    REAL,
    STRING,
    Elementary,
    EnumT,
    Type,
    base_of,
    common,
    is_kind,
    is_string,
    widens,
)
from plc_runtime.lang.values import DAY_US

Resolved = tuple[Type, list[Type]]
_SIMPLE = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*|\(?-?\d+(\.\d+)?(e[+-]?\d+)?\)?")


def is_simple(code: str) -> bool:
    """A name or a number: cheap and side-effect free, so generated code may evaluate it twice."""
    return _SIMPLE.fullmatch(code) is not None


def wrap(code: str, t: Type) -> str:
    """Bring an integer expression back into the range of `t` (two's complement wrap-around)."""
    t = base_of(t)
    if not isinstance(t, Elementary) or t.kind not in ("INT", "BIT") or t is ANY_INT:
        return code
    mask = (1 << t.bits) - 1
    if not t.signed:
        return f"(({code}) & {mask:#x})"
    half = 1 << (t.bits - 1)
    return f"(((({code}) + {half:#x}) & {mask:#x}) - {half:#x})"


def fits(src: Type, dst: Type) -> bool:
    """Every value of integer type `src` is a value of integer type `dst`."""
    src, dst = base_of(src), base_of(dst)
    if src is ANY_INT or not (isinstance(src, Elementary) and isinstance(dst, Elementary)):
        return src is not ANY_INT
    if src.kind == "BOOL":
        return True
    return dst.low <= src.low and src.high <= dst.high


def convertible(src: Type, dst: Type) -> bool:
    """Whether `<src>_TO_<dst>` exists: dates convert among themselves (DT to DATE or TOD), to STRING
    and both ways to the integer and bit-string types (as CODESYS and MatIEC do: DT_TO_LINT,
    UDINT_TO_DT); everything else elementary converts both ways."""
    src, dst = base_of(src), base_of(dst)
    if is_kind(src, *DATES) or is_kind(dst, *DATES):
        return (
            src is dst
            or is_string(dst)
            or (src.name == "DT" and dst.name in ("DATE", "TOD"))
            or is_kind(src, "INT", "BIT")
            or is_kind(dst, "INT", "BIT")
        )
    return True


def convert(code: str, src: Type, dst: Type) -> str:
    """Python expression converting a value of `src` to `dst` (explicit `*_TO_*` semantics)."""
    src, dst = base_of(src), base_of(dst)
    if src is dst:
        return code
    if is_kind(src, *DATES):
        if is_string(dst):
            return f"_format_date({src.name!r}, {code})"
        if is_kind(dst, "INT", "BIT"):  # CODESYS: DATE and DT in seconds since 1970, TOD in ms
            return wrap(f"(({code}) // {1000 if src.name == 'TOD' else 1_000_000})", dst)
        return f"(({code}) % {DAY_US})" if dst.name == "TOD" else f"(({code}) // {DAY_US} * {DAY_US})"
    if isinstance(src, EnumT):
        src = INT
    if is_kind(dst, *DATES):  # from an integer, in the units above
        if dst.name == "TOD":
            return f"((({code}) * 1000) % {DAY_US})"
        if dst.name == "DATE":
            return f"(({code}) // 86400 * {DAY_US})"
        return f"(({code}) * 1_000_000)"
    if is_string(dst):
        if is_kind(src, "BOOL"):
            return f"('TRUE' if {code} else 'FALSE')"
        if is_kind(src, "TIME"):
            return f"_format_time({code})"
        if is_kind(src, "REAL"):
            return f"repr(float({code}))"
        return code if is_string(src) else f"str({code})"
    assert isinstance(dst, Elementary)
    if dst.kind == "BOOL":
        if is_string(src):
            return f"(({code}).strip().upper() in ('TRUE', '1'))"
        return f"(({code}) != 0)"
    if dst.kind in ("INT", "BIT"):
        if is_kind(src, "BOOL"):
            return f"int({code})"
        if is_kind(src, "REAL"):
            return wrap(f"_round({code})", dst)
        if is_kind(src, "TIME"):
            return wrap(f"_trunc(({code}) / 1000)", dst)
        if is_string(src):
            return wrap(f"_parse_int({code})", dst)
        return code if fits(src, dst) else wrap(code, dst)
    if dst.kind == "REAL":
        if is_kind(src, "TIME"):
            inner = f"(({code}) / 1000.0)"
        elif is_string(src):
            inner = f"_parse_real({code})"
        elif is_kind(src, "REAL") or _exact_in(src, dst):
            inner = code  # a Python int of at most 24 (REAL) or 53 (LREAL) bits is exact as a float
        else:
            inner = f"float({code})"
        return inner if dst is not REAL or src is REAL or _exact_in(src, dst) else f"_to_real({inner})"
    if dst.kind == "TIME":
        if is_kind(src, "REAL"):
            return f"_round(({code}) * 1000)"
        if is_kind(src, "TIME"):
            return code
        return f"(({code}) * 1000)"
    raise ValueError(f"no conversion from {src} to {dst}")


def _exact_in(src: Type, dst: Elementary) -> bool:
    """Every integer of type `src` is exactly representable in floating-point type `dst`."""
    return (
        isinstance(src, Elementary)
        and src.kind in ("BOOL", "INT", "BIT")
        and src is not ANY_INT
        and src.bits <= (24 if dst.bits == 32 else 53)
    )


def coerce(code: str, src: Type, dst: Type) -> str:
    """Implicit widening needs no code: Python ints mix with floats, and the widening integer
    types all fit exactly (a REAL store makes the value a float; `to_python` does for reads).
    A BOOL stored in an integer (warning W002) becomes 0 or 1."""
    if is_kind(src, "BOOL") and is_kind(dst, "INT", "BIT"):
        return f"int({code})"
    return code


@dataclass(frozen=True)
class StdFunc:
    """One standard function. `params` are the formal names; `extensible` allows more inputs."""

    name: str
    params: tuple[str, ...]
    resolve: Callable[[list[Type]], Resolved | str]
    emit: Callable[[list[str], list[Type], Type], str]
    extensible: bool = False
    # (code, message) of the warning for what `resolve` accepted beyond IEC 61131-3, if it did
    lenient: Callable[[list[Type]], tuple[str, str] | None] = lambda types: None


def _common_all(types: list[Type]) -> Type | None:
    result: Type | None = types[0]
    for t in types[1:]:
        result = common(result, t) if result is not None else None
    return result


def _same(pred: Callable[[Type], bool], what: str) -> Callable[[list[Type]], Resolved | str]:
    def resolve(types: list[Type]) -> Resolved | str:
        for t in types:
            if not pred(t):
                return f"needs {what} arguments, got {t}"
        result = _common_all(types)
        if result is None:
            return "arguments have incompatible types " + ", ".join(map(str, types)) + " (convert them first)"
        return result, [result] * len(types)

    return resolve


def real_result(t: Type) -> Type:
    if t is ANY_INT or t is ANY_REAL:
        return ANY_REAL
    if is_kind(t, "REAL"):
        return base_of(t)
    return REAL if t.name in ("SINT", "INT", "USINT", "UINT") else LREAL


def _math(pyfunc: str) -> StdFunc:
    def resolve(types: list[Type]) -> Resolved | str:
        if not is_kind(types[0], "INT", "REAL"):
            return f"needs a number, got {types[0]}"
        result = real_result(types[0])
        return result, [result]

    return StdFunc("", ("IN",), resolve, lambda c, t, r: f"{pyfunc}({c[0]})")


def _shift(kind: str) -> StdFunc:
    def resolve(types: list[Type]) -> Resolved | str:
        if not is_kind(types[0], "BIT", "INT"):
            return f"needs a bit string (BYTE, WORD, DWORD, LWORD) to shift, got {types[0]}"
        if not is_kind(types[1], "INT"):
            return f"needs an integer shift count, got {types[1]}"
        return base_of(types[0]), [base_of(types[0]), types[1]]

    def emit(c: list[str], t: list[Type], r: Type) -> str:
        bits = r.bits if isinstance(r, Elementary) and r is not ANY_INT else 64
        mask = (1 << bits) - 1
        x, n = c
        signed = isinstance(r, Elementary) and r.signed and r is not ANY_INT
        if kind == "SHR":
            return f"({x} >> {n})"  # arithmetic on a signed integer, as MatIEC's C does
        if signed:  # on the two's complement bit pattern (warning W004), read back signed
            x = f"({x} & {mask:#x})"
        if kind == "SHL":
            code = f"(({x} << {n}) & {mask:#x})"
        elif kind == "ROL":
            code = f"_rol({x}, {n}, {bits})"
        else:
            code = f"_rol({x}, {bits} - ({n}) % {bits}, {bits})"
        return wrap(code, r) if signed else code

    def lenient(types: list[Type]) -> tuple[str, str] | None:
        if is_kind(types[0], "BIT") or types[0] is ANY_INT:
            return None
        return "W004", (
            f"shifts an integer ({types[0]}): IEC 61131-3 shifts bit strings (ANY_BIT) only; "
            "CODESYS and MatIEC shift its two's complement bits"
        )

    return StdFunc("", ("IN", "N"), resolve, emit, lenient=lenient)


def _string_fn(params: tuple[str, ...], arg_types: tuple[Type, ...], result: Type, template: str) -> StdFunc:
    def resolve(types: list[Type]) -> Resolved | str:
        for t, want in zip(types, arg_types, strict=False):
            if is_string(want) and not is_string(t):
                return f"needs a STRING, got {t}"
            if not is_string(want) and not is_kind(t, "INT"):
                return f"needs an integer, got {t}"
        return result, list(arg_types)

    return StdFunc("", params, resolve, lambda c, t, r: template.format(*c))


def _sel(types: list[Type]) -> Resolved | str:
    if not is_kind(types[0], "BOOL", "INT", "BIT"):
        return f"needs a BOOL selector G, got {types[0]}"
    result = common(types[1], types[2])
    if result is None:
        return f"IN0 and IN1 have incompatible types {types[1]} and {types[2]}"
    return result, [base_of(types[0]), result, result]


def _sel_lenient(types: list[Type]) -> tuple[str, str] | None:
    if is_kind(types[0], "BOOL"):
        return None
    return "W003", (
        f"has an integer selector G ({types[0]}): IEC 61131-3 wants a BOOL; CODESYS and MatIEC "
        "choose IN1 when G is not 0"
    )


def _mux(types: list[Type]) -> Resolved | str:
    if not is_kind(types[0], "INT"):
        return f"needs an integer selector K, got {types[0]}"
    result = _common_all(types[1:])
    if result is None:
        return "inputs have incompatible types " + ", ".join(map(str, types[1:]))
    return result, [types[0]] + [result] * (len(types) - 1)


def _trunc_to(target: Type) -> StdFunc:
    def resolve(types: list[Type]) -> Resolved | str:
        if not is_kind(types[0], "REAL"):
            return f"needs a REAL or LREAL, got {types[0]}"
        return target, [types[0]]

    return StdFunc("", ("IN",), resolve, lambda c, t, r: wrap(f"_trunc({c[0]})", r))


def _abs(types: list[Type]) -> Resolved | str:
    if not is_kind(types[0], "INT", "REAL", "TIME"):
        return f"needs a number, got {types[0]}"
    return base_of(types[0]), [types[0]]


def _expt(types: list[Type]) -> Resolved | str:
    if not is_kind(types[0], "INT", "REAL") or not is_kind(types[1], "INT", "REAL"):
        return f"needs numbers, got {types[0]} and {types[1]}"
    return real_result(types[0]), [real_result(types[0]), types[1]]


def _atan2(types: list[Type]) -> Resolved | str:
    """ATAN2(Y, X): the angle of the point (X, Y) in radians, -pi..pi. Not in IEC 61131-3's
    tables; dialects that have it take Y first, as C does."""
    if not is_kind(types[0], "INT", "REAL") or not is_kind(types[1], "INT", "REAL"):
        return f"needs numbers, got {types[0]} and {types[1]}"
    both = common(types[0], types[1])
    result = real_result(both) if both is not None else LREAL
    return result, [result, result]


def _move(types: list[Type]) -> Resolved | str:
    return base_of(types[0]), [types[0]]


def _elementary(t: Type) -> bool:
    """ANY_ELEMENTARY, what MAX, MIN and LIMIT take: every type the comparisons order (not an
    enumeration, whose values compare only with = and <>)."""
    return is_kind(t, "INT", "BIT", "REAL", "TIME", "BOOL", *DATES) or is_string(t)


_any_of = _same(_elementary, "elementary (number, bit string, BOOL, TIME, date or STRING)")


def _limit_emit(c: list[str], t: list[Type], r: Type) -> str:
    mn, x, mx = c
    if all(is_simple(code) for code in c):
        return f"({mn} if {x} < {mn} else {mx} if {x} > {mx} else {x})"
    return f"_limit({mn}, {x}, {mx})"


_TABLE: dict[str, StdFunc] = {
    "ABS": StdFunc("", ("IN",), _abs, lambda c, t, r: wrap(f"abs({c[0]})", r)),
    "SQRT": _math("_sqrt"),
    "LN": _math("_ln"),
    "LOG": _math("_log10"),
    "EXP": _math("_exp"),
    "SIN": _math("_sin"),
    "COS": _math("_cos"),
    "TAN": _math("_tan"),
    "ASIN": _math("_asin"),
    "ACOS": _math("_acos"),
    "ATAN": _math("_atan"),
    "ATAN2": StdFunc("", ("Y", "X"), _atan2, lambda c, t, r: f"_atan2({c[0]}, {c[1]})"),
    "EXPT": StdFunc("", ("IN1", "IN2"), _expt, lambda c, t, r: f"_expt({c[0]}, {c[1]})"),
    "MOVE": StdFunc("", ("IN",), _move, lambda c, t, r: c[0]),
    "MAX": StdFunc("", ("IN1", "IN2"), _any_of, lambda c, t, r: f"max({', '.join(c)})", extensible=True),
    "MIN": StdFunc("", ("IN1", "IN2"), _any_of, lambda c, t, r: f"min({', '.join(c)})", extensible=True),
    "LIMIT": StdFunc("", ("MN", "IN", "MX"), _any_of, _limit_emit),
    "SEL": StdFunc(
        "", ("G", "IN0", "IN1"), _sel, lambda c, t, r: f"({c[2]} if {c[0]} else {c[1]})", lenient=_sel_lenient
    ),
    "MUX": StdFunc(
        "", ("K", "IN0", "IN1"), _mux, lambda c, t, r: f"_mux({c[0]}, ({', '.join(c[1:])},))", extensible=True
    ),
    "SHL": _shift("SHL"),
    "SHR": _shift("SHR"),
    "ROL": _shift("ROL"),
    "ROR": _shift("ROR"),
    "TRUNC": _trunc_to(DINT),
    "LEN": _string_fn(("IN",), (STRING,), INT, "len({0})"),
    "LEFT": _string_fn(("IN", "L"), (STRING, INT), STRING, "{0}[:max(0, {1})]"),
    "RIGHT": _string_fn(("IN", "L"), (STRING, INT), STRING, "({0}[len({0}) - {1}:] if {1} > 0 else '')"),
    "MID": _string_fn(
        ("IN", "L", "P"), (STRING, INT, INT), STRING, "{0}[max(0, {2} - 1):max(0, {2} - 1 + {1})]"
    ),
    "FIND": _string_fn(("IN1", "IN2"), (STRING, STRING), INT, "({0}.find({1}) + 1)"),
    "INSERT": _string_fn(("IN1", "IN2", "P"), (STRING, STRING, INT), STRING, "({0}[:{2}] + {1} + {0}[{2}:])"),
    "DELETE": _string_fn(
        ("IN", "L", "P"), (STRING, INT, INT), STRING, "({0}[:max(0, {2} - 1)] + {0}[max(0, {2} - 1) + {1}:])"
    ),
    "REPLACE": _string_fn(
        ("IN1", "IN2", "L", "P"),
        (STRING, STRING, INT, INT),
        STRING,
        "({0}[:max(0, {3} - 1)] + {1} + {0}[max(0, {3} - 1) + {2}:])",
    ),
    "CONCAT_DATE_TOD": StdFunc(
        "", ("IN1", "IN2"), lambda t: _concat_date_tod(t), lambda c, t, r: f"({c[0]} + {c[1]})"
    ),
    "CONCAT": StdFunc(
        "",
        ("IN1", "IN2"),
        _same(is_string, "STRING"),
        lambda c, t, r: "(" + " + ".join(c) + ")",
        extensible=True,
    ),
}


def _concat_date_tod(types: list[Type]) -> Resolved | str:
    if base_of(types[0]).name != "DATE" or base_of(types[1]).name != "TOD":
        return f"needs a DATE and a TOD, got {types[0]} and {types[1]}"
    return ELEMENTARY["DT"], [ELEMENTARY["DATE"], ELEMENTARY["TOD"]]


_CONVERSION = re.compile(r"(?:(\w+?)_)?TO_(\w+)")
_BCD_PAIRS = {"BYTE": "USINT", "WORD": "UINT", "DWORD": "UDINT", "LWORD": "ULINT"}
_FROM_BCD = re.compile(r"(BYTE|WORD|DWORD|LWORD)_BCD_TO_(USINT|UINT|UDINT|ULINT)")
_TO_BCD = re.compile(r"(USINT|UINT|UDINT|ULINT)_TO_BCD_(BYTE|WORD|DWORD|LWORD)")
# the 2nd edition's names, which Beremiz and MatIEC keep: BCD_TO_UINT reads a WORD, UINT_TO_BCD writes one
_BCD_ED2 = re.compile(r"BCD_TO_(USINT|UINT|UDINT|ULINT)|(USINT|UINT|UDINT|ULINT)_TO_BCD")
_BCD_OF = {number: bits for bits, number in _BCD_PAIRS.items()}


def _bcd(name: str, src: Type, dst: Type) -> StdFunc:
    """The 3rd edition's BCD conversions (table 22): WORD_BCD_TO_UINT reads each nibble as a
    decimal digit, UINT_TO_BCD_WORD writes them; a bad digit or too many digits faults the scan."""

    def emit(c: list[str], t: list[Type], r: Type) -> str:
        if is_kind(dst, "BIT"):
            return f"_to_bcd({c[0]}, {dst.bits if isinstance(dst, Elementary) else 64}, {name!r})"
        return f"_from_bcd({c[0]}, {name!r})"

    return StdFunc(name, ("IN",), lambda types: (dst, [src]), emit)


_TRUNC = re.compile(r"(?:\w+_)?TRUNC_(\w+)")
_CONVERTIBLE = {**ELEMENTARY, "STRING": STRING}


def _conversion(src: Type | None, dst: Type) -> StdFunc:
    def resolve(types: list[Type]) -> Resolved | str:
        actual = base_of(types[0])
        if (
            src is not None
            and actual is not src
            and not (actual is ANY_INT and is_kind(src, "INT", "BIT"))
            and not (actual is ANY_REAL and is_kind(src, "REAL"))
            and not widens(actual, src)
        ):
            return f"needs an argument of type {src}, got {types[0]}"
        if not convertible(src or actual, dst):
            return f"cannot convert {src or actual} to {dst}"
        return dst, [src or actual]

    def emit(c: list[str], t: list[Type], r: Type) -> str:
        return convert(c[0], t[0], r)

    return StdFunc("", ("IN",), resolve, emit)


@dataclass(frozen=True)
class OperatorFunc:
    """A standard function that names an operator (IEC 61131-3 tables of arithmetic, bitwise,
    comparison and time functions: `ADD(a, b)` is `a + b`, `GT(a, b, c)` is `a > b AND b > c`),
    so it is checked and compiled as that expression and the two forms cannot differ. `kinds` are
    the type kinds each input must have (the typed time functions), empty for the overloaded ones."""

    name: str
    op: str
    params: tuple[str, ...]
    extensible: bool = False
    kinds: tuple[tuple[str, ...], ...] = ()


_TWO = ("IN1", "IN2")
_ANY_NUM = ("INT", "REAL")
OPERATORS: dict[str, OperatorFunc] = {
    f.name: f
    for f in (
        OperatorFunc("ADD", "+", _TWO, True),
        OperatorFunc("MUL", "*", _TWO, True),
        OperatorFunc("SUB", "-", _TWO),
        OperatorFunc("DIV", "/", _TWO),
        OperatorFunc("MOD", "MOD", _TWO),
        OperatorFunc("AND", "AND", _TWO, True),
        OperatorFunc("OR", "OR", _TWO, True),
        OperatorFunc("XOR", "XOR", _TWO, True),
        OperatorFunc("NOT", "NOT", ("IN",)),
        OperatorFunc("GT", ">", _TWO, True),
        OperatorFunc("GE", ">=", _TWO, True),
        OperatorFunc("EQ", "=", _TWO, True),
        OperatorFunc("LE", "<=", _TWO, True),
        OperatorFunc("LT", "<", _TWO, True),
        OperatorFunc("NE", "<>", _TWO),
        OperatorFunc("ADD_TIME", "+", _TWO, kinds=(("TIME",), ("TIME",))),
        OperatorFunc("SUB_TIME", "-", _TWO, kinds=(("TIME",), ("TIME",))),
        OperatorFunc("MUL_TIME", "*", _TWO, kinds=(("TIME",), _ANY_NUM)),
        OperatorFunc("DIV_TIME", "/", _TWO, kinds=(("TIME",), _ANY_NUM)),
        OperatorFunc("ADD_TOD_TIME", "+", _TWO, kinds=(("TOD",), ("TIME",))),
        OperatorFunc("ADD_DT_TIME", "+", _TWO, kinds=(("DT",), ("TIME",))),
        OperatorFunc("SUB_TOD_TIME", "-", _TWO, kinds=(("TOD",), ("TIME",))),
        OperatorFunc("SUB_DT_TIME", "-", _TWO, kinds=(("DT",), ("TIME",))),
        OperatorFunc("SUB_DATE_DATE", "-", _TWO, kinds=(("DATE",), ("DATE",))),
        OperatorFunc("SUB_TOD_TOD", "-", _TWO, kinds=(("TOD",), ("TOD",))),
        OperatorFunc("SUB_DT_DT", "-", _TWO, kinds=(("DT",), ("DT",))),
    )
}


def lookup(name: str) -> StdFunc | None:
    """The standard function called `name` (upper case), including every `<T>_TO_<T>` conversion."""
    fn = _TABLE.get(name)
    if fn is not None:
        return replace(fn, name=name)
    for pattern, bit in ((_FROM_BCD, 1), (_TO_BCD, 2)):
        m = pattern.fullmatch(name)
        if m and _BCD_PAIRS[m.group(bit)] == m.group(3 - bit):
            return _bcd(name, ELEMENTARY[m.group(1)], ELEMENTARY[m.group(2)])
    m = _BCD_ED2.fullmatch(name)
    if m:
        number = m.group(1) or m.group(2)
        bits, value = ELEMENTARY[_BCD_OF[number]], ELEMENTARY[number]
        return _bcd(name, bits, value) if m.group(1) else _bcd(name, value, bits)
    m = _TRUNC.fullmatch(name)
    if m and m.group(1) in ELEMENTARY and is_kind(ELEMENTARY[m.group(1)], "INT"):
        return _trunc_to(ELEMENTARY[m.group(1)])
    m = _CONVERSION.fullmatch(name)
    if m and (m.group(1) is None or m.group(1) in _CONVERTIBLE) and m.group(2) in _CONVERTIBLE:
        return _conversion(_CONVERTIBLE.get(m.group(1) or ""), _CONVERTIBLE[m.group(2)])
    return None
