"""The live power flow of views.flow: evaluated from an instance's values after a scan, checked
against truth tables written out here and against what the scanned program wrote to its coils."""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from plc_runtime.loader import Instance, load_sources
from plc_runtime.stdlib import LIBRARY
from plc_runtime.views.flow import NotLadder, compile_ladder, program_objects
from plc_runtime.views.render import render
from tests.ladder.conftest import DECLS, pou

PROGRAMS = Path(__file__).resolve().parents[2] / "ladder_programs"
SVG = "{http://www.w3.org/2000/svg}"
BITS = list(itertools.product([False, True], repeat=2))


class Live:
    """A ladder program scanned once per `scan`, and its power flow from the values it then holds."""

    def __init__(self, rungs: str, decls: str = DECLS) -> None:
        app = load_sources({"test.ld": pou(rungs, decls)}, LIBRARY)
        self.plc: Instance = app.instantiate()
        self.view = compile_ladder(app.compiled, "test.ld", LIBRARY)

    def scan(self, time_us: int = 0, **inputs: object) -> dict:
        for name, value in inputs.items():
            self.plc.write(name, value)
        self.plc.scan(time_us)
        return self.state()

    def state(self) -> dict:
        return self.view.evaluate(program_objects(self.plc, "T")["T"])


def test_series_is_and_xio_inverts():
    live = Live("XIC(a) XIO(b) OTE(o1);")
    for a, b in BITS:
        s = live.scan(a=a, b=b)
        assert (s["1.0"].into, s["1.0"].holds, s["1.0"].out) == (True, a, a)
        assert (s["1.1"].into, s["1.1"].holds, s["1.1"].out) == (a, not b, a and not b)
        assert s["1.2"].into is (a and not b), (a, b)
        assert s["1.2"].value is live.plc.read("o1") is (a and not b)


def test_branch_is_or_of_its_paths():
    live = Live("[XIC(a) ,XIC(b) ] OTE(o1);")
    for a, b in BITS:
        s = live.scan(a=a, b=b)
        assert s["1.0.0.0"].out is a and s["1.0.1.0"].out is b
        assert s["1.0"].into is True and s["1.0"].out is (a or b)
        assert s["1.1"].into is (a or b) is live.plc.read("o1")


def test_nested_branches_follow_the_truth_table():
    live = Live("XIC(a) [XIC(b) [XIC(c) ,XIO(d) ] ,XIC(d) ] OTE(o1);")
    for a, b, c, d in itertools.product([False, True], repeat=4):
        s = live.scan(a=a, b=b, c=c, d=d)
        inner = c or not d
        expected = a and ((b and inner) or d)
        assert s["1.1.0.1"].into is (a and b) and s["1.1.0.1"].out is (a and b and inner)
        assert s["1.1"].into is a and s["1.1"].out is expected
        assert s["1.2"].into is expected is live.plc.read("o1"), (a, b, c, d)


def test_an_empty_path_is_a_wire():
    live = Live("XIC(a) [XIC(b) , ] OTE(o1);")
    for a, b in BITS:
        s = live.scan(a=a, b=b)
        assert s["1.1"].out is a and s["1.2"].into is a


def test_compares_and_lim_evaluate_their_operands():
    rungs = "GRT(x, 5) OTE(o1);\nLIM(0, x, 10) OTE(o2);\nLIM(10, x, 0) OTE(o3);\nEQU(x + y, 7) OTE(a);"
    live = Live(rungs)
    for x in (-3, 0, 4, 5, 6, 10, 11):
        s = live.scan(x=x, y=2)
        assert s["1.0"].holds is (x > 5) and s["1.1"].into is (x > 5)
        assert s["2.0"].holds is (0 <= x <= 10)
        assert s["3.0"].holds is (x >= 10 or x <= 0)
        assert s["4.0"].holds is (x + 2 == 7) is live.plc.read("a")
        assert s["1.0"].readout == f"x = {x}; 5 = 5"
        assert s["4.0"].readout.startswith(f"x + y = {x + 2}")


def test_a_ton_box_takes_its_power_out_from_q():
    live = Live("XIC(a) TON(t, PT := T#1s) OTE(o1);")
    s = live.scan(0, a=True)
    assert s["1.1"].into is True and s["1.1"].out is False and s["1.2"].into is False
    assert "t.ET = T#0s" in s["1.1"].readout
    s = live.scan(600_000)
    assert s["1.1"].out is False and "t.ET = T#600ms" in s["1.1"].readout
    s = live.scan(1_500_000)
    assert s["1.1"].out is True and s["1.2"].into is True and live.plc.read("o1") is True
    s = live.scan(1_600_000, a=False)
    assert s["1.1"].into is False and s["1.1"].out is False


def test_latched_coils_report_their_actual_value():
    live = Live("XIC(a) OTL(o2);\nXIC(b) OTU(o2);")
    s = live.scan(a=True, b=False)
    assert s["1.1"].into is True and s["1.1"].value is True
    s = live.scan(a=False)
    assert s["1.1"].into is False and s["1.1"].value is True  # not powered, still latched
    assert s["2.1"].into is False and s["2.1"].value is True
    s = live.scan(b=True)
    assert s["2.1"].into is True and s["2.1"].value is False


def test_outputs_pass_power_and_show_their_destination():
    decls = DECLS + "lo, hi : INT;\n"
    live = Live("XIC(a) CPT(y, x * 2) MOV(y, z) OTE(o1);\nLIMIT(MN := 0, IN := x, MX := 5, OUT => n);", decls)
    s = live.scan(a=True, x=4)
    assert [s[k].out for k in ("1.1", "1.2", "1.3")] == [True, True, True]
    assert s["1.1"].readout == "y = 8" and s["1.2"].readout == "z = 8" and s["1.3"].value is True
    s = live.scan(a=False, x=9)
    assert s["1.1"].into is False and s["1.1"].readout == "y = 8"  # not computed while unpowered
    assert s["2.0"].out is True and s["2.0"].readout == "n = 5"


def test_an_operand_that_cannot_be_evaluated_is_unknown_not_an_error():
    decls = DECLS + "w : BOOL;\nEND_VAR\nVAR_TEMP tmp : BOOL;"
    live = Live("GRT(x / n, 1) OTE(o1);\nXIC(tmp) OTE(o2);\n[XIC(a) ,XIC(tmp) ] OTE(o3);", decls)
    live.scan(x=5, n=1, a=True)
    live.plc.write("n", 0)  # as a FAULT leaves it: the scan would divide by zero
    s = live.state()
    assert s["1.0"].out is None and s["1.1"].into is None
    assert "cannot be evaluated" in s["1.0"].readout and "division by zero" in s["1.0"].readout
    assert s["2.0"].out is None and s["2.0"].readout == "tmp is a VAR_TEMP: it has no value between scans"
    assert s["3.0"].out is True  # TRUE OR unknown is TRUE


def test_the_svg_marks_energised_elements_and_wires():
    live = Live("XIC(a) [XIC(b) ,XIO(b) ] OTE(o1);")

    def classes(state) -> dict[str, str]:
        svg = ET.fromstring(render(live.view.unit, state))
        return {g.get("data-key"): g.get("class") for g in svg.iter(f"{SVG}g")}

    on = classes(live.scan(a=True, b=True))
    assert "energised" in on["1.0"] and "energised" in on["1.1.0.0"] and "energised" not in on["1.1.1.0"]
    assert "energised" in on["1.2"]
    off = classes(live.scan(a=False))
    assert "energised" not in off["1.0"] and "energised" not in off["1.2"]
    assert "energised" in off["1.1.0.0"]  # b is still closed: a contact shows its bit, powered or not
    plain = ET.fromstring(render(live.view.unit))
    assert not [e for e in plain.iter() if "energised" in (e.get("class") or "")]


@pytest.mark.parametrize("path", sorted(PROGRAMS.glob("*.ld")), ids=lambda p: p.name)
def test_every_shipped_ladder_program_evaluates_fully(path: Path):
    app = load_sources({path.name: path.read_text()}, LIBRARY)
    plc = app.instantiate()
    for k in range(3):
        plc.scan(k * 10_000)
    view = compile_ladder(app.compiled, path.name, LIBRARY)
    [obj] = program_objects(plc, view.pou).values()
    state = view.evaluate(obj)
    assert {key for key, _, _ in view.elements()} == set(state)
    unknown = [(key, f.readout) for key, f in state.items() if f.into is None or f.out is None]
    assert not unknown


def test_a_structured_text_file_is_not_a_ladder():
    app = load_sources({"main.st": pou("o1 := a;")}, LIBRARY)
    with pytest.raises(NotLadder, match="main.st is not a ladder program"):
        compile_ladder(app.compiled, "main.st", LIBRARY)
