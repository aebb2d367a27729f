"""`plclab grade` on the ECP 220: a trainee's ecp220_pid.st takes the place of the project's main
program and keeps its library (ecp_trajectory.st); a folder may bring its own copy of the library."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

from plc_runtime.cli import main

PROGRAMS = Path(__file__).resolve().parents[2] / "ladder_programs"

EXERCISE = """
[exercise]
title = "C1 on a 2000-count step"
project = "ecp220_pid.toml"
duration_s = 2.5
trace = ["Position1", "Commanded"]

[[events]]
time_s = 0.0
set = {Controller = 1, Trajectory = 1, StepCounts = 2000.0, DwellS = 2.0, Run = true}

[[check]]
name = "settles"
description = 'sec. 1.1.2 item 5: "resposta a um degrau de amplitude 2000 counts": on it by the end'
signal = "Position1"
reference = "Commanded"
measure = "peak"
window = [1.7, 2.0]
max = 10
"""


def test_submissions_replace_the_main_program_and_keep_the_library(tmp_path, capsys):
    for name in ("ecp220_pid.toml", "ecp220_pid.st", "ecp_trajectory.st"):
        shutil.copy(PROGRAMS / name, tmp_path / name)
    exercise = tmp_path / "c1_step.toml"
    exercise.write_text(EXERCISE, encoding="utf-8")
    shipped = (PROGRAMS / "ecp220_pid.st").read_text(encoding="utf-8")
    soft = shipped.replace("KP : LREAL := 0.08;", "KP : LREAL := 0.01;")
    assert soft != shipped
    class_ = tmp_path / "class"
    (class_ / "dora").mkdir(parents=True)
    (class_ / "alice.st").write_text(shipped, encoding="utf-8")  # another name: the main program
    (class_ / "bob.st").write_text(soft, encoding="utf-8")
    (class_ / "dora" / "ecp220_pid.st").write_text(shipped, encoding="utf-8")
    trajectory = (PROGRAMS / "ecp_trajectory.st").read_text(encoding="utf-8")
    broken = trajectory + "\nFUNCTION_BLOCK BROKEN\nVAR x : INT; END_VAR\nx := ;\nEND_FUNCTION_BLOCK\n"
    (class_ / "dora" / "ecp_trajectory.st").write_text(broken, encoding="utf-8")
    out = tmp_path / "grades"
    assert main(["grade", str(exercise), str(class_), "--jobs", "2", "--out", str(out)]) == 0
    rows = {r["trainee"]: r for r in csv.DictReader((out / "results.csv").open(encoding="utf-8"))}
    assert [(t, r["settles_pass"], r["error"]) for t, r in rows.items()] == [
        ("alice", "1", ""), ("bob", "0", ""), ("dora", "0", rows["dora"]["error"]),
    ]  # fmt: skip
    assert float(rows["bob"]["settles"]) > 10  # a soft Kp: far from 2000 counts at the dwell's end
    assert rows["dora"]["error"].startswith("dora/ecp_trajectory.st:")  # dora's own library was used
