"""Every shipped exercise file parses, runs its own project in lockstep and is passed by the program
it ships with: the criteria grade what the programs promise (a wrong program failing them is
tests/ladder/test_grade.py's and tests/control/test_ecp_exercises.py's)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from plc_runtime.commands.runtime_sim import play
from plc_runtime.project import load_project
from plc_runtime.sim_events import load_events

PROGRAMS = Path(__file__).resolve().parents[2] / "ladder_programs"
EXERCISES = sorted((PROGRAMS / "exercises").glob("*.toml"))
LADDER = ("motor_start_stop", "two_hand_start", "traffic_light", "parts_counter")


def test_every_toml_exercise_file_is_an_exercise_with_quoted_criteria():
    assert len(EXERCISES) == 10
    for path in EXERCISES:
        exercise = load_events(path).exercise
        assert exercise is not None, path
        assert exercise.project.is_file(), path
        for check in exercise.checks:
            assert '"' in check.description, (path, check.name)  # the source's own words, quoted
            assert check.description.startswith(("sec. ", f"{exercise.project.stem}.ld: ")), (
                path,
                check.name,
            )


@pytest.mark.parametrize("name", LADDER)
def test_a_ladder_exercise_is_passed_by_its_program(tmp_path, name):
    for file in (f"{name}.toml", f"{name}.ld"):
        shutil.copy(PROGRAMS / file, tmp_path / file)
    script = load_events(PROGRAMS / "exercises" / f"{name}.toml")
    assert script.exercise is not None
    project = load_project(tmp_path / f"{name}.toml")
    run = play(project, script, script.exercise.duration_s, script.exercise.plant, [])
    failed = [(r.check.name, r.value) for r in run.results if not r.passed]
    assert failed == [] and run.fault is None
