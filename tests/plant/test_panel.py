"""The panel rig: its contacts, relays and belt in lockstep, each exercise's project file driving it
through the runtime's lockstep bench, its configuration errors, and the panel served over Modbus TCP
by `plclab plant --rig panel` to a real pymodbus client."""

from __future__ import annotations

import subprocess
import sys
import tomllib

import pytest
from pymodbus.client import ModbusTcpClient

from plant_sim.cli import map_text
from plant_sim.config import ConfigError
from plant_sim.panel import HANDS_BASE, PRESET, PanelDevice, load_panel_config, panel_map
from plc_runtime.io.setup import lockstep
from plc_runtime.project import load_project
from tests.conftest import REPO
from tests.plant.test_cli import start_plant

PROGRAMS = REPO / "ladder_programs"


def panel(**overrides: dict) -> PanelDevice:
    return PanelDevice(load_panel_config(overrides=overrides))


def press(device: PanelDevice, name: str, value: bool = True) -> None:
    device.io.write_value(name, value)


def test_buttons_selector_and_the_latched_emergency_stop_are_the_contacts_the_plc_reads():
    d = panel()
    io = d.io
    assert [io.read_value(n) for n in ("start", "stop_no", "stop_nc", "estop_ok", "selector")] == [
        False,
        False,
        True,
        True,
        False,
    ]
    press(d, "start_pressed")
    press(d, "stop_pressed")
    press(d, "selector_on")
    contacts = [io.read_value(n) for n in ("start", "stop_no", "stop_nc", "selector")]
    assert contacts == [True, True, False, True]
    press(d, "estop_pressed")
    press(d, "motor")
    d.step(0.1)
    assert io.read_value("estop_ok") is False and io.read_value("motor_running") is False  # wired in K1
    press(d, "estop_pressed", False)  # twisted out
    d.step(0.01)
    assert io.read_value("estop_ok") is True and io.read_value("motor_running") is True


def test_the_overload_trips_after_the_configured_over_current_time_and_stays_until_reset():
    d = panel(motor={"overload_trip_s": 1.5}, io={"watchdog_s": 0.0})
    press(d, "motor")
    press(d, "overcurrent")
    d.step(1.4)
    assert d.io.read_value("overload") is False and d.io.read_value("motor_running") is True
    d.step(0.2)
    assert d.io.read_value("overload") is True and d.io.read_value("motor_running") is False
    press(d, "overcurrent", False)
    d.step(5.0)
    assert d.io.read_value("overload") is True  # a tripped relay waits for its reset
    press(d, "overload_reset")
    d.step(0.01)
    assert d.io.read_value("overload") is False and d.io.read_value("motor_running") is True


def test_parts_arrive_at_the_configured_rate_pass_the_photo_eye_and_a_jam_keeps_it_blocked():
    d = panel(conveyor={"part_interval_s": 1.0, "speed_m_s": 0.5}, io={"watchdog_s": 0.0})
    press(d, "conveyor")
    blocked = 0.0
    for _ in range(950):  # 9.5 s: parts put on at 1, 2, ... 9 s; 3.2 s to the eye, 4 s to the box
        d.step(0.01)
        blocked += 0.01 * d.io.read_value("photo_eye")
    assert d.io.read_value("parts_delivered") == 5  # those put on at 1..5 s
    assert d.io.read_value("parts_on_belt") == 4
    assert blocked == pytest.approx(6 * 0.12 / 0.5, abs=0.03)  # those put on at 1..6 s passed the eye
    press(d, "conveyor", False)
    d.step(1.0)
    assert d.io.read_value("parts_on_belt") == 4 and d.io.read_value("conveyor_running") is False

    press(d, "jam")
    press(d, "conveyor")
    d.step(10.0)
    assert d.io.read_value("photo_eye") is True
    delivered = d.io.read_value("parts_delivered")
    d.step(5.0)
    assert d.io.read_value("photo_eye") is True and d.io.read_value("parts_delivered") == delivered
    press(d, "jam", False)
    d.step(2.0)
    assert d.io.read_value("parts_delivered") > delivered


def test_outputs_drop_when_the_master_stops_writing():
    d = panel(io={"watchdog_s": 0.5})
    press(d, "motor")
    press(d, "lamp_run")
    d.step(0.4)
    assert d.io.read_value("motor_running") is True and d.io.read_value("lost_master") is False
    d.step(0.2)
    assert d.io.read_value("lost_master") is True
    assert d.io.read_value("motor") is False and d.io.read_value("lamp_run") is False


def test_configuration_mistakes_name_the_key():
    with pytest.raises(ConfigError, match=r"motor\.overload_trip_s = -1\.0 is out of range"):
        load_panel_config(overrides={"motor": {"overload_trip_s": -1}})
    with pytest.raises(ConfigError, match=r"unknown key conveyor\.sped"):
        load_panel_config(overrides={"conveyor": {"sped": 1}})
    with pytest.raises(ConfigError, match=r"photo_eye_m must lie on the belt"):
        load_panel_config(overrides={"conveyor": {"photo_eye_m": 3.0}})


def test_docs_embed_the_panel_map_and_name_every_preset_key():
    doc = (REPO / "docs" / "plant-io.md").read_text()
    assert panel_map().markdown() in doc
    for section, table in tomllib.loads(PRESET.read_text()).items():
        for key in table:
            assert f"`{key}`" in doc, f"{section}.{key}"


def test_exercise_1_runs_on_the_panel_in_lockstep_from_its_project_file():
    bench = lockstep(load_project(PROGRAMS / "motor_start_stop.toml"))
    io, run = bench.plant.io, bench.runtime.run_for
    bench.runtime.start()
    try:
        run(0.05)
        assert io.read_value("motor") is False
        press(bench.plant, "start_pressed")
        run(0.05)
        press(bench.plant, "start_pressed", False)
        run(0.5)
        assert io.read_value("motor") is True and io.read_value("lamp_run") is True  # sealed in
        assert io.read_value("motor_running") is True
        press(bench.plant, "stop_pressed")
        run(0.05)
        assert io.read_value("motor") is False
    finally:
        bench.runtime.close()


@pytest.mark.parametrize("exercise", ["two_hand_start", "traffic_light", "parts_counter"])
def test_each_exercise_project_maps_its_io_onto_the_panel(exercise):
    """Every %I/%Q of the exercise's program lands on a panel point of the right table."""
    project = load_project(PROGRAMS / f"{exercise}.toml")
    (device,) = project.devices
    rig = panel_map()
    for block in device.mappings:
        table = {"discrete_input": "discrete input", "coil": "coil"}[block.table.value]
        for address in range(block.address, block.address + block.count):
            assert any(p.table.label == table and p.address == address for p in rig.points), (block, address)
    assert [m.table.value for m in device.mappings] == ["discrete_input", "coil"]


def test_parts_counter_counts_the_panels_parts_in_lockstep():
    bench = lockstep(load_project(PROGRAMS / "parts_counter.toml"), {"conveyor": {"part_interval_s": 1.0}})
    bench.runtime.start()
    try:
        bench.runtime.run_for(30.0)
        delivered = bench.plant.io.read_value("parts_delivered")
        assert bench.runtime.read("Count") == 10 and bench.plant.io.read_value("lamp_full") is True
        assert bench.plant.io.read_value("conveyor") is False  # the batch is full: the belt stopped
        assert 8 <= delivered <= 10  # the last parts counted may stand between the eye and the box
    finally:
        bench.runtime.close()


def test_plclab_plant_serves_the_panel_over_modbus_tcp():
    proc, host, port = start_plant("--rig", "panel")
    try:
        client = ModbusTcpClient(host, port=port, timeout=5)
        assert client.connect()
        try:
            assert client.write_coil(HANDS_BASE, True).isError() is False  # Start held down
            assert client.read_discrete_inputs(0, count=3).bits[:3] == [True, False, True]
            assert client.write_coil(0, True).isError() is False  # the motor contactor
            assert client.read_coils(0, count=1).bits[0] is True
            refused = client.read_holding_registers(0, count=1)
            assert refused.isError() and refused.exception_code == 2
        finally:
            client.close()
    finally:
        proc.terminate()
        out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err


def test_plclab_plant_prints_the_panel_map_and_refuses_a_rod_angle():
    command = [sys.executable, "-m", "plc_runtime.cli", "plant", "--rig", "panel"]
    printed = subprocess.run([*command, "--print-map"], capture_output=True, text=True, timeout=60, cwd=REPO)
    assert printed.returncode == 0 and printed.stdout == map_text(panel_map())
    refused = subprocess.run(
        [*command, "--theta0-deg", "3"], capture_output=True, text=True, timeout=60, cwd=REPO
    )
    assert refused.returncode == 2
    assert refused.stderr == "plclab plant: --theta0-deg: the panel rig has no rod\n"


def test_a_config_file_that_names_the_panel_is_served_as_the_panel(tmp_path):
    config = tmp_path / "bench.toml"
    config.write_text('rig = "panel"\n', encoding="utf-8")
    command = [sys.executable, "-m", "plc_runtime.cli", "plant", "--config", str(config), "--print-map"]
    printed = subprocess.run(command, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert printed.returncode == 0 and printed.stdout == map_text(panel_map()), printed.stderr


def test_plclab_sim_runs_the_panel_and_traces_its_points(tmp_path):
    project = PROGRAMS / "motor_start_stop.toml"
    out = tmp_path / "motor.csv"
    command = [sys.executable, "-m", "plc_runtime.cli", "sim", "--project", str(project), "--duration", "1",
               "--trace", "Motor,rig.motor_running", "--csv", str(out)]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert done.returncode == 0, done.stderr
    assert "on rig panel; final outputs on: none; PLC RUN" in done.stdout
    assert out.read_text(encoding="utf-8").splitlines()[0] == "time_s,event,Motor,rig.motor_running"
