"""Standard functions in their function form: operator functions (ADD, AND, MOD, ...), the typed
time functions (ADD_TIME, SUB_DT_DT, ...) and the conversions between dates and integers."""

from __future__ import annotations

import math

import pytest

from .conftest import errors, program, run

INTS = "i : INT; j : INT; k : DINT; w : WORD; b : BOOL; c : BOOL; r : REAL;"


def test_operator_functions_give_the_values_of_their_operators():
    body = (
        "i := ADD(1, 2, 3, 4); j := MUL(2, 3, 4); k := SUB(IN1 := 10, IN2 := 3) + DIV(-7, 2) * 100;"
        "w := XOR(WORD#16#FF, WORD#16#0F, WORD#1); b := AND(TRUE, NOT(FALSE), OR(FALSE, TRUE));"
        "c := XOR(TRUE, TRUE, TRUE); r := DIV(7.0, 2);"
    )
    plc = run(body, INTS)
    assert plc.read("i") == 10 and plc.read("j") == 24
    assert plc.read("k") == 7 - 300  # DIV on integers truncates toward zero, as '/'
    assert plc.read("w") == 0xF1 and plc.read("b") is True and plc.read("c") is True
    assert plc.read("r") == 3.5


def test_operator_functions_wrap_and_fold_like_the_operators():
    body = (
        "i := ADD(i, 1); j := MOD(IN1 := -7, IN2 := 3); w := NOT(w);"
        "k := ADD(i, 1, 100000); k2 := i + 1 + 100000; r := MUL(r, r, 0.1);"
    )
    plc = run(body, "i : INT := 32767; j : INT; k, k2 : DINT; w : WORD := 16#00F0; r : REAL := 0.3;")
    assert plc.read("i") == -32768 and plc.read("j") == -1 and plc.read("w") == 0xFF0F
    assert plc.read("k") == plc.read("k2") == (-32768 + 1 + 100000) - 65536  # INT arithmetic wraps
    assert plc.read("r") == pytest.approx(0.009)


def test_extensible_functions_take_formal_inputs_past_the_second():
    body = "i := ADD(IN1 := 1, IN2 := 2, IN3 := 3); j := MAX(IN1 := 1, IN2 := 5, IN3 := 3, IN4 := 4);"
    plc = run(body, INTS)
    assert plc.read("i") == 6 and plc.read("j") == 5
    assert any(
        "ADD has no parameter 'IN4'" in m
        for m in errors(program("i := ADD(IN1 := 1, IN2 := 2, IN4 := 3);", INTS))
    )


def test_keyword_operators_parse_as_calls_with_operator_precedence_around_them():
    body = "b := NOT(c) AND c; j := MOD(7, 4) * 2; c := AND(c, c) OR FALSE; d := NOT(IN := c) OR c;"
    plc = run(body, "b, d : BOOL; c : BOOL := TRUE; j : INT;")
    assert plc.read("b") is False and plc.read("j") == 6 and plc.read("c") is True and plc.read("d") is True


def test_a_user_function_named_like_an_operator_function_is_called_instead():
    extra = "FUNCTION ADD_TIME : INT\nVAR_INPUT a, b : INT; END_VAR\nADD_TIME := a * b;\nEND_FUNCTION\n"
    plc = run("i := ADD_TIME(6, 7);", "i : INT;", extra=extra)
    assert plc.read("i") == 42


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("i := ADD(b, 1);", "5:6: '+' needs numeric operands, got BOOL and an integer literal"),
        ("i := SUB(1, 2, 3);", "5:6: SUB expects 2 arguments, got 3"),
        ("i := ADD(1);", "5:6: ADD expects 2 or more arguments, got 1"),
        ("b := NOT(IN := b, x := 1);", "5:19: NOT has no parameter 'X'; its parameters: IN"),
        ("b := NOT(IN := b, IN := b);", "5:19: parameter 'IN' is given twice"),
        ("t := ADD_TIME(i, T#1s);", "5:15: ADD_TIME needs TIME as IN1, got INT"),
        ("t := MUL_TIME(t, b);", "5:18: MUL_TIME needs INT or REAL as IN2, got BOOL"),
        ("i := ADD(k, 1);", "5:6: cannot assign DINT to INT implicitly"),
    ],
)
def test_operator_function_mistakes_name_the_place_and_the_rule(body, message):
    msgs = errors(program(body, "i : INT; k : DINT; b : BOOL; t : TIME;"))
    assert any(m.startswith(message) for m in msgs), msgs


COLORS = "TYPE COLOR : (RED, GREEN, BLUE); END_TYPE"


def test_comparison_functions_chain_and_compare_as_their_operators():
    body = (
        "a := GT(3, 2, 1); b := GT(3, 2, 2); c := GE(i, 3, 3); d := EQ(e, RED, e);"
        "f := NE(e, BLUE); g := LT(i, r); h := LE(T#1s, T#1s, T#2s) AND EQ(IN1 := 1, IN2 := 1, IN3 := 1);"
    )
    plc = run(body, "a, b, c, d, f, g, h : BOOL; i : INT := 3; r : REAL := 2.5; e : COLOR;", extra=COLORS)
    assert [plc.read(v) for v in "abcdfgh"] == [True, False, True, True, True, False, True]


@pytest.mark.parametrize(("call", "operator"), [("GT(e, f)", "e > f"), ("LE(e, f, e)", "e <= f")])
def test_a_comparison_function_is_refused_exactly_as_its_operator(call, operator):
    def refused(expr: str) -> list[str]:
        return [
            m.split(": ", 1)[1]
            for m in errors(program(f"b := {expr};", "b : BOOL; e, f : COLOR;", extra=COLORS))
        ]

    assert refused(call) == refused(operator) == ["cannot compare COLOR and COLOR"]


def test_max_min_and_limit_take_every_elementary_type_and_refuse_enumerations():
    body = (
        "t := MAX(T#1s, T#2s, T#500ms); u := LIMIT(T#1s, T#5s, T#2s); s := MIN('b', 'a');"
        "d := MAX(D#2024-01-01, D#2023-01-01); b := MAX(FALSE, TRUE); c := MUX(2, RED, GREEN, BLUE);"
    )
    plc = run(body, "t, u : TIME; s : STRING; d : DATE; b : BOOL; c : COLOR;", extra=COLORS)
    assert plc.read("t") == 2_000_000 and plc.read("u") == 2_000_000 and plc.read("s") == "a"
    assert plc.read_text("d") == "D#2024-01-01" and plc.read("b") is True and plc.read("c") == "BLUE"
    found = errors(program("c := MAX(c, RED);", "c : COLOR;", extra=COLORS))
    assert len(found) == 1 and "MAX needs elementary" in found[0] and "got COLOR" in found[0]


def test_the_time_functions():
    body = (
        "t1 := ADD_TIME(T#1s, T#500ms); t2 := SUB_TIME(T#1s, T#1500ms); t3 := MUL_TIME(T#1s, 2.5);"
        "t4 := DIV_TIME(T#1s, 4); tod1 := ADD_TOD_TIME(TOD#23:00:00, T#2h);"
        "tod2 := SUB_TOD_TIME(TOD#01:00:00, T#2h); dt1 := ADD_DT_TIME(DT#2024-02-28-23:00:00, T#26h);"
        "dt2 := SUB_DT_TIME(dt1, T#1d); t5 := SUB_DT_DT(DT#2024-03-01-00:00:00, DT#2024-02-29-23:00:00);"
        "t6 := SUB_DATE_DATE(D#2024-03-01, D#2024-02-28); t7 := SUB_TOD_TOD(TOD#12:00:00, TOD#11:59:59.5);"
        "dt3 := CONCAT_DATE_TOD(D#2024-02-29, TOD#12:30:00);"
    )
    decls = "t1, t2, t3, t4, t5, t6, t7 : TIME; tod1, tod2 : TOD; dt1, dt2, dt3 : DT;"
    plc = run(body, decls)
    s, h = 1_000_000, 3_600_000_000
    assert [plc.read(f"t{n}") for n in range(1, 8)] == [1.5 * s, -s // 2, 2.5 * s, s // 4, h, 48 * h, s // 2]
    assert plc.read("tod1") == h and plc.read("tod2") == 23 * h
    dt_text = {n: plc.read_text(n) for n in ("dt1", "dt2", "dt3")}
    assert dt_text == {
        "dt1": "DT#2024-03-01-01:00:00",
        "dt2": "DT#2024-02-29-01:00:00",
        "dt3": "DT#2024-02-29-12:30:00",
    }


def test_dates_convert_to_and_from_integers_in_codesys_units():
    body = (
        "a := DT_TO_LINT(DT#1970-01-02-00:00:10); b := TO_LINT(DT#1970-01-01-00:01:00);"
        "c := TOD_TO_DINT(TOD#00:00:01.5); d := DATE_TO_UDINT(D#1970-01-03); e := LINT_TO_DT(86401);"
        "f := UDINT_TO_DATE(86400 * 2 + 5); g := DINT_TO_TOD(1500); h := DT_TO_DWORD(DT#2106-02-07-06:28:16);"
    )
    plc = run(body, "a, b : LINT; c : DINT; d : UDINT; e : DT; f : DATE; g : TOD; h : DWORD;")
    assert [plc.read(n) for n in "abcd"] == [86410, 60, 1500, 2 * 86400]
    assert plc.read("e") == 86401 * 1_000_000 and plc.read("f") == 2 * 86_400_000_000
    assert plc.read("g") == 1_500_000 and plc.read("h") == 0  # 2**32 s wraps in a DWORD


def test_atan2_gives_the_angle_of_the_point_x_y():
    plc = run(
        "r := ATAN2(1.0, -1.0); l := ATAN2(Y := i, X := 0); r0 := ATAN2(0, 0);",
        "r, r0 : REAL; l : LREAL; i : DINT := -2;",
    )
    assert plc.read("r") == pytest.approx(3 * math.pi / 4) and plc.read("l") == -math.pi / 2
    assert plc.read("r0") == 0.0
