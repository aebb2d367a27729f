"""Constructs found in Beremiz's example projects (docs/plcopen.md, Beremiz's examples).

The fixtures are written here, each modelled on one construct as Beremiz saves it: an FBD
`inOutVariable` wired on both sides, an `edge` on a block's input, and the blocks and types of
Beremiz's own libraries, which are refused by name as extensions, not IEC 61131-3.
"""

from __future__ import annotations

from plc_runtime.lang import plcopen
from plc_runtime.lang.compiler import analyse, diagnose
from plc_runtime.lang.values import format_date
from plc_runtime.loader import load_sources
from plc_runtime.stdlib import LIBRARY


def project(interface: str, fbd: str, extra_pous: str = "") -> str:
    """One PROGRAM `main` with an FBD body, run by a task, in the shape Beremiz saves it."""
    return f"""<?xml version='1.0' encoding='utf-8'?>
<project xmlns="http://www.plcopen.org/xml/tc6_0201" xmlns:xhtml="http://www.w3.org/1999/xhtml">
  <fileHeader companyName="plclab" productName="plclab" productVersion="1"
    creationDateTime="2026-01-01T00:00:00"/>
  <contentHeader name="bench"/>
  <types>
    <dataTypes/>
    <pous>
      <pou name="main" pouType="program">
        <interface>
          <localVars>
{interface}
          </localVars>
        </interface>
        <body>
          <FBD>
{fbd}
          </FBD>
        </body>
      </pou>
{extra_pous}
    </pous>
  </types>
  <instances>
    <configurations>
      <configuration name="config">
        <resource name="resource1">
          <task name="task0" priority="0" interval="T#20ms">
            <pouInstance name="instance0" typeName="main"/>
          </task>
        </resource>
      </configuration>
    </configurations>
  </instances>
</project>
"""


def var(name: str, kind: str) -> str:
    inner = f"<{kind}/>" if kind in ("BOOL", "INT") else f'<derived name="{kind}"/>'
    return f'<variable name="{name}"><type>{inner}</type></variable>'


def wire(ref: str, formal: str = "") -> str:
    pin = f' formalParameter="{formal}"' if formal else ""
    return f'<connectionPointIn><connection refLocalId="{ref}"{pin}/></connectionPointIn>'


OUT = "<connectionPointOut/>"

# a toggle: x feeds NOT, whose output is stored back into x (an in-out variable), then copied to y
TOGGLE = project(
    var("x", "BOOL") + var("y", "BOOL"),
    f"""
<block localId="7" typeName="NOT"><position x="180" y="40"/>
  <inputVariables><variable formalParameter="IN">{wire("3")}</variable></inputVariables>
  <inOutVariables/>
  <outputVariables><variable formalParameter="OUT">{OUT}</variable></outputVariables>
</block>
<inOutVariable localId="3" negatedIn="false" negatedOut="false"><position x="30" y="40"/>
  {wire("7", "OUT")}{OUT}<expression>x</expression>
</inOutVariable>
<outVariable localId="8"><position x="300" y="40"/>{wire("3")}<expression>y</expression></outVariable>
""",
)

# a level-sensitive counter FB whose input is drawn with edge="rising"
COUNTER = """
<pou name="Count" pouType="functionBlock">
  <interface>
    <inputVars>{}</inputVars>
    <outputVars>{}</outputVars>
  </interface>
  <body><ST><xhtml:p><![CDATA[IF IN THEN N := N + 1; END_IF;]]></xhtml:p></ST></body>
</pou>
""".format(var("IN", "BOOL"), var("N", "INT"))
EDGED = project(
    var("go", "BOOL") + var("c", "Count") + var("n", "INT"),
    f"""
<inVariable localId="1"><position x="10" y="40"/>{OUT}<expression>go</expression></inVariable>
<block localId="2" typeName="Count" instanceName="c"><position x="100" y="40"/>
  <inputVariables><variable formalParameter="IN" edge="rising">{wire("1")}</variable></inputVariables>
  <inOutVariables/>
  <outputVariables><variable formalParameter="N">{OUT}</variable></outputVariables>
</block>
<outVariable localId="3"><position x="300" y="40"/>{wire("2", "N")}<expression>n</expression></outVariable>
""",
    COUNTER,
)


def reexported(source: str) -> str:
    units, _, diags = analyse({"p.xml": source}, LIBRARY)
    assert not diags, [d.message for d in diags]
    return plcopen.export(units, LIBRARY)


def test_an_in_out_variable_wired_on_its_input_stores_it_and_passes_it_on():
    for source in (TOGGLE, reexported(TOGGLE)):
        plc = load_sources({"p.xml": source}, LIBRARY).instantiate()
        seen = []
        for _ in range(4):
            plc.scan(0)
            seen.append((plc.read("instance0.x"), plc.read("instance0.y")))
        assert seen == [(True, True), (False, False), (True, True), (False, False)]


def test_an_edge_on_a_block_input_passes_only_the_rising_edge():
    for source in (EDGED, reexported(EDGED)):
        plc = load_sources({"p.xml": source}, LIBRARY).instantiate()
        for go in (True, True, True, False, True, True):
            plc.write("instance0.go", go)
            plc.scan(0)
        assert plc.read("instance0.n") == 2


def test_zero_and_one_initialise_a_bool_as_iec_boolean_literals():
    init = '<initialValue><simpleValue value="{}"/></initialValue>'
    decls = (
        f'<variable name="on"><type><BOOL/></type>{init.format(1)}</variable>'
        f'<variable name="off"><type><BOOL/></type>{init.format(0)}</variable>'
    )
    plc = load_sources({"p.xml": project(decls, "")}, LIBRARY).instantiate()
    assert (plc.read("instance0.on"), plc.read("instance0.off")) == (True, False)
    bad = f'<variable name="two"><type><BOOL/></type>{init.format(2)}</variable>'
    [error] = diagnose({"p.xml": project(bad, "")}, LIBRARY)
    assert "cannot initialise an integer literal to BOOL" in error.message and error.line == 12


PY_EVAL = project(
    var("py1", "python_eval") + var("label", "HMI_STRING") + var("b", "BOOL"),
    f"""
<inVariable localId="1"><position x="10" y="40"/>{OUT}<expression>b</expression></inVariable>
<inVariable localId="2"><position x="10" y="80"/>{OUT}<expression>'print(1)'</expression></inVariable>
<block localId="3" typeName="python_eval" instanceName="py1"><position x="100" y="40"/>
  <inputVariables>
    <variable formalParameter="TRIG">{wire("1")}</variable>
    <variable formalParameter="CODE">{wire("2")}</variable>
  </inputVariables>
  <inOutVariables/>
  <outputVariables><variable formalParameter="ACK">{OUT}</variable></outputVariables>
</block>
""",
)


def test_beremiz_extension_blocks_are_refused_once_each_by_name_and_place():
    found = [f"{d.line}:{d.col}: {d.message}" for d in diagnose({"p.xml": PY_EVAL}, LIBRARY)]
    assert found == [
        "12:28: 'PYTHON_EVAL' belongs to Beremiz's py_ext (Python) extension, not IEC 61131-3, "
        "and plclab does not run it",
        "12:104: 'HMI_STRING' belongs to Beremiz's SVGHMI extension, not IEC 61131-3, "
        "and plclab does not run it",
    ]


def test_beremiz_inline_c_and_library_functions_in_st_are_refused_at_their_place():
    st = (
        "PROGRAM P\nVAR x : BOOL; s : STRING; END_VAR\n"
        "{{\n  if (fromPLC) { SetFbVar(OUT, 1); }\n}}\ns := GetBoolString(x);\nEND_PROGRAM\n"
    )
    found = [f"{d.line}:{d.col}: {d.message}" for d in diagnose({"p.st": st}, LIBRARY)]
    assert found == [
        "3:1: '{{ ... }}' is Beremiz's inline C code, not IEC 61131-3, and plclab does not run it",
        "6:6: 'GetBoolString' belongs to Beremiz's own blocks, not IEC 61131-3, and plclab does not run it",
    ]


def test_rtc_and_the_second_edition_bcd_names_are_standard_blocks():
    st = """PROGRAM P
VAR
    clock : RTC; go : BOOL; now : DT; u : UINT; w : WORD;
END_VAR
clock(IN := go, PDT := DT#2013-02-23-22:35:46);
now := clock.CDT;
u := BCD_TO_UINT(WORD#16#97);
w := UINT_TO_BCD(u + 1);
END_PROGRAM
"""
    plc = load_sources({"p.st": st}, LIBRARY).instantiate()
    seen = []
    for k, go in enumerate((True, True, True, False, True)):
        plc.write("go", go)
        plc.scan(k * 1_000_000)
        seen.append((plc.read("clock.Q"), plc.read("now")))
    start = seen[0][1]
    assert format_date("DT", start) == "DT#2013-02-23-22:35:46"
    # the clock advances with the scans while IN is TRUE, holds while FALSE, restarts at PDT
    assert [(q, t - start) for q, t in seen] == [
        (True, 0),
        (True, 1_000_000),
        (True, 2_000_000),
        (False, 2_000_000),
        (True, 0),
    ]
    assert (plc.read("u"), plc.read("w")) == (97, 0x98)


def test_a_chain_of_in_out_variables_past_the_depth_limit_is_one_error():
    n = 150  # each reads the one to its right, drawn right to left so the first read goes deepest
    chain = [f'<inVariable localId="1"><position x="0" y="0"/>{OUT}<expression>a</expression></inVariable>']
    chain += [
        f'<inOutVariable localId="{i}"><position x="{n - i}" y="0"/>{wire(str(i - 1))}{OUT}'
        "<expression>a</expression></inOutVariable>"
        for i in range(2, n)
    ]
    [error] = diagnose({"p.xml": project(var("a", "INT"), "\n".join(chain))}, LIBRARY)
    assert error.message == "elements chained deeper than 100 connections"
