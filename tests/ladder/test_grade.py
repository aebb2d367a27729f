"""`plclab grade`: a class's submissions through the motor_start_stop exercise in parallel processes,
the table and the page written, every broken submission named in its row and never a traceback."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

from plc_runtime.cli import main

PROGRAMS = Path(__file__).resolve().parents[2] / "ladder_programs"
REPO = PROGRAMS.parent

FAULTS = """PROGRAM MOTOR_START_STOP
VAR
    Start AT %IX0.0 : BOOL;
    Stop AT %IX0.1 : BOOL;
    Overload AT %IX0.2 : BOOL;
    Motor AT %QX0.0 : BOOL;
    RunLamp AT %QX0.1 : BOOL;
    Log : ARRAY[0..9] OF BOOL;
    Presses : INT;
    WasStart : BOOL;
END_VAR
Motor := (Start OR Motor) AND NOT Stop AND NOT Overload;
RunLamp := Motor;
IF Start AND NOT WasStart THEN
    Presses := Presses + 1;
    Log[Presses * 5] := TRUE;  (* the second press writes Log[10] *)
END_IF;
WasStart := Start;
END_PROGRAM
"""


def plclab(*args: str) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "plc_runtime.cli", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=REPO)


def bench(tmp_path: Path) -> Path:
    """The exercise and its project copied to tmp_path (nothing lands beside the shipped files)."""
    for name in ("motor_start_stop.toml", "motor_start_stop.ld"):
        shutil.copy(PROGRAMS / name, tmp_path / name)
    (tmp_path / "exercises").mkdir()
    exercise = tmp_path / "exercises" / "motor_start_stop.toml"
    shutil.copy(PROGRAMS / "exercises" / "motor_start_stop.toml", exercise)
    return exercise


def test_a_class_of_five_is_graded_in_two_processes(tmp_path):
    exercise = bench(tmp_path)
    class_ = tmp_path / "class"
    (class_ / "dora").mkdir(parents=True)
    shipped = (PROGRAMS / "motor_start_stop.ld").read_text(encoding="utf-8")
    (class_ / "alice.ld").write_text(shipped, encoding="utf-8")
    no_seal_in = shipped.replace("[XIC(Start) ,XIC(Motor) ]", "XIC(Start)")
    assert no_seal_in != shipped
    (class_ / "bob.ld").write_text(no_seal_in, encoding="utf-8")
    (class_ / "carol.st").write_text(
        "PROGRAM MOTOR_START_STOP\nVAR\n    Start AT %IX0.0 : BOOL;\n    Motor AT %QX0.0 : BOOL;\nEND_VAR\n"
        "Motor := Start AND NOT Stopp;\nEND_PROGRAM\n",
        encoding="utf-8",
    )
    (class_ / "dora" / "motor.st").write_text(FAULTS, encoding="utf-8")
    (class_ / "notes.txt").write_text("not a submission\n", encoding="utf-8")
    assert (
        main(["ladder", "export", str(PROGRAMS / "motor_start_stop.ld"), "-o", str(class_ / "erin.xml")]) == 0
    )
    out = tmp_path / "grades"
    done = plclab("grade", str(exercise), str(class_), "--jobs", "2", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "5 submissions" in done.stderr
    rows = {r["trainee"]: r for r in csv.DictReader((out / "results.csv").open(encoding="utf-8"))}
    assert list(rows) == ["alice", "bob", "carol", "dora", "erin"]
    assert (rows["erin"]["passed"], rows["erin"]["error"]) == ("8", "")  # the same ladder as PLCopen XML
    assert (rows["alice"]["passed"], rows["alice"]["total"], rows["alice"]["error"]) == ("8", "8", "")
    bob = rows["bob"]
    assert bob["seal_in_pass"] == "0" and bob["seal_in"] == "0" and bob["stop_wins_pass"] == "1"
    assert rows["carol"]["error"] == "carol.st:6:24: 'Stopp' is not declared"
    assert rows["carol"]["passed"] == "0" and rows["carol"]["state"] == ""
    dora = rows["dora"]
    assert dora["state"] == "FAULT"
    assert dora["error"].startswith("dora/motor.st:16: FAULT in MOTOR_START_STOP line 16")
    assert dora["seal_in_pass"] == "1" and dora["runs_until_the_trip_pass"] == "0"  # faulted at 2.5 s
    page = (out / "index.html").read_text(encoding="utf-8")
    assert page.count("<svg") == 4 * 5  # four runs, five traced signals each
    assert "<script" not in page and "src=" not in page and "href=" not in page  # no network, no JS
    assert "carol.st:6:24: &#x27;Stopp&#x27; is not declared" in page


def test_usage_errors_are_exit_2_in_one_sentence(tmp_path, capsys):
    exercise = bench(tmp_path)

    def grade(*args: str) -> tuple[int, str]:
        code = main(["grade", *args])
        return code, capsys.readouterr().err

    assert grade(str(exercise), str(tmp_path / "nobody")) == (
        2,
        f"{tmp_path / 'nobody'}: not a folder of submissions\n",
    )
    (tmp_path / "empty").mkdir()
    code, err = grade(str(exercise), str(tmp_path / "empty"))
    assert code == 2 and "no submissions" in err
    assert grade(str(exercise), str(tmp_path / "empty"), "--jobs", "0") == (
        2,
        "--jobs: needs 1 or more processes, not 0\n",
    )
    plain = tmp_path / "plain.toml"
    plain.write_text("[[events]]\ntime_s = 0.0\nset = {Run = true}\n", encoding="utf-8")
    code, err = grade(str(plain), str(tmp_path / "empty"))
    assert code == 2 and "not an exercise" in err


def test_plclab_sim_prints_each_criterion_and_json(tmp_path, capsys):
    exercise = bench(tmp_path)
    project = tmp_path / "motor_start_stop.toml"
    assert main(["sim", "--project", str(project), "--events", str(exercise)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("sim: 4 s of motor_start_stop on rig panel")
    assert lines[3].startswith(
        "PASS seal_in: min of rig.motor in 0.75..1.5 s = 1 (pass: >= 1); motor_start_stop.ld:"
    )
    assert lines[-1] == "motor_start_stop: start/stop with a seal-in contact: 8 of 8 criteria passed"
    assert main(["sim", "--project", str(project), "--events", str(exercise), "--json"]) == 0
    graded = json.loads(capsys.readouterr().out)
    assert (graded["passed"], graded["total"], graded["state"]) == (8, 8, "RUN")
    assert graded["checks"][2] | {"description": ""} == {
        "name": "seal_in", "description": "", "measure": "min of rig.motor in 0.75..1.5 s", "value": 1.0,
        "min": 1.0, "max": None, "pass": True,
    }  # fmt: skip


def test_a_rig_write_or_trace_the_rig_lacks_is_exit_2_before_the_run(tmp_path, capsys):
    exercise = bench(tmp_path)
    project = tmp_path / "motor_start_stop.toml"
    events = tmp_path / "press.toml"
    events.write_text("[[events]]\ntime_s = 0.1\nrig = {start = true}\n", encoding="utf-8")
    args = ["sim", "--project", str(project), "--duration", "1"]
    assert main([*args, "--events", str(events)]) == 2
    assert capsys.readouterr().err == (
        f"{events}: events[0].rig.start: not a coil or holding register of the rig "
        "(plclab plant --rig ... --print-map)\n"
    )  # DI0 is the button's contact: the hand is start_pressed
    assert main([*args, "--trace", "rig.nope"]) == 2
    assert "rig.nope: the rig has no point 'nope'" in capsys.readouterr().err
    assert main(["sim", "--project", str(project), "--events", str(exercise), "--duration", "3.9"]) == 2
    assert capsys.readouterr().err.endswith("check[3].window ends at 4 s, after the run (--duration 3.9 s)\n")
