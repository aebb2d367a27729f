"""The live view of SFC charts: each chart laid out once per deploy, its steps' flags read at view time.

The layout is the one the PLCopen export writes (`lang.plcopen.sfc_writer`): a chart imported
from an editor is drawn where the editor drew it, a chart written in ST on the export's grid. The
browser draws it from plain shapes (boxes, bars, wires); the server sends the shapes and, for one
running instance, each step's `X` (active) and `T` (time active), read through the variable
access as `<instance>.<STEP>.X` and `<instance>.<STEP>.T` like any other variable, so the view
shows what `plclab exec --print` and the tag server show. docs/hmi-screens.md (SFC) says what is drawn.
"""

from __future__ import annotations

import threading
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import PurePath

from plc_runtime.lang import ast, st_text
from plc_runtime.lang.compiler import FRONT_ENDS, Compiled
from plc_runtime.lang.diagnostics import Diagnostics
from plc_runtime.lang.parser import parse
from plc_runtime.lang.plcopen.sfc_writer import draw_chart
from plc_runtime.lang.plcopen.tree import NS
from plc_runtime.lang.types import FbT
from plc_runtime.lang.values import format_time
from plc_runtime.loader import Instance, UnknownVariable
from plc_runtime.views.flow import program_objects

MARGIN = 20  # around the chart
CONDITION_W = 7  # px per character of a transition's condition, written right of its bar


class NotChart(LookupError):
    """The file holds no SFC chart the view can draw."""

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class StepBox:
    name: str
    initial: bool
    x: float
    y: float
    w: float
    h: float


@dataclass(frozen=True)
class TransitionBar:
    """A transition: its bar's centre top (x, y), its name (a named transition) and condition text."""

    index: int
    name: str | None
    condition: str
    priority: int | None
    sources: list[str]
    targets: list[str]
    x: float
    y: float


@dataclass(frozen=True)
class ActionRow:
    action: str
    qualifier: str
    duration: str | None
    indicator: str | None


@dataclass(frozen=True)
class ActionBlock:
    step: str
    x: float
    y: float
    w: float
    h: float
    rows: list[ActionRow]


@dataclass(frozen=True)
class Bar:
    """A divergence or convergence: `simultaneous` ones are drawn as double lines."""

    kind: str  # selectionDivergence, selectionConvergence, simultaneousDivergence, ...
    x: float
    y: float
    w: float


@dataclass(frozen=True)
class Jump:
    target: str
    x: float
    y: float
    w: float
    h: float


@dataclass(frozen=True)
class ChartLayout:
    """What the browser draws for one chart POU; `wires` are polylines of (x, y) points."""

    pou: str
    kind: str
    width: float
    height: float
    steps: list[StepBox]
    transitions: list[TransitionBar]
    actions: list[ActionBlock]
    bars: list[Bar]
    jumps: list[Jump]
    wires: list[list[tuple[float, float]]]


@dataclass
class _Shapes:
    steps: list[StepBox] = field(default_factory=list)
    transitions: list[TransitionBar] = field(default_factory=list)
    actions: list[ActionBlock] = field(default_factory=list)
    bars: list[Bar] = field(default_factory=list)
    jumps: list[Jump] = field(default_factory=list)
    wires: list[list[tuple[float, float]]] = field(default_factory=list)


@dataclass(frozen=True)
class StepState:
    """A step's flags now; None when the running program has no such variable (`why` says so)."""

    active: bool | None
    elapsed_us: int | None
    why: str = ""

    @property
    def elapsed(self) -> str | None:
        return format_time(self.elapsed_us) if self.elapsed_us is not None else None


def _num(node: ET.Element, name: str) -> float:
    return float(node.get(name, "0"))


def _at(node: ET.Element) -> tuple[float, float]:
    pos = node.find(f"{{{NS}}}position")
    return (_num(pos, "x"), _num(pos, "y")) if pos is not None else (0.0, 0.0)


def layout(pou: ast.Pou) -> ChartLayout:
    """The shapes of the POU's chart, from the export's drawing of it."""
    sfc = pou.sfc
    if sfc is None:
        raise NotChart(f"{pou.name} is not an SFC chart")
    body, keys = draw_chart(sfc)
    by_id = {v: k for k, v in keys.items()}
    steps = {s.name: s for s in sfc.steps}
    drawn = _Shapes()
    right = bottom = 0.0
    for node in body:
        tag = node.tag.split("}", 1)[1]
        key = by_id.get(node.get("localId", ""), "")
        (x, y), w, h = _at(node), _num(node, "width"), _num(node, "height")
        text_w = 0.0
        if tag == "step":
            name = key.split(" ", 1)[1]
            drawn.steps.append(StepBox(name, steps[name].initial, x, y, w, h))
        elif tag == "transition":
            k = int(key.split(" ", 1)[1])
            t = sfc.transitions[k]
            condition = (
                st_text.expr(t.condition) if t.condition is not None else " ".join(st_text.statements(t.body))
            )
            bar = TransitionBar(k, t.name, condition, t.priority, t.sources, t.targets, x + w / 2, y)
            drawn.transitions.append(bar)
            label = f"{t.name or ''}: {condition}  (priority {t.priority})"  # as long as the browser's
            text_w = 20 + CONDITION_W * len(label)
        elif tag == "actionBlock":
            name = key.split(" ", 1)[1]
            rows = [
                ActionRow(
                    a.action, a.qualifier, st_text.expr(a.duration) if a.duration else None, a.indicator
                )
                for a in steps[name].actions
            ]
            drawn.actions.append(ActionBlock(name, x, y, w, h, rows))
        elif tag == "jumpStep":
            drawn.jumps.append(Jump(node.get("targetName", ""), x, y, w, h))
        else:
            drawn.bars.append(Bar(tag, x, y, w))
        right, bottom = max(right, x + w + text_w), max(bottom, y + h)
        for link in node.iter(f"{{{NS}}}connection"):
            points = [(_num(p, "x"), _num(p, "y")) for p in link.iter(f"{{{NS}}}position")]
            drawn.wires.append(points)
    return ChartLayout(
        pou.name,
        pou.kind,
        right + MARGIN,
        bottom + MARGIN + 20,
        drawn.steps,
        drawn.transitions,
        drawn.actions,
        drawn.bars,
        drawn.jumps,
        drawn.wires,
    )


def chart_pous(compiled: Compiled, path: str) -> list[ast.Pou]:
    """The chart POUs of source `path` (a key of `compiled.sources`), parsed again from its text."""
    text = compiled.sources.get(path)
    if text is None:
        raise NotChart(f"{path} is not a file of the running program")
    front_end = FRONT_ENDS.get(PurePath(path).suffix.lower(), parse)
    unit = front_end(text, path, Diagnostics())
    pous = [p for p in unit.pous if p.sfc is not None]
    if not pous:
        raise NotChart(f"{path} holds no SFC chart")
    return pous


def chart_instances(chart: ChartLayout, instance: Instance) -> list[str]:
    """Where the chart runs: a PROGRAM's instances by name, a FUNCTION_BLOCK's by variable path
    (`MAIN.LIGHTS`), in the order the variables are listed."""
    if chart.kind == "PROGRAM":
        return list(program_objects(instance, chart.pou))
    found: list[str] = []
    seen: set[str] = set()
    for entry in instance.variables():
        parts = entry.path.split(".")
        for k in range(1, len(parts)):
            path = ".".join(parts[:k])
            if path in seen:
                continue
            seen.add(path)
            try:
                t = instance.type_of(path)
            except UnknownVariable:  # a program instance's name is no variable
                continue
            if isinstance(t, FbT) and t.name.upper() == chart.pou:
                found.append(path)
    return found


def step_states(chart: ChartLayout, instance: Instance, where: str) -> dict[str, StepState]:
    """Each step's X and T in the instance at `where` (a program instance or an FB instance's
    path), read as the variables `<where>.<STEP>.X` and `.T` (just `<STEP>.X` for a program
    when the project has no configuration and names variables alone)."""
    alone = instance.relative and chart.kind == "PROGRAM"
    prefix = "" if alone else f"{where}."
    states = {}
    for step in chart.steps:
        try:
            active = instance.read(f"{prefix}{step.name}.X")
            elapsed = instance.read(f"{prefix}{step.name}.T")
        except UnknownVariable as exc:
            states[step.name] = StepState(None, None, f"{prefix}{step.name}.X cannot be read ({exc})")
            continue
        states[step.name] = StepState(
            bool(active) if isinstance(active, bool) else None,
            int(elapsed) if isinstance(elapsed, int) and not isinstance(elapsed, bool) else None,
        )
    return states


class ChartViews:
    """The chart layouts of one runtime by file, each built on first use and again after a deploy
    (a new `Compiled`); one build at a time, so browsers polling together lay it out once."""

    def __init__(self) -> None:
        self._views: dict[str, tuple[Compiled, list[ChartLayout]]] = {}
        self._instances: dict[str, tuple[Compiled, list[str]]] = {}
        self._lock = threading.Lock()

    def get(self, compiled: Compiled, path: str) -> list[ChartLayout]:
        with self._lock:
            cached = self._views.get(path)
            if cached is None or cached[0] is not compiled:
                cached = (compiled, [layout(p) for p in chart_pous(compiled, path)])
                self._views[path] = cached
            return cached[1]

    def instances(self, compiled: Compiled, chart: ChartLayout, instance: Instance) -> list[str]:
        """`chart_instances`, found once per deploy (a FUNCTION_BLOCK's search walks every variable)."""
        with self._lock:
            cached = self._instances.get(chart.pou)
            if cached is None or cached[0] is not compiled:
                cached = (compiled, chart_instances(chart, instance))
                self._instances[chart.pou] = cached
            return cached[1]
