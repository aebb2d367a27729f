"""Programs nested past the compiler's limits get one located error, not an internal one."""

from __future__ import annotations

import pytest

from plc_runtime.lang.compiler import diagnose
from plc_runtime.lang.nesting import MAX_BLOCK_DEPTH, MAX_EXPRESSION_DEPTH, MAX_LOOP_DEPTH
from plc_runtime.stdlib import LIBRARY

from .conftest import errors, program

DECLS = "x : INT; r : REAL; b : BOOL; i : INT;"
EXPRESSIONS = f"expressions nested deeper than {MAX_EXPRESSION_DEPTH} levels"
BLOCKS = f"statements nested deeper than {MAX_BLOCK_DEPTH} levels (IF, CASE, FOR, WHILE, REPEAT)"
LOOPS = f"loops nested deeper than {MAX_LOOP_DEPTH} levels (FOR, WHILE, REPEAT)"


def nested_ifs(n: int, inner: str = "x := 1;") -> str:
    return "IF b THEN\n" * n + inner + "\n" + "END_IF;\n" * n


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        # `x := ` is 5 columns: the 101st parenthesis, at column 106, opens level 102
        ("x := " + "(" * 900 + "1" + ")" * 900 + ";", f"5:106: {EXPRESSIONS}"),
        ("x := " + "ABS(" * 900 + "1" + ")" * 900 + ";", EXPRESSIONS),
        ("b := " + "NOT " * 3000 + "b;", EXPRESSIONS),
        ("x := " + " + ".join(["x"] * 5000) + ";", EXPRESSIONS),  # a tree as deep as it is long
        (nested_ifs(5000), f"{5 + MAX_BLOCK_DEPTH}:1: {BLOCKS}"),
        ("WHILE b DO\n" * 40 + "x := 1;\n" + "END_WHILE;\n" * 40, f"{5 + MAX_LOOP_DEPTH}:1: {LOOPS}"),
    ],
    ids=["parentheses", "calls", "NOT", "a long sum", "IFs", "WHILEs"],
)
def test_nesting_past_a_limit_is_one_error_where_it_is_passed(body, expected):
    found = errors(program(body, DECLS))
    assert len(found) == 1 and found[0].endswith(expected), found


def test_nesting_up_to_the_limits_compiles_and_runs(st):
    depth = MAX_EXPRESSION_DEPTH - 2
    value = "(" * depth + "x" + " + 1)" * depth
    loops = "FOR i := 0 TO 0 DO\n" * MAX_LOOP_DEPTH + "x := x + 1;\n" + "END_FOR;\n" * MAX_LOOP_DEPTH
    plc = st(
        nested_ifs(MAX_BLOCK_DEPTH - MAX_LOOP_DEPTH, loops + f"x := {value};"),
        "x : INT; i : INT; b : BOOL := TRUE;",
    )
    assert plc.read("x") == 1 + depth


def test_code_past_a_limit_of_python_is_an_error_at_its_statement():
    # each narrowing conversion takes several of the generated Python's 200 nested parentheses
    deep = "INT_TO_REAL(REAL_TO_INT(" * 45 + "r" + "))" * 45
    found = errors(program(f"x := 1;\nr := {deep};", DECLS))
    assert found == [
        "6:1: statement too complex to compile (too many nested parentheses): split it, e.g. with a "
        "temporary variable"
    ]


LADDER = "PROGRAM L\nVAR a : BOOL; o : BOOL; END_VAR\n{}\nEND_PROGRAM\n"


def test_ladder_branches_nested_past_the_limit_are_an_error_at_the_branch():
    rung = "[XIC(a) ," * 5000 + "XIC(a)" + "]" * 5000 + " OTE(o);"
    (found,) = diagnose({"deep.ld": LADDER.format(rung)}, LIBRARY)
    assert (found.line, found.message) == (3, f"branches nested deeper than {MAX_EXPRESSION_DEPTH} levels")
    assert found.col == 9 * MAX_EXPRESSION_DEPTH + 1  # the 101st '[' (each "[XIC(a) ," is 9 columns)


@pytest.mark.parametrize(
    "rung", ["XIC(a) " * 5000 + "OTE(o);", "[" + " ,".join(["XIC(a)"] * 5000) + "] OTE(o);"]
)
def test_a_long_rung_compiles_however_many_contacts_it_has(rung):
    assert diagnose({"long.ld": LADDER.format(rung)}, LIBRARY) == []
