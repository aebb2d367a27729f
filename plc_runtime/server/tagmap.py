"""The tag map: every exported variable and statistic with its Modbus table, address and encoding.

One pure function of the instance's variables and the settings, so the tag server and
`plclab tags` (and through it a SCADA import) always agree on the addresses. docs/tag-server.md
describes the rules; this module is their one implementation.
"""

from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING

from plc_runtime.engine.hooks import STATUS
from plc_runtime.lang.model import Location
from plc_runtime.modbus_tables import Table

if TYPE_CHECKING:
    from plc_runtime.loader import VarEntry
    from plc_runtime.project import Endpoint


class WordOrder(StrEnum):
    """Which register of a 32/64-bit value comes first (bytes inside a register are always big-endian)."""

    HIGH_FIRST = "high_first"
    LOW_FIRST = "low_first"


class TagMapError(ValueError):
    """The variables do not fit the address space (an automatic range ran past 65535)."""


# Encoding type -> (registers, struct format of the big-endian value). SINT/USINT/BYTE take a whole
# register (sign-extended for SINT); TIME is DINT milliseconds, LTIME is LINT microseconds.
ENCODINGS: dict[str, tuple[int, str]] = {
    "BOOL": (1, "?"),
    "SINT": (1, "h"),
    "INT": (1, "h"),
    "DINT": (2, "i"),
    "LINT": (4, "q"),
    "USINT": (1, "H"),
    "UINT": (1, "H"),
    "UDINT": (2, "I"),
    "ULINT": (4, "Q"),
    "BYTE": (1, "H"),
    "WORD": (1, "H"),
    "DWORD": (2, "I"),
    "LWORD": (4, "Q"),
    "REAL": (2, "f"),
    "LREAL": (4, "d"),
    "TIME": (2, "i"),
    "LTIME": (4, "q"),
}

ADDRESS_LIMIT = 65536
# The OpenPLC map: (area, size) -> (table, first address, registers per index); indices 0..1023.
OPENPLC_INDICES = 1024
OPENPLC_MAP: dict[tuple[str, str], tuple[Table, int, int]] = {
    ("I", "X"): (Table.DISCRETE_INPUT, 0, 1),
    ("Q", "X"): (Table.COIL, 0, 1),
    ("I", "W"): (Table.INPUT_REGISTER, 0, 1),
    ("Q", "W"): (Table.HOLDING_REGISTER, 0, 1),
    ("M", "W"): (Table.HOLDING_REGISTER, 1024, 1),
    ("M", "D"): (Table.HOLDING_REGISTER, 2048, 2),
    ("M", "L"): (Table.HOLDING_REGISTER, 4096, 4),
}
# The runtime's status tags (section STATUS: _PLC.*, _TASK.*, _DEV.*) are numbered from STATUS_START
# in input registers (a BOOL as a UINT 0/1: discrete inputs below 8192 belong to %IX); every other
# variable from AUTO_START, one counter per table, in declaration order.
STATUS_START = 4096
AUTO_START = 8192
_SUBRANGE = re.compile(r"(\w+)\(.*\)")


@dataclass(frozen=True)
class TagSettings:
    word_order: WordOrder = WordOrder.HIGH_FIRST
    writable: tuple[str, ...] = ()  # [tags] writable: the non-located variables a client may write

    @classmethod
    def of(cls, tags: Endpoint) -> TagSettings:
        """The settings of a project's [tags] table."""
        return cls(WordOrder(tags.word_order), tags.writable)


@dataclass(frozen=True)
class TagDef:
    """One tag. `registers` counts table entries (1 for a coil or discrete input)."""

    name: str
    type: str
    access: str  # "ro" or "rw"
    table: Table
    address: int
    registers: int
    word_order: WordOrder

    @property
    def writable(self) -> bool:
        return self.access == "rw"

    def record(self) -> dict[str, object]:
        """The tag as CSV/JSON fields (the word order is given once, in the export's metadata)."""
        return {"name": self.name, "type": self.type, "access": self.access, "table": str(self.table),
                "address": self.address, "registers": self.registers}  # fmt: skip


def encoding_type(type_text: str) -> str | None:
    """The ENCODINGS key of a leaf variable's type (VarEntry.type), or None when it is not exported.

    A leaf is elementary, a subrange `INT(0..100)`, a `STRING[n]` (not exported) or an enumeration
    (exported as INT, its integer value)."""
    if type_text in ENCODINGS:
        return type_text
    if type_text.startswith("STRING"):
        return None
    m = _SUBRANGE.fullmatch(type_text)
    if m:
        return m.group(1) if m.group(1) in ENCODINGS else None
    return "INT"


def read_only(entry: VarEntry) -> bool:
    """Inputs, constants and status tags: what a Modbus write must not set, and which go to the
    input tables."""
    located_input = entry.location is not None and entry.location.area == "I"
    return entry.constant or located_input or entry.section in ("VAR_INPUT", STATUS)


def exported_writable(entry: VarEntry, patterns: Sequence[re.Pattern]) -> bool:
    """Whether a Modbus client may write a variable that is not read-only by nature: a located one
    (%Q, %M) may; a program's internal one only when its declaration says
    {attribute 'symbol' := 'readwrite'}, or when a [tags] writable pattern matches it and its
    declaration does not say 'read'. Its table and address do not depend on this."""
    if entry.location is not None or entry.symbol == "readwrite":
        return True
    return entry.symbol != "read" and any(p.fullmatch(_plain(entry.path)) for p in patterns)


def writable_patterns(patterns: Sequence[str]) -> list[re.Pattern]:
    """[tags] writable patterns as expressions: `*` any run of characters, `?` one, the rest
    (brackets included: `A[1]` is an element) literal; case and spaces do not matter."""
    return [
        re.compile("".join({"*": ".*", "?": "."}.get(c) or re.escape(c) for c in _plain(p)), re.IGNORECASE)
        for p in patterns
    ]


def unmatched_patterns(variables: Sequence[VarEntry], patterns: Sequence[str]) -> list[str]:
    """The [tags] writable patterns that match no variable of the program: most likely a typo."""
    paths = [_plain(e.path) for e in variables if e.location is None]
    compiled = writable_patterns(patterns)
    return [p for p, rx in zip(patterns, compiled, strict=True) if not any(rx.fullmatch(x) for x in paths)]


def _plain(path: str) -> str:
    return "".join(path.split())


def tag_map(variables: Sequence[VarEntry], settings: TagSettings = TagSettings()) -> list[TagDef]:
    """Tags in the given (declaration) order; an OpenPLC address goes to the first variable at it."""
    nxt = {(status, t): STATUS_START if status else AUTO_START for status in (True, False) for t in Table}
    taken: set[tuple[Table, int]] = set()
    tags: list[TagDef] = []
    patterns = writable_patterns(settings.writable)
    for entry in variables:
        kind = encoding_type(entry.type)
        if kind is None or entry.section in ("VAR_TEMP", "VAR_IN_OUT"):
            continue
        status = entry.section == STATUS
        if status and kind == "BOOL":
            kind = "UINT"
        ro = read_only(entry)
        count = ENCODINGS[kind][0]
        place = _openplc_place(entry.location, count)
        if place is not None and place not in taken:
            taken.add(place)
        else:
            key = (status, _auto_table(kind, ro))
            end = AUTO_START if status else ADDRESS_LIMIT
            if nxt[key] + count > end:
                raise TagMapError(
                    f"too many variables to export: {entry.path} does not fit in the {key[1]} "
                    f"table (its range ends at {end - 1})"
                )
            place = key[1], nxt[key]
            nxt[key] += count
        table, address = place
        writable = not ro and table.writable and exported_writable(entry, patterns)
        access = "rw" if writable else "ro"
        tags.append(TagDef(entry.path, kind, access, table, address, count, settings.word_order))
    return tags


def _auto_table(kind: str, ro: bool) -> Table:
    if kind == "BOOL":
        return Table.DISCRETE_INPUT if ro else Table.COIL
    return Table.INPUT_REGISTER if ro else Table.HOLDING_REGISTER


def _openplc_place(loc: Location | None, count: int) -> tuple[Table, int] | None:
    if loc is None or loc.partial or (loc.area, loc.size) not in OPENPLC_MAP:
        return None
    table, start, step = OPENPLC_MAP[(loc.area, loc.size)]
    if loc.flat >= Location.elements(loc.size, OPENPLC_INDICES) or count != step:
        return None
    return table, start + loc.flat * step


# ---- exports for SCADA import (`plclab tags`) -------------------------------------------------------

CSV_COLUMNS = ("name", "type", "access", "table", "address", "registers")


def to_csv(tags: Sequence[TagDef], settings: TagSettings) -> str:
    """One comment line with the word order, the header, one row per tag."""
    out = io.StringIO()
    out.write(f"# plclab tag map; word_order={settings.word_order}\n")
    writer = csv.DictWriter(out, CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(t.record() for t in tags)
    return out.getvalue()


def to_json(tags: Sequence[TagDef], settings: TagSettings) -> str:
    return (
        json.dumps({"word_order": str(settings.word_order), "tags": [t.record() for t in tags]}, indent=2)
        + "\n"
    )
