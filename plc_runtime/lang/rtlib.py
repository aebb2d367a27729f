"""The run-time library of generated code: the one fault type, the watchdog and a few helpers.

Helpers exist only where an inline expression cannot do the job (a value used twice, a check that
must raise with the POU and line). Everything here is bound into the generated module's namespace.
"""

from __future__ import annotations

import copy
import math

from plc_runtime.lang.values import format_date, format_time, to_real


class PlcFault(Exception):
    """A run-time fault of the user's program: the engine stops the PLC safely on it."""

    def __init__(self, pou: str, line: int, cause: str) -> None:
        super().__init__(f"fault in {pou} at line {line}: {cause}")
        self.pou = pou
        self.line = line
        self.cause = cause


class Watchdog:
    """The abort flag loop back-edges test (`if _wd.tripped`), settable from any thread.

    It does no timing itself: whoever runs the scan trips it when the scan outlives its budget (the
    engine's one monitor thread, plc_runtime/engine/watchdog.py), so a runaway loop ends with a
    `PlcFault` at its line instead of a hang.
    """

    def __init__(self) -> None:
        self.tripped = False

    def trip(self) -> None:
        self.tripped = True

    def fault(self, pou: str, line: int, what: str) -> None:
        self.tripped = False
        raise PlcFault(pou, line, f"watchdog: {what} exceeded its time budget")


def idiv(a: int, b: int, pou: str, line: int) -> int:
    """Integer division truncating toward zero, as IEC (and C) define it."""
    if b == 0:
        raise PlcFault(pou, line, "integer division by zero")
    q = abs(a) // abs(b)
    return q if (a < 0) == (b < 0) else -q


def imod(a: int, b: int, pou: str, line: int) -> int:
    """MOD with the sign of the dividend; MOD by zero is a fault like division."""
    if b == 0:
        raise PlcFault(pou, line, "integer division by zero (MOD 0)")
    r = abs(a) % abs(b)
    return -r if a < 0 else r


def fdiv(a: float, b: float) -> float:
    """IEEE division: x/0.0 is +-inf (NaN for 0/0) rather than a Python exception."""
    if b == 0:
        return math.nan if a == 0 or a != a else math.copysign(math.inf, a) * math.copysign(1.0, b)
    return a / b


def index_fault(pou: str, line: int, index: int, low: int, high: int) -> int:
    raise PlcFault(pou, line, f"array index {index} out of range {low}..{high}")


def ix(index: int, low: int, high: int, pou: str, line: int) -> int:
    """Offset of an array index computed by an expression, checked against the bounds."""
    if low <= index <= high:
        return index - low
    raise PlcFault(pou, line, f"array index {index} out of range {low}..{high}")


def range_fault(pou: str, line: int, value: int, low: int, high: int) -> int:
    raise PlcFault(pou, line, f"value {value} out of subrange {low}..{high}")


def round_int(x: float) -> int:
    """REAL to integer: round to nearest, ties to even (IEC 60559); NaN and inf give 0."""
    try:
        return round(x)
    except (OverflowError, ValueError):
        return 0


def trunc(x: float) -> int:
    return math.trunc(x) if math.isfinite(x) else 0


def parse_int(s: str) -> int:
    try:
        return int(s.strip().replace("_", ""), 0)
    except ValueError:
        return 0


def parse_real(s: str) -> float:
    try:
        return float(s.strip().replace("_", ""))
    except ValueError:
        return 0.0


def _domain(fn, low: float = -math.inf):
    """A math function that answers NaN/inf outside its domain, as IEEE arithmetic does."""

    def safe(x: float) -> float:
        try:
            return fn(x) if x >= low else math.nan
        except OverflowError:
            return math.inf
        except ValueError:
            return -math.inf if x == 0 else math.nan

    return safe


def expt(x: float, y: float) -> float:
    try:
        result = x**y
    except ZeroDivisionError:
        return math.inf
    except OverflowError:
        return math.inf
    return math.nan if isinstance(result, complex) else float(result)


def limit(mn, x, mx):
    return mn if x < mn else mx if x > mx else x


def mux(k: int, values: tuple):
    """MUX with K clamped into range (the standard leaves an out-of-range K as an error)."""
    return values[min(max(k, 0), len(values) - 1)]


def rol(x: int, n: int, bits: int) -> int:
    n %= bits
    return ((x << n) | (x >> (bits - n))) & ((1 << bits) - 1)


def from_bcd(x: int, name: str) -> int:
    """The number whose decimal digits are the nibbles of `x` (WORD_BCD_TO_UINT and friends); a
    nibble above 9 is no BCD digit, an error (a fault of the scan, as the standard says)."""
    value, scale, rest = 0, 1, x
    while rest:
        digit = rest & 0xF
        if digit > 9:
            raise ValueError(f"{name}: 16#{x:X} is not BCD (a digit {digit:X})")
        value, scale, rest = value + digit * scale, scale * 10, rest >> 4
    return value


def to_bcd(x: int, bits: int, name: str) -> int:
    """`x`'s decimal digits as nibbles (UINT_TO_BCD_WORD and friends); more digits than the bit
    string holds is an error."""
    if x >= 10 ** (bits // 4):
        raise ValueError(f"{name}: {x} has more than {bits // 4} decimal digits")
    return int(str(x), 16)


def real_cell() -> memoryview[float]:
    """A one-element binary32 buffer: storing into it and reading back rounds a REAL exactly
    (IEEE round to nearest even; beyond the range gives inf). A memoryview is the fastest such
    buffer (about 45 ns per store and read on CPython 3.11, against 70 ns for array('f'))."""
    return memoryview(bytearray(4)).cast("f")


NAMESPACE = {
    "_PlcFault": PlcFault,
    "_idiv": idiv,
    "_imod": imod,
    "_fdiv": fdiv,
    "_index_fault": index_fault,
    "_ix": ix,
    "_deepcopy": copy.deepcopy,
    "_range_fault": range_fault,
    "_round": round_int,
    "_trunc": trunc,
    "_parse_int": parse_int,
    "_parse_real": parse_real,
    "_format_time": format_time,
    "_format_date": format_date,
    "_to_real": to_real,
    "_sqrt": _domain(math.sqrt, 0.0),
    "_ln": _domain(math.log, 0.0),
    "_log10": _domain(math.log10, 0.0),
    "_exp": _domain(math.exp),
    "_sin": _domain(math.sin),
    "_cos": _domain(math.cos),
    "_tan": _domain(math.tan),
    "_asin": _domain(math.asin),
    "_acos": _domain(math.acos),
    "_atan": math.atan,
    "_atan2": math.atan2,
    "_expt": expt,
    "_limit": limit,
    "_mux": mux,
    "_rol": rol,
    "_from_bcd": from_bcd,
    "_to_bcd": to_bcd,
    "_real_cell": real_cell,
}
