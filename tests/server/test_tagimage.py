"""The register image without a network: encodings, word order, write checks, rebinding on deploy."""

from __future__ import annotations

import struct
from functools import partial

from plc_runtime.server.tagimage import ILLEGAL_ADDRESS, ILLEGAL_VALUE, TagImage, fused, time_to_ms
from plc_runtime.server.tagmap import AUTO_START, Table, TagSettings, WordOrder
from tests.server.plc import Plc

HR = Table.HOLDING_REGISTER
SOURCE = """
PROGRAM P
VAR
    count AT %MW0 : INT := -2;
    gain AT %MD0 : REAL := 1.5;
    total AT %ML0 : LINT := -3;
    word AT %QW1 : WORD := 16#BEEF;
    small : SINT := -5;
    delay : TIME := T#1s500ms;
    pair : ARRAY[1..2] OF UDINT := [70000, 7];
    lamp AT %QX0.3 : BOOL := TRUE;
END_VAR
VAR CONSTANT
    fixed AT %MW1 : INT := 9;
END_VAR
END_PROGRAM
"""


def published(word_order: WordOrder = WordOrder.HIGH_FIRST) -> tuple[TagImage, Plc]:
    image = TagImage(TagSettings(word_order, writable=("*",)))  # the internals too: these tests write them
    plc = Plc(SOURCE, image)
    image.publish(plc.view)
    return image, plc


def test_values_are_encoded_as_their_types():
    image, _ = published()
    assert image.read(HR, 1024, 1) == [0xFFFE]  # INT -2
    assert image.read(HR, 2048, 2) == list(struct.unpack(">2H", struct.pack(">f", 1.5)))
    assert image.read(HR, 4096, 4) == [0xFFFF, 0xFFFF, 0xFFFF, 0xFFFD]  # LINT -3, high word first
    assert image.read(HR, 1, 1) == [0xBEEF]
    assert image.read(HR, AUTO_START, 1) == [0xFFFB]  # SINT -5, sign-extended
    assert image.read(HR, AUTO_START + 1, 2) == [0, 1500]  # TIME as DINT milliseconds
    assert image.read(HR, AUTO_START + 3, 4) == [1, 70000 - 65536, 0, 7]
    assert image.read(Table.COIL, 0, 4) == [False, False, False, True]
    assert image.read(HR, 2, 2) == [0, 0]  # an unused address inside the table reads 0


def test_low_word_first_swaps_the_registers_of_wide_values_only():
    image, _ = published(WordOrder.LOW_FIRST)
    assert image.read(HR, 1024, 2) == [0xFFFE, 9]
    assert image.read(HR, 2048, 2) == list(struct.unpack(">2H", struct.pack(">f", 1.5)))[::-1]
    assert image.read(HR, 4096, 4) == [0xFFFD, 0xFFFF, 0xFFFF, 0xFFFF]
    assert not image.write(HR, 2048, list(struct.unpack(">2H", struct.pack(">f", -0.25)))[::-1])
    assert image.drain_writes() == [("GAIN", -0.25)]


def test_writes_of_whole_writable_tags_are_queued_in_order():
    image, plc = published()
    assert image.write(HR, 1024, [7]) is None
    assert image.write(HR, AUTO_START + 3, [0, 5, 0, 6]) is None  # both elements in one request
    assert image.write(Table.COIL, 3, [False]) is None
    assert image.write(HR, AUTO_START + 1, [0, 250]) is None
    assert image.read(HR, 1024, 1) == [7]  # echoed until the next publish
    assert image.drain_writes() == [("COUNT", 7), ("PAIR[1]", 5), ("PAIR[2]", 6), ("LAMP", False),
                                    ("DELAY", 250_000)]  # fmt: skip
    assert image.drain_writes() == []
    plc.scan()
    assert plc.instance.read("COUNT") == -2  # nothing queued any more: the program's value stays


def test_refused_writes_queue_nothing():
    image, _ = published()
    assert image.write(HR, 2048, [0x3F80]) == ILLEGAL_VALUE  # half of a REAL
    assert image.write(HR, 4097, [0, 0]) == ILLEGAL_VALUE  # the middle of an LINT
    assert image.write(HR, 2049, [0, 0]) == ILLEGAL_ADDRESS  # an unmapped address counts first
    assert image.write(HR, 1025, [1]) == ILLEGAL_ADDRESS  # a CONSTANT at %MW1
    assert image.write(HR, 1023, [1, 2]) == ILLEGAL_ADDRESS  # starts on an unmapped address
    assert image.write(HR, 60000, [1]) == ILLEGAL_ADDRESS
    assert image.write(Table.COIL, 2, [True, True]) == ILLEGAL_ADDRESS
    assert image.write(HR, AUTO_START, [200]) == ILLEGAL_VALUE  # SINT range is -128..127
    assert image.read(HR, AUTO_START + 100, 1) == ILLEGAL_ADDRESS  # past the last tag
    assert image.drain_writes() == []


def test_a_new_generation_rebuilds_the_map_and_an_unfit_value_reads_as_zero():
    image, plc = published()
    other = Plc("PROGRAM Q VAR e : (A := 1, B := 40000); n AT %MW0 : INT := 4; END_VAR e := B; END_PROGRAM",
                image)  # fmt: skip
    other.view.generation = 2
    other.scan()
    assert [t.name for t in image.tags] == ["E", "N", "_TAGS.CLIENTS", "_TAGS.REQUESTS", "_TAGS.EXCEPTIONS"]
    assert image.read(HR, 1024, 1) == [4]
    assert image.read(HR, AUTO_START, 1) == [0]  # 40000 is not an INT


def test_a_program_too_big_for_the_map_is_served_empty_with_the_reason():
    image = TagImage()
    Plc("PROGRAM P VAR a : ARRAY[0..16400] OF LREAL; END_VAR END_PROGRAM", image).scan()
    assert image.tags == [] and "does not fit in the holding_register table" in image.error
    assert image.read(HR, 8192, 1) == ILLEGAL_ADDRESS


def test_time_is_truncated_toward_zero_and_saturated_in_milliseconds():
    assert [time_to_ms(us) for us in (1999, -1999, 0)] == [1, -1, 0]
    assert time_to_ms(10**15) == 2**31 - 1 and time_to_ms(-(10**15)) == -(2**31)


def test_fused_reads_every_getter_in_order_grouped_or_not():
    class Holder:
        a, b = 1, 2

    one, two, items = Holder(), Holder(), [10, 20, 30]
    two.a = 5
    getters = [
        partial(getattr, one, "b"),
        lambda: "called",
        partial(items.__getitem__, 2),
        partial(getattr, two, "a"),
        partial(getattr, one, "a"),
        partial(items.__getitem__, 0),
        partial(getattr, two, "b"),
    ]
    read = fused(getters)
    assert list(read()) == [get() for get in getters] == [2, "called", 30, 5, 1, 10, 2]
    one.b, items[2] = 7, 31  # read live, not at fusing
    assert list(read()) == [7, "called", 31, 5, 1, 10, 2]
    assert list(fused([partial(getattr, one, "a")])()) == [1]
    assert list(fused([])()) == []


def test_coils_pack_truthiness_with_gaps_as_zero():
    image, plc = published()
    bits = image.read(Table.COIL, 0, 4)
    assert bits == [False, False, False, True]  # lamp at %QX0.3 only
    plc.instance.write("LAMP", False)
    image.publish(plc.view)
    assert image.read(Table.COIL, 0, 4) == [False] * 4


def test_resolving_every_variable_of_a_large_program_walks_its_names_once(monkeypatch):
    """The tag image makes a getter per exported variable at each deploy; the program's top-level
    names are gathered once for all of them, not once per variable (quadratic: a 5,000-variable
    program's first scan stalled past its watchdog)."""
    from plc_runtime.loader import Instance, load_sources

    names = [f"V{i}" for i in range(2000)]
    decls = "\n".join(f"    {n} : REAL;" for n in names)
    instance = load_sources({"big.st": f"PROGRAM P\nVAR\n{decls}\nEND_VAR\nEND_PROGRAM\n"}).instantiate()
    made = []
    original = Instance._make_roots
    monkeypatch.setattr(Instance, "_make_roots", lambda self: made.append(1) or original(self))
    getters = [instance.getter(n) for n in names]
    assert [g() for g in getters[:3]] == [0.0, 0.0, 0.0]
    assert len(made) <= 1
