"""The Experiment 5 exercise files' criteria, graded in lockstep: the shipped programs pass them, and
the 505's stable design on the unstable counterweight fails them (the criteria can tell)."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from plc_runtime.commands.runtime_sim import play
from plc_runtime.project import Retain, load_project
from plc_runtime.sim_events import load_events

PROGRAMS = Path(__file__).resolve().parents[2] / "ladder_programs"


def grade(tmp_path: Path, name: str, overrides: dict | None = None) -> dict[str, tuple[float | None, bool]]:
    script = load_events(PROGRAMS / "exercises" / f"{name}.toml")
    exercise = script.exercise
    assert exercise is not None
    project_name = exercise.project.stem
    for file in (f"{project_name}.toml", f"{project_name}.st", "ecp_trajectory.st"):
        shutil.copy(PROGRAMS / file, tmp_path / file)
    # A scan budget for a loaded machine: the watchdog is wall-clock time even in lockstep.
    project = dataclasses.replace(load_project(tmp_path / f"{project_name}.toml"), retain=Retain(None),
                                  watchdog_factor=1000.0)  # fmt: skip
    run = play(project, script, exercise.duration_s, overrides or exercise.plant, [])
    assert run.fault is None
    return {r.check.name: (r.value, r.passed) for r in run.results}


@pytest.mark.parametrize("name", ["ecp220_step", "ecp220_ramp", "ecp505_stable", "ecp505_unstable"])
def test_the_shipped_programs_pass_the_exercise(tmp_path, name):
    results = grade(tmp_path, name)
    assert [n for n, (_, ok) in results.items() if not ok] == []


def test_the_step_exercise_shows_the_saturation_and_c2s_overshoot(tmp_path):
    results = grade(tmp_path, "ecp220_step")
    assert results["saturated_at_10v"][0] == pytest.approx(10.0, abs=1e-3)
    assert results["c2_overshoot"][0] == pytest.approx(81.0, abs=3.0)  # docs/ecp-experiment5.md: 3623 counts


def test_the_stable_design_on_the_unstable_counterweight_fails(tmp_path):
    results = grade(tmp_path, "ecp505_stable", {"model": {"l_t": 0.07}})
    assert not (results["balanced"][1] and results["holds_the_jog"][1])
