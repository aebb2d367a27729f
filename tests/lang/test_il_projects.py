"""IL where projects hold it: a PLCopen <IL> body beside ST ones, .il files, `plclab exec`, export."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from plc_runtime.lang import plcopen, st_text
from plc_runtime.lang.compiler import analyse, diagnose
from plc_runtime.loader import load_files, load_sources
from plc_runtime.stdlib import LIBRARY

# A project as Beremiz saves one: a counter block written in IL, called by an ST program.
PROJECT = """<?xml version="1.0" encoding="utf-8"?>
<project xmlns="http://www.plcopen.org/xml/tc6_0201" xmlns:xhtml="http://www.w3.org/1999/xhtml">
  <fileHeader companyName="Unknown" productName="Unnamed" productVersion="1"
              creationDateTime="2026-01-01T00:00:00"/>
  <contentHeader name="Counters"><coordinateInfo><fbd><scaling x="0" y="0"/></fbd>
    <ld><scaling x="0" y="0"/></ld><sfc><scaling x="0" y="0"/></sfc></coordinateInfo></contentHeader>
  <types>
    <dataTypes/>
    <pous>
      <pou name="Wrapping" pouType="functionBlock">
        <interface>
          <inputVars><variable name="Reset"><type><BOOL/></type></variable></inputVars>
          <outputVars><variable name="Out"><type><INT/></type></variable></outputVars>
          <localVars>
            <variable name="Cnt"><type><INT/></type></variable>
            <variable name="Limit"><type><INT/></type>
              <initialValue><simpleValue value="3"/></initialValue></variable>
          </localVars>
        </interface>
        <body>
          <IL>
            <xhtml:p><![CDATA[
  LD Reset
  JMPC ResetCnt
  (* count up, wrapping at Limit *)
  LD Cnt
  ADD 1
  GE( Limit
  ADD 1
  )
  JMPCN Store
ResetCnt:
  LD 0
  JMP Save
Store:
  LD Cnt
  ADD 1
Save:
  ST Cnt
  ST Out
  (* done *)
]]></xhtml:p>
          </IL>
        </body>
      </pou>
      <pou name="plc_prg" pouType="program">
        <interface>
          <inputVars><variable name="Reset"><type><BOOL/></type></variable></inputVars>
          <outputVars><variable name="Count"><type><INT/></type></variable></outputVars>
          <localVars>
            <variable name="Counter0"><type><derived name="Wrapping"/></type></variable>
          </localVars>
        </interface>
        <body>
          <ST>
            <xhtml:p><![CDATA[Counter0(Reset := Reset);
Count := Counter0.Out;]]></xhtml:p>
          </ST>
        </body>
      </pou>
    </pous>
  </types>
  <instances>
    <configurations>
      <configuration name="config">
        <resource name="resource1">
          <task name="task0" priority="0" interval="T#20ms">
            <pouInstance name="instance0" typeName="plc_prg"/>
          </task>
        </resource>
      </configuration>
    </configurations>
  </instances>
</project>
"""
EXPECTED = [1, 2, 3, 0, 1, 0, 1]  # wraps after 3; Reset at the sixth scan


def counts(plc, path: str = "instance0.Count") -> list[int]:
    seen = []
    for k in range(len(EXPECTED)):
        plc.write(path.replace("Count", "Reset"), k == 5)
        plc.scan(k * 20_000)
        seen.append(plc.read(path))
    return seen


def test_a_plcopen_project_with_an_il_pou_runs_next_to_an_st_one():
    plc = load_sources({"plc.xml": PROJECT}, LIBRARY).instantiate()
    assert counts(plc) == EXPECTED


def test_an_il_error_in_xml_names_the_line_in_the_file():
    broken = PROJECT.replace("  JMPCN Store\n", "  JMPCN Stored\n")
    [diag] = diagnose({"plc.xml": broken}, LIBRARY)
    line = broken[: broken.index("JMPCN Stored")].count("\n") + 1
    assert (diag.line, diag.col, diag.code) == (line, 3, "E141")
    assert diag.message == "JMP to label 'Stored', which is not defined"


def test_an_st_error_beside_it_names_its_line_too():
    broken = PROJECT.replace("Count := Counter0.Out;", "Count := nothere;")
    [diag] = diagnose({"plc.xml": broken}, LIBRARY)
    assert diag.line == broken[: broken.index("nothere")].count("\n") + 1
    assert diag.message == "'nothere' is not declared"


def test_plclab_exec_runs_the_project_in_a_subprocess(run_plclab, tmp_path):
    xml = tmp_path / "plc.xml"
    xml.write_text(PROJECT)
    result = run_plclab(
        "exec", str(xml), "--cycles", "4", "--cycle-ms", "20", "--print", "instance0.Count", "--json"
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == {"instance0.Count": 0}  # 1, 2, 3, then wrapped


def test_export_writes_the_il_back_as_an_il_body_that_reimports_the_same(tmp_path):
    units, _, diags = analyse({"plc.xml": PROJECT}, LIBRARY)
    assert not diags
    exported = plcopen.export(units, LIBRARY)
    ns = {"p": "http://www.plcopen.org/xml/tc6_0201", "x": "http://www.w3.org/1999/xhtml"}
    root = ET.fromstring(exported)
    [pou] = [p for p in root.iterfind(".//p:pou", ns) if p.get("name") == "WRAPPING"]
    body = pou.find("p:body/p:IL/x:p", ns)
    assert body is not None and "JMPCN Store" in (body.text or "")
    names = [v.get("name") for v in pou.iterfind(".//p:variable", ns)]
    assert names == ["Reset", "Out", "Cnt", "Limit"]  # no hidden variable of the lowering
    again = tmp_path / "again.xml"
    again.write_text(exported)
    assert counts(load_files([again], LIBRARY).instantiate()) == EXPECTED
    units, _, _ = analyse({"again.xml": exported}, LIBRARY)
    assert plcopen.export(units, LIBRARY) == exported


def test_import_to_st_keeps_the_il_body_and_an_il_file_loads(tmp_path):
    units, _, _ = analyse({"plc.xml": PROJECT}, LIBRARY)
    text = st_text.unit(units[0])
    assert "FUNCTION_BLOCK WRAPPING" in text and "  JMPCN Store" in text and "_IL_" not in text
    source = tmp_path / "counters.il"
    source.write_text(text)
    assert counts(load_files([source], LIBRARY).instantiate()) == EXPECTED
    units, _, diags = analyse({str(source): text}, LIBRARY)  # and from the .il file back to XML
    assert not diags
    xml = tmp_path / "back.xml"
    xml.write_text(plcopen.export(units, LIBRARY))
    assert "<IL>" in xml.read_text() and counts(load_files([xml], LIBRARY).instantiate()) == EXPECTED
    assert "(* count up, wrapping at Limit *)" in xml.read_text() and "(* done *)" in xml.read_text()


@pytest.mark.timeout(60)
def test_a_runaway_backward_jump_and_a_fault_name_their_il_lines(run_plclab, tmp_path):
    loop = tmp_path / "loop.il"
    loop.write_text(
        "PROGRAM L\nVAR n : DINT; END_VAR\n  LD 1\n  ST n\nagain:\n"
        "  LD n\n  ADD 1\n  ST n\n  JMP again\nEND_PROGRAM\n"
    )
    result = run_plclab("exec", str(loop), "--cycles", "1", "--budget-ms", "50")
    assert result.returncode == 1
    assert f"{loop}:5: fault in L: watchdog" in result.stderr  # the loop's first label
    div = tmp_path / "div.il"
    div.write_text("PROGRAM D\nVAR a, b : INT; END_VAR\n  LD 1\n  DIV b\n  ST a\nEND_PROGRAM\n")
    result = run_plclab("exec", str(div), "--cycles", "1")
    assert result.stderr.strip() == f"{div}:4: fault in D: integer division by zero"
