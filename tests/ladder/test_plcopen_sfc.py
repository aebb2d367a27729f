"""PLCopen XML <SFC> bodies: import into the POU's chart, export, and import of the export again.

The fixture is written here in the shape Beremiz saves a chart (positions, sizes, `inline name=""`
conditions, `action localId="0"` inline actions, `:= expr;` named transitions); the semantics of
the chart are the engine's, so these tests stop at the AST.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from plc_runtime.cli import main
from plc_runtime.lang import ast, st_text
from plc_runtime.lang.compiler import analyse, diagnose
from plc_runtime.lang.diagnostics import Diagnostics, Span
from plc_runtime.lang.lexer import tokenize
from plc_runtime.lang.parser import Parser
from plc_runtime.lang.parser import parse as parse_st
from plc_runtime.lang.plcopen import export, parse
from plc_runtime.stdlib import LIBRARY

NS = {"p": "http://www.plcopen.org/xml/tc6_0201"}


def project(pous: str) -> str:
    return f"""<?xml version="1.0" encoding="utf-8"?>
<project xmlns="http://www.plcopen.org/xml/tc6_0201" xmlns:xhtml="http://www.w3.org/1999/xhtml">
  <fileHeader companyName="plclab" productName="plclab" productVersion="1"
    creationDateTime="2026-01-01T00:00:00"/>
  <contentHeader name="charts"/>
  <types><dataTypes/><pous>
{pous}
  </pous></types>
  <instances><configurations/></instances>
</project>
"""


def wire(*refs: str) -> str:
    links = "".join(f'<connection refLocalId="{r}"/>' for r in refs)
    return f'<connectionPointIn><relPosition x="10" y="0"/>{links}</connectionPointIn>'


def inline(text: str) -> str:
    return f'<condition><inline name=""><ST><xhtml:p><![CDATA[{text}]]></xhtml:p></ST></inline></condition>'


VARS = """
    <interface><localVars>
      <variable name="start"><type><BOOL/></type></variable>
      <variable name="stop"><type><BOOL/></type></variable>
      <variable name="full"><type><BOOL/></type></variable>
      <variable name="level"><type><REAL/></type></variable>
      <variable name="valve"><type><BOOL/></type></variable>
      <variable name="horn"><type><BOOL/></type></variable>
      <variable name="n"><type><INT/></type></variable>
    </localVars></interface>"""

# IDLE -> (start AND NOT stop | stop, priority 1) -> FILL | IDLE; FILL -> FILLED -> HEAT and STIR at
# once; HEAT, STIR -> DONE -> DRAIN; DRAIN -> (a contact on `full`, wired) -> jump IDLE
MIXER = f"""
<pou name="Mixer" pouType="program">{VARS}
  <actions>
    <action name="Open"><body><ST><xhtml:p><![CDATA[valve := TRUE;]]></xhtml:p></ST></body></action>
    <action name="Alarm"><body><ST><xhtml:p><![CDATA[horn := TRUE;]]></xhtml:p></ST></body></action>
  </actions>
  <transitions>
    <transition name="Filled"><body><ST><xhtml:p><![CDATA[:= level > 90.0;]]></xhtml:p></ST></body>
      </transition>
    <transition name="Done"><body><ST>
      <xhtml:p><![CDATA[Done := FALSE; IF HEAT.T > T#5s THEN Done := TRUE; END_IF;]]></xhtml:p></ST>
      </body></transition>
  </transitions>
  <body><SFC>
    <step localId="1" name="Idle" initialStep="true" height="34" width="90">
      <position x="241" y="14"/><connectionPointOut formalParameter=""><relPosition x="45" y="34"/>
        </connectionPointOut>
    </step>
    <selectionDivergence localId="2" height="1" width="300"><position x="140" y="80"/>{wire("1")}
      <connectionPointOut formalParameter=""><relPosition x="0" y="1"/></connectionPointOut>
      <connectionPointOut formalParameter=""><relPosition x="300" y="1"/></connectionPointOut>
    </selectionDivergence>
    <transition localId="3" height="2" width="20"><position x="130" y="120"/>{wire("2")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut>{inline("start AND NOT stop")}
    </transition>
    <transition localId="4" height="2" width="20" priority="1"><position x="430" y="120"/>{wire("2")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut>{inline("stop")}
    </transition>
    <jumpStep localId="5" targetName="Idle" height="13" width="12"><position x="434" y="160"/>
      {wire("4")}</jumpStep>
    <step localId="6" name="Fill" initialStep="false" height="30" width="80">
      <position x="100" y="180"/>{wire("3")}
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut>
      <connectionPointOutAction formalParameter=""><relPosition x="80" y="15"/></connectionPointOutAction>
    </step>
    <actionBlock localId="7" height="60" width="200"><position x="220" y="180"/>{wire("6")}
      <action localId="0" qualifier="N"><relPosition x="0" y="0"/><reference name="Open"/></action>
      <action localId="0" qualifier="L" duration="T#2s" indicator="horn"><relPosition x="0" y="30"/>
        <reference name="Alarm"/></action>
      <action localId="0"><relPosition x="0" y="0"/><inline><ST><xhtml:p><![CDATA[n := n + 1;]]>
        </xhtml:p></ST></inline></action>
    </actionBlock>
    <transition localId="8" height="2" width="20"><position x="130" y="250"/>{wire("6")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition>
        <reference name="Filled"/></condition>
    </transition>
    <simultaneousDivergence localId="9" height="3" width="300"><position x="140" y="270"/>{wire("8")}
      <connectionPointOut formalParameter=""><relPosition x="0" y="3"/></connectionPointOut>
      <connectionPointOut formalParameter=""><relPosition x="300" y="3"/></connectionPointOut>
    </simultaneousDivergence>
    <step localId="10" name="Heat" height="30" width="80"><position x="100" y="300"/>{wire("9")}
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut></step>
    <step localId="11" name="Stir" height="30" width="80"><position x="400" y="300"/>{wire("9")}
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut></step>
    <simultaneousConvergence localId="12" height="3" width="300"><position x="140" y="350"/>
      {wire("10")}{wire("11")}<connectionPointOut><relPosition x="0" y="3"/></connectionPointOut>
    </simultaneousConvergence>
    <transition localId="13" height="2" width="20"><position x="130" y="370"/>{wire("12")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition>
        <reference name="Done"/></condition>
    </transition>
    <step localId="14" name="Drain" height="30" width="80"><position x="100" y="400"/>{wire("13")}
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut></step>
    <leftPowerRail localId="20" height="40" width="3"><position x="20" y="440"/>
      <connectionPointOut formalParameter=""><relPosition x="3" y="20"/></connectionPointOut>
        </leftPowerRail>
    <contact localId="21" height="15" width="21" negated="true"><position x="60" y="452"/>
      {wire("20")}<connectionPointOut><relPosition x="21" y="7"/></connectionPointOut>
        <variable>full</variable></contact>
    <transition localId="15" height="2" width="20"><position x="130" y="460"/>{wire("14")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition>{wire("21")}
        </condition>
    </transition>
    <jumpStep localId="16" targetName="Idle" height="13" width="12"><position x="134" y="490"/>
      {wire("15")}</jumpStep>
  </SFC></body>
</pou>"""


def load(text: str, path: str = "mixer.xml") -> tuple[ast.Unit, Diagnostics]:
    diags = Diagnostics()
    return parse(text, path, diags), diags


def shape(node: object) -> object:
    """A node's content without source positions, for comparing what two imports read."""
    if dataclasses.is_dataclass(node) and not isinstance(node, type):
        return (
            type(node).__name__,
            tuple(
                (f.name, shape(getattr(node, f.name)))
                for f in dataclasses.fields(node)
                if f.compare and f.name != "span"
            ),
        )
    if isinstance(node, list | tuple):
        return tuple(shape(x) for x in node)
    return node


def transitions(sfc: ast.Sfc) -> list[tuple[object, ...]]:
    return [
        (
            t.name,
            t.sources,
            t.targets,
            t.priority,
            st_text.expr(t.condition) if t.condition is not None else st_text.statements(t.body),
        )
        for t in sfc.transitions
    ]


def test_a_beremiz_style_chart_becomes_steps_transitions_and_actions():
    unit, diags = load(project(MIXER))
    assert not diags.items
    pou = unit.pous[0]
    sfc = pou.sfc
    assert sfc is not None and pou.body == []
    assert [(s.name, s.initial) for s in sfc.steps] == [
        ("IDLE", True),
        ("FILL", False),
        ("HEAT", False),
        ("STIR", False),
        ("DRAIN", False),
    ]
    assert transitions(sfc) == [
        (None, ["IDLE"], ["FILL"], None, "(start AND NOT (stop))"),
        (None, ["IDLE"], ["IDLE"], 1, "stop"),
        ("FILLED", ["FILL"], ["HEAT", "STIR"], None, "(level > 90.0)"),
        (
            "DONE",
            ["HEAT", "STIR"],
            ["DRAIN"],
            None,
            ["Done := FALSE;", "IF (HEAT.T > T#5s) THEN", "    Done := TRUE;", "END_IF;"],
        ),
        (None, ["DRAIN"], ["IDLE"], None, "NOT (full)"),  # the contact on the rail
    ]
    fill = sfc.steps[1]
    assert [(a.action, a.qualifier, a.indicator) for a in fill.actions] == [
        ("OPEN", "N", None),
        ("ALARM", "L", "HORN"),
        ("FILL_INLINE1", "N", None),
    ]
    assert st_text.expr(fill.actions[1].duration) == "T#2s"
    assert [(a.name, st_text.statements(a.body)) for a in sfc.actions] == [
        ("OPEN", ["valve := TRUE;"]),
        ("ALARM", ["horn := TRUE;"]),
        ("FILL_INLINE1", ["n := (n + 1);"]),
    ]
    assert sfc.layout["step IDLE"] == (241, 14, 90, 34)
    assert sfc.layout["jump 4 IDLE"] == (134, 490, 12, 13)


def test_export_then_import_gives_the_same_chart_where_the_editor_drew_it():
    unit, _ = load(project(MIXER))
    xml = export([unit], LIBRARY)
    again, diags = load(xml, "again.xml")
    assert not diags.items
    assert shape(again.pous[0]) == shape(unit.pous[0])
    assert again.pous[0].sfc.layout == unit.pous[0].sfc.layout
    pou = ET.fromstring(xml).find(".//p:pou", NS)
    assert [c.tag.split("}")[1] for c in pou] == ["interface", "actions", "transitions", "body"]
    assert [a.get("name") for a in pou.iterfind("p:actions/p:action", NS)] == ["OPEN", "ALARM"]
    inline_actions = pou.findall(".//p:actionBlock/p:action/p:inline", NS)
    assert len(inline_actions) == 1  # FILL_INLINE1 goes back inside FILL's block


# In the shape of Beremiz's traffic-light example: a named transition with an FBD body (NOT into an
# outVariable of its name) used by two transitions, an action with an LD body, and BOOL variables
# set and reset as actions.
LIGHTS = f"""
<pou name="Lights" pouType="functionBlock">{VARS}
  <actions>
    <action name="Blink"><body><LD>
      <leftPowerRail localId="1" height="40" width="3"><position x="50" y="120"/>
        <connectionPointOut formalParameter=""><relPosition x="3" y="20"/></connectionPointOut>
          </leftPowerRail>
      <contact localId="2" height="15" width="21" negated="true"><position x="120" y="132"/>
        {wire("1")}<connectionPointOut><relPosition x="21" y="8"/></connectionPointOut>
          <variable>horn</variable>
      </contact>
      <coil localId="3" height="15" width="21"><position x="200" y="132"/>
        {wire("2")}<connectionPointOut><relPosition x="21" y="8"/></connectionPointOut>
          <variable>horn</variable>
      </coil>
    </LD></body></action>
  </actions>
  <transitions>
    <transition name="Halt"><body><FBD>
      <block localId="42" width="59" height="53" typeName="NOT" executionOrderId="0">
        <position x="237" y="31"/>
        <inputVariables><variable formalParameter="IN">{wire("43")}</variable></inputVariables>
        <inOutVariables/>
        <outputVariables><variable formalParameter="OUT">
          <connectionPointOut><relPosition x="59" y="36"/></connectionPointOut></variable></outputVariables>
      </block>
      <inVariable localId="43" height="39" width="164" executionOrderId="0" negated="false">
        <position x="38" y="48"/><connectionPointOut><relPosition x="164" y="19"/></connectionPointOut>
        <expression>start</expression></inVariable>
      <outVariable localId="44" height="40" width="46" executionOrderId="0" negated="false">
        <position x="351" y="47"/><connectionPointIn><relPosition x="0" y="20"/>
        <connection refLocalId="42" formalParameter="OUT"/></connectionPointIn><expression>Halt</expression>
      </outVariable>
    </FBD></body></transition>
  </transitions>
  <body><SFC>
    <step localId="1" height="37" width="121" name="Standstill" initialStep="true">
      <position x="509" y="31"/>
      <connectionPointOut formalParameter=""><relPosition x="60" y="37"/></connectionPointOut></step>
    <actionBlock localId="8" width="231" height="60"><position x="711" y="34"/>{wire("1")}
      <action localId="0" qualifier="P"><relPosition x="0" y="0"/>
        <inline><ST><xhtml:p><![CDATA[valve := TRUE;]]></xhtml:p></ST></inline></action>
      <action localId="0"><relPosition x="0" y="0"/><reference name="Blink"/></action>
      <action localId="0" qualifier="R"><relPosition x="0" y="0"/><reference name="valve"/></action>
    </actionBlock>
    <transition localId="2" height="2" width="20"><position x="559" y="222"/>{wire("1")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut>{inline("start")}</transition>
    <step localId="3" height="30" width="118" name="Orange"><position x="510" y="250"/>{wire("2")}
      <connectionPointOut formalParameter=""><relPosition x="59" y="30"/></connectionPointOut></step>
    <transition localId="16" height="2" width="20"><position x="405" y="377"/>{wire("3")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition>
        <reference name="Halt"/></condition>
    </transition>
    <step localId="4" height="30" width="118" name="Red"><position x="510" y="400"/>{wire("16")}
      <connectionPointOut formalParameter=""><relPosition x="59" y="30"/></connectionPointOut></step>
    <transition localId="17" height="2" width="20"><position x="405" y="460"/>{wire("4")}
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition>
        <reference name="Halt"/></condition>
    </transition>
    <jumpStep localId="5" height="13" width="12" targetName="Standstill"><position x="409" y="490"/>
      {wire("17")}</jumpStep>
  </SFC></body>
</pou>"""


def test_a_named_transition_drawn_in_fbd_is_its_condition_wherever_it_is_used():
    unit, diags = load(project(LIGHTS))
    assert not diags.items
    sfc = unit.pous[0].sfc
    assert transitions(sfc) == [
        (None, ["STANDSTILL"], ["ORANGE"], None, "start"),
        ("HALT", ["ORANGE"], ["RED"], None, "NOT (start)"),
        (None, ["RED"], ["STANDSTILL"], None, "NOT (start)"),  # the same condition, once named
    ]
    actions = [(a.action, a.qualifier) for a in sfc.steps[0].actions]
    assert actions == [("STANDSTILL_INLINE1", "P"), ("BLINK", "N"), ("VALVE", "R")]  # a BOOL as action
    blink = next(a for a in sfc.actions if a.name == "BLINK")
    assert st_text.statements(blink.body) == ["horn := NOT (horn);"]
    xml = export([unit], LIBRARY)
    again, diags = load(xml, "again.xml")
    assert not diags.items and shape(again.pous[0]) == shape(unit.pous[0])
    names = [t.get("name") for t in ET.fromstring(xml).iterfind(".//p:transitions/p:transition", NS)]
    assert names == ["HALT"]


def test_a_negated_condition_is_not_the_condition():
    chart = f"""<step localId="1" name="A" initialStep="true"><position x="0" y="0"/></step>
        <transition localId="2"><position x="0" y="40"/>{wire("1")}
          <condition negated="true"><inline name=""><ST><xhtml:p>start OR stop</xhtml:p></ST></inline>
          </condition>
        </transition>
        <step localId="3" name="B"><position x="0" y="80"/>{wire("2")}</step>"""
    unit, diags = load(
        project(f'<pou name="P" pouType="program">{VARS}<body><SFC>{chart}</SFC></body></pou>')
    )
    assert not diags.items
    assert transitions(unit.pous[0].sfc) == [(None, ["A"], ["B"], None, "NOT ((start OR stop))")]


def expression(text: str) -> ast.Expr:
    diags = Diagnostics()
    return Parser(tokenize(text, "chart.st", diags), "chart.st", diags).expression()


def textual_chart() -> ast.Pou:
    """A chart as the ST front end gives it (no positions): a loop with both kinds of branch."""
    at = Span("chart.st", 1, 1)

    def step(name: str, initial: bool = False, *actions: ast.ActionAssociation) -> ast.Step:
        return ast.Step(name, initial, list(actions), at)

    def go(sources: list[str], targets: list[str], cond: str, priority: int | None = None) -> ast.Transition:
        return ast.Transition(None, sources, targets, priority, expression(cond), [], at)

    steps = [
        step("S0", True),
        step("S1", False, ast.ActionAssociation("RUN", "S", None, None, at)),
        step("S2"),
        step("S3"),
        step("S4"),
    ]
    moves = [
        go(["S0"], ["S1"], "a"),
        go(["S1"], ["S2", "S3"], "b"),
        go(["S1"], ["S0"], "c", 1),
        go(["S2", "S3"], ["S4"], "d"),
        go(["S4"], ["S0"], "e"),
    ]
    run = ast.Action("RUN", [], at)
    return ast.Pou("PROGRAM", "SEQ", None, [], [], at, ast.Sfc(steps, moves, [run], at))


def placed(xml: str) -> dict[str, tuple[str, ...]]:
    """Each SFC element by localId: its tag, name or target, x, y, and the ids wired to it."""
    body = ET.fromstring(xml).find(".//p:SFC", NS)
    found = {}
    for el in body:
        pos = el.find("p:position", NS)
        ins = tuple(c.get("refLocalId") for c in el.iterfind("p:connectionPointIn/p:connection", NS))
        name = el.get("name") or el.get("targetName") or ""
        found[el.get("localId")] = (el.tag.split("}")[1], name, pos.get("x"), pos.get("y"), *ins)
    return found


def test_a_textual_chart_is_drawn_in_a_column_with_its_branches_side_by_side():
    pou = textual_chart()
    xml = export([ast.Unit("chart.st", [pou])], LIBRARY)
    again, diags = load(xml, "chart.xml")
    assert not diags.items
    assert shape(again.pous[0].sfc) == shape(pou.sfc)
    elements = placed(xml)
    steps = {e[1]: (int(e[2]), int(e[3])) for e in elements.values() if e[0] == "step"}
    assert steps["S0"][0] == steps["S1"][0] == steps["S2"][0] == steps["S4"][0]  # one column
    assert steps["S0"][1] < steps["S1"][1] < steps["S2"][1] < steps["S4"][1]
    assert steps["S3"][1] == steps["S2"][1] and steps["S3"][0] > steps["S2"][0]  # side by side
    tags = sorted(e[0] for e in elements.values())
    for tag in ("selectionDivergence", "simultaneousDivergence", "simultaneousConvergence"):
        assert tag in tags
    jumps = sorted(e[1] for e in elements.values() if e[0] == "jumpStep")
    assert jumps == ["S0", "S0"]  # back to the top: S1's other branch and the end of the loop


BAD = [
    (  # a transition wired under a transition
        f"""<step localId="1" name="A" initialStep="true"><position x="0" y="0"/></step>
        <transition localId="2"><position x="0" y="40"/>{wire("1")}{inline("TRUE")}</transition>
        <transition localId="3"><position x="0" y="60"/>{wire("2")}{inline("TRUE")}</transition>
        <step localId="4" name="B"><position x="0" y="80"/>{wire("3")}</step>""",
        "E121",
        "this <transition> leads to a <transition>; a transition leads to steps",
    ),
    (
        f"""<step localId="1" name="A" initialStep="true"><position x="0" y="0"/></step>
        <transition localId="2"><position x="0" y="40"/>{wire("1")}<condition>
          <reference name="Nope"/></condition></transition>
        <step localId="4" name="B"><position x="0" y="80"/>{wire("2")}</step>""",
        "E121",
        "no transition 'NOPE' among the POU's <transitions> (none)",
    ),
    (
        f"""<step localId="1" name="A" initialStep="true"><position x="0" y="0"/></step>
        <transition localId="2"><position x="0" y="40"/>{wire("1")}{inline("TRUE")}</transition>""",
        "E121",
        "this <transition> leads to no step",
    ),
    (
        """<macroStep localId="1" name="M"><position x="0" y="0"/></macroStep>""",
        "E121",
        "a <macroStep> is not supported: draw its steps in the chart itself",
    ),
    (
        f"""<step localId="1" name="A" initialStep="true"><position x="0" y="0"/></step>
        <transition localId="2"><position x="0" y="40"/>{wire("9")}{inline("TRUE")}</transition>
        <step localId="4" name="B"><position x="0" y="80"/>{wire("2")}</step>""",
        "E121",
        "connection to unknown element 9",
    ),
]


def deep(n: int) -> str:
    """A transition under n selection divergences in a row, each wired under the next."""
    bars = "".join(
        f'<selectionDivergence localId="{10 + k}"><position x="0" y="0"/>{wire(str(10 + k + 1))}'
        "</selectionDivergence>"
        for k in range(n)
    )
    return f"""<step localId="{10 + n}" name="A" initialStep="true"><position x="0" y="0"/></step>{bars}
        <transition localId="2"><position x="0" y="40"/>{wire("10")}{inline("TRUE")}</transition>
        <step localId="3" name="B"><position x="0" y="80"/>{wire("2")}</step>"""


BAD.append((deep(5000), "E121", "divergences and convergences chained deeper than 100"))


@pytest.mark.parametrize(("chart", "code", "message"), BAD)
def test_a_chart_that_does_not_fit_is_refused_at_the_element(chart, code, message):
    text = project(f'<pou name="P" pouType="program">{VARS}<body><SFC>\n{chart}\n</SFC></body></pou>')
    _, diags = load(text, "bad.xml")
    found = [(d.code, d.message) for d in diags.items]
    assert found == [(code, message)]
    d = diags.items[0]
    line = text.splitlines()[d.line - 1]
    assert d.path == "bad.xml" and line[d.col - 1] == "<"  # at the start of the element


def test_the_checker_finds_a_charts_mistakes_at_its_xml_elements():
    """The chart's rules are the checker's (E130-E136), at the element that breaks them."""
    function = project(
        '<pou name="F" pouType="function"><interface><returnType><BOOL/></returnType></interface>'
        '<body><SFC><step localId="1" name="A" initialStep="true"/></SFC></body></pou>'
    )
    found = [(d.code, d.line, d.message) for d in diagnose({"f.xml": function}, LIBRARY)]
    line = next(n for n, text in enumerate(function.splitlines(), 1) if '<pou name="F"' in text)
    assert found == [("E130", line, "FUNCTION F cannot be written in SFC (a PROGRAM or FUNCTION_BLOCK can)")]
    drain = '<variable name="Drain"><type><BOOL/></type></variable></localVars>'
    clash = project(MIXER.replace("</localVars>", drain))
    found = [(d.code, d.line, d.message) for d in diagnose({"m.xml": clash}, LIBRARY)]
    assert len(found) == 1 and found[0][0] == "E131"
    assert clash.splitlines()[found[0][1] - 1].lstrip().startswith('<step localId="14" name="Drain"')
    odd = project(MIXER.replace('qualifier="N"', 'qualifier="Q"'))
    found = [(d.code, d.line) for d in diagnose({"q.xml": odd}, LIBRARY)]
    assert [code for code, _ in found] == ["E134"]
    assert 'qualifier="Q"' in odd.splitlines()[found[0][1] - 1]


# What TC6 v2.01 (tc6_xml_v201.xsd) requires of the SFC elements the export writes: the order of
# their children and their required attributes, connection points included.
SCHEMA = {
    "step": (("position", "connectionPointIn", "connectionPointOut", "connectionPointOutAction"), ("name",)),
    "transition": (("position", "connectionPointIn", "connectionPointOut", "condition"), ()),
    "selectionDivergence": (("position", "connectionPointIn", "connectionPointOut"), ()),
    "selectionConvergence": (("position", "connectionPointIn", "connectionPointOut"), ()),
    "simultaneousDivergence": (("position", "connectionPointIn", "connectionPointOut"), ()),
    "simultaneousConvergence": (("position", "connectionPointIn", "connectionPointOut"), ()),
    "jumpStep": (("position", "connectionPointIn"), ("targetName",)),
    "actionBlock": (("position", "connectionPointIn", "action"), ()),
}
NAMED_OUTPUTS = ("step", "selectionDivergence", "simultaneousDivergence")  # formalParameter required


@pytest.mark.parametrize("source", ["beremiz", "text"])
def test_the_export_has_what_the_tc6_schema_requires(source):
    unit = load(project(MIXER))[0] if source == "beremiz" else ast.Unit("chart.st", [textual_chart()])
    body = ET.fromstring(export([unit], LIBRARY)).find(".//p:SFC", NS)
    ids = [el.get("localId") for el in body.iter() if el.get("localId") is not None]
    assert all(i.isdigit() for i in ids) and len(ids) == len(set(ids))
    for el in body:
        tag = el.tag.split("}")[1]
        order, required = SCHEMA[tag]
        children = [c.tag.split("}")[1] for c in el]
        assert children == sorted(children, key=order.index), (tag, children)
        assert all(el.get(a) for a in required), (tag, el.attrib)
        for out in el:
            if out.tag.endswith("connectionPointOut") or out.tag.endswith("connectionPointOutAction"):
                assert (out.get("formalParameter") is not None) == (tag in NAMED_OUTPUTS), tag
        for action in el.iterfind("p:action", NS):
            assert action.get("localId") and action[0].tag.endswith("relPosition")
        condition = el.find("p:condition", NS)
        if condition is not None and condition[0].tag.endswith("inline"):
            assert condition[0].get("name") is not None


def test_an_imported_chart_written_as_st_reads_back_as_the_same_chart(tmp_path):
    """`plclab ladder import` writes the chart in the textual form of IEC 61131-3 (annex B)."""
    diags = Diagnostics()
    (tmp_path / "mixer.xml").write_text(project(MIXER), encoding="utf-8")
    out = tmp_path / "mixer.st"
    assert main(["ladder", "import", str(tmp_path / "mixer.xml"), "-o", str(out)]) == 0
    charts = [load(project(MIXER))[0], load(project(LIGHTS))[0]]
    texts = [out.read_text(encoding="utf-8"), st_text.unit(charts[1])]
    for unit, text in zip(charts, texts, strict=True):
        again = parse_st(text, "chart.st", diags)
        assert not diags.items
        assert shape(again.pous[0].sfc) == shape(unit.pous[0].sfc)


def test_the_shipped_sfc_program_exports_and_imports_as_the_same_chart(tmp_path):
    """ladder_programs/traffic_light_sfc.st, compiled, exported and imported: the same chart, and
    the same program as ST once its export is read back (the engine runs it as before)."""
    source = Path(__file__).resolve().parents[2] / "ladder_programs" / "traffic_light_sfc.st"
    units, _, diags = analyse({"traffic_light_sfc.st": source.read_text(encoding="utf-8")}, LIBRARY)
    assert not diags
    xml = export(units, LIBRARY)
    again, diags = load(xml, "traffic_light_sfc.xml")
    assert not diags.items
    charts = [p for p in units[0].pous if p.sfc is not None]
    assert charts and [shape(p.sfc) for p in charts] == [shape(p.sfc) for p in again.pous if p.sfc]
    assert not diagnose({"traffic_light_sfc.xml": xml}, LIBRARY)
