"""The tag server's register image: runtime values in, Modbus words out, Modbus writes back in.

No network here: the Modbus layer asks for table ranges and gets values or an exception code; the
engine's scan thread calls `publish` and `drain_writes` (the `Publisher` of engine/hooks.py).
Each publish packs a table in one struct call into a new array and swaps it in whole, so a reader
never sees half of a 32-bit value from one scan and half from the next.
The two sides can live in two processes (server/modbus_tags.py): the runtime's image publishes
and hands each table over as bytes (`raw`); the server's image is given the same map without the
runtime's variables (`serve`) and takes the tables in (`load`).
"""

from __future__ import annotations

import struct
import sys
import threading
from array import array
from collections.abc import Callable, Sequence
from functools import partial
from operator import attrgetter, itemgetter
from typing import TYPE_CHECKING, Any, cast

from plc_runtime.modbus_tables import Table
from plc_runtime.server.tagmap import (
    ENCODINGS,
    SERVER_STATUS,
    TagDef,
    TagMapError,
    TagSettings,
    WordOrder,
    tag_map,
)

if TYPE_CHECKING:
    from plc_runtime.engine.hooks import RuntimeView  # not imported: the tag server process does without

# Modbus exception codes the image answers with.
ILLEGAL_ADDRESS = 2
ILLEGAL_VALUE = 3

# Types that take a whole register but accept a narrower range on write.
NARROW = {"SINT": (-128, 127), "USINT": (0, 255), "BYTE": (0, 255)}
DINT_MIN, DINT_MAX = -(1 << 31), (1 << 31) - 1
TIME_LIMIT_US = (DINT_MAX + 1) * 1000  # |TIME| from which the milliseconds saturate


def time_to_ms(us: int) -> int:
    """TIME (µs) as the DINT milliseconds on the wire: truncated toward zero, saturated."""
    if -TIME_LIMIT_US < us < TIME_LIMIT_US:
        return int(us / 1000)  # exact here: a quotient below 2**31 keeps 22 bits for its fraction
    return DINT_MAX if us > 0 else DINT_MIN


def decode(tag: TagDef, words: Sequence[int] | Sequence[bool]) -> bool | int | float:
    """A Modbus write's words for one whole tag -> the value to write; ValueError when out of range."""
    if tag.table.bits:
        return bool(words[0])
    ordered = words if tag.word_order is WordOrder.HIGH_FIRST else words[::-1]
    value = struct.unpack(">" + ENCODINGS[tag.type][1], struct.pack(f">{len(words)}H", *ordered))[0]
    low, high = NARROW.get(tag.type, (value, value))
    if not low <= value <= high:
        raise ValueError(f"{tag.name} is a {tag.type}: {value} is out of range {low}..{high}")
    return value * 1000 if tag.type == "TIME" else value


def fused(getters: Sequence[Callable[[], object]]) -> Callable[[], Sequence[object]]:
    """One call that returns every getter's value, in order. The getters that read attributes of
    one object (`partial(getattr, obj, name)`, what the loader's getters are) or items of one list
    are read by one `attrgetter`/`itemgetter` call each, in C; the others are called one by one.
    A publish then costs a few calls per program instance, not a Python call per tag."""
    groups: dict[tuple[int, bool], tuple[object, list[object], list[int]]] = {}
    calls: list[tuple[int, Callable[[], object]]] = []
    for i, get in enumerate(getters):
        if isinstance(get, partial) and not get.keywords:
            if get.func is getattr and len(get.args) == 2 and isinstance(get.args[1], str):
                holder, key = get.args
                groups.setdefault((id(holder), False), (holder, [], []))[1].append(key)
                groups[(id(holder), False)][2].append(i)
                continue
            owner = getattr(get.func, "__self__", None)
            if isinstance(owner, list) and get.func == owner.__getitem__ and len(get.args) == 1:
                groups.setdefault((id(owner), True), (owner, [], []))[1].append(get.args[0])
                groups[(id(owner), True)][2].append(i)
                continue
        calls.append((i, get))
    parts: list[tuple[Callable[[Any], Any], object]] = []
    order: list[int] = []
    for (_, items), (holder, keys, where) in groups.items():
        reader: Callable[[Any], Any]
        if len(keys) == 1:  # one key: a tuple of one value, as for several
            reader = _single(keys[0], items)
        else:
            reader = itemgetter(*keys) if items else attrgetter(*cast(list[str], keys))
        parts.append((reader, holder))
        order.extend(where)
    rest = [get for _, get in calls]
    order.extend(i for i, _ in calls)
    position = [0] * len(order)
    for at, i in enumerate(order):
        position[i] = at
    permute = itemgetter(*position) if len(position) > 1 else None

    def read() -> Sequence[object]:
        flat: list[object] = []
        for reader, holder in parts:
            flat.extend(cast(tuple, reader(holder)))
        flat.extend([get() for get in rest])
        return cast(tuple, permute(flat)) if permute is not None else flat

    return read


def _single(key: object, items: bool) -> Callable[[Any], tuple[Any]]:
    if items:
        return lambda holder: (holder[key],)
    return lambda holder: (getattr(holder, cast(str, key)),)


def _zero() -> int:
    return 0


def encode(tag: TagDef, value: int | float) -> list[int]:
    """The words of one register tag's value, in the tag's word order (the inverse of `decode`)."""
    words = list(struct.unpack(f">{tag.registers}H", struct.pack(">" + ENCODINGS[tag.type][1], value)))
    return words if tag.word_order is WordOrder.HIGH_FIRST else words[::-1]


class _Block:
    """One table's tags, with the getters of one runtime generation and the table's live entries."""

    def __init__(self, tags: list[TagDef], getters: list[Callable[[], object]]) -> None:
        self.read_all = fused(getters)  # nothing on the serving side of two processes: it never refreshes
        self.size = max((t.address + t.registers for t in tags), default=0)
        self.owners = {a: t for t in tags if t.writable for a in range(t.address, t.address + t.registers)}
        self.addresses = [t.address for t in tags]
        self.times = [i for i, t in enumerate(tags) if t.type == "TIME"]

    def values(self) -> Sequence:
        values = self.read_all()
        if not self.times:
            return values
        values = list(values)
        for i in self.times:
            values[i] = time_to_ms(cast(int, values[i]))  # TIME getters give int µs
        return values


class _Bits(_Block):
    def __init__(self, tags: list[TagDef], getters: list[Callable[[], object]]) -> None:
        super().__init__(tags, getters)
        layout, end = [], 0
        for address in self.addresses:  # one byte per bit: pads over the gaps, `?` packs 0 or 1
            layout.append(f"{address - end}x?")
            end = address + 1
        self.packer = struct.Struct("<" + "".join(layout) + f"{self.size - end}x")
        self.live = bytearray(self.size)

    def refresh(self) -> None:
        self.live = bytearray(self.packer.pack(*self.values()))

    def read(self, address: int, count: int) -> list[bool]:
        return [bool(b) for b in self.live[address : address + count]]

    def echo(self, address: int, values: Sequence[int] | Sequence[bool]) -> None:
        self.live[address : address + len(values)] = bytearray(map(bool, values))

    def raw(self) -> bytes:
        return bytes(self.live)

    def load(self, raw: bytes) -> None:
        self.live = bytearray(raw)


class _Words(_Block):
    """Packed with one struct for the whole table: pad bytes over the gaps, little-endian for low word
    first (a 16-bit array in native order then holds the words) or big-endian for high word first."""

    def __init__(
        self, tags: list[TagDef], getters: list[Callable[[], object]], word_order: WordOrder
    ) -> None:
        super().__init__(tags, getters)
        self.formats = [ENCODINGS[t.type][1] for t in tags]
        layout, end = [], 0
        for tag, fmt in zip(tags, self.formats, strict=True):
            layout.append(f"{2 * (tag.address - end)}x{fmt}")
            end = tag.address + tag.registers
        layout.append(f"{2 * (self.size - end)}x")
        self.byte_order = "<" if word_order is WordOrder.LOW_FIRST else ">"
        self.packer = struct.Struct(self.byte_order + "".join(layout))
        self.swap = (self.byte_order == ">") == (sys.byteorder == "little")
        self.live = array("H", bytes(2 * self.size))

    def refresh(self) -> None:
        values = self.values()
        try:
            raw = self.packer.pack(*values)
        except (struct.error, OverflowError, TypeError):  # a value its encoding cannot hold reads as 0
            raw = self.packer.pack(
                *(v if self._fits(f, v) else 0 for f, v in zip(self.formats, values, strict=True))
            )
        words = array("H", raw)
        if self.swap:
            words.byteswap()
        self.live = words

    def _fits(self, fmt: str, value: object) -> bool:
        try:
            struct.pack(self.byte_order + fmt, value)
        except (struct.error, OverflowError, TypeError):
            return False
        return True

    def read(self, address: int, count: int) -> list[int]:
        return self.live[address : address + count].tolist()

    def echo(self, address: int, values: Sequence[int] | Sequence[bool]) -> None:
        self.live[address : address + len(values)] = array("H", values)

    def raw(self) -> bytes:
        return self.live.tobytes()

    def load(self, raw: bytes) -> None:
        self.live = array("H", raw)


class TagImage:
    """The register image of the tag map, rebuilt from the runtime's variables on each deploy."""

    def __init__(
        self, settings: TagSettings | None = None, own: dict[str, Callable[[], object]] | None = None
    ) -> None:
        self.settings = settings or TagSettings()
        # The getters of the tags the tag server keeps itself (SERVER_STATUS), not the runtime's.
        self.own: dict[str, Callable[[], object]] = {name: _zero for name in SERVER_STATUS} | (own or {})
        self.tags: list[TagDef] = []
        self.error: str | None = None  # why the running program's map is empty
        self._blocks: dict[Table, _Bits | _Words] = {}
        self._named: dict[str, TagDef] = {}
        self.generation: int | None = None  # of the runtime whose map is served
        self._lock = threading.Lock()
        self._writes: list[tuple[str, object]] = []

    # ---- the engine's side (scan thread) ------------------------------------------------------

    def publish(self, view: RuntimeView, tables: Sequence[Table] | None = None) -> None:
        """Refresh `tables` (None: all) from the running program; a new program's map all at once."""
        if view.generation != self.generation:
            self._bind(view)
            tables = None
        for table, block in self._blocks.items():
            if tables is None or table in tables:
                block.refresh()

    def tables(self) -> list[Table]:
        """The tables the map served now has tags in."""
        return [table for table, block in self._blocks.items() if block.size]

    def drain_writes(self) -> list[tuple[str, object]]:
        with self._lock:
            writes, self._writes = self._writes, []
        return writes

    def echo(self, table: Table, address: int, values: Sequence[int] | Sequence[bool]) -> None:
        """Show written words until the table is published again (the serving side of two processes)."""
        block = self._blocks.get(table)
        if block is not None and address + len(values) <= block.size:
            block.echo(address, values)

    def table_bytes(self, table: Table) -> int:
        """How many bytes `raw(table)` has for the map served now."""
        block = self._blocks.get(table)
        return 0 if block is None else block.size * (1 if table.bits else 2)

    def raw(self, table: Table) -> bytes:
        """The table as published last, for the serving side of two processes."""
        block = self._blocks.get(table)
        return block.raw() if block is not None else b""

    def _bind(self, view: RuntimeView) -> None:
        """Resolve the map of a new program; one that does not fit is served empty (all exception 02)."""
        try:
            tags, self.error = tag_map(view.variables(), self.settings, view.program), None
        except TagMapError as err:
            tags, self.error = [], str(err)
        self._install(tags, view.generation, view.getter)

    def _install(self, tags: list[TagDef], generation: int, getter: Callable | None) -> None:
        blocks: dict[Table, _Bits | _Words] = {}
        for table in Table:
            mine = sorted((t for t in tags if t.table is table), key=lambda t: t.address)
            getters = [self.own.get(t.name) or getter(t.name) for t in mine] if getter is not None else []
            blocks[table] = (
                _Bits(mine, getters) if table.bits else _Words(mine, getters, self.settings.word_order)
            )
        self.tags, self._blocks, self.generation = tags, blocks, generation
        self._named = {t.name: t for t in tags}

    def find(self, name: str) -> TagDef | None:
        """The tag of that path in the map served now."""
        return self._named.get(name)

    # ---- the serving side of two processes ------------------------------------------------------

    def serve(self, tags: list[TagDef], generation: int, error: str | None) -> None:
        """Answer from this map (the runtime's, handed over) until the next; all zero until `load`."""
        self.error = error
        self._install(tags, generation, None)

    def load(self, table: Table, raw: bytes) -> None:
        """A table as the runtime published it (the `raw` of the same generation)."""
        block = self._blocks.get(table)
        if block is not None and len(raw) == self.table_bytes(table):
            block.load(raw)

    # ---- the Modbus side (server thread) ------------------------------------------------------

    def read(self, table: Table, address: int, count: int) -> list[int] | list[bool] | int:
        """The words or bits, or ILLEGAL_ADDRESS past the table's last tag."""
        block = self._blocks.get(table)
        if block is None or address + count > block.size:
            return ILLEGAL_ADDRESS
        return block.read(address, count)

    def write(self, table: Table, address: int, values: Sequence[int] | Sequence[bool]) -> int | None:
        """Queue the writes of whole writable tags; an exception code and nothing queued otherwise."""
        block = self._blocks.get(table)
        end = address + len(values)
        if block is None or any(a not in block.owners for a in range(address, end)):
            return ILLEGAL_ADDRESS
        writes = []
        a = address
        while a < end:
            tag = block.owners[a]
            if tag.address != a or tag.address + tag.registers > end:
                return ILLEGAL_VALUE
            try:
                writes.append((tag.name, decode(tag, values[a - address : a - address + tag.registers])))
            except ValueError:
                return ILLEGAL_VALUE
            a += tag.registers
        with self._lock:
            self._writes.extend(writes)
        block.echo(address, values)  # shown until the next publish shows what the scan made of it
        return None
