"""Device words and bits to process-image elements and back, in both word orders."""

from __future__ import annotations

import pytest

from plant_sim.config import load_config
from plant_sim.device import Device as PlantDevice
from plc_runtime.engine.hooks import Driver
from plc_runtime.engine.image import ProcessImage, codec
from plc_runtime.io.blocks import blocks
from plc_runtime.io.memory import MemoryDriver
from plc_runtime.io.modbus import ModbusTcpDriver
from plc_runtime.lang.model import Location
from plc_runtime.modbus_tables import Table
from plc_runtime.project import FieldDevice, IoMap


def device(order: str, *maps: IoMap) -> FieldDevice:
    return FieldDevice("d", "modbus_tcp", "127.0.0.1", 502, word_order=order, mappings=maps)


@pytest.mark.parametrize(
    ("order", "words"), [("high_first", [0x1234, 0x5678]), ("low_first", [0x5678, 0x1234])]
)
def test_double_words_follow_the_word_order(order, words):
    image = ProcessImage()
    m_in = IoMap(Location("I", "D", (3,)), Table.INPUT_REGISTER, 0, 1)
    m_out = IoMap(Location("Q", "D", (0,)), Table.HOLDING_REGISTER, 0, 1)
    (inp,), (out,) = blocks(device(order, m_in, m_out), image)
    inp.to_image(words)
    assert image.get(Location("I", "D", (3,))) == 0x12345678
    image.set(Location("Q", "D", (0,)), 0x12345678)
    assert out.from_image() == words
    inp.clear()
    assert image.get(Location("I", "D", (3,))) == 0


def test_bits_and_words_and_the_codecs():
    image = ProcessImage()
    bits = IoMap(Location("I", "X", (0, 6)), Table.DISCRETE_INPUT, 0, 4)
    regs = IoMap(Location("I", "W", (0,)), Table.INPUT_REGISTER, 0, 2)
    (b, w), _ = blocks(device("high_first", bits, regs), image)
    b.to_image([True, False, True, True])
    w.to_image([5850, 0xFFFF])
    assert [image.get(Location("I", "X", (i // 8, i % 8))) for i in range(6, 10)] == [1, 0, 1, 1]
    decode, encode = codec("INT", "W")
    assert decode(image.get(Location("I", "W", (1,)))) == -1 and encode(-2) == 0xFFFE
    decode, encode = codec("REAL", "D")
    assert decode(encode(1.5)) == 1.5 and encode(1.0) == 0x3F800000


def test_both_drivers_follow_the_driver_protocol():
    image, dev = ProcessImage(), device("high_first")
    rig = PlantDevice(load_config("silva2013"))
    assert isinstance(MemoryDriver(dev, rig.io, image), Driver) and isinstance(
        ModbusTcpDriver(dev, image), Driver
    )


def test_the_memory_drivers_status_is_the_same_dict_until_a_request_is_refused():
    """The runtime compares the status after every I/O scan; a new one only when something changed."""
    image = ProcessImage()
    ok = IoMap(Location("I", "W", (0,)), Table.INPUT_REGISTER, 0, 1)
    gap = IoMap(Location("I", "W", (1,)), Table.INPUT_REGISTER, 900, 1)  # no such register
    rig = PlantDevice(load_config("silva2013"))
    good = MemoryDriver(device("high_first", ok), rig.io, image)
    first = good.status()
    good.read_inputs(image)
    assert good.status() is first and first["errors"] == 0
    bad = MemoryDriver(device("high_first", ok, gap), rig.io, image)
    before = bad.status()
    bad.read_inputs(image)
    after = bad.status()
    assert after is not before and after["errors"] == 1 and "exception 2" in str(after["last_error"])
    bad.read_inputs(image)
    assert bad.status()["errors"] == 2
