"""RETAIN variables across restarts and kills; corrupt or mismatched files are reported and ignored."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from plc_runtime.engine import Runtime, retain
from plc_runtime.io.setup import lockstep
from tests.conftest import REPO

from .conftest import write_project

SOURCE = """
PROGRAM MAIN
VAR RETAIN total : DINT; level : REAL := 0.5; END_VAR
VAR n : DINT; END_VAR
n := n + 1;
total := total + 1;
END_PROGRAM
"""
BODY = 'watch = false\n[retain]\nfile = "retain.json"\nperiod_s = 0.1\n[tags]\nport = 0\n[api]\nport = 0\n'


def run(project, seconds: float) -> Runtime:
    runtime = Runtime.from_project(project, lockstep=True)
    runtime.start()
    runtime.run_for(seconds)
    return runtime


def test_retain_values_come_back_after_a_restart_of_the_process(project, tmp_path):
    p = project(SOURCE, BODY)
    rt = run(p, 0.5)
    rt.write("level", 2.25)
    rt.step()
    rt.close()
    saved = json.loads((tmp_path / "retain.json").read_text())
    assert saved["variables"]["TOTAL"] == {"type": "DINT", "value": 51}
    rt = run(p, 0.1)
    assert rt.read("total") == 61 and rt.read("level") == 2.25 and rt.read("n") == 10
    assert rt.warnings == []
    rt.close()


def test_stop_saves_the_retain_values(project, tmp_path):
    p = project(SOURCE, BODY.replace("period_s = 0.1", "period_s = 3600"))
    rt = run(p, 0.2)
    rt.stop()
    path = tmp_path / "retain.json"

    def saved_total() -> int | None:
        return json.loads(path.read_text())["variables"]["TOTAL"]["value"] if path.exists() else None

    deadline = time.monotonic() + 5
    while saved_total() != 20:  # the first scan's periodic save had 1; STOP's is written in the background
        assert time.monotonic() < deadline, f"STOP did not save the retain values (file: {saved_total()})"
        time.sleep(0.02)
    rt.close()


def test_a_corrupt_retain_file_is_reported_and_ignored(project, tmp_path):
    p = project(SOURCE, BODY)
    (tmp_path / "retain.json").write_text('{"format": 1, "variables": {"TOTAL": ')
    rt = run(p, 0.1)
    assert rt.read("total") == 10
    assert any("corrupt" in w for w in rt.warnings)
    rt.close()


def test_a_retain_entry_whose_type_changed_is_reset(project, tmp_path):
    p = project(SOURCE, BODY)
    entries = {"TOTAL": {"type": "INT", "value": 5}, "LEVEL": {"type": "REAL", "value": 1.0}}
    (tmp_path / "retain.json").write_text(json.dumps({"format": 1, "program": "MAIN", "variables": entries}))
    rt = run(p, 0.01)
    assert rt.read("total") == 1 and rt.read("level") == 1.0
    assert any("TOTAL was saved as INT but is now DINT" in w for w in rt.warnings)
    rt.close()


def test_retain_values_are_kept_by_path_and_type_whatever_the_program_is_called(project, tmp_path):
    p = project(SOURCE, BODY)
    entries = {"TOTAL": {"type": "DINT", "value": 500}, "LEVEL": {"type": "REAL", "value": 0.75}}
    saved = {"format": 1, "saved_at": 1.0, "variables": entries}
    (tmp_path / "retain.json").write_text(json.dumps({**saved, "program": "MIXER"}))  # the old format's name
    rt = run(p, 0.01)
    assert rt.read("total") == 501 and rt.read("level") == 0.75 and rt.warnings == []
    rt.close()


def test_a_deploy_renaming_the_program_keeps_its_retain_values(project, tmp_path):
    p = project(SOURCE, BODY)
    rt = run(p, 0.1)
    path = next(iter(rt.sources()))
    report = rt.deploy({path: SOURCE.replace("PROGRAM MAIN", "PROGRAM COUNTER")})
    assert report.ok and "TOTAL" in report.kept and report.reset == []
    assert rt.read("total") == 10
    rt.run_for(0.1)
    rt.close()
    assert json.loads((tmp_path / "retain.json").read_text())["variables"]["TOTAL"]["value"] == 20


def test_retain_survives_kill_9_of_a_real_time_runtime(project, tmp_path):
    path = write_project(tmp_path, SOURCE, BODY, port=1)  # the device is unreachable: it keeps running
    proc = subprocess.Popen(
        [sys.executable, "-m", "plc_runtime.cli", "runtime", "--project", str(path)],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    retain = tmp_path / "retain.json"
    try:
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and proc.poll() is None:
            if retain.exists() and json.loads(retain.read_text())["variables"]["TOTAL"]["value"] >= 30:
                break
            time.sleep(0.05)
        else:
            raise AssertionError(f"no retain save: {proc.stderr.read() if proc.poll() is not None else ''}")
        time.sleep(0.37)  # let a few saves and renames happen, then kill at an arbitrary moment
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    saved = json.loads(retain.read_text())["variables"]["TOTAL"]["value"]  # whole, never half-written
    assert saved >= 30
    rt = run(project(SOURCE, BODY), 0.01)
    assert rt.read("total") == saved + 1 and rt.warnings == []
    rt.close()


def test_a_simulation_neither_restores_nor_saves_retain(project, tmp_path):
    (tmp_path / "retain.json").write_text(
        '{"format": 1, "variables": {"TOTAL": {"type": "DINT", "value": 9}}}'
    )
    bench = lockstep(project(SOURCE, BODY))
    bench.runtime.start()
    bench.runtime.run_for(0.05)
    bench.runtime.close()
    assert bench.runtime.read("total") == 5
    assert "9" in (tmp_path / "retain.json").read_text()


def test_a_retain_save_that_cannot_replace_its_file_leaves_no_temporary_file(tmp_path):
    target = tmp_path / "retain.json"
    target.mkdir()  # a directory where the file should be: the rename fails
    snapshot = retain.Snapshot(1.0, {"TOTAL": ("DINT", 3)})
    with pytest.raises(OSError):
        retain.save(target, snapshot)
    assert [p.name for p in tmp_path.iterdir()] == ["retain.json"]
    target.rmdir()
    retain.save(target, snapshot)
    assert retain.load(target, []) == snapshot and [p.name for p in tmp_path.iterdir()] == ["retain.json"]


GLOBALS = """
CONFIGURATION C
VAR_GLOBAL RETAIN kept : DINT := 100; END_VAR
VAR_GLOBAL fresh : DINT := 10; END_VAR
RESOURCE R ON PLC
    TASK t (INTERVAL := T#10ms);
    PROGRAM p WITH t : MAIN;
END_RESOURCE
END_CONFIGURATION
PROGRAM MAIN
VAR_EXTERNAL kept, fresh : DINT; END_VAR
kept := kept + 1;
fresh := fresh + 1;
END_PROGRAM
"""


def test_a_retain_global_starts_at_its_initial_value_and_keeps_its_value_across_a_restart(project):
    p = project(GLOBALS, BODY)
    rt = run(p, 0.1)
    assert rt.read("kept") == 110 and rt.read("fresh") == 20  # 10 scans from the initial values
    rt.close()
    rt = run(p, 0.1)
    assert rt.read("kept") == 120 and rt.read("fresh") == 20  # the warm restart keeps only RETAIN
    rt.close()
