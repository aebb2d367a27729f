"""The OPC UA address space of a tag map as a NodeSet2 document (OPC UA Part 6 annex F, UANodeSet).

One document serves twice: `plclab tags --format opcua-nodeset` writes it for a SCADA to import,
and the running OPC UA server (server/opcua_process.py) builds Objects/PLC by importing the same
text into its asyncua server, so the two can never differ. Pure: no asyncua here.

Objects/PLC (`ns=1;i=1` in the document, the server's plclab namespace) holds the run/stop
methods and a folder per program, FB instance and structure; each tag is a variable at its
`TagDef.node` path (an array's elements one array variable). A variable the program or the HMI
catalogue gives a unit or range to is an AnalogItemType (with a range) or a BaseAnalogType (a unit
alone) with EngineeringUnits (EUInformation, UNECE code) and EURange properties.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import escape

from plc_runtime.server.tagmap import ELEMENT, OPCUA_NAMESPACE, STATUS, TagDef

if TYPE_CHECKING:
    from plc_runtime.loader import VarEntry

ROOT_ID = 1  # Objects/PLC: ns=<plclab>;i=1
METHODS = {
    "Run": 2,
    "Stop": 3,
    "Restart": 4,
}  # what POST /api/plc/run|stop|restart does; their ns=<plclab>;i=
# IEC 61131-3 encoding type (tagmap.ENCODINGS) -> OPC UA built-in data type (Part 6 5.1.2) and its node id.
DATA_TYPES: dict[str, tuple[str, int]] = {
    "BOOL": ("Boolean", 1), "SINT": ("SByte", 2), "USINT": ("Byte", 3), "BYTE": ("Byte", 3),
    "INT": ("Int16", 4), "UINT": ("UInt16", 5), "WORD": ("UInt16", 5), "DINT": ("Int32", 6),
    "TIME": ("Int32", 6), "UDINT": ("UInt32", 7), "DWORD": ("UInt32", 7), "LINT": ("Int64", 8),
    "LTIME": ("Int64", 8), "ULINT": ("UInt64", 9), "LWORD": ("UInt64", 9), "REAL": ("Float", 10),
    "LREAL": ("Double", 11),
}  # fmt: skip
ALIASES = {
    **{name: f"i={number}" for name, number in DATA_TYPES.values()},
    "Range": "i=884", "EUInformation": "i=887", "Organizes": "i=35", "HasComponent": "i=47",
    "HasProperty": "i=46", "HasTypeDefinition": "i=40",
}  # fmt: skip
FOLDER_TYPE, VARIABLE_TYPE, PROPERTY_TYPE = "i=61", "i=63", "i=68"
# Part 8 5.3.2: AnalogItemType needs an EURange; BaseAnalogType (1.04) takes a unit alone.
ANALOG_ITEM_TYPE, BASE_ANALOG_TYPE = "i=2368", "i=15318"
OBJECTS_FOLDER = "i=85"
XML_ENCODINGS = {"EUInformation": "i=888", "Range": "i=885"}  # the ExtensionObjects' TypeId: DefaultXml
UNECE_URI = "http://www.opcfoundation.org/UA/units/un/cefact"
# The units an HMI catalogue writes -> UN/CEFACT Recommendation 20 common code and its name. A unit
# not here keeps its text as DisplayName with UnitId -1 (Part 8 5.6.3: no code known).
UNECE: dict[str, tuple[str, str]] = {
    "m": ("MTR", "metre"), "cm": ("CMT", "centimetre"), "mm": ("MMT", "millimetre"),
    "m/s": ("MTS", "metre per second"), "cm/s": ("2M", "centimetre per second"),
    "m/s2": ("MSK", "metre per second squared"), "rad": ("C81", "radian"), "deg": ("DD", "degree"),
    "°": ("DD", "degree"), "rad/s": ("2A", "radian per second"), "deg/s": ("E96", "degree per second"),
    "rpm": ("RPM", "revolutions per minute"), "s": ("SEC", "second"), "ms": ("C26", "millisecond"),
    "min": ("MIN", "minute"), "h": ("HUR", "hour"), "Hz": ("HTZ", "hertz"), "V": ("VLT", "volt"),
    "mV": ("2Z", "millivolt"), "A": ("AMP", "ampere"), "mA": ("4K", "milliampere"), "W": ("WTT", "watt"),
    "kW": ("KWT", "kilowatt"), "N": ("NEW", "newton"), "N·m": ("NU", "newton metre"),
    "Nm": ("NU", "newton metre"), "kg": ("KGM", "kilogram"), "g": ("GRM", "gram"),
    "°C": ("CEL", "degree Celsius"), "K": ("KEL", "kelvin"), "%": ("P1", "percent"),
    "bar": ("BAR", "bar"), "Pa": ("PAL", "pascal"), "kPa": ("KPA", "kilopascal"),
    "l/min": ("L2", "litre per minute"), "l": ("LTR", "litre"),
}  # fmt: skip
_SUBRANGE = re.compile(r"\w+\(\s*([-+]?\d+)\s*\.\.\s*([-+]?\d+)\s*\)")


class CatalogueError(ValueError):
    """An HMI catalogue the runtime cannot read units from; the message names the file and key."""


@dataclass(frozen=True)
class Engineering:
    """What a tag's node says of its value: unit and range as the node's own (raw) value has them."""

    unit: str = ""
    low: float | None = None
    high: float | None = None
    description: str = ""
    deadband: float | None = None  # the change the MQTT publisher publishes, in raw units (docs/mqtt.md)


def unit_id(code: str) -> int:
    """A UNECE common code as EUInformation.UnitId (Part 8 5.6.3: its ASCII bytes, big-endian)."""
    number = 0
    for char in code:
        number = (number << 8) | ord(char)
    return number


def catalogue_path(project: Path) -> Path:
    """The project's HMI catalogue: `<stem>.hmi.toml` beside the project file (ecp220_pid.toml's
    is ecp220_pid.hmi.toml), the file `plclab hmi --config` reads."""
    return project.with_name(f"{project.stem}.hmi.toml")


def read_catalogue(path: Path) -> dict[str, Engineering]:
    """Unit, range, description and deadband of each `[display."TAG"]` table; nothing when there is no file.

    The HMI shows raw * scale + offset in `unit`, so a scaled tag's range and deadband are taken back to
    raw values and its unit left out (it names the shown value, not the node's). CatalogueError for a
    file or key that cannot be read; the HMI checks the rest of the file itself."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, UnicodeDecodeError) as exc:
        raise CatalogueError(f"{path}: cannot be read ({getattr(exc, 'strerror', None) or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise CatalogueError(f"{path}: not TOML: {exc}") from None
    tables = data.get("display", {})
    if not isinstance(tables, dict):
        raise CatalogueError(f"{path}: display: is a table of tags")
    found: dict[str, Engineering] = {}
    for name, table in tables.items():
        where = f'{path}: display."{name}"'
        if not isinstance(table, dict):
            raise CatalogueError(f"{where}: is a table (unit, min, max, ...)")
        number: dict[str, float | None] = {}
        defaults = (("scale", 1.0), ("offset", 0.0), ("min", None), ("max", None), ("deadband", None))
        for key, default in defaults:
            value = table.get(key, default)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
                raise CatalogueError(f"{where}.{key}: is a number, got {value!r}")
            number[key] = value
        unit, description = table.get("unit", ""), table.get("description", "")
        if not isinstance(unit, str) or not isinstance(description, str):
            raise CatalogueError(f"{where}: unit and description are text")
        scale, offset = float(number["scale"] or 0.0), float(number["offset"] or 0.0)
        if scale == 0:
            raise CatalogueError(f"{where}.scale: is not 0")
        band = number["deadband"]
        if band is not None and band < 0:
            raise CatalogueError(f"{where}.deadband: is a change of 0 or more, got {band!r}")
        low, high = ((None if v is None else (v - offset) / scale) for v in (number["min"], number["max"]))
        if low is not None and high is not None and low > high:  # a negative scale turns them round
            low, high = high, low
        plain = scale == 1 and offset == 0
        deadband = None if band is None else band / abs(scale)  # shown units -> the raw value's
        found[name.upper()] = Engineering(unit if plain else "", low, high, description, deadband)
    return found


def engineering(
    variables: Sequence[VarEntry], catalogue: Mapping[str, Engineering]
) -> dict[str, Engineering]:
    """Per tag path: a subrange type's bounds (INT(0..100)), then what the catalogue says of it."""
    found: dict[str, Engineering] = {}
    for entry in variables:
        match = _SUBRANGE.fullmatch(entry.type) if entry.section != STATUS else None
        if match:
            found[entry.path] = Engineering(low=float(match.group(1)), high=float(match.group(2)))
    for name, given in catalogue.items():
        kept = found.get(name, Engineering())
        low = kept.low if given.low is None else given.low
        high = kept.high if given.high is None else given.high
        found[name] = Engineering(given.unit, low, high, given.description)
    return found


@dataclass(frozen=True)
class UaVariable:
    """One variable node: a tag, or the tags of a one-dimensional array's elements in index order."""

    path: str  # TagDef.node: the node id's string
    tags: tuple[TagDef, ...]
    array: bool

    @property
    def writable(self) -> bool:
        return all(t.writable for t in self.tags)


def variables(tags: Sequence[TagDef]) -> list[UaVariable]:
    """The tag map's variables, in the map's order (an array where its first element is)."""
    groups: dict[str, list[TagDef]] = {}
    for tag in tags:
        if tag.type in DATA_TYPES:
            groups.setdefault(tag.node, []).append(tag)
    return [
        UaVariable(path, tuple(members), ELEMENT.fullmatch(members[0].name) is not None)
        for path, members in groups.items()
    ]


def _parts(path: str) -> tuple[str, str]:
    """(parent path, last part), split at the last dot outside brackets."""
    depth = 0
    for i in range(len(path) - 1, -1, -1):
        depth += {"]": 1, "[": -1}.get(path[i], 0)
        if path[i] == "." and depth == 0:
            return path[:i], path[i + 1 :]
    return "", path


def _node(path: str) -> str:
    return f"ns=1;i={ROOT_ID}" if not path else f"ns=1;s={escape(path)}"


def _description(text: str) -> list[str]:
    return [f"    <Description>{escape(text)}</Description>"] if text else []


def _number(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else ("INF" if value > 0 else "-INF")


def nodeset(tags: Sequence[TagDef], units: Mapping[str, Engineering], name: str) -> str:
    """The NodeSet2 XML of Objects/PLC for `tags`, with `units` by tag path."""
    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        '<UANodeSet xmlns="http://opcfoundation.org/UA/2011/03/UANodeSet.xsd" '
        'xmlns:uax="http://opcfoundation.org/UA/2008/02/Types.xsd" '
        'xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" LastModified="2000-01-01T00:00:00Z">',
        f"  <NamespaceUris><Uri>{OPCUA_NAMESPACE}</Uri></NamespaceUris>",
        '  <Models><Model ModelUri="urn:plclab:tags" Version="1.0.0" PublicationDate="2000-01-01T00:00:00Z">'
        '<RequiredModel ModelUri="http://opcfoundation.org/UA/" Version="1.04.0" '
        'PublicationDate="2019-05-01T00:00:00Z"/></Model></Models>',
        "  <Aliases>",
        *(f'    <Alias Alias="{alias}">{target}</Alias>' for alias, target in ALIASES.items()),
        "  </Aliases>",
    ]

    def folder(path: str, parent: str, label: str, description: str) -> None:
        parent_id = OBJECTS_FOLDER if path == "" else _node(parent)
        lines.extend([
            f'  <UAObject NodeId="{_node(path)}" BrowseName="1:{escape(label)}" ParentNodeId="{parent_id}">',
            f"    <DisplayName>{escape(label)}</DisplayName>",
            *_description(description),
            "    <References>",
            f'      <Reference ReferenceType="HasTypeDefinition">{FOLDER_TYPE}</Reference>',
            f'      <Reference ReferenceType="Organizes" IsForward="false">{parent_id}</Reference>',
            "    </References>",
            "  </UAObject>",
        ])  # fmt: skip

    folder("", "", "PLC", f"plclab {name}: the PLC's tags, and its run/stop methods")
    for method, number in METHODS.items():
        lines.extend([
            f'  <UAMethod NodeId="ns=1;i={number}" BrowseName="1:{method}" ParentNodeId="{_node("")}">',
            f"    <DisplayName>{method}</DisplayName>",
            f"    <Description>as POST /api/plc/{method.lower()} (authenticated sessions)</Description>",
            "    <References>",
            f'      <Reference ReferenceType="HasComponent" IsForward="false">{_node("")}</Reference>',
            "    </References>",
            "  </UAMethod>",
        ])  # fmt: skip
    made = {""}

    def folders_to(path: str) -> None:
        if path in made:
            return
        parent, label = _parts(path)
        folders_to(parent)
        folder(path, parent, label, "")
        made.add(path)

    for variable in variables(tags):
        parent, label = _parts(variable.path)
        folders_to(parent)
        data_type, _ = DATA_TYPES[variable.tags[0].type]
        access = 3 if variable.writable else 1  # CurrentRead, CurrentWrite (Part 3 8.57)
        given = units.get(variable.tags[0].name)  # an array: its first element's (a subrange is each one's)
        analog = (
            given is not None
            and data_type != "Boolean"
            and (given.unit or given.low is not None or given.high is not None)
        )
        rank = (f' ValueRank="1" ArrayDimensions="{len(variable.tags)}"' if variable.array
                else ' ValueRank="-1"')  # fmt: skip
        node = _node(variable.path)
        type_definition = VARIABLE_TYPE
        if analog and given is not None:
            ranged = given.low is not None or given.high is not None
            type_definition = ANALOG_ITEM_TYPE if ranged else BASE_ANALOG_TYPE
        description = given.description if given is not None else ""
        lines.extend([
            f'  <UAVariable NodeId="{node}" BrowseName="1:{escape(label)}" ParentNodeId="{_node(parent)}" '
            f'DataType="{data_type}"{rank} AccessLevel="{access}" UserAccessLevel="{access}">',
            f"    <DisplayName>{escape(label)}</DisplayName>",
            *_description(description),
            "    <References>",
            f'      <Reference ReferenceType="HasTypeDefinition">{type_definition}'
            "</Reference>",
            f'      <Reference ReferenceType="HasComponent" IsForward="false">{_node(parent)}</Reference>',
        ])  # fmt: skip
        properties: list[tuple[str, str, str]] = []
        if analog and given is not None:
            if given.unit:
                code, long_name = UNECE.get(given.unit, ("", given.unit))
                properties.append(("EngineeringUnits", "EUInformation", (
                    "<uax:EUInformation>"
                    f"<uax:NamespaceUri>{UNECE_URI}</uax:NamespaceUri>"
                    f"<uax:UnitId>{unit_id(code) if code else -1}</uax:UnitId>"
                    f"<uax:DisplayName><uax:Text>{escape(given.unit)}</uax:Text></uax:DisplayName>"
                    f"<uax:Description><uax:Text>{escape(long_name)}</uax:Text></uax:Description>"
                    "</uax:EUInformation>"
                )))  # fmt: skip
            if given.low is not None or given.high is not None:
                low = -math.inf if given.low is None else given.low
                high = math.inf if given.high is None else given.high
                properties.append(("EURange", "Range", (
                    f"<uax:Range><uax:Low>{_number(low)}</uax:Low><uax:High>{_number(high)}</uax:High></uax:Range>"
                )))  # fmt: skip
        for prop, _, _ in properties:
            lines.append(
                f'      <Reference ReferenceType="HasProperty">{_node(f"{variable.path}.{prop}")}</Reference>'
            )
        lines.append("    </References>")
        lines.append("  </UAVariable>")
        for prop, prop_type, body in properties:
            lines.extend([
                f'  <UAVariable NodeId="{_node(variable.path + "." + prop)}" BrowseName="{prop}" '
                f'ParentNodeId="{node}" DataType="{prop_type}" ValueRank="-1" AccessLevel="1" '
                'UserAccessLevel="1">',
                f"    <DisplayName>{prop}</DisplayName>",
                "    <References>",
                f'      <Reference ReferenceType="HasTypeDefinition">{PROPERTY_TYPE}</Reference>',
                f'      <Reference ReferenceType="HasProperty" IsForward="false">{node}</Reference>',
                "    </References>",
                "    <Value>",
                "      <uax:ExtensionObject>",
                f"        <uax:TypeId><uax:Identifier>{XML_ENCODINGS[prop_type]}</uax:Identifier>"
                "</uax:TypeId>",
                f"        <uax:Body>{body}</uax:Body>",
                "      </uax:ExtensionObject>",
                "    </Value>",
                "  </UAVariable>",
            ])  # fmt: skip
    lines.append("</UANodeSet>")
    return "\n".join(lines) + "\n"
