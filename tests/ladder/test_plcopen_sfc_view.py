"""The SFC live view: a chart's layout (views/sfc.py) and GET /api/programs/{path}/sfc against a real
lockstep Runtime, its step flags read as `<instance>.<STEP>.X` / `.T` while the chart moves by its
transitions.
"""

from __future__ import annotations

import pytest

from plc_runtime.engine.runtime import Runtime
from plc_runtime.lang import ast
from plc_runtime.loader import load_sources
from plc_runtime.project import load_project
from plc_runtime.stdlib import LIBRARY
from plc_runtime.views.sfc import layout, step_states
from tests.api.client import api_client
from tests.ladder.test_plcopen_sfc import LIGHTS, MIXER, project, textual_chart

CONFIG = "CONFIGURATION C\nRESOURCE R ON PLC\nTASK T (INTERVAL := T#10ms);\n"
CONFIG += "PROGRAM mix WITH T : MIXER;\nEND_RESOURCE\nEND_CONFIGURATION\n"
CHART = project(MIXER)
LIGHTS_CHART = project(LIGHTS)
ROAD = """PROGRAM ROAD
VAR north, south : LIGHTS; END_VAR
north(); south();
END_PROGRAM
CONFIGURATION C
RESOURCE R ON PLC
TASK T (INTERVAL := T#10ms);
PROGRAM road WITH T : ROAD;
END_RESOURCE
END_CONFIGURATION
"""


def make_runtime(tmp_path, files: dict[str, str]) -> Runtime:
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    listed = ", ".join(f'"{name}"' for name in files)
    (tmp_path / "project.toml").write_text(f'name = "sfc"\nprograms = [{listed}]\n', encoding="utf-8")
    return Runtime.from_project(load_project(tmp_path / "project.toml"), lockstep=True)


def test_the_layout_has_every_shape_of_the_chart():
    chart = layout(textual_chart())
    assert [(s.name, s.initial) for s in chart.steps] == [
        ("S0", True),
        ("S1", False),
        ("S2", False),
        ("S3", False),
        ("S4", False),
    ]
    assert [(t.index, t.condition, t.targets) for t in chart.transitions] == [
        (0, "a", ["S1"]),
        (1, "b", ["S2", "S3"]),
        (2, "c", ["S0"]),
        (3, "d", ["S4"]),
        (4, "e", ["S0"]),
    ]
    assert sorted(b.kind for b in chart.bars) == [
        "selectionDivergence",
        "simultaneousConvergence",
        "simultaneousDivergence",
    ]
    assert sorted(j.target for j in chart.jumps) == ["S0", "S0"]
    (block,) = chart.actions
    assert (block.step, [(r.action, r.qualifier) for r in block.rows]) == ("S1", [("RUN", "S")])
    tops = {(s.x + s.w / 2, s.y) for s in chart.steps}
    ends = {tuple(w[0]) for w in chart.wires}
    assert len(tops & ends) == 4  # every step but the initial one has a wire into its top
    for shape in [*chart.steps, *chart.actions, *chart.jumps]:
        assert shape.x >= 0 and shape.x + shape.w <= chart.width and shape.y + shape.h <= chart.height


def test_a_pou_without_a_chart_has_no_layout():
    at = textual_chart().span
    with pytest.raises(LookupError, match="P is not an SFC chart"):
        layout(ast.Pou("PROGRAM", "P", None, [], [], at))


@pytest.fixture
def rt(tmp_path):
    runtime = make_runtime(tmp_path, {"chart.xml": CHART, "main.st": CONFIG})
    yield runtime
    runtime.close()


@pytest.fixture
def client(rt):
    with api_client(rt) as client:
        assert client.post("/api/plc/run").status_code == 200
        rt.run_for(0.02)
        yield client


def flags(view: dict) -> dict[str, tuple[object, object]]:
    return {s["name"]: (s["active"], s["elapsed"]) for s in view["steps"]}


def test_the_view_shows_each_steps_flags_as_the_variables_hold_them(rt, client):
    view = client.get("/api/programs/chart.xml/sfc").json()
    assert (view["pou"], view["pous"], view["kind"]) == ("MIXER", ["MIXER"], "PROGRAM")
    assert (view["instance"], view["instances"], view["live"], view["detail"]) == ("MIX", ["MIX"], True, "")
    assert flags(view)["FILL"] == (False, "T#0s") and flags(view)["IDLE"][0] is True
    step = next(s for s in view["steps"] if s["name"] == "IDLE")
    assert (step["initial"], step["x"], step["y"], step["w"], step["h"]) == (True, 241, 14, 90, 34)
    assert [t["condition"] for t in view["transitions"]][:3] == [
        "(start AND NOT (stop))",
        "stop",
        "(level > 90.0)",
    ]
    assert view["transitions"][2]["name"] == "FILLED"
    assert view["actions"][0]["rows"][1] == {
        "action": "ALARM", "qualifier": "L", "duration": "T#2s", "indicator": "HORN",
    }  # fmt: skip

    assert client.put("/api/variables/mix.start", json={"value": True}).status_code == 202  # IDLE -> FILL
    rt.run_for(1.5)
    view = client.get("/api/programs/chart.xml/sfc").json()
    fill = next(s for s in view["steps"] if s["name"] == "FILL")
    assert fill["active"] is True and 1_400_000 <= fill["elapsed_us"] <= 1_500_000
    assert fill["elapsed"].startswith("T#1s")
    assert flags(view)["IDLE"][0] is False


def test_steps_whose_flags_cannot_be_read_are_unknown():
    """A chart read against a program that has not got its steps: each step unknown, and why."""
    chart = layout(textual_chart())
    other = load_sources({"p.st": "PROGRAM P\nVAR x : INT; END_VAR\nEND_PROGRAM\n"}, LIBRARY).instantiate()
    states = step_states(chart, other, "P")
    assert [(s.active, s.elapsed) for s in states.values()] == [(None, None)] * 5
    assert states["S0"].why.startswith("S0.X cannot be read (")


def test_refusals_are_one_sentence(client):
    st = client.get("/api/programs/main.st/sfc")
    assert (st.status_code, st.json()) == (409, {"detail": "main.st holds no SFC chart"})
    other = client.get("/api/programs/chart.xml/sfc?pou=nope")
    assert (other.status_code, other.json()) == (
        404,
        {"detail": "no SFC chart 'nope' in chart.xml (charts: MIXER)"},
    )
    missing = client.get("/api/programs/chart.xml/sfc?instance=left")
    assert missing.status_code == 404
    assert missing.json() == {"detail": "no running instance 'left' of MIXER (instances: MIX)"}


def test_a_function_blocks_chart_is_shown_in_each_of_its_instances(tmp_path):
    rt = make_runtime(tmp_path, {"lights.xml": LIGHTS_CHART, "road.st": ROAD})
    try:
        with api_client(rt) as client:
            assert client.post("/api/plc/run").status_code == 200
            # south: STANDSTILL -> ORANGE
            assert client.put("/api/variables/road.south.start", json={"value": True}).status_code == 202
            rt.run_for(0.02)
            first = client.get("/api/programs/lights.xml/sfc").json()
            assert (first["kind"], first["instances"]) == ("FUNCTION_BLOCK", ["ROAD.NORTH", "ROAD.SOUTH"])
            assert first["instance"] == "ROAD.NORTH" and first["live"] is True
            active = [s["name"] for s in first["steps"] if s["active"]]
            assert active == ["STANDSTILL"]
            south = client.get("/api/programs/lights.xml/sfc?instance=road.south").json()
            assert south["instance"] == "ROAD.SOUTH"
            assert [s["name"] for s in south["steps"] if s["active"]] == ["ORANGE"]
    finally:
        rt.close()
