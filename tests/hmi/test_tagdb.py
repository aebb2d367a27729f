"""Tag-list import (the runtime's export and a plain OpenPLC list), batching, decoding, quality."""

from __future__ import annotations

import pytest

from hmi_web.config import Display, HmiConfigError, parse_config
from hmi_web.tagdb import DeviceTag, Quality, Tag, TagDB, TagListError, make_blocks, parse_csv, parse_json
from plc_runtime.loader import load_sources
from plc_runtime.server.tagmap import TagDef as RuntimeTag
from plc_runtime.server.tagmap import TagSettings, WordOrder, tag_map, to_csv, to_json

SOURCE = """PROGRAM P
VAR
    speed AT %MD3 : REAL;
    count AT %QW2 : INT;
    run : BOOL;
    big : LREAL;
    t : TIME;
END_VAR
VAR CONSTANT
    K : DINT := 7;
END_VAR
END_PROGRAM
"""


def runtime_map(order: WordOrder) -> tuple[list[RuntimeTag], TagSettings]:
    settings = TagSettings(order)
    return tag_map(load_sources({"p.st": SOURCE}).instantiate().variables(), settings), settings


@pytest.mark.parametrize("order", list(WordOrder))
def test_the_runtime_export_imports_the_same_in_csv_and_json(order):
    tags, settings = runtime_map(order)
    from_csv = parse_csv(to_csv(tags, settings), "tags.csv")
    from_json = parse_json(__import__("json").loads(to_json(tags, settings)), "tags.json")
    assert from_csv == from_json
    expected = [(t.name, t.type, t.access, str(t.table), t.address, t.registers) for t in tags]
    assert [(t.name, t.type, t.access, t.table, t.address, t.registers) for t in from_csv] == expected
    assert all(t.low_first == (order is WordOrder.LOW_FIRST) for t in from_csv)


def test_an_openplc_list_with_short_table_names():
    text = "name,type,table,address\nmotor_speed,REAL,hr,2054\nlamp,BOOL,co,3\nlevel,INT,ir,0\n"
    speed, lamp, level = parse_csv(text, "openplc.csv")
    assert (speed.table, speed.address, speed.registers, speed.access) == ("holding_register", 2054, 2, "rw")
    assert (lamp.table, lamp.access) == ("coil", "rw")
    assert (level.table, level.access) == ("input_register", "ro")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name,type,table\nA,INT,hr\n", "x.csv:1: the header has no `address` column"),
        ("name,type,table,address\nA,FLOAT,hr,0\n", "x.csv:2: A: unknown type 'FLOAT'"),
        ("name,type,table,address\nA,INT,xx,0\n", "x.csv:2: A: `table` must be"),
        ("name,type,table,address\nA,INT,hr,-1\n", "x.csv:2: A: `address` must be in 0..65535"),
        ("name,type,table,address\nA,INT,co,0\n", "x.csv:2: A: a INT cannot live in the coil table"),
        ("# word_order=sideways\nname,type,table,address\n", "x.csv:1: word_order must be"),
        ("name,type,table,address\nA,INT,hr,0\na,INT,hr,1\n", "x.csv: tag A is listed twice"),
    ],
)
def test_a_bad_list_names_the_line_and_field(text, message):
    with pytest.raises(TagListError) as error:
        parse_csv(text, "x.csv")
    assert str(error.value).startswith(message)


def test_values_decode_in_both_word_orders_and_encode_back():
    for low_first in (False, True):
        real = DeviceTag("R", "REAL", "rw", "holding_register", 0, 2, low_first)
        words = real.encode(-3.5)
        assert words == ([0, 0xC060] if low_first else [0xC060, 0])
        assert real.decode(words) == -3.5
        lreal = DeviceTag("L", "LREAL", "rw", "holding_register", 0, 4, low_first)
        assert lreal.decode(lreal.encode(1e300)) == 1e300
    dint = DeviceTag("D", "DINT", "rw", "holding_register", 0, 2)
    assert dint.decode(dint.encode(-2)) == -2 and dint.encode(-2) == [0xFFFF, 0xFFFE]


def test_blocks_batch_contiguous_registers_within_limits():
    defs = [DeviceTag(f"R{i}", "REAL", "rw", "holding_register", 8192 + 2 * i, 2) for i in range(70)]
    defs += [DeviceTag("FAR", "INT", "rw", "holding_register", 9000, 1)]
    defs += [DeviceTag(f"C{i}", "BOOL", "rw", "coil", i * 3, 1) for i in range(4)]
    tags = [Tag("plc", d) for d in defs]
    spans = [(b.table, b.start, b.count) for b in make_blocks(tags, max_gap=2)]
    assert spans == [
        ("holding_register", 8192, 124),
        ("holding_register", 8316, 16),
        ("holding_register", 9000, 1),
        ("coil", 0, 10),
    ]
    assert [(b.start, b.count) for b in make_blocks(tags[-4:], max_gap=0)] == [(0, 1), (3, 1), (6, 1), (9, 1)]


def test_quality_goes_stale_then_comm_lost_and_back_to_good():
    db = TagDB()
    db.set_device(
        "plc", [DeviceTag("X", "REAL", "rw", "holding_register", 0, 2)], {"X": Display(scale=100.0)}, 0
    )
    block = db.blocks["plc"][0]
    (changed,) = db.update(block, [0x3F00, 0], now_ms=1000)  # 0.5 m
    assert changed.state() == {"v": 50.0, "q": "good", "t": 1000}
    assert db.update(block, [0x3F00, 0], now_ms=1050) == []  # unchanged: nothing to push
    assert db.refresh_quality("plc", True, 100, now_ms=1150) == []  # stale after 100 ms
    (stale,) = db.refresh_quality("plc", True, 100, now_ms=1151)
    assert stale.quality is Quality.STALE and stale.time_ms == 1151 and stale.value == 50.0
    (lost,) = db.refresh_quality("plc", False, 100, now_ms=1200)
    assert lost.quality is Quality.COMM_LOST
    (back,) = db.update(block, [0x3F00, 0], now_ms=1300)
    assert back.state() == {"v": 50.0, "q": "good", "t": 1300}


def test_config_mistakes_name_the_key():
    with pytest.raises(HmiConfigError, match=r"\[poll\]: unknown key `plc_hz`"):
        parse_config({"poll": {"plc_hz": 20}}, "hmi.toml")
    with pytest.raises(HmiConfigError, match="at least 10 ms"):
        parse_config({"poll": {"plc_ms": 1}}, "hmi.toml")
    with pytest.raises(HmiConfigError, match=r"#1 \(A\): give either `when` or analog limits"):
        parse_config({"alarms": [{"name": "A", "tag": "X"}]}, "hmi.toml")
    with pytest.raises(HmiConfigError, match=r"\[display.\"X\"\]: `scale` has the wrong type"):
        parse_config({"display": {"X": {"scale": "big"}}}, "hmi.toml")


def test_a_display_deadband_is_the_runtimes_mqtt_publishers_and_the_hmi_takes_the_file():
    config = parse_config({"display": {"x": {"unit": "cm", "deadband": 0.5}}}, "hmi.toml")
    assert config.display["X"] == Display(unit="cm")


def test_a_block_decodes_each_tag_as_the_tag_alone_does():
    """One struct for a whole block (gaps read through, every type), and the tag-by-tag path for a
    block that one struct cannot describe (reversed words, two tags on the same registers)."""
    import random
    import struct

    kinds = ["SINT", "INT", "UINT", "DINT", "UDINT", "LINT", "REAL", "LREAL", "TIME", "WORD"]
    for low_first, overlap in ((False, False), (True, False), (False, True)):
        defs, address = [], 0
        for i, kind in enumerate(kinds * 3):
            size = 4 if kind in ("LINT", "LREAL") else 2 if kind in ("DINT", "UDINT", "REAL", "TIME") else 1
            defs.append(DeviceTag(f"T{i}", kind, "ro", "holding_register", address, size, low_first))
            address += size + (i % 3)  # gaps of 0..2 registers
        if overlap:
            defs.append(DeviceTag("ALIAS", "UINT", "ro", "holding_register", defs[3].address, 1))
        db = TagDB()
        db.set_device("plc", defs, {}, 4)
        (block,) = db.blocks["plc"]
        rng = random.Random(7)
        words = [rng.randrange(0x4000) for _ in range(block.count)]
        got = {t.name: v for t, v in block.values(words)}
        for t in block.tags:
            alone = t.defn.decode(words[t.defn.address - block.start :][: t.defn.registers])
            assert got[t.name] == t.scaled(alone), (low_first, overlap, t.name)
    # a REAL reads with its 7 significant digits, not the binary32 bits widened to a double
    real = DeviceTag("R", "REAL", "ro", "holding_register", 0, 2)
    db = TagDB()
    db.set_device("plc", [real], {}, 0)
    (tag,) = db.update(db.blocks["plc"][0], list(struct.unpack(">2H", struct.pack(">f", 0.1))), 1, 2)
    assert tag.value == 0.1 and tag.time_ms == 2  # stamped with the cycle's time
