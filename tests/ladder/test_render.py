"""`plclab ladder render` draws every rung, its comment, instructions and branches as SVG."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from plc_runtime.cli import main
from plc_runtime.lang import ladder
from plc_runtime.lang.diagnostics import Diagnostics
from plc_runtime.views.render import CELL_H, CELL_W, render

PROGRAMS = Path(__file__).resolve().parents[2] / "ladder_programs"
SVG = "{http://www.w3.org/2000/svg}"


def drawing(source: str) -> ET.Element:
    diags = Diagnostics()
    unit = ladder.parse(source, "test.ld", diags)
    assert not diags
    return ET.fromstring(render(unit))


def texts(svg: ET.Element) -> list[str]:
    return [t.text or "" for t in svg.iter(f"{SVG}text")]


def test_rungs_comments_and_operands_are_drawn():
    svg = drawing((PROGRAMS / "motor_start_stop.ld").read_text())
    words = texts(svg)
    assert "1  Start, or the seal-in contact, while neither Stop nor the overload" in words
    assert "2  the run lamp follows the contactor" in words
    assert words.count("Motor") == 3 and words.count("Start") == 1  # two contacts and a coil
    assert svg.find(f"{SVG}title").text == "MOTOR_START_STOP"


def test_branch_paths_stack_and_boxes_take_two_cells():
    source = "PROGRAM P\nVAR a, b, c, q : BOOL; t : TON; END_VAR\n"
    source += "[XIC(a) ,XIC(b) [XIC(c) ,XIO(c) ] ] TON(t, PT := T#1s) OTE(q);\nEND_PROGRAM\n"
    svg = drawing(source)
    # rows: a; b with c; the nested XIO(c): three rows of cells
    assert float(svg.get("height")) >= 3 * CELL_H
    # columns: 2 (branch) + 2 (box) + 1 (coil)
    assert float(svg.get("width")) >= 5 * CELL_W
    [box] = list(svg.iter(f"{SVG}rect"))
    assert float(box.get("width")) == 2 * CELL_W - 16
    assert "TON" in texts(svg) and "t, PT := T#1s" in texts(svg)
    verticals = [
        ln for ln in svg.iter(f"{SVG}line") if ln.get("x1") == ln.get("x2") and ln.get("class") == "wire"
    ]
    assert len(verticals) >= 4 + 4  # contact plates, and both sides of each branch


def test_cli_render_writes_the_svg(tmp_path, capsys):
    out = tmp_path / "traffic.svg"
    assert main(["ladder", "render", str(PROGRAMS / "traffic_light.ld"), "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    svg = ET.fromstring(out.read_text())
    assert sum(1 for t in texts(svg) if t.startswith(("1 ", "8 "))) == 2


def test_cli_render_reports_syntax_errors(tmp_path, capsys):
    bad = tmp_path / "bad.ld"
    bad.write_text("PROGRAM P\nVAR a : BOOL; END_VAR\nXIC(a) [OTE(a);\nEND_PROGRAM\n")
    assert main(["ladder", "render", str(bad)]) == 1
    assert f"{bad}:3:8: error: unbalanced branch" in capsys.readouterr().err
    assert not bad.with_suffix(".svg").exists()
