"""The events file of `plclab sim --events`: scripted disturbances at given simulated times.

JSON or TOML by the file's suffix, read into frozen dataclasses before anything runs, so every
mistake is one sentence naming the file and the entry (`run.toml: events[2].time_s: ...`, entries
counted from 0). The actions are the operator panel's: a rod push, a cart push, a variable write,
a write to the rig's own registers (a panel button held down). What the names and values mean for
a given program is checked by `plclab sim` against the program.

An exercise is an events file with an `[exercise]` table (the project it runs on, its duration,
what to trace) and `[[check]]` criteria over the traced signals: `evaluate` grades a run's trace
against them, the same for `plclab sim` and `plclab grade` (docs/exercises.md).
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

PUSH_LIMIT = 32.767  # rad/s or N: the rig's push registers are signed 16-bit thousandths
DURATION_RANGE = (0.001, 65.535)  # s: the cart-push duration register is unsigned 16-bit ms
ACTIONS = ("push_rod", "push_cart", "set", "rig")
SUFFIXES = (".json", ".toml")


class EventsError(ValueError):
    """An events file that cannot be used; the message names the file and the entry."""


@dataclass(frozen=True)
class PushRod:
    """A rod push: the step of the rod's angular rate it causes (rad/s, positive raises theta)."""

    rate: float

    def __str__(self) -> str:
        return f"push_rod {self.rate:g} rad/s"


@dataclass(frozen=True)
class PushCart:
    """A cart push: `force` N on the cart for `duration` s."""

    force: float
    duration: float

    def __str__(self) -> str:
        return f"push_cart {self.force:g} N for {self.duration:g} s"


@dataclass(frozen=True)
class SetVariables:
    """Program variables written, in this order, at the start of the event's scan."""

    values: tuple[tuple[str, Any], ...]

    def __str__(self) -> str:
        return "set " + ", ".join(f"{name}={value}" for name, value in self.values)


@dataclass(frozen=True)
class WriteRig:
    """The rig's own points written by name (`plclab plant --print-map`), as the HMI or a hand does."""

    values: tuple[tuple[str, Any], ...]

    def __str__(self) -> str:
        return "rig " + ", ".join(f"{name}={value}" for name, value in self.values)


Action = PushRod | PushCart | SetVariables | WriteRig


@dataclass(frozen=True)
class Event:
    index: int  # the entry in the file, from 0
    time_s: float
    action: Action

    @property
    def where(self) -> str:
        return f"events[{self.index}]"


@dataclass(frozen=True)
class Events:
    path: Path
    events: tuple[Event, ...]  # in time order; events at the same time in file order
    exercise: Exercise | None = None  # the [exercise] table and its [[check]] criteria


def load_events(path: Path) -> Events:
    """Read and check an events file; EventsError names the file and the entry."""
    if path.suffix.lower() not in SUFFIXES:
        raise EventsError(f"{path}: an events file is .json or .toml (by its suffix)")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise EventsError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise EventsError(f"{path}: not UTF-8 text") from None
    return parse_events(_decode(path, text), path)


def _decode(path: Path, text: str) -> Any:
    if path.suffix.lower() == ".json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise EventsError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise EventsError(f"{path}: not valid TOML: {exc}") from None


def parse_events(data: Any, path: Path) -> Events:
    if isinstance(data, dict) and "exercise" in data:
        unknown = [key for key in data if key not in TOP_KEYS]
        if unknown:
            raise EventsError(f"{path}: unknown key `{unknown[0]}` (keys: {', '.join(TOP_KEYS)})")
        entries = data.get("events", [])
    elif not isinstance(data, dict) or set(data) != {"events"}:
        found = ", ".join(data) if isinstance(data, dict) and data else "nothing"
        raise EventsError(f"{path}: expected one key `events`, a list of entries (found {found})")
    else:
        entries = data["events"]
    if not isinstance(entries, list):
        raise EventsError(f"{path}: events: expected a list of entries, not {_kind(entries)}")
    events = [_event(entry, i, f"{path}: events[{i}]") for i, entry in enumerate(entries)]
    exercise = _exercise(data, path) if "exercise" in data else None
    return Events(path, tuple(sorted(events, key=lambda e: e.time_s)), exercise)


def _event(entry: Any, index: int, where: str) -> Event:
    if not isinstance(entry, dict):
        raise EventsError(f"{where}: expected a table with time_s and one of {', '.join(ACTIONS)}")
    for key in entry:
        if key != "time_s" and key not in ACTIONS:
            raise EventsError(f"{where}: unknown key `{key}` (keys: time_s, {', '.join(ACTIONS)})")
    if "time_s" not in entry:
        raise EventsError(f"{where}: time_s is missing (simulated seconds from the start)")
    time_s = _number(entry["time_s"], f"{where}.time_s")
    if time_s < 0.0:
        raise EventsError(f"{where}.time_s: {time_s:g} is before the start of the run (0 s)")
    actions = [key for key in ACTIONS if key in entry]
    if len(actions) != 1:
        raise EventsError(f"{where}: give exactly one of {', '.join(ACTIONS)} (found {len(actions)})")
    key = actions[0]
    value, here = entry[key], f"{where}.{key}"
    if key == "push_rod":
        action: Action = PushRod(_push(value, here, "rad/s"))
    elif key == "push_cart":
        action = _push_cart(value, here)
    elif key == "rig":
        if not isinstance(value, dict) or not value:
            raise EventsError(
                f"{here}: expected a table of the rig's points and values, e.g. {{start_pressed = true}}"
            )
        action = WriteRig(tuple(_flat(value, here)))
    else:
        if not isinstance(value, dict) or not value:
            raise EventsError(
                f'{here}: expected a table of variables and values, e.g. {{"pendulum.Stop" = true}}'
            )
        action = SetVariables(tuple(_flat(value, here)))
    return Event(index, time_s, action)


def _flat(table: dict[str, Any], where: str, prefix: str = "") -> list[tuple[str, Any]]:
    """Variable names with their values; TOML's dotted keys (pendulum.Stop = true) nest tables."""
    out = []
    for key, value in table.items():
        name = prefix + key
        if isinstance(value, dict):
            out += _flat(value, where, name + ".")
        elif isinstance(value, list):
            raise EventsError(f"{where}.{name}: expected one value, not a list")
        else:
            out.append((name, value))
    return out


def _push_cart(value: Any, where: str) -> PushCart:
    if not isinstance(value, dict) or set(value) != {"force_n", "duration_s"}:
        raise EventsError(
            f"{where}: expected a table with force_n and duration_s, e.g. {{force_n = 2.0, duration_s = 0.1}}"
        )
    duration = _number(value["duration_s"], f"{where}.duration_s")
    lo, hi = DURATION_RANGE
    if not lo <= duration <= hi:
        raise EventsError(f"{where}.duration_s: {duration:g} is outside {lo:g}..{hi:g} s")
    return PushCart(_push(value["force_n"], f"{where}.force_n", "N"), duration)


def _push(value: Any, where: str, unit: str) -> float:
    size = _number(value, where)
    if abs(size) > PUSH_LIMIT:
        raise EventsError(f"{where}: {size:g} {unit} is outside -{PUSH_LIMIT}..{PUSH_LIMIT} {unit}")
    return size


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise EventsError(f"{where}: expected a number, not {_kind(value)}")
    if not math.isfinite(value):
        raise EventsError(f"{where}: expected a finite number, not {value}")
    return float(value)


def _kind(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "a list"
    names = {bool: "a boolean", str: "a string", type(None): "null"}
    return f"{names.get(type(value), type(value).__name__)} ({value!r})"


# ---- exercises: the [exercise] table and its [[check]] criteria -------------------------------------

TOP_KEYS = ("exercise", "events", "check")
EXERCISE_KEYS = ("title", "project", "duration_s", "trace", "plant")
CHECK_KEYS = ("name", "description", "signal", "measure", "window", "reference", "target", "band",
              "versus", "min", "max")  # fmt: skip
VERSUS_KEYS = ("signal", "measure", "window", "reference")
# measure: what it makes of the samples in the window (booleans count as 0 and 1)
MEASURES = {
    "final": "the last sample",
    "mean": "the mean (of a boolean: the fraction of the time it is TRUE)",
    "rms": "the root mean square",
    "max": "the largest sample",
    "min": "the smallest sample",
    "peak": "the largest magnitude",
    "amplitude": "half the peak-to-peak",
    "overshoot": "the peak beyond `target`, % of the move from the window's first sample",
    "settling_time": "s from the window's start until the signal stays within `band` of `target`",
    "rises": "the number of FALSE-to-TRUE changes",
    "first_true": "s from the window's start to the first TRUE sample",
}
NEEDS_TARGET = ("overshoot", "settling_time")
BAND = 0.02  # settling_time's default band: 2 % of the move


@dataclass(frozen=True)
class Measure:
    """One number from a trace: `measure` of the summed `signal`s minus `reference` in `window`."""

    signal: tuple[str, ...]  # summed sample by sample (["Red", "Green", "Yellow"]: lamps lit)
    measure: str
    window: tuple[float, float]  # s from the start of the run, start included, end excluded
    reference: str | float | None = None  # subtracted: a number or another signal
    target: float | None = None
    band: float = BAND

    def names(self) -> tuple[str, ...]:
        return self.signal + ((self.reference,) if isinstance(self.reference, str) else ())

    def __str__(self) -> str:
        signal = " + ".join(self.signal)
        if self.reference is not None:
            signal = (
                f"{signal} - {self.reference:g}"
                if isinstance(self.reference, float)
                else f"{signal} - {self.reference}"
            )
        return f"{self.measure} of {signal} in {self.window[0]:g}..{self.window[1]:g} s"


@dataclass(frozen=True)
class Check:
    """A pass criterion: the measured value (or its ratio to `versus`) within min..max."""

    index: int
    name: str
    description: str  # one line, the source's words and section
    of: Measure
    versus: Measure | None = None  # the value is of / versus
    min: float | None = None
    max: float | None = None

    def names(self) -> tuple[str, ...]:
        return self.of.names() + (self.versus.names() if self.versus else ())

    def bounds(self) -> str:
        if self.min is not None and self.max is not None:
            return f"{self.min:g}..{self.max:g}"
        return f">= {self.min:g}" if self.min is not None else f"<= {self.max:g}"

    def __str__(self) -> str:
        return f"{self.of} / {self.versus}" if self.versus else str(self.of)


@dataclass(frozen=True)
class Exercise:
    title: str
    project: Path  # resolved against the exercise file's folder
    duration_s: float
    trace: tuple[str, ...]  # recorded beside what the checks read
    plant: dict[str, dict[str, Any]]  # rig overrides over the project's [sim.plant], as --set
    checks: tuple[Check, ...]

    def signals(self) -> tuple[str, ...]:
        """Every name the run must record: the trace, then what the checks read, each once."""
        names = list(self.trace) + [n for c in self.checks for n in c.names()]
        return tuple(dict.fromkeys(names))


@dataclass(frozen=True)
class Result:
    check: Check
    value: float | None  # None: the measure has no value (never TRUE, never settled, a 0 divisor)
    passed: bool

    def as_json(self) -> dict[str, Any]:
        c = self.check
        return {"name": c.name, "description": c.description, "measure": str(c), "value": self.value,
                "min": c.min, "max": c.max, "pass": self.passed}  # fmt: skip


def _exercise(data: dict[str, Any], path: Path) -> Exercise:
    table, where = data["exercise"], f"{path}: exercise"
    if not isinstance(table, dict):
        raise EventsError(f"{where}: expected a table, not {_kind(table)}")
    _known(table, EXERCISE_KEYS, where)
    for key in ("project", "duration_s"):
        if key not in table:
            raise EventsError(f"{where}: {key} is missing (keys: {', '.join(EXERCISE_KEYS)})")
    title = _text(table.get("title", path.stem), f"{where}.title")
    project = path.parent / _text(table["project"], f"{where}.project")
    duration = _number(table["duration_s"], f"{where}.duration_s")
    if duration <= 0.0:
        raise EventsError(f"{where}.duration_s: {duration:g} must be greater than 0")
    trace = _names(table.get("trace", []), f"{where}.trace")
    plant = table.get("plant", {})
    if not isinstance(plant, dict) or not all(isinstance(v, dict) for v in plant.values()):
        raise EventsError(f"{where}.plant: expected tables of rig parameters, e.g. plant.model.l_t = 0.07")
    checks = data.get("check", [])
    if not isinstance(checks, list) or not checks:
        raise EventsError(f"{path}: check: an exercise needs one or more [[check]] criteria")
    parsed = tuple(_check(entry, i, f"{path}: check[{i}]", duration) for i, entry in enumerate(checks))
    seen: set[str] = set()
    for c in parsed:
        if c.name in seen:
            raise EventsError(f"{path}: check[{c.index}].name: {c.name!r} is used twice")
        seen.add(c.name)
    return Exercise(title, project, duration, trace, plant, parsed)


def _check(entry: Any, index: int, where: str, duration: float) -> Check:
    if not isinstance(entry, dict):
        raise EventsError(f"{where}: expected a table with name, description, signal, measure, window")
    _known(entry, CHECK_KEYS, where)
    for key in ("name", "description", "signal", "measure", "window"):
        if key not in entry:
            raise EventsError(f"{where}: {key} is missing")
    name = _text(entry["name"], f"{where}.name")
    if not name.replace("_", "").isalnum():
        raise EventsError(f"{where}.name: {name!r}: letters, digits and _ only (it names a CSV column)")
    description = _text(entry["description"], f"{where}.description")
    if "\n" in description:
        raise EventsError(f"{where}.description: one line")
    of = _measure(entry, where, duration, None)
    versus = None
    if "versus" in entry:
        other = entry["versus"]
        if not isinstance(other, dict):
            raise EventsError(f"{where}.versus: expected a table with window (and signal, measure)")
        _known(other, VERSUS_KEYS, f"{where}.versus")
        if "window" not in other:
            raise EventsError(f"{where}.versus: window is missing")
        versus = _measure({**entry, **other}, f"{where}.versus", duration, of)
    bounds = [None if key not in entry else _number(entry[key], f"{where}.{key}") for key in ("min", "max")]
    if bounds == [None, None]:
        raise EventsError(f"{where}: give min, max or both (the value passes within them)")
    if None not in bounds and bounds[0] > bounds[1]:  # type: ignore[operator]
        raise EventsError(f"{where}: min {bounds[0]:g} is above max {bounds[1]:g}")
    return Check(index, name, description, of, versus, bounds[0], bounds[1])


def _measure(entry: dict[str, Any], where: str, duration: float, of: Measure | None) -> Measure:
    measure = _text(entry["measure"], f"{where}.measure")
    if measure not in MEASURES:
        raise EventsError(f"{where}.measure: {measure!r} is not one of {', '.join(MEASURES)}")
    signal = entry["signal"]
    signals = (signal,) if isinstance(signal, str) else _names(signal, f"{where}.signal")
    if not signals or not all(signals):
        raise EventsError(f"{where}.signal: name a traced variable or rig point (rig.NAME)")
    window = entry["window"]
    if not isinstance(window, list) or len(window) != 2:
        raise EventsError(f"{where}.window: expected [start_s, end_s]")
    start, end = (_number(v, f"{where}.window") for v in window)
    if not 0.0 <= start < end <= duration:
        raise EventsError(
            f"{where}.window: [{start:g}, {end:g}] must lie within the run (0..{duration:g} s), "
            "its start before its end"
        )
    reference = entry.get("reference")
    if reference is not None and not isinstance(reference, str):
        reference = _number(reference, f"{where}.reference")
    target = None
    if measure in NEEDS_TARGET:
        if "target" not in entry:
            raise EventsError(f"{where}: measure {measure} needs target (the value the step goes to)")
        target = _number(entry["target"], f"{where}.target")
    band = _number(entry.get("band", BAND), f"{where}.band")
    if not 0.0 < band < 1.0:
        raise EventsError(f"{where}.band: {band:g} is a fraction of the move, between 0 and 1")
    return Measure(signals, measure, (start, end), reference, target, band)


def _known(table: dict[str, Any], keys: tuple[str, ...], where: str) -> None:
    for key in table:
        if key not in keys:
            raise EventsError(f"{where}: unknown key `{key}` (keys: {', '.join(keys)})")


def _text(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise EventsError(f"{where}: expected a non-empty string, not {_kind(value)}")
    return value.strip()


def _names(value: Any, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) and v.strip() for v in value):
        raise EventsError(f'{where}: expected a list of names, e.g. ["Position1", "rig.motor"]')
    return tuple(v.strip() for v in value)


def evaluate(exercise: Exercise, times: list[float], columns: dict[str, list[Any]]) -> list[Result]:
    """Each check against a run: `times` (s from the start) and one list of samples per signal."""
    results = []
    for check in exercise.checks:
        value = _value(check.of, times, columns)
        if check.versus is not None and value is not None:
            other = _value(check.versus, times, columns)
            value = value / other if other else None
        passed = value is not None and math.isfinite(value)
        if passed and check.min is not None:
            passed = value >= check.min  # type: ignore[operator]
        if passed and check.max is not None:
            passed = value <= check.max  # type: ignore[operator]
        results.append(Result(check, value, passed))
    return results


def _value(m: Measure, times: list[float], columns: dict[str, list[Any]]) -> float | None:
    start, end = m.window
    picked = [i for i, t in enumerate(times) if start - 1e-9 <= t < end - 1e-9]
    if not picked:
        return None
    t = [times[i] - start for i in picked]
    y = [sum(float(columns[name][i]) for name in m.signal) for i in picked]
    if isinstance(m.reference, str):
        y = [v - float(columns[m.reference][i]) for v, i in zip(y, picked, strict=True)]
    elif m.reference is not None:
        y = [v - m.reference for v in y]
    kind = m.measure
    if kind == "final":
        return y[-1]
    if kind == "mean":
        return sum(y) / len(y)
    if kind == "rms":
        return math.sqrt(sum(v * v for v in y) / len(y))
    if kind in ("max", "min", "peak", "amplitude"):
        return {"max": max(y), "min": min(y), "peak": max(abs(v) for v in y),
                "amplitude": (max(y) - min(y)) / 2}[kind]  # fmt: skip
    if kind == "rises":
        high = [v > 0.5 for v in y]
        return float(sum(1 for a, b in zip(high, high[1:], strict=False) if b and not a))
    if kind == "first_true":
        return next((tt for tt, v in zip(t, y, strict=True) if v > 0.5), None)
    assert m.target is not None  # NEEDS_TARGET, checked by the parser
    move = m.target - y[0]
    if move == 0.0:
        return None
    if kind == "overshoot":
        return max(0.0, max((v - m.target) / move for v in y)) * 100.0
    out = [i for i, v in enumerate(y) if abs(v - m.target) > m.band * abs(move)]  # settling_time
    if not out:
        return 0.0
    return None if out[-1] == len(y) - 1 else t[out[-1] + 1]
