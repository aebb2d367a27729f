"""What CODESYS and MatIEC accept and IEC 61131-3 forbids: compiled with a warning naming the rule
(and run as those runtimes run it), an error under `plclab check --strict`."""

from __future__ import annotations

import pytest

from plc_runtime.lang.compiler import diagnose
from plc_runtime.stdlib import LIBRARY

from .conftest import program, run

TWICE = "FUNCTION TWICE : INT\nVAR_INPUT a : INT; END_VAR\na := a * 2;\nTWICE := a + 1;\nEND_FUNCTION\n"


def warnings(source: str, strict: bool = False) -> list[tuple[str, str, str]]:
    return [(d.severity, d.code, d.message) for d in diagnose({"test.st": source}, LIBRARY, strict)]


@pytest.mark.parametrize(
    ("body", "decls", "code", "rule"),
    [
        ("w := w + 1;", "w : WORD;", "W001", "IEC 61131-3 defines arithmetic on ANY_NUM, not on bit strings"),
        ("w := -w;", "w : WORD;", "W001", "unary '-' on WORD"),
        ("w := w MOD 3;", "w : WORD;", "W001", "'MOD' on WORD and an integer literal"),
        ("x := b;", "x : INT; b : BOOL;", "W002", "converts BOOL to a number only explicitly (BOOL_TO_INT)"),
        (
            "x := SEL(x, 1, 2);",
            "x : INT;",
            "W003",
            "SEL has an integer selector G (INT): IEC 61131-3 wants a BOOL",
        ),
        ("x := SHL(x, 1);", "x : INT;", "W004", "IEC 61131-3 shifts bit strings (ANY_BIT) only"),
    ],
)
def test_each_accepted_deviation_is_one_warning_naming_the_rule_and_an_error_when_strict(
    body, decls, code, rule
):
    source = program(body, decls)
    [(severity, got, message)] = warnings(source)
    assert (severity, got) == ("warning", code) and rule in message
    assert [(s, c) for s, c, _ in warnings(source, strict=True)] == [("error", code)]


def test_a_function_writing_its_input_is_a_warning_a_function_block_writing_one_an_error():
    fb = "FUNCTION_BLOCK FB\nVAR_INPUT a : INT; END_VAR\na := 1;\nEND_FUNCTION_BLOCK\n"
    assert [(s, c) for s, c, _ in warnings(TWICE)] == [("warning", "W005")]
    assert [(s, c) for s, c, _ in warnings(fb)] == [("error", "E036")]


def test_accepted_deviations_run_as_codesys_and_matiec_run_them():
    body = (
        "w := w + 1; w2 := -w2; b2 := BYTE#200 * 2 + BYTE#7 MOD 4; x := b; y := TRUE; s := SEL(k, 10, 20);"
        "s1 := SHL(i, 2); s2 := SHR(i, 1); s3 := ROL(i, 1); s4 := SHL(INT#16#4000, 1); f := TWICE(5);"
    )
    decls = (
        "w : WORD := 16#FFFF; w2 : WORD := 1; b2 : BYTE; x : INT; y : DINT := FALSE; b : BOOL := TRUE;"
        "k : DINT := 3; s, s1, s2, s3, s4, f : INT; i : INT := -3;"
    )
    plc = run(body, decls, extra=TWICE)
    assert [plc.read(n) for n in ("w", "w2", "b2", "x", "y", "s")] == [0, 0xFFFF, 147, 1, 1, 20]
    assert type(plc.read("x")) is int  # stored as 1, not as Python's True
    assert [plc.read(n) for n in ("s1", "s2", "s3", "s4", "f")] == [-12, -2, -5, -32768, 11]


def test_check_strict_turns_warnings_into_errors_on_the_command_line(run_plclab, tmp_path):
    path = tmp_path / "lenient.st"
    path.write_text(program("x := b;", "x : INT; b : BOOL;"))
    lenient = run_plclab("check", str(path))
    assert lenient.returncode == 0 and "no errors, 1 warning" in lenient.stdout
    assert f"{path}:5:6: warning: assign BOOL to INT" in lenient.stderr
    strict = run_plclab("check", "--strict", str(path))
    assert strict.returncode == 1 and strict.stderr.splitlines()[-1] == "1 error"
    assert f"{path}:5:6: error: assign BOOL to INT" in strict.stderr


def test_exec_prints_the_warnings_and_strict_refuses_them(run_plclab, tmp_path):
    path = tmp_path / "lenient.st"
    path.write_text(program("x := b;", "x : INT; b : BOOL := TRUE;"))
    lenient = run_plclab("exec", str(path), "--cycles", "1", "--print", "x")
    assert lenient.returncode == 0 and lenient.stdout == "x = 1\n"
    first = lenient.stderr.splitlines()[0]
    assert first.startswith(f"{path}:5:6: warning: assign BOOL to INT") and first.endswith("[W002]")
    strict = run_plclab("exec", "--strict", str(path), "--cycles", "1", "--print", "x")
    assert strict.returncode == 1 and strict.stdout == ""
    assert strict.stderr.startswith(f"{path}:5:6: error: assign BOOL to INT")
