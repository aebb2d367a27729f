"""Instruction List bodies: each operator and modifier, jumps and labels, calls, errors at the IL line."""

from __future__ import annotations

import random

import pytest

from plc_runtime.lang.compiler import diagnose
from plc_runtime.lang.diagnostics import Diagnostics
from plc_runtime.lang.il import starts_il
from plc_runtime.lang.lexer import tokenize
from plc_runtime.stdlib import LIBRARY
from tests.lang.conftest import errors, instance, program, run

DECLS = """a, b, x, y : INT; w, v : WORD; p, q, r, s : BOOL; f : REAL; u : UINT;"""


def il(body: str, **given) -> object:
    """Run an IL PROGRAM once with `given` initial values; the instance, to read."""
    plc = instance(program(body, DECLS))
    for name, value in given.items():
        plc.write(name, value)
    plc.scan(0)
    return plc


@pytest.mark.parametrize(
    ("body", "given", "name", "expected"),
    [
        ("LD 7\nST x", {}, "x", 7),
        ("LDN p\nST q", {"p": False}, "q", True),
        ("LD TRUE\nSTN q", {}, "q", False),
        ("LD TRUE\nS q", {}, "q", True),
        ("LD FALSE\nS q", {}, "q", False),
        ("LD TRUE\nR q", {"q": True}, "q", False),
        ("LD FALSE\nR q", {"q": True}, "q", True),
        ("LD p\nAND q\nST r", {"p": True, "q": True}, "r", True),
        ("LD p\nANDN q\nST r", {"p": True, "q": True}, "r", False),
        ("LD w\n& 16#0F\nST v", {"w": 0xF5}, "v", 0x05),
        ("LD w\n&N 16#0F\nST v", {"w": 0xF5}, "v", 0xF0),
        ("LD p\nOR q\nST r", {"p": False, "q": True}, "r", True),
        ("LD p\nORN q\nST r", {"p": False, "q": True}, "r", False),
        ("LD p\nXOR q\nST r", {"p": True, "q": True}, "r", False),
        ("LD p\nXORN q\nST r", {"p": True, "q": True}, "r", True),
        ("LD p\nNOT\nST r", {"p": True}, "r", False),
        ("LD w\nNOT\nST v", {"w": 0x00FF}, "v", 0xFF00),
        ("LD 17\nADD 3\nSUB 2\nMUL 2\nDIV 4\nMOD 5\nST x", {}, "x", 4),
        ("LD a\nDIV 2\nST x", {"a": -7}, "x", -3),
        ("LD a\nGT 3\nST r", {"a": 4}, "r", True),
        ("LD a\nGE 4\nST r", {"a": 4}, "r", True),
        ("LD a\nEQ 4\nST r", {"a": 4}, "r", True),
        ("LD a\nNE 4\nST r", {"a": 4}, "r", False),
        ("LD a\nLE 3\nST r", {"a": 4}, "r", False),
        ("LD a\nLT 5\nST r", {"a": 4}, "r", True),
        ("LD a\nADD 1\nST x", {"a": 32767}, "x", -32768),  # INT arithmetic wraps, as in ST
    ],
)
def test_each_operator_and_modifier(body, given, name, expected):
    assert il(body, **given).read(name) == expected


def test_the_current_result_takes_the_type_of_the_last_load_and_a_comparison_makes_it_bool():
    assert il("LD f\nMUL 2.5\nST f", f=2.0).read("f") == 5.0
    assert errors(program("LD a\nGT 3\nADD 1\nST x", DECLS)) == [
        "7:1: '+' needs numeric operands, got BOOL and an integer literal"
    ]


def test_a_store_keeps_the_stored_value_as_the_current_result():
    plc = il("LD a\nADD 1\nST a\nST b", a=4)
    assert (plc.read("a"), plc.read("b")) == (5, 5)
    plc = il("LDN p\nS p\nST q", p=False)  # the CR is the value before S changed p
    assert (plc.read("p"), plc.read("q")) == (True, True)


def test_deferred_parentheses_evaluate_their_own_list_first():
    body = "LD p\nAND( q\nOR r\n)\nST s"
    for p, q, r in [(True, False, True), (True, False, False), (False, True, True)]:
        assert il(body, p=p, q=q, r=r).read("s") == (p and (q or r))
    assert il("LD 2\nMUL( 3\nADD 4\n)\nST x").read("x") == 14
    assert il("LD 2\nMUL(\nLD 3\nADD( a\nSUB 1\n)\n)\nST x", a=5).read("x") == 14
    assert il("LD TRUE\nANDN( p\nOR q\n)\nST s", p=False, q=False).read("s") is True


def test_forward_and_backward_jumps_with_labels_on_their_own_line_or_before_an_instruction():
    loop = "LD 0\nST x\nLD 1\nST a\nnext: LD x\nADD a\nST x\nLD a\nADD 1\nST a\nLE 10\nJMPC next"
    assert il(loop).read("x") == 55
    skip = "LD p\nJMPCN done\nLD 5\nST x\ndone:\nLD x\nADD 1\nST y"
    assert (il(skip, p=True).read("y"), il(skip, p=False).read("y")) == (6, 1)
    jump = "JMP over\nLD 9\nST x\nover: LD 2\nST y"
    assert (il(jump).read("x"), il(jump).read("y")) == (0, 2)


COUNTER_IL = """FUNCTION_BLOCK CounterIL
  VAR_INPUT Reset : BOOL; END_VAR
  VAR_OUTPUT OUT : INT; END_VAR
  VAR Cnt : INT; ResetCounterValue : INT := 17; END_VAR
  LD Reset
  JMPC ResetCnt
  (* increment counter *)
  LD Cnt
  ADD 1
  JMP QuitFb
  ResetCnt:
  LD ResetCounterValue
  QuitFb:
  (* the current result of either path, stored *)
  ST Cnt
  ST Out
END_FUNCTION_BLOCK
PROGRAM P
VAR c : CounterIL; reset : BOOL; n : INT; END_VAR
c(Reset := reset);
n := c.OUT;
END_PROGRAM
"""


def test_a_carried_result_has_the_type_of_the_operation_as_the_checker_widens_it():
    body = "LD p\nJMPC wide\nLD a\nADD 1\nJMP done\nwide: LD a\nADD d\ndone: ST d"
    for p, expected in [(True, 70005), (False, 6)]:
        plc = instance(program(body, "a : INT := 5; d : DINT := 70000; p : BOOL;"))
        plc.write("p", p)
        plc.scan(0)
        assert plc.read("d") == expected


def test_the_current_result_is_carried_into_a_label_from_each_path():
    plc = instance(COUNTER_IL, "P")
    seen = []
    for k, reset in enumerate([False, False, True, False]):
        plc.write("reset", reset)
        plc.scan(k * 10_000)
        seen.append(plc.read("n"))
    assert seen == [1, 2, 17, 18]


FUNCTIONS = """FUNCTION CLAMP10 : INT
VAR_INPUT v : INT; END_VAR
  LD v
  ST CLAMP10
  GT 10
  RETCN
  LD 10
  ST CLAMP10
END_FUNCTION
FUNCTION TWICE : INT
VAR_INPUT v : INT; END_VAR
  LD v
  MUL 2
  ST TWICE
  RET
  LD 0
  ST TWICE
END_FUNCTION
"""


def test_ret_retc_retcn_and_functions_called_as_operators():
    plc = instance(FUNCTIONS + program("LD a\nCLAMP10\nST x\nLD b\nCLAMP10\nTWICE\nST y", DECLS))
    plc.write("a", 4)
    plc.write("b", 40)
    plc.scan(0)
    assert (plc.read("x"), plc.read("y")) == (4, 20)  # the CR is a function's first input


def test_standard_functions_as_operators_with_more_operands_or_formal():
    assert il("LD f\nSQRT\nST f", f=16.0).read("f") == 4.0
    body = "LD 0\nLIMIT a, 100\nST x"  # LIMIT(CR, a, 100): MN := 0, IN := a, MX := 100
    assert [il(body, a=v).read("x") for v in (-5, 50, 150)] == [0, 50, 100]
    formal = "LIMIT(MN := 0, IN := a, MX := 100)\nST x"
    assert [il(formal, a=v).read("x") for v in (-5, 50, 150)] == [0, 50, 100]
    assert il("LD a\nINT_TO_REAL\nMUL 0.5\nST f", a=3).read("f") == 1.5


TIMER_DECLS = "go, q : BOOL; t : TON; et : TIME;"
TIMER_FORMS = {
    "formal": "CAL t(IN := go, PT := T#100ms)",
    "loads": "LD go\nST t.IN\nLD T#100ms\nST t.PT\nCAL t",
    "positional": "CAL t(go, T#100ms)",
    "input operators": "LD T#100ms\nST t.PT\nLD go\nIN t",
    "positional outputs": "CAL t(go, T#100ms, q, et)",
}


@pytest.mark.parametrize("form", TIMER_FORMS)
def test_cal_of_a_timer_in_each_form(form):
    tail = "" if form == "positional outputs" else "\nLD t.Q\nST q\nLD t.ET\nST et"
    plc = instance(program(TIMER_FORMS[form] + tail, TIMER_DECLS))
    plc.write("go", True)
    qs = []
    for k in range(4):
        plc.scan(k * 50_000)
        qs.append(plc.read("q"))
    assert qs == [False, False, True, True]
    assert plc.read("et") == 100_000


BLOCK_FORMS = {
    ("R_TRIG", "q"): [
        "CAL e(CLK := x)",
        "LD x\nST e.CLK\nCAL e",
        "CAL e(x)",
        "LD x\nCLK e",
    ],
    ("CTU", "n"): [
        "CAL e(CU := x, R := FALSE, PV := 2)",
        "LD x\nST e.CU\nLD 2\nST e.PV\nCAL e",
        "CAL e(x, FALSE, 2)",
        "LD 2\nPV e\nLD FALSE\nR e\nLD x\nCU e",
    ],
}
SEEN = {"q": [False, True, False, False, True], "n": [1, 1, 2, 2, 3]}


@pytest.mark.parametrize(
    ("block", "out", "call"), [(*k, c) for k, calls in BLOCK_FORMS.items() for c in calls]
)
def test_cal_of_an_edge_and_a_counter_block_in_each_form(block, out, call):
    read = "LD e.Q\nST q" if block == "R_TRIG" else "LD e.CV\nST n"
    plc = instance(program(f"{call}\n{read}", f"x, q : BOOL; n : INT; e : {block};"))
    seen = []
    for k, x in enumerate(
        [True, False, True, False, True] if block == "CTU" else [False, True, True, False, True]
    ):
        plc.write("x", x)
        plc.scan(k * 10_000)
        seen.append(plc.read(out))
    assert seen == SEEN[out]


def test_counter_and_edge_blocks_by_their_input_operators_and_calc():
    decls = "pulse, q, up, load : BOOL; c : CTU; e : R_TRIG; n, hits : INT;"
    body = (
        "LD 3\nPV c\nLD pulse\nCU c\nLD load\nR c\nLD c.CV\nST n\nLD c.Q\nST q\n"
        "LD pulse\nCLK e\nLD e.Q\nJMPCN done\nLD hits\nADD 1\nST hits\ndone: LD up\nCALC c(CU := FALSE)"
    )
    plc = instance(program(body, decls))
    for k, pulse in enumerate([True, False, True, False, True, True, False]):
        plc.write("pulse", pulse)
        plc.scan(k * 10_000)
    assert (plc.read("n"), plc.read("q"), plc.read("hits")) == (3, True, 3)
    plc.write("load", True)
    plc.scan(100_000)
    assert (plc.read("n"), plc.read("q")) == (0, False)


def test_ld_on_a_down_counter_is_its_load_input_and_on_anything_else_a_load():
    decls = "go, pulse : BOOL; c : CTD; n : INT;"
    body = "LD 5\nPV c\nLD go\nLD c\nLD pulse\nCD c\nLD c.CV\nST n"
    plc = instance(program(body, decls))
    plc.write("go", True)
    plc.scan(0)  # `LD c` with the CR TRUE loads PV into CV
    assert plc.read("n") == 5
    plc.write("go", False)
    plc.write("pulse", True)
    plc.scan(10_000)  # then CD counts down
    assert plc.read("n") == 4


def test_set_and_reset_operators_on_an_sr_block_and_calcn():
    decls = "s1, r1, q : BOOL; latch : SR; t : TON;"
    body = "LD s1\nS1 latch\nLD r1\nR latch\nLD latch.Q1\nST q\nLD q\nCALCN t(IN := FALSE)"
    plc = instance(program(body, decls))
    plc.write("s1", True)
    plc.scan(0)
    assert plc.read("q") is True
    plc.write("s1", False)
    plc.write("r1", True)
    plc.scan(10_000)
    assert plc.read("q") is False


def test_comments_labels_and_case_do_not_matter():
    body = "(* sum *)\nstart: ld A // inline\n  add 2 (* two *)\n\n  st Y"
    assert il(body, a=3).read("y") == 5


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("ST x", "5:1: there is no current result for ST: load a value (LD) first"),
        ("LD 1\nJMP nowhere", "6:1: JMP to label 'nowhere', which is not defined"),
        ("here: LD 1\nhere: ST x", "6:1: label 'here' is already defined (first at line 5)"),
        ("LD p\nAND( q\nST r", "6:1: this parenthesis is never closed: end it with ')'"),
        ("LD p\n)", "6:1: ')' closes no parenthesis"),
        ("LD p\nAND( q\nJMP out\n)\nout: ST r", "7:1: JMP inside a parenthesis: close it with ')' first"),
        ("LD 1\nST 5", "6:4: ST needs a variable to write, not an expression"),
        ("LD\nST x", "5:1: LD needs an operand"),
        ("LD 1\nNOT x", "6:5: NOT takes no operand"),
        ("LD 1\nADD 2 3", "6:7: expected the end of the ADD instruction, found '3'"),
        ("LD 1\nNOSUCH 2\nST x", "6:1: unknown function 'NOSUCH'"),
        ("LD p\nADD 1\nST x", "6:1: '+' needs numeric operands"),
        ("LD p\nS t", "6:1: TON has no input 'S'"),
        ("LD t.Q\nCAL t\nST p", "7:1: the current result read what the call at line 6 changed"),
        ("LD 1\nJMP l\nLD 2\nl: ADD 1\nST x", "8:1: the current result carried into label 'l'"),
        ("JMP l\nl: ST x", "5:1: there is no current result for the jump"),
    ],
)
def test_errors_name_the_il_line_and_column(body, message):
    found = errors(program(body, DECLS + " t : TON;"))
    assert any(e.startswith(message) for e in found), found


def test_il_error_codes_and_no_traceback_for_any_il_mistake():
    codes = {
        d.code
        for d in diagnose({"t.st": program("ST x\nJMP nowhere\n)", DECLS)}, LIBRARY)
        if d.severity == "error"
    }
    assert codes == {"E140", "E141"}
    for text in ("LD (", "CAL", "CAL 5", "JMP 5", "LD 1\nST", "AND(", "&", "LD 'a\nST x", "l:\nl:"):
        assert all(d.code != "E999" for d in diagnose({"t.st": program(text, DECLS)}, LIBRARY)), text


def test_st_bodies_are_still_st():
    assert run("x := 3;\nfoo := x;", "x, foo : INT;").read("foo") == 3
    assert errors(program("x = 1;", "x : INT;"))[0].endswith(
        "expected ':=' for an assignment, found '=' (which compares)"
    )
    # a body whose first word is no IL operator is ST, its mistake told as ST's
    for body, found in [("x S= b;", "'S'"), ("foo bar;", "'bar'")]:
        assert errors(program(body, "x, b : BOOL;"))[0].endswith(
            f"after '{body.split()[0]}', found identifier {found}"
        )


def test_a_chart_body_is_not_taken_for_il():
    for text, expected in [
        ("INITIAL_STEP s1:", False),
        ("STEP s2:", False),
        ("LD x", True),
        ("x := 1;", False),
    ]:
        assert starts_il(tokenize(text, "t.st", Diagnostics()), 0) is expected, text


def test_random_instruction_lists_never_crash_the_compiler():
    words = ["LD", "LDN", "ST", "S", "R", "AND(", "OR", ")", "NOT", "ADD", "GT", "JMPC", "JMP", "CAL", "RETC"]
    words += ["IN", "CU", "SQRT", "LIMIT", "l1:", "l2:", "&N", "("]
    operands = ["a", "p", "t", "t.Q", "1", "2.5", "TRUE", "l1", "l2", "t(IN := p)", "a, 3", "'s'", ""]
    rng = random.Random(61131)
    for _ in range(150):
        lines = [f"{rng.choice(words)} {rng.choice(operands)}" for _ in range(rng.randint(1, 8))]
        found = diagnose({"t.st": program("\n".join(lines), DECLS + " t : TON;")}, LIBRARY)
        assert all(d.code != "E999" for d in found), lines
