"""The SFC example, ladder_programs/traffic_light_sfc.st: its exercise scenario through `plclab exec`,
and the chart driving the panel rig's traffic and walk lights in lockstep from its project file."""

from __future__ import annotations

import json
import shutil

from plant_sim.panel import PanelDevice
from plc_runtime.io.setup import lockstep
from plc_runtime.project import load_project
from tests.conftest import REPO

PROGRAMS = REPO / "ladder_programs"


def copy_example(tmp_path):
    for name in ("traffic_light_sfc.st", "traffic_light_sfc.toml"):
        shutil.copy(PROGRAMS / name, tmp_path / name)
    return tmp_path / "traffic_light_sfc.toml"


def test_the_exercise_scenario_walks_the_crossing(run_plclab):
    result = run_plclab(
        "exec",
        "ladder_programs/traffic_light_sfc.st",
        "--script",
        "ladder_programs/exercises/traffic_light_sfc.json",
        "--json",
    )
    assert result.returncode == 0, result.stderr
    rows = [json.loads(line) for line in result.stdout.splitlines()]
    lights = [tuple(r.get(k) for k in ("Green", "Yellow", "Red", "Walk")) for r in rows]
    assert lights == [
        (True, False, False, False),  # green at once
        (None, None, None, None),
        (False, True, False, False),  # 5 s of green, a pedestrian waiting: yellow
        (False, False, True, True),  # walk, cars red
        (True, False, False, False),  # green again after the clearance
        (False, True, None, None),  # selector off: standby, the yellow flashes
    ]
    assert rows[1] == {"Request": True, "CarsGo.T": "T#1s10ms"}
    assert rows[3]["Request"] is False and rows[5]["Lit.X"] is True


def light(plant: PanelDevice) -> tuple[object, ...]:
    io = plant.io
    return tuple(io.read_value(n) for n in ("light_green", "light_yellow", "light_red", "walk"))


def test_the_chart_drives_the_panel_lights_in_lockstep(tmp_path):
    bench = lockstep(load_project(copy_example(tmp_path)))
    plant, run = bench.plant, bench.runtime.run_for
    assert isinstance(plant, PanelDevice)
    plant.io.write_value("selector_on", True)
    bench.runtime.start()
    try:
        run(1.0)
        assert light(plant) == (True, False, False, False)
        plant.io.write_value("walk_pressed", True)
        run(0.1)
        plant.io.write_value("walk_pressed", False)
        assert bench.runtime.read("Request") is True
        seen = []
        for _ in range(150):  # 15 s, sampled every 0.1 s
            run(0.1)
            if not seen or seen[-1] != light(plant):
                seen.append(light(plant))
        assert seen == [
            (True, False, False, False),
            (False, True, False, False),
            (False, False, True, False),
            (False, False, True, True),
            (False, False, True, False),
            (True, False, False, False),
        ]
        plant.io.write_value("selector_on", False)
        flashes = []
        for _ in range(30):
            run(0.1)
            flashes.append(light(plant)[1])
        assert 10 <= flashes.count(True) <= 20 and not any(light(plant)[0::2])
    finally:
        bench.runtime.close()


def test_the_docs_show_what_the_scenario_prints(run_plclab):
    text = (REPO / "docs" / "st-language.md").read_text()
    command = (
        "plclab exec ladder_programs/traffic_light_sfc.st "
        "--script ladder_programs/exercises/traffic_light_sfc.json --json"
    )
    after = text[text.index(command) :]
    shown = after[after.index("```text\n") + 8 : after.index("\n```", after.index("```text\n"))]
    result = run_plclab(*command.split()[1:])
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == shown.strip()
