"""R_TRIG, F_TRIG, SR and RS, including the standard's first-call behaviour."""

from __future__ import annotations

import itertools

import pytest

from plc_runtime.stdlib.bistables import RS, SR
from plc_runtime.stdlib.edges import F_TRIG, R_TRIG


def outputs(bench, cls, clks):
    b = bench(cls)
    return [b.scan(t, CLK=clk).Q for t, clk in enumerate(clks)]


def test_r_trig_sequence(bench):
    clks = [False, True, True, False, True, False, False]
    assert outputs(bench, R_TRIG, clks) == [False, True, False, False, True, False, False]


def test_f_trig_sequence(bench):
    clks = [True, True, False, False, True, False]
    assert outputs(bench, F_TRIG, clks) == [False, False, True, False, False, True]


def test_first_call_after_cold_restart(bench):
    """R_TRIG fed TRUE reports an edge at first (M starts FALSE); F_TRIG fed FALSE does not (M
    starts TRUE), and its first falling edge is the first TRUE-to-FALSE change of CLK."""
    assert outputs(bench, R_TRIG, [True, True]) == [True, False]
    assert outputs(bench, R_TRIG, [False]) == [False]
    assert outputs(bench, F_TRIG, [False, False]) == [False, False]
    assert outputs(bench, F_TRIG, [False, True, False]) == [False, False, True]
    assert outputs(bench, F_TRIG, [True]) == [False]


@pytest.mark.parametrize(("cls", "dominant"), [(SR, True), (RS, False)])
def test_bistable_truth_table(bench, cls, dominant):
    set_name, reset_name = (p.name for p in cls.INPUTS)
    for q_before, s, r in itertools.product([False, True], repeat=3):
        b = bench(cls)
        b.block.Q1 = q_before
        q = b.scan(0, **{set_name: s, reset_name: r}).Q1
        expected = dominant if s and r else (s or (q_before and not r))
        assert q is expected, (q_before, s, r)


def test_bistable_names_and_initial_state(bench):
    assert [p.name for p in SR.INPUTS] == ["S1", "R"]
    assert [p.name for p in RS.INPUTS] == ["S", "R1"]
    for cls in (SR, RS):
        assert [p.name for p in cls.OUTPUTS] == ["Q1"]
        assert bench(cls).block.Q1 is False


def test_sr_latches_over_scans(bench):
    b = bench(SR)
    seq = [(True, False), (False, False), (False, False), (False, True), (False, False)]
    assert [b.scan(t, S1=s, R=r).Q1 for t, (s, r) in enumerate(seq)] == [True, True, True, False, False]
