"""The tag database: definitions imported from a tag map, read blocks, decoding, live values, quality.

The HMI reads the runtime's tag-map export (docs/tag-server.md) or a plain CSV/JSON of another
Modbus device, so it parses the format itself instead of importing plc_runtime. Values are kept
in engineering units (raw * scale + offset) with a quality and the time they were first seen.
"""

from __future__ import annotations

import csv
import io
import json
import math
import struct
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Literal

from hmi_web.config import Display
from hmi_web.errors import BadValue

# Encoding type -> (registers, struct format of the big-endian value): the wire format of the
# runtime's tag server (docs/tag-server.md), restated here because hmi_web talks to it only over TCP.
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
NARROW = {"SINT": (-128, 127), "USINT": (0, 255), "BYTE": (0, 255)}
TABLE_ALIASES = {
    "coil": "coil",
    "co": "coil",
    "coils": "coil",
    "discrete_input": "discrete_input",
    "di": "discrete_input",
    "discrete_inputs": "discrete_input",
    "input_register": "input_register",
    "ir": "input_register",
    "input_registers": "input_register",
    "holding_register": "holding_register",
    "hr": "holding_register",
    "holding_registers": "holding_register",
}
BIT_TABLES = ("coil", "discrete_input")
Access = Literal["ro", "rw"]
DeviceName = Literal["plc", "rig"]  # the two devices the HMI polls
WRITABLE_TABLES = ("coil", "holding_register")
MODICON = {"coil": 0, "discrete_input": 100000, "input_register": 300000, "holding_register": 400000}
MAX_REGISTERS = 125
MAX_BITS = 2000


class Quality(StrEnum):
    GOOD = "good"
    STALE = "stale"
    COMM_LOST = "comm_lost"


class TagListError(ValueError):
    """A tag list that cannot be used; the message names the file, the line and the field."""


@dataclass(frozen=True)
class DeviceTag:
    """A tag as its device serves it."""

    name: str
    type: str
    access: Access
    table: str
    address: int
    registers: int
    low_first: bool = False
    node_id: str = ""  # the runtime's map names its OPC UA node and Sparkplug metric; "" elsewhere
    metric: str = ""

    @property
    def modicon(self) -> str:
        """The one-based Modicon address SCADAs show (holding register 0 is 400001)."""
        return f"{MODICON[self.table] + self.address + 1:06d}"

    @property
    def bits(self) -> bool:
        return self.table in BIT_TABLES

    @property
    def writable(self) -> bool:
        return self.access == "rw" and self.table in WRITABLE_TABLES

    def decode(self, words: Sequence[int]) -> bool | int | float:
        """Words (or bits) as read from the device -> raw value."""
        if self.bits:
            return bool(words[0])
        ordered = list(words[::-1] if self.low_first else words)
        fmt = ENCODINGS[self.type][1]
        value = struct.unpack(">" + fmt, struct.pack(f">{len(ordered)}H", *ordered))[0]
        return max(-128, min(127, value)) if self.type == "SINT" else value

    def encode(self, raw: bool | int | float) -> list[int] | bool:
        """A raw value -> the words (or the bit) to write."""
        if self.bits:
            return bool(raw)
        packed = struct.pack(">" + ENCODINGS[self.type][1], raw)
        words = list(struct.unpack(f">{len(packed) // 2}H", packed))
        return words[::-1] if self.low_first else words


@dataclass
class Tag:
    """A tag, its display rules and its live value."""

    device: DeviceName
    defn: DeviceTag
    display: Display = field(default_factory=Display)
    value: bool | int | float | None = None
    quality: Quality = Quality.COMM_LOST
    time_ms: int = 0

    @property
    def name(self) -> str:
        return self.defn.name

    def scaled(self, raw: bool | int | float) -> bool | int | float:
        d = self.display
        if isinstance(raw, bool):
            return raw
        value = raw if d.scale == 1.0 and d.offset == 0.0 else raw * d.scale + d.offset
        # A REAL carries about 7 significant digits; more, from its binary32 bits widened or from
        # scaling, would only be noise (and a third of every message's bytes).
        return float(f"{value:.7g}") if self.defn.type == "REAL" else value

    def state(self) -> dict[str, Any]:
        value = self.value
        if isinstance(value, float) and not math.isfinite(value):
            value = None
        return {"v": value, "q": str(self.quality), "t": self.time_ms}

    def to_raw(self, value: Any) -> bool | int | float:
        """A value from a user (engineering units) -> the raw value; BadValue says why, naming the tag."""
        d, kind = self.display, self.defn.type
        unit = f" in {d.unit}" if d.unit else ""
        if kind == "BOOL":
            if isinstance(value, bool) or value in (0, 1):
                return bool(value)
            raise BadValue(f"{self.name} is a BOOL: expected true or false")
        if isinstance(value, str) and d.enum:
            names = [n.upper() for n in d.enum]
            if value.upper() not in names:
                raise BadValue(f"{self.name} takes one of {', '.join(d.enum)}")
            value = names.index(value.upper())
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise BadValue(f"{self.name} is a {kind}{unit}: expected a number{_range(d)}")
        if (d.min is not None and value < d.min) or (d.max is not None and value > d.max):
            raise BadValue(f"{self.name} is a {kind}{unit}: expected a number{_range(d)}")
        raw = (value - d.offset) / d.scale
        if kind in ("REAL", "LREAL"):
            if kind == "REAL" and abs(raw) > 3.4e38:
                raise BadValue(f"{self.name} is a REAL: {value} is out of its range")
            return float(raw)
        if abs(raw - round(raw)) > 1e-9:
            raise BadValue(f"{self.name} is a {kind}{unit}: expected a whole number{_range(d)}")
        raw = int(round(raw))
        low, high = _int_range(kind)
        if not low <= raw <= high:
            raise BadValue(f"{self.name} is a {kind}: {value} is out of range {low}..{high}")
        return raw


def _range(d: Display) -> str:
    if d.min is not None and d.max is not None:
        return f" in {d.min:g}..{d.max:g}"
    return ""


def _int_range(kind: str) -> tuple[int, int]:
    if kind in NARROW:
        return NARROW[kind]
    fmt = ENCODINGS[kind][1]
    bits = struct.calcsize(fmt) * 8
    return (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if fmt.islower() else (0, (1 << bits) - 1)


@dataclass
class ReadBlock:
    """One read request: contiguous addresses of one table and the tags inside them."""

    table: str
    start: int
    count: int
    tags: list[Tag]
    last_ok_ms: int = 0
    _decode: Callable[[Sequence[int]], Sequence[bool | int | float]] | None = field(default=None, repr=False)

    def values(self, words: Sequence[int] | Sequence[bool]) -> Iterable[tuple[Tag, bool | int | float]]:
        if self.table in BIT_TABLES:
            for tag in self.tags:
                yield tag, bool(words[tag.defn.address - self.start])
            return
        decode = self._decode or self._compile()
        for tag, value in zip(self.tags, decode(words), strict=True):
            yield tag, tag.scaled(max(-128, min(127, value)) if tag.defn.type == "SINT" else value)

    def _compile(self) -> Callable[[Sequence[int]], Sequence[bool | int | float]]:
        """The block's words decoded in one struct call (its tags' formats, pad bytes between them):
        5,000 tags decoded one call each cost more than the rest of a poll cycle. Overlapping tags
        or reversed words are decoded tag by tag."""
        parts, at = [">"], self.start
        for tag in self.tags:
            if tag.defn.address < at or tag.defn.low_first:
                self._decode = self._per_tag
                return self._decode
            parts.append(f"{2 * (tag.defn.address - at)}x{ENCODINGS[tag.defn.type][1]}")
            at = tag.defn.address + tag.defn.registers
        parts.append(f"{2 * (self.start + self.count - at)}x")
        layout, words_format = struct.Struct("".join(parts)), f">{self.count}H"
        self._decode = lambda words: layout.unpack(struct.pack(words_format, *words[: self.count]))
        return self._decode

    def _per_tag(self, words: Sequence[int]) -> list[bool | int | float]:
        return [
            tag.defn.decode(words[tag.defn.address - self.start :][: tag.defn.registers]) for tag in self.tags
        ]


def make_blocks(tags: Sequence[Tag], max_gap: int) -> list[ReadBlock]:
    """Group tags into as few reads as the protocol limits allow, reading through gaps of up to max_gap."""
    blocks: list[ReadBlock] = []
    by_table: dict[str, list[Tag]] = {}
    for tag in tags:
        by_table.setdefault(tag.defn.table, []).append(tag)
    for table, members in by_table.items():
        limit = MAX_BITS if table in BIT_TABLES else MAX_REGISTERS
        current: ReadBlock | None = None
        for tag in sorted(members, key=lambda t: t.defn.address):
            end = tag.defn.address + tag.defn.registers
            if (
                current is not None
                and tag.defn.address <= current.start + current.count + max_gap
                and end - current.start <= limit
            ):
                current.count = max(current.count, end - current.start)
                current.tags.append(tag)
            else:
                current = ReadBlock(table, tag.defn.address, tag.defn.registers, [tag])
                blocks.append(current)
    return blocks


# ---- tag-list import ----------------------------------------------------------------------------------


def load_tag_list(path: Path) -> list[DeviceTag]:
    """Tags from a `.json` or `.csv` file (the runtime's export or another device's list)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise TagListError(f"{path}: cannot read it ({exc.strerror})") from None
    if path.suffix.lower() == ".json":
        try:
            return parse_json(json.loads(text), str(path))
        except json.JSONDecodeError as exc:
            raise TagListError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}") from None
    return parse_csv(text, str(path))


def parse_json(data: Any, where: str) -> list[DeviceTag]:
    rows = data.get("tags") if isinstance(data, dict) else data
    if not isinstance(rows, list):
        raise TagListError(f"{where}: expected a list of tags or an object with `tags`")
    order = data.get("word_order", "high_first") if isinstance(data, dict) else "high_first"
    low_first = _word_order(order, where)
    return _unique([_tag(row, low_first, f"{where}: tag #{i + 1}") for i, row in enumerate(rows)], where)


def parse_csv(text: str, where: str) -> list[DeviceTag]:
    low_first = False
    lines: list[tuple[int, str]] = []
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("#"):
            for part in line[1:].split(";"):
                key, _, value = part.strip().partition("=")
                if key.strip() == "word_order":
                    low_first = _word_order(value.strip(), f"{where}:{number}")
        elif line.strip():
            lines.append((number, line))
    if not lines:
        raise TagListError(f"{where}: no header line (name,type,access,table,address,registers)")
    reader = csv.DictReader(io.StringIO("\n".join(line for _, line in lines)))
    header = [h.strip().lower() for h in reader.fieldnames or ()]
    reader.fieldnames = header
    for needed in ("name", "type", "table", "address"):
        if needed not in header:
            raise TagListError(f"{where}:{lines[0][0]}: the header has no `{needed}` column")
    tags = [
        _tag({k: (v or "").strip() for k, v in row.items() if k}, low_first, f"{where}:{number}")
        for (number, _), row in zip(lines[1:], reader, strict=True)
    ]
    return _unique(tags, where)


def _word_order(value: str, where: str) -> bool:
    if value not in ("high_first", "low_first"):
        raise TagListError(f"{where}: word_order must be high_first or low_first, not {value!r}")
    return value == "low_first"


def _tag(row: Any, low_first: bool, where: str) -> DeviceTag:
    if not isinstance(row, dict):
        raise TagListError(f"{where}: expected an object with name, type, table, address")
    name = str(row.get("name", "")).strip()
    if not name:
        raise TagListError(f"{where}: `name` is missing")
    kind = str(row.get("type", "")).strip().upper()
    if kind not in ENCODINGS:
        raise TagListError(f"{where}: {name}: unknown type {kind!r} (types: {', '.join(ENCODINGS)})")
    table = TABLE_ALIASES.get(str(row.get("table", "")).strip().lower())
    if table is None:
        raise TagListError(
            f"{where}: {name}: `table` must be coil, discrete_input, input_register or holding_register"
        )
    try:
        address = int(row.get("address", ""))
    except (TypeError, ValueError):
        raise TagListError(f"{where}: {name}: `address` must be a whole number") from None
    if not 0 <= address <= 65535:
        raise TagListError(f"{where}: {name}: `address` must be in 0..65535")
    bits = table in BIT_TABLES
    if bits != (kind == "BOOL"):
        raise TagListError(f"{where}: {name}: a {kind} cannot live in the {table} table")
    default_access = "rw" if table in WRITABLE_TABLES else "ro"
    given = str(row.get("access") or default_access).strip().lower()
    if given not in ("ro", "rw"):
        raise TagListError(f"{where}: {name}: `access` must be ro or rw")
    access: Access = "ro" if given == "ro" or table in BIT_TABLES[1:] + ("input_register",) else "rw"
    registers = 1 if bits else ENCODINGS[kind][0]
    node_id, metric = (str(row.get(key) or "").strip() for key in ("node_id", "metric"))
    return DeviceTag(name.upper(), kind, access, table, address, registers, low_first, node_id, metric)


def _unique(tags: list[DeviceTag], where: str) -> list[DeviceTag]:
    seen: set[str] = set()
    for tag in tags:
        if tag.name in seen:
            raise TagListError(f"{where}: tag {tag.name} is listed twice")
        seen.add(tag.name)
    return tags


# ---- the database ------------------------------------------------------------------------------------


class TagDB:
    """Every tag of every device by upper-case name, with the read blocks of each device."""

    def __init__(self) -> None:
        self.tags: dict[str, Tag] = {}
        self.blocks: dict[str, list[ReadBlock]] = {}

    def set_device(
        self, device: DeviceName, defs: Sequence[DeviceTag], display: dict[str, Display], max_gap: int
    ) -> None:
        """Replace a device's tags (a new map after a deploy keeps the values of tags that stayed)."""
        old = {n: t for n, t in self.tags.items() if t.device == device}
        for name in old:
            del self.tags[name]
        members = []
        for defn in defs:
            tag = Tag(device, defn, display.get(defn.name, Display()))
            previous = old.get(defn.name)
            if previous is not None and previous.defn == defn:
                tag.value, tag.quality, tag.time_ms = previous.value, previous.quality, previous.time_ms
            self.tags[defn.name] = tag
            members.append(tag)
        self.blocks[device] = make_blocks(members, max_gap)

    def get(self, name: str) -> Tag | None:
        return self.tags.get(name.upper())

    def update(
        self, block: ReadBlock, words: Sequence[int] | Sequence[bool], now_ms: int, seen_ms: int | None = None
    ) -> list[Tag]:
        """A successful read of a block at now_ms: the tags whose value or quality changed, stamped
        seen_ms (the poll cycle's time, one for all its blocks; now_ms without it)."""
        block.last_ok_ms = now_ms
        seen = now_ms if seen_ms is None else seen_ms
        changed = []
        for tag, value in block.values(words):
            if value != tag.value or tag.quality is not Quality.GOOD or type(value) is not type(tag.value):
                tag.value, tag.quality, tag.time_ms = value, Quality.GOOD, seen
                changed.append(tag)
        return changed

    def refresh_quality(self, device: str, connected: bool, stale_ms: int, now_ms: int) -> list[Tag]:
        """Good -> stale after stale_ms without a successful read, any -> comm_lost when down."""
        changed = []
        for block in self.blocks.get(device, ()):
            if not connected:
                quality = Quality.COMM_LOST
            elif now_ms - block.last_ok_ms > stale_ms:
                quality = Quality.STALE
            else:
                continue
            for tag in block.tags:
                if tag.quality is not quality and not (tag.quality is Quality.COMM_LOST and connected):
                    tag.quality, tag.time_ms = quality, now_ms
                    changed.append(tag)
        return changed
