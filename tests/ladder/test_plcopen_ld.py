"""Every ladder instruction exported as PLCopen LD: export, import, and the same variables every scan."""

from __future__ import annotations

import random
from collections.abc import Callable
from pathlib import Path

import pytest

from plc_runtime.lang import plcopen
from plc_runtime.lang.compiler import analyse, diagnose
from plc_runtime.lang.diagnostics import Diagnostics
from plc_runtime.loader import Instance, load_files, load_sources, read_sources
from plc_runtime.stdlib import LIBRARY
from tests.ladder.conftest import DECLS, pou
from tests.ladder.test_equivalence import CASES

PROGRAMS = Path(__file__).resolve().parents[2] / "ladder_programs"
LADDER_FILES = sorted([*PROGRAMS.glob("*.ld"), *PROGRAMS.glob("exercises/*.ld")])
SCANS = 200

DECLS_MORE = (
    DECLS
    + """
    r1, r2 : REAL;
    et : TIME;
    h : HYSTERESIS;
    lg : LAG;
    acc : ACC;
"""
)
# a function block without a BOOL input (run on EN) and a function, from another file
HELPERS = """
FUNCTION_BLOCK ACC
VAR_INPUT step : INT; END_VAR
VAR_OUTPUT total : INT; big : BOOL; END_VAR
total := total + step;
big := total > 10;
IF total > 20 OR total < -20 THEN total := 0; END_IF;
END_FUNCTION_BLOCK

FUNCTION TWICE : INT
VAR_INPUT v : INT; END_VAR
TWICE := v * 2;
END_FUNCTION
"""

RUNGS = {name: rungs for name, (rungs, _) in CASES.items()} | {
    "ONS read after": "XIC(a) ONS(s) OTE(o1) XIC(s) OTE(o2);",
    "ONS last": "XIC(a) ONS(s);",
    "ONS in a branch": "[XIC(a) ONS(s) OTE(o1) ,XIC(b) OTE(o2) ] OTE(o3);",
    "LIM inside": "LIM(-2, x, 3) OTE(o1);",
    "LIM outside": "XIC(a) LIM(3, x, -2) OTE(o1);",
    "LIM of variables then more": "XIC(a) LIM(y, x, z) OTE(o1) XIC(b) OTE(o2);",
    "compares in a row": "XIC(a) GRT(x, y) LEQ(y, z) OTE(o1) NEQ(x, 0) OTE(o2);",
    "compare reads what MOV wrote": "EQU(n, 0) MOV(1, n) GRT(n, 0) OTE(o1);",
    "MOV and CPT in a branch": "XIC(a) [MOV(x, n) ,XIC(b) CPT(n, n + 1) ] OTE(o1);",
    "MOV first": "MOV(x, n) XIC(a) OTE(o1);",
    "CPT alone": "CPT(n, x - y * 2);",
    "branch writes its power": "XIO(a) [OTE(a) ,OTE(b) ] OTE(o1);",
    "path writes an earlier path's power": "XIC(c) [XIC(b) ,XIC(d) OTE(b) ] OTE(o2);",
    "nested outputs then more": (
        "XIC(a) [XIC(b) [OTE(o1) ,XIO(c) OTL(o2) ] ,XIC(d) OTU(o2) ] XIC(o2) OTE(o3);"
    ),
    "empty path beside an output": "XIC(a) [OTE(o1) , ] OTE(o2);",
    "timer in a branch": "XIC(a) [TON(t, PT := T#30ms) OTE(o1) ,XIC(t.Q) OTE(o2) ] OTE(o3);",
    "timer output bound": "XIC(a) TON(t, PT := T#20ms, ET => et) OTE(o1);",
    "block without BOOL input": "XIC(a) HYSTERESIS(h, XIN1 := r1, XIN2 := r2, EPS := 0.5, Q => o2) OTE(o1);",
    "user block on EN": "XIC(a) ACC(acc, step := x, total => n) OTE(o1);",
    "user block on EN last": "XIC(b) ACC(acc, step := y);",
    "block without BOOL output": "XIC(a) LAG(lg, XIN := r1, TAU := T#20ms) OTE(o1);",
    "block without BOOL output, read": "GRT(lg.XOUT, r2) LAG(lg, XIN := r1, TAU := T#20ms) OTE(o1);",
    "function positional": "XIC(a) LIMIT(-2, x, 3, OUT => n) OTE(o1);",
    "extensible function": "XIC(a) MAX(x, y, z, OUT => n) OTE(o1);",
    "user function": "XIC(b) TWICE(x, OUT => n) XIC(c) OTE(o1);",
    "function on the rail": "LIMIT(0, x + y, 3, OUT => n);",
}


def exported(sources: dict[str, str]) -> str:
    units, _, diags = analyse(sources, LIBRARY)
    assert not diags, diags.sorted()
    return plcopen.export(units, LIBRARY)


def bodies(xml: str) -> list[str]:
    root = plcopen.read_xml(xml, "x.xml", Diagnostics())
    return [b.children[0].tag for b in root.path("types", "pous", "pou", "body")]


def same_scans(original: Instance, again: Instance, inputs: dict[str, Pick], seed: str) -> None:
    """Random inputs every scan; every variable (not the ladder's temporaries) equal every scan."""
    observed = [v.path for v in original.variables() if v.section != "VAR_TEMP"]
    rng = random.Random(seed)
    for k in range(SCANS):
        values = {name: value for name, pick in inputs.items() if (value := pick(rng)) is not None}
        for plc in (original, again):
            for name, value in values.items():
                plc.write(name, value)
            plc.scan(k * 10_000)
        assert [original.read(v) for v in observed] == [again.read(v) for v in observed], f"scan {k}"


Pick = Callable[[random.Random], object]


def coin(rng: random.Random) -> bool:
    return rng.random() < 0.5


def sometimes(pick: Pick) -> Pick:
    """A value one scan in ten, else None (not written): outputs changed from outside."""
    return lambda rng: pick(rng) if rng.random() < 0.1 else None


INPUTS: dict[str, Pick] = {
    **dict.fromkeys(("a", "b", "c", "d"), coin),
    **dict.fromkeys(("x", "y", "z"), lambda rng: rng.randint(-4, 4)),
    **dict.fromkeys(("r1", "r2"), lambda rng: rng.uniform(-2.0, 2.0)),
    **dict.fromkeys(("o1", "o2", "s"), sometimes(coin)),
    "n": sometimes(lambda rng: rng.randint(-3, 3)),
}


@pytest.mark.parametrize("case", RUNGS)
def test_each_instruction_round_trips_through_ld(case):
    sources = {"test.ld": pou(RUNGS[case], DECLS_MORE), "helpers.st": HELPERS}
    xml = exported(sources)
    assert bodies(xml) == ["LD", "ST", "ST"]  # the ladder program; ACC and TWICE stay ST
    original = load_sources(sources, LIBRARY).instantiate()
    again = load_sources({"plc.xml": xml}, LIBRARY).instantiate()
    same_scans(original, again, INPUTS, case)


@pytest.mark.parametrize("path", LADDER_FILES, ids=lambda p: p.name)
def test_every_ladder_program_round_trips_through_ld(path, tmp_path):
    xml = tmp_path / "plc.xml"
    xml.write_text(exported(read_sources([path])))
    assert bodies(xml.read_text()) == ["LD"]
    original, again = load_files([path]).instantiate(), load_files([xml]).instantiate()
    inputs: dict[str, Pick] = {}
    for v in original.variables():
        if v.location is not None and v.location.area == "I":
            inputs[v.path] = coin if v.type == "BOOL" else (lambda rng: rng.randint(0, 12_000))
    same_scans(original, again, inputs, path.name)


def ld_elements(rungs: str, decls: str = DECLS_MORE) -> list[plcopen.Node]:
    xml = exported({"test.ld": pou(rungs, decls), "helpers.st": HELPERS})
    root = plcopen.read_xml(xml, "x.xml", Diagnostics())
    [ld] = root.path("types", "pous", "pou", "body")[0].children
    assert ld.tag == "LD"
    return ld.children


def describe(node: plcopen.Node) -> str:
    """An element as `tag text flags`; a block as `block type instance wired-input-pins`."""
    if node.tag == "block":
        pins = [
            v.attrs["formalParameter"]
            for v in node.path("inputVariables", "variable")
            if v.path("connectionPointIn", "connection")
        ]
        words = [node.tag, node.attrs["typeName"], node.attrs.get("instanceName", ""), ",".join(pins)]
    else:
        text = (node.child("variable") or node.child("expression") or node).text.strip()
        flags = [
            f"{k}={node.attrs[k]}" for k in ("negated", "storage") if node.attrs.get(k, "none") != "none"
        ]
        words = [node.tag, text, *(f for f in flags if f != "negated=false")]
    return " ".join(w for w in words if w)


MAPPING = {
    "XIC(a) XIO(b) OTE(o1);": ["contact a", "contact b negated=true", "coil o1"],
    "XIC(a) OTL(o1) OTU(o2);": ["contact a", "coil o1 storage=set", "coil o2 storage=reset"],
    "XIC(a) GRT(x, 3) OTE(o1);": [
        "contact a",
        "block GT EN,IN1,IN2",
        "inVariable x",
        "inVariable 3",
        "coil o1",
    ],
    "XIC(a) MOV(x, n);": ["contact a", "block MOVE EN,IN", "inVariable x", "outVariable n"],
    "XIC(a) CPT(n, x + 1);": ["contact a", "block MOVE EN,IN", "inVariable (x + 1)", "outVariable n"],
    "XIC(a) ONS(s) OTE(o1);": ["contact a", "contact s negated=true", "coil _RUNG1", "coil s", "coil o1"],
    "XIC(a) TON(t, PT := T#1s) OTE(o1);": ["contact a", "block TON t IN,PT", "inVariable T#1s", "coil o1"],
    "XIC(a) HYSTERESIS(h, XIN1 := r1, XIN2 := r2);": [
        "contact a",
        "block HYSTERESIS h EN,XIN1,XIN2",
        "inVariable r1",
        "inVariable r2",
    ],
    "XIC(a) ABS(x, OUT => n);": ["contact a", "block ABS EN,IN", "inVariable x", "outVariable n"],
    "LIM(0, x, 9) OTE(o1);": [
        *("block LE EN,IN1,IN2", "inVariable 0", "inVariable x"),
        *("block LE EN,IN1,IN2", "inVariable x", "inVariable 9"),
        "coil o1",
    ],
}


@pytest.mark.parametrize("rungs", MAPPING)
def test_instructions_map_to_ld_elements(rungs):
    elements = [describe(n) for n in ld_elements(rungs) if "PowerRail" not in n.tag]
    assert elements == MAPPING[rungs]


def temps(rungs: str) -> list[str]:
    """The BOOL temporaries the exported LD declares (the pins' variables)."""
    xml = exported({"test.ld": pou(rungs, DECLS_MORE), "helpers.st": HELPERS})
    root = plcopen.read_xml(xml, "x.xml", Diagnostics())
    return [v.attrs["name"] for v in root.path("types", "pous", "pou", "interface", "tempVars", "variable")]


def test_pins_only_where_a_later_output_changes_the_power():
    assert temps("XIC(a) [OTE(o1) ,OTE(o2) ] XIC(b) OTE(o3);") == []
    assert temps("XIO(a) [OTE(a) ,OTE(b) ] OTE(o1);") == ["_RUNG1"]
    assert temps("XIC(c) [OTE(o1) XIC(b) ,OTL(b) ] OTE(o2);") == ["_RUNG1"]
    assert temps("XIC(a) ONS(s);\nXIC(b) ONS(o3);") == ["_RUNG1", "_RUNG2"]


def test_a_loop_of_connections_is_an_error_at_the_element():
    xml = exported({"test.ld": pou("XIC(a) XIC(b) OTE(o1);"), "helpers.st": HELPERS})
    contacts = [k for k in range(len(xml)) if xml.startswith("<contact ", k)]
    # wire the first contact's input to the second contact's output
    first = xml.index('refLocalId="1"', contacts[0])
    looped = xml[:first] + 'refLocalId="3"' + xml[first + len('refLocalId="1"') :]
    found = [(d.line, d.message) for d in diagnose({"loop.xml": looped}, LIBRARY)]
    lines = {looped[:k].count("\n") + 1 for k in contacts}
    assert found and all("loop of connections" in m and line in lines for line, m in found)


LADDER_POUS = {
    "latch.ld": """FUNCTION_BLOCK LATCH
VAR_INPUT set, reset : BOOL; END_VAR
VAR_OUTPUT q : BOOL; END_VAR
[XIC(set) ,XIC(q) ] XIO(reset) OTE(q);
END_FUNCTION_BLOCK
""",
    "clamp.ld": """FUNCTION CLAMP : INT
VAR_INPUT v : INT; END_VAR
MOV(v, CLAMP);
GRT(v, 3) MOV(3, CLAMP);
END_FUNCTION
""",
    "main.ld": pou(
        "XIC(a) LATCH(l, reset := b) OTE(o1);\nXIC(c) CLAMP(x, OUT => n) ONS(s) OTE(o2);",
        DECLS + "l : LATCH;",
    ),
}


def test_ladder_function_blocks_and_functions_round_trip_as_ld():
    xml = exported(LADDER_POUS)
    assert bodies(xml) == ["LD", "LD", "LD"]
    original = load_sources(LADDER_POUS, LIBRARY).instantiate()
    again = load_sources({"plc.xml": xml}, LIBRARY).instantiate()
    same_scans(original, again, {k: v for k, v in INPUTS.items() if k not in ("r1", "r2")}, "pous")


def test_mutilated_ld_export_never_ends_in_an_internal_error():
    text = exported(
        {"test.ld": pou("\n".join(list(RUNGS.values())[-12:]), DECLS_MORE), "helpers.st": HELPERS}
    )
    rng = random.Random(11)
    for _ in range(150):
        k, n = rng.randrange(len(text)), rng.randint(1, 40)
        broken = text[:k] + text[k + n :]
        assert [d.message for d in diagnose({"p.xml": broken}, LIBRARY) if "internal" in d.message] == [], (
            k,
            n,
        )
