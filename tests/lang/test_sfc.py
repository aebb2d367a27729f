"""SFC charts: the rules of evolution, divergence and convergence, priorities, jumps and the step
and action flags, scan by scan (IEC 61131-3 sec. 6.7; docs/st-language.md, SFC)."""

from __future__ import annotations

from plc_runtime.engine import retain
from plc_runtime.engine.program import transfer

from .conftest import instance


def chart(body: str, decls: str = "") -> str:
    return f"PROGRAM P\nVAR\n{decls}\nEND_VAR\n{body}\nEND_PROGRAM\n"


def trace(source: str, reads: list[str], scans: int, writes: dict[int, dict[str, object]] | None = None):
    """The values of `reads` after each scan, scans 100 ms apart (writes[k] applied before scan k)."""
    plc = instance(source)
    rows = []
    for k in range(scans):
        for path, value in (writes or {}).get(k, {}).items():
            plc.write(path, value)
        plc.scan(k * 100_000)
        rows.append(tuple(plc.read(path) for path in reads))
    return rows


SEQUENCE = """
INITIAL_STEP S0: END_STEP
STEP S1: END_STEP
STEP S2: END_STEP
TRANSITION FROM S0 TO S1 := go; END_TRANSITION
TRANSITION FROM S1 TO S2 := go; END_TRANSITION
TRANSITION FROM S2 TO S0 := go; END_TRANSITION
"""


def test_one_evolution_per_scan_even_when_every_condition_holds():
    rows = trace(chart(SEQUENCE, "go : BOOL := TRUE;"), ["S0.X", "S1.X", "S2.X"], 4)
    assert rows == [(False, True, False), (False, False, True), (True, False, False), (False, True, False)]


def test_nothing_moves_while_the_condition_is_false():
    rows = trace(chart(SEQUENCE, "go : BOOL;"), ["S0.X", "S1.X"], 3, {2: {"go": True}})
    assert rows == [(True, False), (True, False), (False, True)]


def test_step_time_resets_on_activation_accumulates_while_active_and_holds_after():
    body = """
INITIAL_STEP S0: END_STEP
STEP S1: END_STEP
TRANSITION FROM S0 TO S1 := go; END_TRANSITION
TRANSITION FROM S1 TO S0 := S1.T >= T#300ms; END_TRANSITION
"""
    rows = trace(chart(body, "go : BOOL;"), ["S1.X", "S1.T", "S0.T"], 7, {1: {"go": True}, 2: {"go": False}})
    assert rows == [
        (False, 0, 0),
        (True, 0, 100_000),  # S1 entered at 100 ms; S0 held the 100 ms it was active
        (True, 100_000, 100_000),
        (True, 200_000, 100_000),
        (False, 300_000, 0),  # S1.T reached 300 ms at this scan's start: the transition fired
        (False, 300_000, 100_000),
        (False, 300_000, 200_000),
    ]


def test_alternative_divergence_takes_the_first_written_then_the_lowest_priority():
    first = """
INITIAL_STEP S0: END_STEP
STEP A: END_STEP
STEP B: END_STEP
TRANSITION FROM S0 TO A := TRUE; END_TRANSITION
TRANSITION FROM S0 TO B := TRUE; END_TRANSITION
"""
    assert trace(chart(first), ["A.X", "B.X", "S0.X"], 1) == [(True, False, False)]
    by_priority = first.replace("TRANSITION FROM S0 TO A", "TRANSITION (PRIORITY := 2) FROM S0 TO A")
    by_priority = by_priority.replace("TRANSITION FROM S0 TO B", "TRANSITION (PRIORITY := 1) FROM S0 TO B")
    assert trace(chart(by_priority), ["A.X", "B.X", "S0.X"], 1) == [(False, True, False)]


def test_a_lower_precedence_transition_fires_when_the_first_one_does_not():
    body = """
INITIAL_STEP S0: END_STEP
STEP A: END_STEP
STEP B: END_STEP
TRANSITION FROM S0 TO A := ca; END_TRANSITION
TRANSITION FROM S0 TO B := cb; END_TRANSITION
"""
    assert trace(chart(body, "ca : BOOL; cb : BOOL := TRUE;"), ["A.X", "B.X"], 1) == [(False, True)]


def test_simultaneous_divergence_and_convergence():
    body = """
INITIAL_STEP S0: END_STEP
STEP L1: END_STEP
STEP L2: END_STEP
STEP R1: END_STEP
STEP JOIN: END_STEP
TRANSITION FROM S0 TO (L1, R1) := TRUE; END_TRANSITION
TRANSITION FROM L1 TO L2 := TRUE; END_TRANSITION
TRANSITION FROM (L2, R1) TO JOIN := done; END_TRANSITION
TRANSITION FROM JOIN TO S0 := TRUE; END_TRANSITION
"""
    reads = ["S0.X", "L1.X", "L2.X", "R1.X", "JOIN.X"]
    rows = trace(chart(body, "done : BOOL;"), reads, 5, {3: {"done": True}})
    assert rows == [
        (False, True, False, True, False),  # both branches start together
        (False, False, True, True, False),
        (False, False, True, True, False),  # the convergence waits for its condition
        (False, False, False, False, True),  # both branches leave together
        (True, False, False, False, False),
    ]


def test_convergence_waits_for_every_source_step():
    body = """
INITIAL_STEP S0: END_STEP
STEP L: END_STEP
STEP R: END_STEP
STEP JOIN: END_STEP
TRANSITION FROM S0 TO L := TRUE; END_TRANSITION
TRANSITION FROM (L, R) TO JOIN := TRUE; END_TRANSITION
"""
    rows = trace(chart(body), ["L.X", "JOIN.X"], 3)
    assert rows == [(True, False)] * 3


def test_a_jump_back_to_the_same_step_restarts_its_time():
    body = """
INITIAL_STEP S0: END_STEP
TRANSITION FROM S0 TO S0 := S0.T >= T#200ms; END_TRANSITION
"""
    rows = trace(chart(body), ["S0.X", "S0.T"], 5)
    assert rows == [(True, 0), (True, 100_000), (True, 0), (True, 100_000), (True, 0)]


def test_transitions_see_the_steps_as_the_scan_found_them():
    """S0 -> S1 and S1 -> S2 in one scan: S1 was not active at the scan's start, so S2 waits."""
    body = """
INITIAL_STEP S0: END_STEP
STEP S1: END_STEP
STEP S2: END_STEP
TRANSITION FROM S1 TO S2 := TRUE; END_TRANSITION
TRANSITION FROM S0 TO S1 := TRUE; END_TRANSITION
"""
    assert trace(chart(body), ["S1.X", "S2.X"], 2) == [(True, False), (False, True)]


def test_a_named_transition_body_assigns_its_name():
    body = """
INITIAL_STEP S0: END_STEP
STEP S1: END_STEP
TRANSITION Ready FROM S0 TO S1 :
    IF n > 2 THEN Ready := TRUE; END_IF;
END_TRANSITION
ACTION Count: n := n + 1; END_ACTION
"""
    body = body.replace("INITIAL_STEP S0: END_STEP", "INITIAL_STEP S0: Count(N); END_STEP")
    rows = trace(chart(body, "n : INT;"), ["S1.X", "n"], 4)
    assert rows == [(False, 1), (False, 2), (False, 3), (True, 4)]  # the 4th run is the final scan


def test_flags_are_read_in_the_program_actions_and_conditions():
    body = """
INITIAL_STEP S0: Run(N); END_STEP
STEP S1: END_STEP
TRANSITION FROM S0 TO S1 := Run.Q AND seen; END_TRANSITION
ACTION Run: seen := S0.X AND Run.A; END_ACTION
"""
    # the second scan leaves S0: Run's final scan (A TRUE, Q FALSE) sees S0.X FALSE
    assert trace(chart(body, "seen : BOOL;"), ["seen", "S1.X", "Run.Q"], 2) == [
        (True, False, True),
        (False, True, False),
    ]


def test_a_chart_in_a_function_block_is_read_through_its_instance():
    source = """
FUNCTION_BLOCK Seq
VAR_INPUT go : BOOL; END_VAR
INITIAL_STEP Idle: END_STEP
STEP Busy: END_STEP
TRANSITION FROM Idle TO Busy := go; END_TRANSITION
END_FUNCTION_BLOCK
PROGRAM P
VAR s : Seq; busy : BOOL; END_VAR
s(go := TRUE);
busy := FALSE;
END_PROGRAM
"""
    plc = instance(source)
    plc.scan(0)
    assert plc.read("s.Busy.X") is True and plc.read("s.Idle.X") is False


def test_a_warm_restart_restores_retain_and_begins_the_chart_at_its_initial_step():
    source = chart(SEQUENCE, "go : BOOL := TRUE; n : INT;").replace("VAR\n", "VAR RETAIN\n", 1)
    plc = instance(source)
    plc.write("n", 7)
    plc.scan(0)
    plc.scan(100_000)
    assert plc.read("S2.X") is True
    saved = retain.snapshot_of(plc)
    assert set(saved.values) == {"GO", "N"}  # no step or action flag is RETAIN
    again = instance(source)  # a warm restart: a new instance, RETAIN written back
    assert retain.restore(again, {k: v for k, (_, v) in saved.values.items()}) == []
    again.scan(200_000)
    assert (again.read("n"), again.read("S0.X"), again.read("S1.X"), again.read("S2.X")) == (
        7,
        False,
        True,
        False,
    )


def test_a_variable_named_step_or_action_outside_a_chart_still_compiles():
    source = chart("step := step + 1; action := from + 1;", "step, action, from : INT;")
    plc = instance(source)
    plc.scan(0)
    assert plc.read("step") == 1 and plc.read("action") == 1
    with_chart = chart(SEQUENCE, "go : BOOL := TRUE; step : INT;")
    assert trace(with_chart, ["S1.X", "step"], 1) == [(True, 0)]


def test_in_a_configuration_the_flags_are_read_under_the_program_instance():
    source = chart(SEQUENCE, "go : BOOL := TRUE;") + (
        "CONFIGURATION C\nRESOURCE R ON CPU\nTASK t (INTERVAL := T#10ms);\n"
        "PROGRAM main WITH t : P;\nEND_RESOURCE\nEND_CONFIGURATION\n"
    )
    plc = instance(source)
    plc.scan(0)
    assert plc.read("main.S1.X") is True and plc.read("main.S1.T") == 0
    paths = {e.path for e in plc.variables()}
    assert {"MAIN.S0.X", "MAIN.S1.T"} <= paths


def test_an_online_change_keeps_the_chart_where_it_was():
    old = instance(chart(SEQUENCE, "go : BOOL := TRUE;"))
    old.scan(0)
    old.scan(100_000)
    new = instance(chart(SEQUENCE, "go : BOOL := TRUE; extra : INT;"))
    transfer(old, new)
    new.scan(200_000)
    assert (new.read("S2.X"), new.read("S0.X")) == (False, True)  # S2 was active: the chart went on


def test_a_step_with_three_hundred_transitions_in_and_out_compiles():
    n = 300
    body = "INITIAL_STEP S0: END_STEP\nSTEP Fault: END_STEP\n"
    body += "".join(f"STEP S{k}: END_STEP\n" for k in range(1, n + 1))
    body += "".join(f"TRANSITION FROM S0 TO S{k} := sel = {k}; END_TRANSITION\n" for k in range(1, n + 1))
    body += "".join(f"TRANSITION FROM S{k} TO Fault := TRUE; END_TRANSITION\n" for k in range(1, n + 1))
    rows = trace(chart(body, "sel : INT := 250;"), ["S250.X", "Fault.X", "S1.X"], 2)
    assert rows == [(True, False, False), (False, True, False)]


def test_the_chart_of_a_retain_function_block_instance_restarts_too():
    source = """
FUNCTION_BLOCK Seq
VAR count : INT; END_VAR
INITIAL_STEP Idle: Tally(N); END_STEP
STEP Busy: END_STEP
TRANSITION FROM Idle TO Busy := count >= 2; END_TRANSITION
ACTION Tally: count := count + 1; END_ACTION
END_FUNCTION_BLOCK
PROGRAM P
VAR RETAIN s : Seq; END_VAR
s();
END_PROGRAM
"""
    plc = instance(source)
    for k in range(4):
        plc.scan(k * 100_000)
    assert plc.read("s.Busy.X") is True
    saved = retain.snapshot_of(plc)
    assert set(saved.values) == {"S.COUNT"}
    again = instance(source)
    assert retain.restore(again, {k: v for k, (_, v) in saved.values.items()}) == []
    assert (again.read("s.count"), again.read("s.Idle.X"), again.read("s.Busy.X")) == (3, True, False)
