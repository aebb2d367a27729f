"""SFC mistakes: one located message each, with its code; and a chart through `plclab exec`."""

from __future__ import annotations

import json

import pytest

from plc_runtime.lang import st_text
from plc_runtime.lang.compiler import diagnose
from plc_runtime.lang.diagnostics import Diagnostics
from plc_runtime.lang.parser import parse
from plc_runtime.stdlib import LIBRARY
from tests.conftest import REPO

from .conftest import instance
from .test_sfc import chart

BASE = """
INITIAL_STEP S0: END_STEP
STEP S1: END_STEP
TRANSITION FROM S0 TO S1 := go; END_TRANSITION
TRANSITION FROM S1 TO S0 := NOT go; END_TRANSITION
"""
DECLS = "go, b : BOOL; x : INT; d : TIME;"


def found(body: str, decls: str = DECLS) -> list[tuple[str, int, int, str]]:
    """(code, line, col, message) of each diagnostic; the chart's body starts on line 5."""
    return [(d.code, d.line, d.col, d.message) for d in diagnose({"p.st": chart(body, decls)}, LIBRARY)]


def codes(body: str, decls: str = DECLS) -> list[str]:
    return [code for code, *_ in found(body, decls)]


def test_a_clean_chart_has_no_diagnostic():
    assert found(BASE) == []
    with_indicator = BASE.replace("STEP S1: END_STEP", "STEP S1: b(D, d, go); b(); END_STEP")
    assert found(with_indicator) == []


def test_a_function_blocks_steps_are_its_own():
    source = (
        "FUNCTION_BLOCK Seq\nINITIAL_STEP Idle: END_STEP\nEND_FUNCTION_BLOCK\n"
        "PROGRAM P\nVAR s : Seq; b : BOOL; END_VAR\ns();\nb := s.Idle.X;\nEND_PROGRAM\n"
    )
    diags = diagnose({"p.st": source}, LIBRARY)
    assert [(d.code, d.line) for d in diags] == [("E019", 7)]


@pytest.mark.parametrize(
    ("change", "code", "fragment"),
    [
        (("INITIAL_STEP S0", "STEP S0"), "E130", "has no INITIAL_STEP"),
        (("STEP S1", "INITIAL_STEP S1"), "E130", "a second INITIAL_STEP 'S1'"),
        (("STEP S1: END_STEP", "STEP S1: END_STEP STEP S0: END_STEP"), "E131", "the step at line 6"),
        (
            ("STEP S1: END_STEP", "STEP S1: END_STEP STEP x: END_STEP"),
            "E131",
            "step 'X' has the name of a var",
        ),
        (("TO S1 :=", "TO S9 :="), "E132", "names step 'S9', which the chart does not declare"),
        (("FROM S1 TO S0", "FROM (S1, S7) TO S0"), "E132", "names step 'S7'"),
        ((":= go;", ":= x;"), "E133", "a transition condition must be BOOL, got INT"),
        (("STEP S1: END_STEP", "STEP S1: b(L); END_STEP"), "E134", "qualifier L needs a duration"),
        (("STEP S1: END_STEP", "STEP S1: b(N, T#1s); END_STEP"), "E134", "qualifier N takes no duration"),
        (("STEP S1: END_STEP", "STEP S1: b(D, x); END_STEP"), "E134", "the duration of D must be a TIME"),
        (("STEP S1: END_STEP", "STEP S1: b(Q); END_STEP"), "E134", "unknown action qualifier 'Q'"),
        (("STEP S1: END_STEP", "STEP S1: x(N); END_STEP"), "E135", "'X' in step S1 is neither an ACTION"),
        (("STEP S1: END_STEP", "STEP S1: nope(N); END_STEP"), "E135", "is neither an ACTION"),
        (("STEP S1: END_STEP", "STEP S1: b(D, d, x); END_STEP"), "E135", "the indicator 'X' is not a BOOL"),
    ],
)
def test_each_rule_has_its_code_and_a_located_message(change, code, fragment):
    body = BASE.replace(*change, 1)
    diags = found(body)
    assert [c for c, *_ in diags] == [code], diags
    assert fragment in diags[0][3]
    assert diags[0][1] >= 5


def test_two_durations_for_one_action_and_qualifier():
    body = BASE.replace("STEP S1: END_STEP", "STEP S1: b(L, T#1s); END_STEP").replace(
        "INITIAL_STEP S0: END_STEP", "INITIAL_STEP S0: b(L, T#2s); END_STEP"
    )
    diags = found(body)
    assert [(c, line) for c, line, *_ in diags] == [("E134", 7)]
    assert "another L duration at line 6" in diags[0][3]


def test_a_variable_with_a_name_the_chart_makes_for_itself():
    body = BASE.replace("STEP S1: END_STEP", "STEP S1: b(N); END_STEP")
    diags = found(body, DECLS + " b__ACTION : INT; SFC__FIRED1 : BOOL;")
    diags = [d for d in diags if d[0] != "E101"]  # two underscores in a row: no IEC name either
    assert [(c, line) for c, line, *_ in diags] == [("E131", 3), ("E131", 3)]
    assert "the name the chart of P gives its own action control block" in diags[0][3]
    assert "gives its own transition flag" in diags[1][3]


def test_the_chart_alone_writes_its_flags_and_calls_its_blocks():
    body = BASE.replace("STEP S1: END_STEP", "STEP S1: Act(N); END_STEP")
    body += "ACTION Act: S0.X := TRUE; Act.Q := FALSE; S1(ENTERED := TRUE); S0.T := T#1s; END_ACTION\n"
    diags = found(body)
    assert [c for c, *_ in diags] == ["E136"] * 4
    assert "S0 is a step of the chart, which alone sets its flags: a program reads its X and T" in diags[0][3]
    assert "Act is an action of the chart" in diags[1][3] and "reads its Q and A" in diags[1][3]
    assert "which alone calls it" in diags[2][3]


def test_an_unreachable_step_is_a_warning():
    diags = found(BASE + "STEP Lost: END_STEP\nTRANSITION FROM Lost TO S0 := TRUE; END_TRANSITION\n")
    assert [(c, line, col) for c, line, col, _ in diags] == [("W010", 10, 1)]
    assert "step LOST cannot be reached from the initial step S0" in diags[0][3]


def test_an_action_no_step_names_is_a_warning():
    diags = found(BASE + "ACTION Idle: x := 1; END_ACTION\n")
    assert [(c, line) for c, line, *_ in diags] == [("W011", 10)]
    assert "action IDLE is named by no step: it never runs" in diags[0][3]


def test_syntax_errors_name_what_was_expected():
    mixed = found("x := 1;\n" + BASE)
    assert mixed[0][0] == "E100" and "either ST statements or an SFC chart" in mixed[0][3]
    assert (mixed[0][1], mixed[0][2]) == (7, 1)
    no_end = found("INITIAL_STEP S0: END_STEP\nTRANSITION FROM S0 TO S0 := go;\n")
    assert (
        no_end[0][0] == "E100" and "expected 'END_TRANSITION' after the transition condition" in no_end[0][3]
    )
    no_from = found("INITIAL_STEP S0: END_STEP\nTRANSITION T1 S0 TO S0 := go; END_TRANSITION\n")
    assert no_from[0][0] == "E100" and "expected 'FROM'" in no_from[0][3]
    statement = found("INITIAL_STEP S0: END_STEP\nx := 1;\n")
    assert statement[0][0] == "E100" and "in a chart (its statements go in ACTIONs)" in statement[0][3]


def test_mistakes_in_action_bodies_are_reported_by_the_statement_checks():
    body = (
        BASE.replace("STEP S1: END_STEP", "STEP S1: Act(N); END_STEP") + "ACTION Act: x := b2; END_ACTION\n"
    )
    assert codes(body) == ["E001"]


def test_a_chart_in_a_function_is_refused():
    diags = [
        d.code
        for d in diagnose(
            {"f.st": "FUNCTION F : INT\nINITIAL_STEP S0: END_STEP\nF := 1;\nEND_FUNCTION\n"}, LIBRARY
        )
    ]
    assert diags[0] == "E100"


def test_plclab_exec_prints_step_flags(run_plclab, tmp_path):
    prog = tmp_path / "seq.st"
    prog.write_text(
        chart(BASE.replace(":= go;", ":= TRUE;").replace(":= NOT go;", ":= S1.T >= T#50ms;"), DECLS)
    )
    result = run_plclab("exec", str(prog), "--cycles", "4", "--print", "S0.X,S1.X,S1.T", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == {"S0.X": False, "S1.X": True, "S1.T": "T#30ms"}
    script = tmp_path / "steps.json"
    steps = [{"run": {"time_us": t}} for t in (0, 20_000, 50_000)] + [{"read": ["S0.X", "S1.X", "S1.T"]}]
    script.write_text(json.dumps(steps))
    result = run_plclab("exec", str(prog), "--script", str(script), "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == {"S0.X": True, "S1.X": False, "S1.T": "T#50ms"}


def test_the_documented_example_compiles_and_runs():
    text = (REPO / "docs" / "st-language.md").read_text()
    section = text[text.index("## SFC") :]
    example = section[section.index("```\n") + 4 : section.index("```", section.index("```\n") + 4)]
    assert diagnose({"filler.st": example}, LIBRARY) == []
    plc = instance(example)
    plc.write("Start", True)
    plc.scan(0)
    plc.scan(100_000)
    assert (plc.read("Fill.X"), plc.read("Valve"), plc.read("Lamp"), plc.read("n")) == (True, True, True, 1)


def test_a_chart_written_back_as_text_reads_back_the_same():
    source = (REPO / "ladder_programs" / "traffic_light_sfc.st").read_text()
    source = source.replace("Granted(P1);", "Granted(P1); Walk(L, T#9s, Request);")
    diags = Diagnostics()
    once = st_text.unit(parse(source, "a.st", diags))
    twice = st_text.unit(parse(once, "b.st", diags))
    assert not diags and once == twice
    assert "TRANSITION ASKED (PRIORITY := 1) FROM CARSGO TO CARSSLOW :" in once
    assert "STEP CROSSING: RED(N); WALK(N); GRANTED(P1); WALK(L, T#9s, REQUEST); END_STEP" in once
    assert diagnose({"b.st": once}, LIBRARY) == []
