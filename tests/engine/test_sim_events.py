"""`plclab sim --events`: the events file's reader, and the real command applying it in lockstep."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from plc_runtime.sim_events import EventsError, PushCart, PushRod, SetVariables, load_events, parse_events

SILVA = "ladder_programs/silva2013.toml"
TOML = """
[[events]]
time_s = 3
set.pendulum.SetpointMode = "SP_STEP"
set."pendulum.SetpointAmplitude" = 0.02

[[events]]
time_s = 0.5
push_rod = -0.1

[[events]]
time_s = 2.0
push_cart = {force_n = 1.5, duration_s = 0.05}
"""


def test_toml_and_json_read_the_same_events_in_time_order(tmp_path):
    toml = tmp_path / "run.toml"
    toml.write_text(TOML)
    as_json = {
        "events": [
            {"time_s": 3, "set": {"pendulum.SetpointMode": "SP_STEP", "pendulum.SetpointAmplitude": 0.02}},
            {"time_s": 0.5, "push_rod": -0.1},
            {"time_s": 2.0, "push_cart": {"force_n": 1.5, "duration_s": 0.05}},
        ]
    }
    (tmp_path / "run.json").write_text(json.dumps(as_json))
    read = load_events(toml)
    assert [e.action for e in read.events] == [
        PushRod(-0.1),
        PushCart(1.5, 0.05),
        SetVariables((("pendulum.SetpointMode", "SP_STEP"), ("pendulum.SetpointAmplitude", 0.02))),
    ]
    assert [e.index for e in read.events] == [1, 2, 0]  # entries keep their place in the file
    assert load_events(tmp_path / "run.json").events == read.events
    assert str(read.events[1].action) == "push_cart 1.5 N for 0.05 s"


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"push_rod": 0.1}, "events[0]: time_s is missing"),
        ({"time_s": "1s", "push_rod": 0.1}, "events[0].time_s: expected a number, not a string ('1s')"),
        ({"time_s": -1, "push_rod": 0.1}, "events[0].time_s: -1 is before the start of the run"),
        ({"time_s": 1}, "events[0]: give exactly one of push_rod, push_cart, set, rig (found 0)"),
        (
            {"time_s": 1, "push_rod": 1, "set": {"a": 1}},
            "give exactly one of push_rod, push_cart, set, rig (found 2)",
        ),
        ({"time_s": 1, "push": 1}, "events[0]: unknown key `push`"),
        ({"time_s": 1, "push_rod": True}, "events[0].push_rod: expected a number, not a boolean (True)"),
        ({"time_s": 1, "push_rod": 40}, "events[0].push_rod: 40 rad/s is outside -32.767..32.767 rad/s"),
        (
            {"time_s": 1, "push_cart": 2.0},
            "events[0].push_cart: expected a table with force_n and duration_s",
        ),
        (
            {"time_s": 1, "push_cart": {"force_n": 1, "duration_s": 0}},
            "duration_s: 0 is outside 0.001..65.535 s",
        ),
        ({"time_s": 1, "set": {}}, "events[0].set: expected a table of variables and values"),
        (
            {"time_s": 1, "set": {"pendulum.K1": [1, 2]}},
            "events[0].set.pendulum.K1: expected one value, not a list",
        ),
    ],
)
def test_each_mistake_is_one_sentence_naming_the_file_and_the_entry(entry, message):
    with pytest.raises(EventsError) as err:
        parse_events({"events": [entry]}, Path("run.toml"))
    assert str(err.value).startswith("run.toml: ") and message in str(err.value)


def test_a_file_that_is_not_an_events_file_is_named_with_where_it_breaks(tmp_path):
    broken = tmp_path / "run.json"
    broken.write_text('{"events": [\n  {"time_s": 1,, "push_rod": 1}]}')
    with pytest.raises(EventsError, match=r"run\.json:2:16: not valid JSON"):
        load_events(broken)
    with pytest.raises(EventsError, match=r"run\.yaml: an events file is \.json or \.toml"):
        load_events(tmp_path / "run.yaml")
    with pytest.raises(EventsError, match=r"expected one key `events`, a list of entries \(found pushes\)"):
        parse_events({"pushes": []}, Path("run.toml"))


def sim(run_plclab, tmp_path: Path, events: dict | None, duration: str = "4") -> tuple[list[dict], str]:
    """`plclab sim` of the silva2013 bench from upright; the trajectory's rows by column name."""
    out = tmp_path / "run.csv"
    args = ["sim", "--project", SILVA, "--duration", duration, "--theta0-deg", "0", "--csv", str(out)]
    if events is not None:
        (tmp_path / "events.json").write_text(json.dumps(events))
        args += ["--events", str(tmp_path / "events.json")]
    result = run_plclab(*args)
    assert result.returncode == 0, result.stderr
    with open(out, encoding="utf-8") as f:
        return list(csv.DictReader(f)), result.stdout


def test_sim_applies_each_event_at_the_first_scan_at_or_after_its_time_and_marks_the_row(
    run_plclab, tmp_path
):
    (tmp_path / "quiet").mkdir()
    quiet, _ = sim(run_plclab, tmp_path / "quiet", None)
    events = {
        "events": [
            {"time_s": 1.005, "push_rod": 0.1},
            {"time_s": 2.5, "push_cart": {"force_n": 1.0, "duration_s": 0.05}},
            {"time_s": 3.0, "set": {"pendulum.SetpointMode": "SP_STEP", "pendulum.SetpointAmplitude": 0.02}},
        ]
    }
    rows, stdout = sim(run_plclab, tmp_path, events)
    assert "3 events" in stdout
    assert list(rows[0]) == ["time_s", "x_m", "theta_rad", "u_volts", "setpoint", "event"]
    marked = {row["time_s"]: row["event"] for row in rows if row["event"]}
    assert marked == {
        "1.01": "push_rod 0.1 rad/s",
        "2.5": "push_cart 1 N for 0.05 s",
        "3.0": "set pendulum.SetpointMode=SP_STEP, pendulum.SetpointAmplitude=0.02",
    }
    k = next(i for i, row in enumerate(rows) if row["event"])
    assert [r["theta_rad"] for r in rows[: k + 1]] == [r["theta_rad"] for r in quiet[: k + 1]]
    assert float(rows[k + 1]["theta_rad"]) > float(quiet[k + 1]["theta_rad"])  # +0.1 rad/s raises theta
    step = next(i for i, row in enumerate(rows) if row["time_s"] == "3.0")
    assert float(rows[step - 1]["setpoint"]) == 0.0 and float(rows[step]["setpoint"]) == pytest.approx(0.02)


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"time_s": 1, "set": {"pendulum.Nope": 1}}, "events[0].set.pendulum.Nope: "),
        ({"time_s": 1, "set": {"pendulum.SetpointMode": 1.5}}, "events[0].set.pendulum.SetpointMode: "),
        ({"time_s": 3.995, "push_rod": 0.1}, "events[0].time_s: 3.995 s is after the last scan of the run"),
    ],
)
def test_sim_refuses_an_event_the_program_or_the_run_cannot_take(run_plclab, tmp_path, entry, message):
    path = tmp_path / "run.json"
    path.write_text(json.dumps({"events": [entry]}))
    result = run_plclab("sim", "--project", SILVA, "--duration", "4", "--events", str(path))
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.startswith(f"{path}: {message}") and result.stderr.count("\n") == 1, result.stderr
