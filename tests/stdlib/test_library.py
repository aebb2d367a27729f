"""The LIBRARY mapping keeps the compiler contract for every block, whatever the inputs."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plc_runtime.lang.library import Param, ScanClock
from plc_runtime.lang.values import to_real
from plc_runtime.stdlib import LIBRARY
from plc_runtime.stdlib.general_form import ORDER_MAX, POLY_TYPE

INT_RANGES = {
    "INT": (-(2**15), 2**15 - 1),
    "DINT": (-(2**31), 2**31 - 1),
    "LINT": (-(2**63), 2**63 - 1),
    "UDINT": (0, 2**32 - 1),
    "ULINT": (0, 2**64 - 1),
}
KNOWN_TYPES = {"BOOL", "TIME", "DT", "REAL", "LREAL", "STRING", POLY_TYPE, *INT_RANGES}
STANDARD = [
    *("TON", "TOF", "TP", "RTC", "CTU", "CTD", "CTUD", "R_TRIG", "F_TRIG", "SR", "RS"),
    *("INTEGRAL", "DERIVATIVE", "PID", "RAMP", "HYSTERESIS", "LAG", "DERIV_FILTER", "TRANSFER_FN"),
    "GENERAL_FORM",
]


def test_library_names_the_standard_blocks():
    assert set(STANDARD) <= set(LIBRARY)
    for name, cls in LIBRARY.items():
        assert name == name.upper() == cls.__name__


@pytest.mark.parametrize("name", sorted(LIBRARY))
def test_block_shape(name):
    cls = LIBRARY[name]
    params = cls.INPUTS + cls.OUTPUTS
    assert all(isinstance(p, Param) and p.type in KNOWN_TYPES for p in params)
    assert len({p.name for p in params}) == len(params)
    block = cls(ScanClock())
    assert not hasattr(block, "__dict__")  # slots only
    for p in params:
        if p.type == POLY_TYPE:  # an array starts as its elements' default, one list per instance
            assert getattr(block, p.name) == [p.default] * (ORDER_MAX + 1)
            assert getattr(block, p.name) is not getattr(cls(ScanClock()), p.name)
            continue
        assert getattr(block, p.name) == p.default
        kinds = {"BOOL": bool, "REAL": float, "LREAL": float, "STRING": str}
        assert type(p.default) is kinds.get(p.type, int)


def value_for(param: Param):
    if param.type == "BOOL":
        return st.booleans()
    if param.type == "TIME":
        return st.integers(-(10**6), 10**7)
    if param.type in INT_RANGES:
        return st.integers(*INT_RANGES[param.type])
    if param.type == POLY_TYPE:
        element = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e3, 1e3))
        return st.lists(element, min_size=ORDER_MAX + 1, max_size=ORDER_MAX + 1)
    return st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e3, 1e3))


def check_outputs(block):
    for p in block.OUTPUTS:
        v = getattr(block, p.name)
        if p.type == "BOOL":
            assert type(v) is bool, p.name
        elif p.type in INT_RANGES:
            low, high = INT_RANGES[p.type]
            assert type(v) is int and low <= v <= high, p.name
        elif p.type == "TIME":
            assert type(v) is int, p.name
        elif p.type == "STRING":
            assert type(v) is str, p.name
        elif p.type == "REAL":
            assert math.isnan(v) or v == to_real(v), p.name


@settings(max_examples=40, deadline=None)
@given(data=st.data(), name=st.sampled_from(sorted(LIBRARY)))
def test_any_inputs_never_raise(data, name):
    """Parameter mistakes (NaN, zero or negative times, huge gains) end in outputs, not tracebacks."""
    cls = LIBRARY[name]
    clock = ScanClock()
    block = cls(clock)
    for _ in range(data.draw(st.integers(1, 25))):
        clock.now_us += data.draw(st.sampled_from([0, 1, 1000, 4420, 10**6]))
        for p in cls.INPUTS:
            if data.draw(st.booleans()):
                setattr(block, p.name, data.draw(value_for(p)))
        block()
        check_outputs(block)
