"""What trainees bring from other runtimes: CODESYS's `Type.VALUE` enumeration values beside IEC's
`Type#VALUE`, and initial values of structures given in their TYPE declaration."""

from __future__ import annotations

import pytest

from .conftest import errors, program, run

TYPES = """TYPE
  Light : (RED, AMBER, GREEN);
  Pt : STRUCT x : INT := 3; y : REAL := 1.5; c : Light := Light.GREEN; END_STRUCT;
  Pt3 : STRUCT a : INT; b : INT := 2; END_STRUCT := (a := 9);
  Pt4 : Pt := (y := 2.5);
END_TYPE
"""


def test_enumeration_values_qualified_with_a_dot_in_expressions_and_case_labels():
    body = (
        "s := Light.AMBER; IF s = Light#AMBER AND s <> Light.RED THEN n := 1; END_IF;"
        "CASE s OF Light.RED: n := 10; Light.AMBER, Light#GREEN: n := n + 20; END_CASE;"
        "CASE Light.GREEN OF RED..AMBER: m := 1; Light.GREEN: m := 2; END_CASE;"
    )
    plc = run(body, "s : Light; n, m : INT;", extra=TYPES)
    assert plc.read("s") == "AMBER" and plc.read("n") == 21 and plc.read("m") == 2


def test_initial_values_of_structures_in_type_declarations():
    body = "a := p.x; r := p.y; c := p.c; u := p3.a; v := p3.b; r4 := p4.y; r1 := p1.y;"
    decls = "a, u, v : INT; r, r4, r1 : REAL; c : Light; p, p1 : Pt; p3 : Pt3; p4 : Pt4;"
    plc = run(body, decls, extra=TYPES)
    assert (plc.read("a"), plc.read("r"), plc.read("c")) == (3, 1.5, "GREEN")
    assert (plc.read("u"), plc.read("v")) == (9, 2)  # the TYPE's value over the field's own
    assert plc.read("r4") == 2.5 and plc.read("r1") == 1.5  # Pt4's initial value leaves Pt alone


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("s := Light.BLUE;", "enumeration LIGHT has no value 'BLUE' (its values: RED, AMBER, GREEN)"),
        ("Light.RED := s;", "cannot assign to enumeration value 'Light.RED'"),
        ("CASE s OF Light.RED: ; RED: ; END_CASE;", "CASE label 0 is already used at line"),
        ("CASE n OF Light.RED: ; END_CASE;", "CASE label of type LIGHT does not match the selector type INT"),
    ],
)
def test_dotted_enumeration_value_mistakes(body, message):
    msgs = errors(program(body, "s : Light; n : INT;", extra=TYPES))
    assert any(message in m for m in msgs), msgs


def test_a_variable_named_like_an_enumeration_type_keeps_its_members():
    extra = "TYPE Light : (RED, GREEN); END_TYPE\nTYPE S : STRUCT RED : INT := 4; END_STRUCT; END_TYPE\n"
    plc = run("n := light.RED;", "light : S; n : INT;", extra=extra)
    assert plc.read("n") == 4


def test_an_initial_value_of_another_derived_type_is_refused_in_one_sentence():
    msgs = errors(program("n := 1;", "n : Lvl;", extra="TYPE Lvl : INT := 5; END_TYPE\n"))
    assert any("supported for enumerations, subranges and structures only" in m for m in msgs), msgs
