"""The tag map: OpenPLC addresses, the automatic ranges, access, encodings, CSV and JSON exports."""

from __future__ import annotations

import csv
import io
import json

import pytest

from plc_runtime.loader import VarEntry, load_sources
from plc_runtime.server.tagmap import (
    AUTO_START,
    STATUS_START,
    TagMapError,
    TagSettings,
    WordOrder,
    fuxa_skipped,
    read_blocks,
    tag_map,
    to_csv,
    to_fuxa,
    to_json,
    to_node_red,
)

LOCATED = """
PROGRAM P
VAR
    di AT %IX1.2 : BOOL;
    co AT %QX0.1 : BOOL;
    ir AT %IW3 : INT;
    hr AT %QW5 : WORD;
    mw AT %MW2 : INT;
    md AT %MD1 : REAL;
    ml AT %ML1 : LREAL;
    twin AT %MW2 : INT;
    mb AT %MB0 : USINT;
    qd AT %QD1 : DINT;
    id AT %ID0 : UDINT;
END_VAR
VAR CONSTANT
    kw AT %MW5 : INT := 3;
END_VAR
END_PROGRAM
"""

AUTO = """
TYPE
    Color : (RED, GREEN := 5, BLUE);
END_TYPE
PROGRAM P
VAR_INPUT
    cmd : INT;
END_VAR
VAR_OUTPUT
    done : BOOL;
END_VAR
VAR
    flag : BOOL;
    c : Color := GREEN;
    pct : INT(0..100);
    t : TIME;
    lt : LTIME;
    arr : ARRAY[1..2] OF DINT;
    grid : ARRAY[0..1, 1..2] OF SINT;
    timer : TON;
    name : STRING[8];
    big : ULINT;
END_VAR
VAR CONSTANT
    k : REAL := 2.5;
    yes : BOOL := TRUE;
END_VAR
VAR_TEMP
    scratch : INT;
END_VAR
END_PROGRAM
"""


def variables(source: str) -> list[VarEntry]:
    return load_sources({"test.st": source}).instantiate().variables()


def places(tags) -> dict[str, tuple[str, int, int, str, str]]:
    return {t.name: (str(t.table), t.address, t.registers, t.access, t.type) for t in tags}


def test_located_variables_get_the_openplc_addresses():
    got = places(tag_map(variables(LOCATED)))
    assert got["DI"] == ("discrete_input", 10, 1, "ro", "BOOL")  # byte 1 * 8 + bit 2
    assert got["CO"] == ("coil", 1, 1, "rw", "BOOL")
    assert got["IR"] == ("input_register", 3, 1, "ro", "INT")
    assert got["HR"] == ("holding_register", 5, 1, "rw", "WORD")
    assert got["MW"] == ("holding_register", 1026, 1, "rw", "INT")
    assert got["MD"] == ("holding_register", 2050, 2, "rw", "REAL")
    assert got["ML"] == ("holding_register", 4100, 4, "rw", "LREAL")
    assert got["KW"] == ("holding_register", 1029, 1, "ro", "INT")  # a CONSTANT keeps its address, read-only
    # Not on OpenPLC's map (a second variable at a taken address, %MB, %QD, %ID): the automatic range.
    assert got["TWIN"] == ("holding_register", AUTO_START, 1, "rw", "INT")
    assert got["MB"] == ("holding_register", AUTO_START + 1, 1, "rw", "USINT")
    assert got["QD"] == ("holding_register", AUTO_START + 2, 2, "rw", "DINT")
    assert got["ID"] == ("input_register", AUTO_START, 2, "ro", "UDINT")


def test_other_variables_are_numbered_in_declaration_order_per_table():
    tags = tag_map(variables(AUTO))
    got = places(tags)
    assert got["CMD"] == ("input_register", AUTO_START, 1, "ro", "INT")  # a program's VAR_INPUT
    # internals are read-only unless [tags] writable or {attribute 'symbol'} say otherwise; they keep
    # the writable tables, so that making one writable moves no address
    assert got["DONE"] == ("coil", AUTO_START, 1, "ro", "BOOL")
    assert got["FLAG"] == ("coil", AUTO_START + 1, 1, "ro", "BOOL")
    assert got["C"] == ("holding_register", AUTO_START, 1, "ro", "INT")  # an enumeration: its integer
    assert got["PCT"] == ("holding_register", AUTO_START + 1, 1, "ro", "INT")  # a subrange: its base
    assert got["T"] == ("holding_register", AUTO_START + 2, 2, "ro", "TIME")
    assert got["LT"] == ("holding_register", AUTO_START + 4, 4, "ro", "LTIME")
    assert got["ARR[1]"][:3] == ("holding_register", AUTO_START + 8, 2)
    assert got["ARR[2]"][:3] == ("holding_register", AUTO_START + 10, 2)
    assert [n for n in got if n.startswith("GRID")] == [
        "GRID[0, 1]",
        "GRID[0, 2]",
        "GRID[1, 1]",
        "GRID[1, 2]",
    ]
    assert got["GRID[1, 2]"] == ("holding_register", AUTO_START + 15, 1, "ro", "SINT")
    assert [n for n in got if n.startswith("TIMER.")] == ["TIMER.IN", "TIMER.PT", "TIMER.Q", "TIMER.ET"]
    assert got["TIMER.Q"][0] == "coil"
    assert got["BIG"][2] == 4
    assert got["K"] == ("input_register", AUTO_START + 1, 2, "ro", "REAL")
    assert got["YES"] == ("discrete_input", AUTO_START, 1, "ro", "BOOL")
    assert "NAME" not in got and "SCRATCH" not in got  # STRING and VAR_TEMP are not exported
    assert tag_map(variables(AUTO)) == tags  # deterministic: a SCADA imports it once


WRITABLE = """
TYPE
    Pair : STRUCT a : INT; b : INT; END_STRUCT;
END_TYPE
FUNCTION_BLOCK Gain
VAR_INPUT k : REAL; END_VAR
VAR
    {attribute 'symbol' := 'readwrite'}
    trim : REAL;
    hidden : REAL;
END_VAR
END_FUNCTION_BLOCK
PROGRAM P
VAR
    SetpointBase, SetpointMode : REAL;
    Setpoint : REAL;
    K1, K2, K10 : REAL;
    {attribute 'symbol' := 'readwrite'}
    manual : BOOL;
    {attribute 'symbol' := 'read'}
    Setpoint2 : REAL;
    g : Gain;
    {attribute 'symbol' := 'readwrite'} pair : Pair;
    arr : ARRAY[1..2] OF INT;
    motor AT %QW0 : INT;
END_VAR
END_PROGRAM
"""


def test_writable_patterns_and_the_symbol_pragma_open_internals_to_modbus_writes():
    settings = TagSettings(writable=("setpoint?*", "K?", "g.K", "arr[2]"))  # paths as the map names them
    tags = tag_map(variables(WRITABLE), settings)
    access = {t.name: t.access for t in tags}
    assert [n for n, a in access.items() if a == "rw"] == [
        "SETPOINTBASE", "SETPOINTMODE", "K1", "K2", "MANUAL", "G.K", "G.TRIM", "PAIR.A", "PAIR.B", "ARR[2]",
        "MOTOR",
    ]  # fmt: skip
    # not matched: Setpoint (`?*` wants one more character), K10; 'read' wins over a pattern;
    # G.HIDDEN has no attribute of its own and no pattern; brackets are literal: ARR[2] only
    assert {access[n] for n in ("SETPOINT", "K10", "SETPOINT2", "G.HIDDEN", "ARR[1]")} == {"ro"}
    unchanged = {t.name: (t.table, t.address) for t in tag_map(variables(WRITABLE))}
    assert {t.name: (t.table, t.address) for t in tags} == unchanged  # the same addresses either way


def test_status_tags_fill_input_registers_from_their_own_range():
    status = [
        VarEntry("_PLC.STATE", "INT", "STATUS", True, False, None),
        VarEntry("_PLC.RUN", "BOOL", "STATUS", True, False, None),
        VarEntry("_TASK.MAIN.CYCLES", "UDINT", "STATUS", True, False, None),
        VarEntry("_TASK.MAIN.EXEC_US_MEAN", "LREAL", "STATUS", True, False, None),
    ]
    got = places(tag_map(variables(LOCATED) + status))
    assert got["_PLC.STATE"] == ("input_register", STATUS_START, 1, "ro", "INT")
    assert got["_PLC.RUN"] == ("input_register", STATUS_START + 1, 1, "ro", "UINT")  # a BOOL as 0/1
    assert got["_TASK.MAIN.CYCLES"] == ("input_register", STATUS_START + 2, 2, "ro", "UDINT")
    assert got["_TASK.MAIN.EXEC_US_MEAN"] == ("input_register", STATUS_START + 4, 4, "ro", "LREAL")


def test_a_program_too_big_for_the_address_space_is_one_clear_error():
    source = "PROGRAM P VAR a : ARRAY[0..16400] OF LREAL; END_VAR END_PROGRAM"
    with pytest.raises(TagMapError, match=r"A\[14336\] does not fit in the holding_register table"):
        tag_map(variables(source))


def test_csv_and_json_exports_carry_the_word_order_and_the_same_rows():
    settings = TagSettings(WordOrder.LOW_FIRST)
    tags = tag_map(variables(LOCATED), settings, "P")
    text = to_csv(tags, settings)
    first, rest = text.split("\n", 1)
    assert first == "# plclab tag map; word_order=low_first"
    rows = list(csv.DictReader(io.StringIO(rest)))
    assert list(rows[0]) == ["name", "type", "access", "table", "address", "modicon", "registers",
                             "node_id", "metric"]  # fmt: skip
    assert rows[5] == {"name": "MD", "type": "REAL", "access": "rw", "table": "holding_register",
                       "address": "2050", "modicon": "402051", "registers": "2",
                       "node_id": "ns=2;s=P.MD", "metric": "MD"}  # fmt: skip
    doc = json.loads(to_json(tags, settings))
    assert doc["word_order"] == "low_first"
    assert [{k: str(v) for k, v in t.items()} for t in doc["tags"]] == rows


ALIGN = """
PROGRAM P
VAR
    a : INT; b : REAL; c : INT; d : LREAL; e : DINT; q AT %QW1 : INT;
END_VAR
END_PROGRAM
"""


def test_align32_puts_automatic_32_and_64_bit_tags_on_even_addresses():
    packed = places(tag_map(variables(ALIGN)))
    assert [packed[n][1] for n in "ABCDE"] == [8192, 8193, 8195, 8196, 8200]  # without gaps
    aligned = tag_map(variables(ALIGN), TagSettings(align32=True))
    at = places(aligned)
    assert [at[n][1] for n in "ABCDE"] == [8192, 8194, 8196, 8198, 8202]
    assert at["Q"][1] == 1  # an OpenPLC address stays where it is
    assert all(t.address % 2 == 0 for t in aligned if t.registers > 1)  # the status tags too


def test_the_fuxa_export_has_one_based_addresses_and_the_types_of_the_word_order():
    source = "PROGRAM P VAR g AT %MD0 : REAL; n : DINT; x : LREAL; s AT %QX0.0 : BOOL; END_VAR END_PROGRAM"
    high = tag_map(variables(source))
    (device,) = json.loads(to_fuxa(high, TagSettings(), "my bench", "127.0.0.1", 5502))
    assert (device["type"], device["property"]["address"]) == ("ModbusTCP", "127.0.0.1:5502")
    tags = {t["name"]: t for t in device["tags"].values()}
    assert all(tag_id == t["id"] for tag_id, t in device["tags"].items())
    g, n, x, s = (tags[k] for k in ("G", "N", "X", "S"))
    assert (g["memaddress"], g["address"], g["type"], g["access"]) == ("400000", "2049", "Float32", "rw")
    assert (n["memaddress"], n["address"], n["type"], n["access"]) == ("400000", "8193", "Int32", "r")
    assert (x["type"], s["memaddress"], s["address"], s["type"]) == ("Float64", "000000", "1", "Bool")
    low = tag_map(variables(source), TagSettings(WordOrder.LOW_FIRST))
    (device,) = json.loads(to_fuxa(low, TagSettings(WordOrder.LOW_FIRST), "b", "127.0.0.1", 5502))
    kinds = {t["name"]: t["type"] for t in device["tags"].values()}
    assert (kinds["G"], kinds["N"]) == ("Float32MLE", "Int32MLE") and "X" not in kinds
    assert "X" in fuxa_skipped(low) and "G" not in fuxa_skipped(low)


def test_node_red_reads_each_table_in_blocks_within_one_request_that_never_split_a_tag():
    source = "PROGRAM P VAR " + " ".join(f"r{i} : LREAL;" for i in range(40)) + " END_VAR END_PROGRAM"
    tags = [t for t in tag_map(variables(source)) if t.name.startswith("R")]
    blocks = read_blocks(tags)
    assert [(start, quantity) for _, start, quantity, _ in blocks] == [(8192, 124), (8316, 36)]
    assert sum(len(members) for *_, members in blocks) == 40
    flow = json.loads(to_node_red(tags, TagSettings(), "bench", "127.0.0.1", 5502))
    reads = [n for n in flow if n["type"] == "modbus-read"]
    client = next(n for n in flow if n["type"] == "modbus-client")
    assert [(r["dataType"], r["adr"], r["quantity"]) for r in reads] == [
        ("HoldingRegister", "8192", "124"), ("HoldingRegister", "8316", "36")]  # fmt: skip
    assert all(r["server"] == client["id"] for r in reads) and client["tcpPort"] == "5502"


CONFIGURED = """
PROGRAM Mixer
VAR
    speed : REAL;
    arr : ARRAY[1..2] OF INT;
    t : TON;
END_VAR
END_PROGRAM
CONFIGURATION Plant
VAR_GLOBAL
    level : INT;
END_VAR
RESOURCE R ON PLC
    TASK Main(INTERVAL := T#10ms, PRIORITY := 1);
    PROGRAM Line1 WITH Main : Mixer;
END_RESOURCE
END_CONFIGURATION
"""


def test_node_ids_put_a_programs_variables_under_its_name_and_an_arrays_elements_in_one_node():
    lone = load_sources({"test.st": CONFIGURED.split("CONFIGURATION")[0]}).instantiate()
    assert lone.relative
    nodes = {t.name: t.node_id for t in tag_map(lone.variables(), program=lone.name)}
    assert nodes == {"SPEED": "ns=2;s=MIXER.SPEED", "ARR[1]": "ns=2;s=MIXER.ARR",
                     "ARR[2]": "ns=2;s=MIXER.ARR",
                     "T.IN": "ns=2;s=MIXER.T.IN", "T.PT": "ns=2;s=MIXER.T.PT", "T.Q": "ns=2;s=MIXER.T.Q",
                     "T.ET": "ns=2;s=MIXER.T.ET", "_TAGS.CLIENTS": "ns=2;s=_TAGS.CLIENTS",
                     "_TAGS.REQUESTS": "ns=2;s=_TAGS.REQUESTS",
                     "_TAGS.EXCEPTIONS": "ns=2;s=_TAGS.EXCEPTIONS"}  # fmt: skip
    configured = load_sources({"test.st": CONFIGURED}).instantiate()
    assert not configured.relative  # the instances' names start the paths: nothing is added
    nodes = {t.name: t.node_id for t in tag_map(configured.variables())}
    assert nodes["LEVEL"] == "ns=2;s=LEVEL" and nodes["LINE1.SPEED"] == "ns=2;s=LINE1.SPEED"
    assert nodes["LINE1.ARR[2]"] == "ns=2;s=LINE1.ARR"
    assert {t.name: t.metric for t in tag_map(configured.variables())}["LINE1.T.ET"] == "LINE1/T/ET"
