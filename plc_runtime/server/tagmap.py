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
# The tag server's own counters, served by its process after the runtime's status tags: clients
# connected now, requests answered and those answered with an exception since it started.
SERVER_STATUS: dict[str, str] = {
    "_TAGS.CLIENTS": "UINT",
    "_TAGS.REQUESTS": "UDINT",
    "_TAGS.EXCEPTIONS": "UDINT",
}
# The one-based Modicon numbering many SCADAs show: 0xxxxx coils, 1xxxxx discrete inputs, 3xxxxx
# input registers, 4xxxxx holding registers (holding register 8212 is 408213).
MODICON = {
    Table.COIL: 0,
    Table.DISCRETE_INPUT: 100000,
    Table.INPUT_REGISTER: 300000,
    Table.HOLDING_REGISTER: 400000,
}
_SUBRANGE = re.compile(r"(\w+)\(.*\)")
# The OPC UA server's namespace (docs/opcua.md): the first it registers, so index 2 on its address
# space, and a tag's node id `ns=2;s=<node path>`.
OPCUA_NAMESPACE = "urn:plclab:tags"
OPCUA_NS = 2
ELEMENT = re.compile(r"(.+)\[(\d+)\]")  # the last part of a one-dimensional array element's path


@dataclass(frozen=True)
class TagSettings:
    word_order: WordOrder = WordOrder.HIGH_FIRST
    writable: tuple[str, ...] = ()  # [tags] writable: the non-located variables a client may write
    align32: bool = False  # [tags] align32: automatic 32- and 64-bit tags start on even addresses

    @classmethod
    def of(cls, tags: Endpoint) -> TagSettings:
        """The settings of a project's [tags] table."""
        return cls(WordOrder(tags.word_order), tags.writable, tags.align32)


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
    node: str  # the OPC UA variable's path: Objects/PLC/<its parts>, its node id's string

    @property
    def writable(self) -> bool:
        return self.access == "rw"

    @property
    def modicon(self) -> int:
        """The one-based Modicon address, as FUXA and KEPServerEX show it (holding register 0 is 400001)."""
        return MODICON[self.table] + self.address + 1

    @property
    def metric(self) -> str:
        """The Sparkplug B metric name: the tag's path with "/" between its parts (Sparkplug's folders)."""
        return self.name.replace(".", "/")

    @property
    def node_id(self) -> str:
        """The OPC UA node id of the variable that holds the tag (an array element's: the array's)."""
        return f"ns={OPCUA_NS};s={self.node}"

    def record(self) -> dict[str, object]:
        """The tag as CSV/JSON fields (the word order is given once, in the export's metadata)."""
        return {"name": self.name, "type": self.type, "access": self.access, "table": str(self.table),
                "address": self.address, "modicon": f"{self.modicon:06d}",
                "registers": self.registers, "node_id": self.node_id,
                "metric": self.metric}  # fmt: skip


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


def node_path(entry_path: str, section: str, program: str | None) -> str:
    """A tag's OPC UA path: a program's variable under its program (`program` names the one
    PROGRAM whose variables' paths do not start with it; a configuration's do), the elements of a
    one-dimensional array as their array; globals and status tags as they are."""
    path = entry_path
    if program is not None and section not in (STATUS, "VAR_GLOBAL") and path not in SERVER_STATUS:
        path = f"{program}.{path}"
    match = ELEMENT.fullmatch(path)
    return match.group(1) if match else path


def tag_map(
    variables: Sequence[VarEntry], settings: TagSettings = TagSettings(), program: str | None = None
) -> list[TagDef]:
    """Tags in the given (declaration) order; an OpenPLC address goes to the first variable at it.
    The tag server's counters (SERVER_STATUS) come last, after the runtime's status tags.
    `program`: the running PROGRAM's name when its variables' paths do not start with it
    (RuntimeView.program), for the OPC UA paths."""
    nxt = {(status, t): STATUS_START if status else AUTO_START for status in (True, False) for t in Table}

    def auto(path: str, key: tuple[bool, Table], count: int) -> tuple[Table, int]:
        """The next free address of the automatic (or status) range of a table."""
        start = nxt[key] + (nxt[key] % 2 if settings.align32 and count > 1 else 0)
        end = AUTO_START if key[0] else ADDRESS_LIMIT
        if start + count > end:
            raise TagMapError(
                f"too many variables to export: {path} does not fit in the {key[1]} "
                f"table (its range ends at {end - 1})"
            )
        nxt[key] = start + count
        return key[1], start

    taken: set[tuple[Table, int]] = set()
    tags: list[TagDef] = []
    patterns = writable_patterns(settings.writable)
    for entry in variables:
        if entry.path in SERVER_STATUS:
            continue  # placed below, whether the runtime lists them or not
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
            place = auto(entry.path, (status, _auto_table(kind, ro)), count)
        table, address = place
        writable = not ro and table.writable and exported_writable(entry, patterns)
        access = "rw" if writable else "ro"
        node = node_path(entry.path, entry.section, program)
        tags.append(TagDef(entry.path, kind, access, table, address, count, settings.word_order, node))
    for path, kind in SERVER_STATUS.items():
        count = ENCODINGS[kind][0]
        table, address = auto(path, (True, Table.INPUT_REGISTER), count)
        tags.append(TagDef(path, kind, "ro", table, address, count, settings.word_order, path))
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

CSV_COLUMNS = ("name", "type", "access", "table", "address", "modicon", "registers", "node_id", "metric")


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


# ---- FUXA and Node-RED (`plclab tags --format fuxa | node-red`) ----------------------------------------

# FUXA's Modbus types (server/runtime/devices/modbus/datatypes.js, FUXA 1.3.4) per encoding type and
# word order. FUXA's `...MLE` 32-bit types swap the two words: plclab's low_first. It has no unsigned
# 64-bit type (ULINT, LWORD read signed) and no 64-bit type with the four words reversed, so with
# low_first the 64-bit tags are left out of a FUXA export (`fuxa_skipped` names them).
_FUXA_16 = {"BOOL": "Bool", "SINT": "Int16", "INT": "Int16", "USINT": "UInt16", "UINT": "UInt16",
            "BYTE": "UInt16", "WORD": "UInt16"}  # fmt: skip
_FUXA_32 = {"DINT": "Int32", "TIME": "Int32", "UDINT": "UInt32", "DWORD": "UInt32", "REAL": "Float32"}
_FUXA_64 = {"LREAL": "Float64", "LINT": "Int64", "LTIME": "Int64", "ULINT": "Int64", "LWORD": "Int64"}
FUXA_MEMORY = {Table.COIL: "000000", Table.DISCRETE_INPUT: "100000", Table.INPUT_REGISTER: "300000",
               Table.HOLDING_REGISTER: "400000"}  # fmt: skip
FUXA_POLL_MS = 1000


def fuxa_type(tag: TagDef) -> str | None:
    """The FUXA Modbus type that reads `tag` as plclab encodes it, or None when FUXA has none."""
    if tag.type in _FUXA_16:
        return _FUXA_16[tag.type]
    if tag.type in _FUXA_32:
        return _FUXA_32[tag.type] + ("MLE" if tag.word_order is WordOrder.LOW_FIRST else "")
    return _FUXA_64[tag.type] if tag.word_order is WordOrder.HIGH_FIRST else None


def fuxa_skipped(tags: Sequence[TagDef]) -> list[str]:
    """The tags a FUXA export leaves out (64-bit tags with low_first)."""
    return [t.name for t in tags if fuxa_type(t) is None]


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_") or "plclab"


def to_fuxa(tags: Sequence[TagDef], settings: TagSettings, name: str, host: str, port: int) -> str:
    """FUXA's device list (its editor's "export devices" JSON, which "import devices" takes as it
    is): one ModbusTCP device at host:port with every tag, at FUXA's one-based address in its
    table (`memaddress` 000000/100000/300000/400000). Ids are derived from the names, so a second
    import replaces the device instead of adding one. FUXA 1.3.4 keeps `access` but does not act
    on it: a write to a read-only tag reaches plclab and is refused there (exception 02). With
    `options` false FUXA reads each table in blocks of 100 addresses (at most 103 registers a
    request, within Modbus's 125); with true it would merge runs past that."""
    device = _slug(name)
    fuxa_tags: dict[str, dict[str, object]] = {}
    for tag in tags:
        kind = fuxa_type(tag)
        if kind is None:
            continue
        tag_id = f"t_{device}_{_slug(tag.name)}"
        fuxa_tags[tag_id] = {
            "id": tag_id,
            "name": tag.name,
            "label": tag.name,
            "type": kind,
            "memaddress": FUXA_MEMORY[tag.table],
            "address": str(tag.address + 1),
            "divisor": 1,
            "access": "rw" if tag.writable else "r",
            "description": f"{tag.type} {tag.access}, {tag.table} {tag.address} ({tag.modicon:06d})",
            "daq": {"enabled": False, "changed": False, "interval": 60, "restored": False},
        }
    devices = [
        {
            "id": f"d_{device}",
            "name": name,
            "enabled": True,
            "type": "ModbusTCP",
            "polling": FUXA_POLL_MS,
            "property": {"address": f"{host}:{port}", "slaveid": "1", "options": False},
            "tags": fuxa_tags,
        }
    ]
    return json.dumps(devices, indent=2) + "\n"


# node-red-contrib-modbus: one `modbus-read` node per table and contiguous run of at most 125
# registers (2000 bits), all on one `modbus-client` config node; its addresses are zero-based.
NODE_RED_DATATYPE = {Table.COIL: "Coil", Table.DISCRETE_INPUT: "Input",
                     Table.HOLDING_REGISTER: "HoldingRegister",
                     Table.INPUT_REGISTER: "InputRegister"}  # fmt: skip
_NODE_RED_MAX = {True: 2000, False: 125}


def read_blocks(tags: Sequence[TagDef]) -> list[tuple[Table, int, int, list[TagDef]]]:
    """(table, start, quantity, tags) requests covering every tag, each within one request's limit;
    a block never splits a tag, and gaps inside one read as 0."""
    blocks: list[tuple[Table, int, int, list[TagDef]]] = []
    for table in Table:
        limit = _NODE_RED_MAX[table.bits]
        for tag in sorted((t for t in tags if t.table is table), key=lambda t: t.address):
            if blocks and blocks[-1][0] is table and tag.address + tag.registers - blocks[-1][1] <= limit:
                t, start, _, members = blocks[-1]
                blocks[-1] = (t, start, tag.address + tag.registers - start, [*members, tag])
            else:
                blocks.append((table, tag.address, tag.registers, [tag]))
    return blocks


def to_node_red(tags: Sequence[TagDef], settings: TagSettings, name: str, host: str, port: int) -> str:
    """A Node-RED flow (Import > Clipboard): a `modbus-client` to host:port and one `modbus-read`
    per block of read_blocks, each named by its table, range and first and last tag."""
    flow_id = f"plclab_{_slug(name)}"
    client_id = f"{flow_id}_client"
    nodes: list[dict[str, object]] = [
        {"id": flow_id, "type": "tab", "label": f"plclab {name}", "disabled": False,
         "info": f"plclab tag map of {name}; word_order={settings.word_order}"},
        {"id": client_id, "type": "modbus-client", "name": f"plclab {name}", "clienttype": "tcp",
         "bufferCommands": True, "stateLogEnabled": False, "queueLogEnabled": False,
         "failureLogEnabled": True, "tcpHost": host, "tcpPort": str(port), "tcpType": "DEFAULT",
         "unit_id": "1", "commandDelay": "1", "clientTimeout": "1000", "reconnectOnTimeout": True,
         "reconnectTimeout": "2000", "parallelUnitIdsAllowed": True},
    ]  # fmt: skip
    for i, (table, start, quantity, members) in enumerate(read_blocks(tags)):
        label = f"{table} {start}..{start + quantity - 1}: {members[0].name} .. {members[-1].name}"
        nodes.append(
            {"id": f"{flow_id}_read{i}", "type": "modbus-read", "z": flow_id, "name": label,
             "topic": str(table), "showStatusActivities": False, "logIOActivities": False,
             "showErrors": True, "showWarnings": True, "unitid": "", "dataType": NODE_RED_DATATYPE[table],
             "adr": str(start), "quantity": str(quantity), "rate": "1", "rateUnit": "s",
             "delayOnStart": False, "startDelayTime": "", "server": client_id, "useIOFile": False,
             "ioFile": "", "useIOForPayload": False, "emptyMsgOnFail": False,
             "x": 220, "y": 60 + 40 * i, "wires": [[], []]}
        )  # fmt: skip
    return json.dumps(nodes, indent=2) + "\n"
