"""Location: the one place that knows how an address counts, how wide it is and whether it is whole."""

import pytest

from plc_runtime.lang.model import SIZES, Location


@pytest.mark.parametrize(
    ("text", "flat"), [("%IX0.0", 0), ("%QX2.5", 21), ("%I1.7", 15), ("%IW7", 7), ("%MD3", 3), ("%QL9", 9)]
)
def test_flat_index_counts_bits_by_byte_and_bit(text, flat):
    assert Location.parse(text).flat == flat


@pytest.mark.parametrize(
    ("text", "complete"),
    [("%IX0.1", True), ("%IW0", True), ("%IX*", False), ("%Q*", False), ("%IX0", False), ("%IW0.1", False)],
)
def test_complete_address(text, complete):
    assert Location.parse(text).complete is complete


@pytest.mark.parametrize(
    ("text", "ok"), [("%IX0.7", True), ("%IX0.8", False), ("%IW8", True), ("%IX*", True)]
)
def test_bit_number_is_0_to_7(text, ok):
    assert Location.parse(text).bit_in_range is ok


def test_sizes_bits_and_registers():
    assert SIZES == ("X", "B", "W", "D", "L")
    widths = {s: (Location("I", s, (0,)).bits, Location("I", s, (0,)).words) for s in SIZES}
    assert widths == {"X": (1, 0), "B": (8, 0), "W": (16, 1), "D": (32, 2), "L": (64, 4)}
    assert (Location.elements("X", 1024), Location.elements("W", 1024)) == (8192, 1024)
