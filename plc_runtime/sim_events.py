"""The events file of `plclab sim --events`: scripted disturbances at given simulated times.

JSON or TOML by the file's suffix, read into frozen dataclasses before anything runs, so every
mistake is one sentence naming the file and the entry (`run.toml: events[2].time_s: ...`, entries
counted from 0). The actions are the operator panel's: a rod push, a cart push, a variable write.
What the names and values mean for a given program is checked by `plclab sim` against the program.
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
ACTIONS = ("push_rod", "push_cart", "set")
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


Action = PushRod | PushCart | SetVariables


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
    if not isinstance(data, dict) or set(data) != {"events"}:
        found = ", ".join(data) if isinstance(data, dict) and data else "nothing"
        raise EventsError(f"{path}: expected one key `events`, a list of entries (found {found})")
    entries = data["events"]
    if not isinstance(entries, list):
        raise EventsError(f"{path}: events: expected a list of entries, not {_kind(entries)}")
    events = [_event(entry, i, f"{path}: events[{i}]") for i, entry in enumerate(entries)]
    return Events(path, tuple(sorted(events, key=lambda e: e.time_s)))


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
