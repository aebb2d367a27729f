"""The exercise file's [exercise] table and [[check]] criteria (plc_runtime/sim_events.py): what each
measure makes of a trace, and every mistake one sentence naming the file and the check."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from plc_runtime.sim_events import EventsError, evaluate, load_events, parse_events

EXERCISE = """
[exercise]
project = "bench.toml"
duration_s = 2.0
"""


def exercise(checks: str, tmp_path: Path):
    text = EXERCISE + checks
    return parse_events(tomllib.loads(text), tmp_path / "ex.toml").exercise


def grade(checks: str, tmp_path: Path, t: list[float], **columns: list[float]):
    ex = exercise(checks, tmp_path)
    return [(r.value, r.passed) for r in evaluate(ex, t, columns)]


T = [i * 0.1 for i in range(20)]  # 0.0 .. 1.9 s
STEP = [0.0, 50.0, 90.0, 115.0, 108.0, 103.0, 101.0] + [100.0] * 13  # a step to 100 with 15 % overshoot


def check(measure: str, signal: str = "y", window: str = "[0.0, 2.0]", **extra: object) -> str:
    signal = signal if signal.startswith("[") else f'"{signal}"'
    lines = [f'name = "c{len(extra)}{measure}"', 'description = "d"', f"signal = {signal}",
             f'measure = "{measure}"', f"window = {window}"]  # fmt: skip
    lines += [f"{k} = {v}" for k, v in extra.items()]
    return "\n[[check]]\n" + "\n".join(lines) + "\n"


def test_the_step_measures(tmp_path):
    checks = (
        check("overshoot", target=100.0, max=20)
        + check("settling_time", target=100.0, band=0.02, max=0.5)
        + check("final", min=99, max=101)
        + check("peak", window="[0.5, 2.0]", reference="100.0", max=3)
    )
    got = grade(checks, tmp_path, T, y=STEP)
    assert got[0] == (pytest.approx(15.0), True)
    assert got[1] == (pytest.approx(0.6), False)  # the last sample outside 98..102 is at 0.5 s
    assert got[2] == (100.0, True)
    assert got[3] == (pytest.approx(3.0), True)  # |y - 100| from 0.5 s: 3, 1, 0, ...


def test_boolean_measures_and_sums(tmp_path):
    a = [i % 4 < 2 for i in range(20)]  # TRUE, TRUE, FALSE, FALSE, ...
    b = [not v for v in a]
    checks = (
        check("rises", signal="a", min=4, max=4)
        + check("mean", signal="a", min=0.5, max=0.5)
        + check("first_true", signal="b", min=0.2, max=0.2)
        + check("max", signal='["a", "b"]', max=1)
        + check("min", signal='["a", "b"]', min=1)
    )
    assert [ok for _, ok in grade(checks, tmp_path, T, a=a, b=b)] == [True] * 5


def test_versus_is_a_ratio_of_two_windows_and_no_value_fails(tmp_path):
    y = [1.0, -1.0] * 5 + [4.0, -4.0] * 5  # amplitude 1, then 4
    checks = (
        check("amplitude", window="[0.0, 1.0]", versus="{window = [1.0, 2.0]}", max=0.3)
        + check("first_true", signal="never", max=1.0)
        + check("settling_time", target=0.0, max=1.0)  # never settles: oscillates to the end
    )
    got = grade(checks, tmp_path, T, y=y, never=[False] * 20)
    assert got == [(pytest.approx(0.25), True), (None, False), (None, False)]


@pytest.mark.parametrize(
    ("checks", "message"),
    [
        (check("median", max=1), "check[0].measure: 'median' is not one of final, mean"),
        (check("overshoot", max=1), "check[0]: measure overshoot needs target"),
        (
            check("final", window="[1.0, 3.0]", max=1),
            "check[0].window: [1, 3] must lie within the run (0..2 s)",
        ),
        (check("final"), "check[0]: give min, max or both"),
        (check("final", max=1) + check("final", min=2), "check[1].name: 'c1final' is used twice"),
        (check("final", max=1, min=2), "check[0]: min 2 is above max 1"),
        (check("final", max=1, colour='"red"'), "check[0]: unknown key `colour`"),
        ("", "check: an exercise needs one or more [[check]] criteria"),
    ],
)
def test_a_mistake_is_one_sentence_naming_the_check(tmp_path, checks, message):
    with pytest.raises(EventsError) as err:
        exercise(checks, tmp_path)
    assert str(err.value).startswith(f"{tmp_path / 'ex.toml'}: {message}")


def test_an_exercise_resolves_its_project_and_keeps_its_events(tmp_path):
    path = tmp_path / "ex.toml"
    events = "[[events]]\ntime_s = 0.5\nrig = {start_pressed = true}\n"
    text = EXERCISE + "plant.motor.overload_trip_s = 0.5\n" + events + check("final", max=1)
    path.write_text(text, encoding="utf-8")
    script = load_events(path)
    assert script.exercise is not None and script.exercise.project == tmp_path / "bench.toml"
    assert script.exercise.plant == {"motor": {"overload_trip_s": 0.5}}
    assert str(script.events[0].action) == "rig start_pressed=True"
    plain = tmp_path / "plain.toml"
    plain.write_text(
        '[[events]]\ntime_s = 0.0\nset = {Run = true}\n[[check]]\nname = "x"\n', encoding="utf-8"
    )
    with pytest.raises(EventsError, match="expected one key `events`"):
        load_events(plain)  # criteria without an [exercise] are a mistake, not ignored
