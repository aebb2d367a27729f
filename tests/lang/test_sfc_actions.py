"""SFC action qualifiers with their timing, scan by scan: the action control block of IEC 61131-3
(3rd ed., with the final scan), a Boolean variable as an action, and the order actions run in."""

from __future__ import annotations

import json

import pytest

from .test_sfc import chart, trace

# S1 is active in scans 0-3 (0-300 ms), S2 in scans 4-6, S3 (which resets the action) from scan 7.
TIMELINE = """
INITIAL_STEP S0: END_STEP
STEP S1: {assoc} END_STEP
STEP S2: END_STEP
STEP S3: Act(R); END_STEP
TRANSITION FROM S0 TO S1 := TRUE; END_TRANSITION
TRANSITION FROM S1 TO S2 := S1.T >= T#400ms; END_TRANSITION
TRANSITION FROM S2 TO S3 := S2.T >= T#300ms; END_TRANSITION
ACTION Act: runs := runs + 1; END_ACTION
"""


def bits(rows: list[tuple], column: int) -> str:
    return "".join("1" if row[column] else "0" for row in rows)


@pytest.mark.parametrize(
    ("assoc", "q", "a"),
    [
        ("Act(N);", "1111000000", "1111100000"),  # the final scan after Q falls
        ("Act();", "1111000000", "1111100000"),  # no qualifier is N
        ("Act(S);", "1111111000", "1111111100"),  # stored until S3's R
        ("Act(L, T#200ms);", "1100000000", "1110000000"),  # limited to 200 ms of the step
        ("Act(D, T#200ms);", "0011000000", "0011100000"),  # after 200 ms, while the step lasts
        ("Act(P);", "1000000000", "1000000000"),  # one scan, no final scan
        ("Act(P1);", "0000000000", "1000000000"),  # once on the step's activation, Q FALSE
        ("Act(P0);", "0000000000", "0000100000"),  # once on its deactivation, Q FALSE
        ("Act(SD, T#200ms);", "0011111000", "0011111100"),  # stored, then delayed, until R
        ("Act(DS, T#200ms);", "0011111000", "0011111100"),  # delayed while active, then stored
        ("Act(SL, T#200ms);", "1100000000", "1110000000"),  # stored, limited to 200 ms
    ],
)
def test_each_qualifier_with_its_timing(assoc, q, a):
    rows = trace(chart(TIMELINE.format(assoc=assoc), "runs : INT;"), ["Act.Q", "Act.A", "runs"], 10)
    assert (bits(rows, 0), bits(rows, 1)) == (q, a)
    assert rows[-1][2] == a.count("1")  # the body runs exactly while A is TRUE


def test_delayed_stored_is_not_stored_when_the_step_leaves_before_its_delay():
    rows = trace(chart(TIMELINE.format(assoc="Act(DS, T#1s);"), "runs : INT;"), ["Act.Q", "runs"], 10)
    assert bits(rows, 0) == "0000000000" and rows[-1][1] == 0


def test_a_delayed_action_does_not_start_when_the_step_leaves_first():
    rows = trace(chart(TIMELINE.format(assoc="Act(D, T#1s);"), "runs : INT;"), ["Act.Q", "runs"], 10)
    assert bits(rows, 0) == "0000000000" and rows[-1][1] == 0


def test_a_boolean_variable_as_an_action_gets_q():
    body = TIMELINE.format(assoc="lamp(N); horn(L, T#100ms);").replace("Act(R);", "")
    rows = trace(chart(body, "runs : INT; lamp, horn : BOOL;"), ["lamp", "horn"], 6)
    assert (bits(rows, 0), bits(rows, 1)) == ("111100", "100000")


def test_an_action_of_two_steps_is_the_or_of_them_and_set_reset_across_steps():
    body = """
INITIAL_STEP S0: Act(N); END_STEP
STEP S1: Act(N); Latch(S); END_STEP
STEP S2: Latch(R); END_STEP
TRANSITION FROM S0 TO S1 := TRUE; END_TRANSITION
TRANSITION FROM S1 TO S2 := TRUE; END_TRANSITION
ACTION Act: runs := runs + 1; END_ACTION
ACTION Latch: latched := latched + 1; END_ACTION
"""
    rows = trace(chart(body, "runs, latched : INT;"), ["Act.Q", "Latch.Q", "runs", "latched"], 4)
    assert rows == [(True, True, 1, 1), (False, False, 2, 2), (False, False, 2, 2), (False, False, 2, 2)]


def test_actions_run_after_the_evolution_in_the_order_declared():
    body = """
INITIAL_STEP S0: Second(N); First(N); END_STEP
ACTION First: log := log * 10 + 1; END_ACTION
ACTION Second: log := log * 10 + 2; END_ACTION
"""
    assert trace(chart(body, "log : DINT;"), ["log"], 2) == [(12,), (1212,)]


def test_the_initial_steps_actions_do_not_run_when_it_is_left_in_the_first_scan():
    body = """
INITIAL_STEP S0: Act(N); END_STEP
STEP S1: END_STEP
TRANSITION FROM S0 TO S1 := TRUE; END_TRANSITION
ACTION Act: runs := runs + 1; END_ACTION
"""
    assert trace(chart(body, "runs : INT;"), ["runs", "Act.A"], 2) == [(0, False), (0, False)]


def test_a_duration_may_be_a_time_variable():
    body = TIMELINE.format(assoc="Act(L, limit);")
    rows = trace(chart(body, "runs : INT; limit : TIME := T#300ms;"), ["Act.Q"], 6)
    assert bits(rows, 0) == "111000"


def test_plclab_exec_gives_the_same_scans_as_the_api(run_plclab, tmp_path):
    assocs = "qn(N); ql(L, T#200ms); qd(D, T#200ms); qp(P); qsd(SD, T#200ms); qsl(SL, T#200ms);"
    decls = "runs : INT; qn, ql, qd, qp, qsd, qsl : BOOL;"
    source = chart(TIMELINE.format(assoc=assocs + " Act(P0);"), decls)
    reads = ["qn", "ql", "qd", "qp", "qsd", "qsl", "Act.A", "runs", "S1.T"]
    prog = tmp_path / "qualifiers.st"
    prog.write_text(source)
    script = tmp_path / "scans.json"
    steps: list[dict] = []
    for k in range(10):
        steps += [{"run": {"time_us": k * 100_000}}, {"read": reads}]
    script.write_text(json.dumps(steps))
    result = run_plclab("exec", str(prog), "--script", str(script), "--json")
    assert result.returncode == 0, result.stderr
    printed = [json.loads(line) for line in result.stdout.splitlines()]
    api = trace(source, reads, 10)
    as_printed = [dict(zip(reads, row, strict=True)) for row in api]
    for row in as_printed:
        row["S1.T"] = f"T#{row['S1.T'] // 1000}ms" if row["S1.T"] else "T#0s"
    assert printed == as_printed
    assert [r["qsd"] for r in printed] == [False, False] + [True] * 8  # stored: nothing resets qsd


def test_p_and_p1_pulse_on_each_activation_also_of_a_step_that_jumps_back_to_itself():
    body = """
INITIAL_STEP S0: Once(P1); Pulse(P); Held(N); END_STEP
TRANSITION FROM S0 TO S0 := S0.T >= T#200ms; END_TRANSITION
ACTION Once: ones := ones + 1; END_ACTION
ACTION Pulse: pulses := pulses + 1; END_ACTION
ACTION Held: kept := kept + 1; END_ACTION
"""
    rows = trace(chart(body, "ones, pulses, kept : INT;"), ["ones", "pulses", "kept", "Pulse.Q"], 6)
    assert [r[:3] for r in rows] == [(1, 1, 1), (1, 1, 2), (2, 2, 3), (2, 2, 4), (3, 3, 5), (3, 3, 6)]
    assert bits(rows, 3) == "101010"  # re-entered at 200 ms and 400 ms; N stays on throughout
