"""A POU's chart (`ast.Sfc`) as a PLCopen XML `<SFC>` body with its `<actions>` and `<transitions>`.

Steps go one under the other in the order declared, each with its action block to its right; a
step's transitions stand side by side under it (behind a selection divergence when there are
several), a transition to several steps opens a simultaneous divergence, several steps into one
transition meet in a simultaneous convergence. A transition reaches the step drawn right after its
step directly (through a selection convergence when several do); any other target is a jump. An
imported chart keeps its editor's positions (`Sfc.layout`) and its jumps. Every connection carries
its end points, with right-angle bends, so editors draw the wires as written.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from plc_runtime.lang import ast, st_text
from plc_runtime.lang.plcopen.sfc import INLINE
from plc_runtime.lang.plcopen.tree import NS, XHTML, sub

STEP_W, STEP_H = 100, 30
TRANS_W, TRANS_H = 20, 2
JUMP_W, JUMP_H = 12, 13
ACTIONS_W, ACTION_H = 160, 30
COLUMN = 320  # between the branches under one step (a step and its action block fit in one)
ROW = 170  # from one step to the next, more when its action block is taller
LEFT, TOP = 40, 20

Point = tuple[float, float]
Box = tuple[float, float, float, float]  # x, y, width, height


@dataclass
class _Out:
    """An element's output wires start from: its localId and where the point is on the page."""

    ref: str
    at: Point


@dataclass
class _ChartWriter:
    ids: int = 0
    body: ET.Element = field(default_factory=lambda: ET.Element(f"{{{NS}}}SFC"))
    keys: dict[str, str] = field(default_factory=dict)  # "step NAME", "transition K", ... -> localId

    def new_id(self) -> str:
        self.ids += 1
        return str(self.ids)

    def element(
        self, tag: str, at: Point, width: float, height: float, key: str = "", **attrs: str
    ) -> ET.Element:
        node = sub(self.body, tag, localId=self.new_id(), height=_n(height), width=_n(width), **attrs)
        sub(node, "position", x=_n(at[0]), y=_n(at[1]))
        if key:
            self.keys[key] = node.attrib["localId"]
        return node


def _n(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else str(value)


def _wire(node: ET.Element, at: Point, rel: Point, sources: list[_Out]) -> None:
    """An input point at `at` (relative `rel` in its element) wired to `sources`."""
    point = sub(node, "connectionPointIn")
    sub(point, "relPosition", x=_n(rel[0]), y=_n(rel[1]))
    for src in sources:
        link = sub(point, "connection", refLocalId=src.ref)
        (x, y), (sx, sy) = at, src.at
        turn = y - 10 if sy < y else sy + 10
        points = [at, src.at] if x == sx else [at, (x, turn), (sx, turn), src.at]
        for px, py in points:
            sub(link, "position", x=_n(px), y=_n(py))


def _out(node: ET.Element, rel: Point, tag: str = "connectionPointOut", **attrs: str) -> None:
    sub(sub(node, tag, **attrs), "relPosition", x=_n(rel[0]), y=_n(rel[1]))


# the schema requires a formalParameter on a step's and a divergence's outputs (Beremiz writes "")
PIN = {"formalParameter": ""}


def _st(holder: ET.Element, text: str) -> None:
    ET.SubElement(sub(holder, "ST"), f"{{{XHTML}}}p").text = text


def write_chart(pou: ET.Element, sfc: ast.Sfc) -> None:
    """The POU's `<actions>`, `<transitions>` and `<body><SFC>`, after its interface."""
    inline = _inline(sfc)
    actions = sub(pou, "actions")
    for action in sfc.actions:
        if action.name not in inline:
            _st(
                sub(sub(actions, "action", name=action.name), "body"),
                "\n".join(st_text.statements(action.body)),
            )
    transitions = sub(pou, "transitions")
    written: set[str] = set()  # a name the chart uses twice has one entry
    for t in sfc.transitions:
        if t.name is not None and t.name not in written:
            written.add(t.name)
            text = f":= {st_text.expr(t.condition)};" if t.condition is not None else ""
            text = text or "\n".join(st_text.statements(t.body))
            _st(sub(sub(transitions, "transition", name=t.name), "body"), text)
    body, _ = draw_chart(sfc)
    sub(pou, "body").append(body)


def draw_chart(sfc: ast.Sfc) -> tuple[ET.Element, dict[str, str]]:
    """The `<SFC>` body, and the localId of each element by the keys of `Sfc.layout`."""
    inline = _inline(sfc)
    chart = _ChartWriter()
    _ChartLayout(sfc, chart, {a.name: a for a in sfc.actions if a.name in inline}).draw()
    return chart.body, chart.keys


def _inline(sfc: ast.Sfc) -> set[str]:
    """The actions to write inside their step's action block: those named `<STEP>_INLINE<n>` (the
    n-th such of the step) that only that association uses, as the reader names inline actions."""
    uses: dict[str, int] = {}
    for step in sfc.steps:
        for a in step.actions:
            uses[a.action] = uses.get(a.action, 0) + 1
    found = set()
    for step in sfc.steps:
        count = 0
        for a in step.actions:
            if a.action == f"{step.name}{INLINE}{count + 1}" and uses[a.action] == 1:
                count += 1
                found.add(a.action)
    return found & {a.name for a in sfc.actions}


class _ChartLayout:
    def __init__(self, sfc: ast.Sfc, chart: _ChartWriter, inline: dict[str, ast.Action]) -> None:
        self.sfc = sfc
        self.chart = chart
        self.inline = inline
        self.layout = sfc.layout
        self.step_at: dict[str, Box] = {}
        self.trans_at: dict[int, Point] = {}  # the transition's centre top
        # the transitions leaving each step, by the step they are drawn under (their first source)
        self.leaving: dict[str, list[int]] = {s.name: [] for s in sfc.steps}
        self.owned: dict[str, list[int]] = {s.name: [] for s in sfc.steps}
        self.branches: dict[tuple[str, int], _Out] = {}  # (step, transition) -> its divergence's output
        self.cell: dict[tuple[int, int], tuple[int, int]] = {}  # (transition, target) -> the cell below
        self.cells: dict[str, tuple[int, int]] = {}  # step -> its (row, column)
        for k, t in enumerate(sfc.transitions):
            for name in t.sources:
                self.leaving.setdefault(name, []).append(k)
            if t.sources and t.sources[0] in self.owned:
                self.owned[t.sources[0]].append(k)
        self.place()

    # ---- where everything goes -------------------------------------------------------------------

    def place(self) -> None:
        """Steps on a grid of rows and columns: each in the row under the step it follows, the
        targets of a step's transitions side by side (a simultaneous divergence's too); a step
        that no branch placed opens the next row at the left. An imported chart's own positions win."""
        cells: dict[str, tuple[int, int]] = {}
        taken: set[tuple[int, int]] = set()
        order = {s.name: n for n, s in enumerate(self.sfc.steps)}
        rows = 0
        for step in self.sfc.steps:
            if step.name not in cells:
                cells[step.name] = (rows, 0)
                taken.add((rows, 0))
            row, col = cells[step.name]
            rows = max(rows, row + 1)
            for k in self.owned[step.name]:
                targets = self.sfc.transitions[k].targets
                for m, target in enumerate(targets):
                    cell = (row + 1, col + m)
                    self.cell[(k, m)] = cell
                    later = order.get(target, -1) > order[step.name]
                    if target not in cells and later and cell not in taken:
                        cells[target] = cell
                        taken.add(cell)
                col += max(1, len(targets))
        heights = [ROW] * (rows + 1)
        for step in self.sfc.steps:
            row = cells[step.name][0]
            heights[row] = max(heights[row], len(step.actions) * ACTION_H + 60)
        tops = [TOP + sum(heights[:r]) for r in range(rows + 1)]
        for step in self.sfc.steps:
            row, col = cells[step.name]
            box = (LEFT + col * COLUMN, tops[row], STEP_W, STEP_H)
            x, y, w, h = self.layout.get(f"step {step.name}", box)
            self.step_at[step.name] = (x, y, w or STEP_W, h or STEP_H)
        self.cells = cells
        for step in self.sfc.steps:
            x, y, w, _ = self.step_at[step.name]
            left = x + w / 2
            for k in self.owned[step.name]:
                at = self.layout.get(f"transition {k}")
                self.trans_at[k] = (at[0] + (at[2] or TRANS_W) / 2, at[1]) if at else (left, y + 90)
                left += max(1, len(self.sfc.transitions[k].targets)) * COLUMN

    def direct(self, k: int, m: int, target: str) -> bool:
        """Whether transition k's wire goes down to its m-th target (else a jump names it): in an
        imported chart unless the editor drew a jump, else when the target stands in the cell below."""
        if self.layout:
            return f"jump {k} {target}" not in self.layout and target in self.step_at
        return self.cells.get(target) == self.cell.get((k, m))

    # ---- drawing ---------------------------------------------------------------------------------

    def draw(self) -> None:
        chart = self.chart
        step_nodes: dict[str, ET.Element] = {}
        outs: dict[str, _Out] = {}  # a step's output, or the selection divergence below it
        for step in self.sfc.steps:
            x, y, w, h = self.step_at[step.name]
            attrs = {"name": step.name, "initialStep": str(step.initial).lower()}
            node = chart.element("step", (x, y), w, h, f"step {step.name}", **attrs)
            step_nodes[step.name] = node
            outs[step.name] = _Out(node.attrib["localId"], (x + w / 2, y + h))
        feeders: dict[str, list[_Out]] = {s.name: [] for s in self.sfc.steps}
        pending: list[tuple[ET.Element, str, list[_Out]]] = []  # steps' inputs, wired at the end
        for step in self.sfc.steps:
            self.divergence(step.name, outs)
        for k, t in enumerate(self.sfc.transitions):
            self.transition(k, t, outs, feeders)
        for step in self.sfc.steps:
            node = step_nodes[step.name]
            x, y, w, _ = self.step_at[step.name]
            sources = feeders[step.name]
            if len(sources) > 1:
                wired = [(src, src.at[0]) for src in sources]
                sources = [self.convergence("selectionConvergence", wired, (x + w / 2, y - 20), 1)]
            pending.append((node, step.name, sources))
        for node, name, sources in pending:
            x, y, w, h = self.step_at[name]
            step = next(s for s in self.sfc.steps if s.name == name)
            if sources:
                _wire(node, (x + w / 2, y), (w / 2, 0), sources)
            _out(node, (w / 2, h), **PIN)
            if step.actions:
                _out(node, (w, h / 2), "connectionPointOutAction", **PIN)
                self.actions(step, node)

    def divergence(self, name: str, outs: dict[str, _Out]) -> None:
        """A selection divergence under a step that several transitions leave."""
        leaving = self.leaving.get(name, [])
        if len(leaving) < 2:
            return
        _, y, _, h = self.step_at[name]
        src = outs[name]
        branches = [self._input_x(k, name) for k in leaving]
        left, right = min([*branches, src.at[0]]), max([*branches, src.at[0]])
        bar_y = min(self._input_y(k) for k in leaving) - 30
        bar_y = max(bar_y, y + h + 10)
        node = self.chart.element("selectionDivergence", (left, bar_y), right - left, 1)
        _wire(node, (src.at[0], bar_y), (src.at[0] - left, 0), [src])
        for bx in branches:
            _out(node, (bx - left, 1), **PIN)
        for k, bx in zip(leaving, branches, strict=True):
            self.branches[(name, k)] = _Out(node.attrib["localId"], (bx, bar_y + 1))

    def _input_x(self, k: int, name: str) -> float:
        """Where transition k takes the wire from step `name`: under the step for a convergence."""
        if len(self.sfc.transitions[k].sources) > 1 and name in self.step_at:
            x, _, w, _ = self.step_at[name]
            return x + w / 2
        return self.trans_at.get(k, (0.0, 0.0))[0]

    def _input_y(self, k: int) -> float:
        y = self.trans_at.get(k, (0.0, 0.0))[1]
        return y - 20 if len(self.sfc.transitions[k].sources) > 1 else y

    def source(self, name: str, k: int, outs: dict[str, _Out]) -> _Out:
        return self.branches.get((name, k), outs[name])

    def transition(
        self, k: int, t: ast.Transition, outs: dict[str, _Out], feeders: dict[str, list[_Out]]
    ) -> None:
        if k not in self.trans_at:
            return  # a transition from no step drawn: nothing to hang it on
        cx, y = self.trans_at[k]
        attrs = {"priority": str(t.priority)} if t.priority is not None else {}
        at = (cx - TRANS_W / 2, y)
        node = self.chart.element("transition", at, TRANS_W, TRANS_H, f"transition {k}", **attrs)
        wired = [(self.source(n, k, outs), self._input_x(k, n)) for n in t.sources if n in outs]
        sources = [src for src, _ in wired]
        if len(t.sources) > 1:
            sources = [self.convergence("simultaneousConvergence", wired, (cx, y - 20), 3)]
        _wire(node, (cx, y), (TRANS_W / 2, 0), sources)
        _out(node, (TRANS_W / 2, TRANS_H))
        condition = sub(node, "condition")
        if t.name is not None:
            sub(condition, "reference", name=t.name)
        else:
            _st(sub(condition, "inline", name=""), st_text.expr(t.condition) if t.condition else "FALSE")
        out = _Out(node.attrib["localId"], (cx, y + TRANS_H))
        if len(t.targets) > 1:
            out = self.simultaneous_divergence(out, len(t.targets))
        for m, target in enumerate(t.targets):
            at = (out.at[0] + m * COLUMN, out.at[1]) if len(t.targets) > 1 else out.at
            here = _Out(out.ref, at)
            if self.direct(k, m, target):
                feeders[target].append(here)
            else:
                self.jump(k, target, here)

    def convergence(self, tag: str, wired: list[tuple[_Out, float]], at: Point, height: float) -> _Out:
        """A convergence bar at `at` (its output) with an input at each x wired to its source."""
        xs = [x for _, x in wired]
        left, right = min([*xs, at[0]]), max([*xs, at[0]])
        node = self.chart.element(tag, (left, at[1]), right - left, height)
        for src, x in wired:
            _wire(node, (x, at[1]), (x - left, 0), [src])
        _out(node, (at[0] - left, height))
        return _Out(node.attrib["localId"], (at[0], at[1] + height))

    def simultaneous_divergence(self, src: _Out, branches: int) -> _Out:
        x, y = src.at[0], src.at[1] + 18
        node = self.chart.element("simultaneousDivergence", (x, y), (branches - 1) * COLUMN, 3)
        _wire(node, (x, y), (0, 0), [src])
        for m in range(branches):
            _out(node, (m * COLUMN, 3), **PIN)
        return _Out(node.attrib["localId"], (x, y + 3))

    def jump(self, k: int, target: str, src: _Out) -> None:
        x, y, *_ = self.layout.get(f"jump {k} {target}", (src.at[0] - JUMP_W / 2, src.at[1] + 25, 0, 0))
        key = f"jump {k} {target}"
        node = self.chart.element("jumpStep", (x, y), JUMP_W, JUMP_H, key, targetName=target)
        _wire(node, (x + JUMP_W / 2, y), (JUMP_W / 2, 0), [src])

    def actions(self, step: ast.Step, step_node: ET.Element) -> None:
        x, y, w, h = self.step_at[step.name]
        size = (ACTIONS_W, ACTION_H * len(step.actions))
        ax, ay, aw, ah = self.layout.get(f"actions {step.name}", (x + w + 40, y, *size))
        aw, ah = aw or size[0], ah or size[1]
        node = self.chart.element("actionBlock", (ax, ay), aw, ah, f"actions {step.name}")
        src = _Out(step_node.attrib["localId"], (x + w, y + h / 2))
        rel_y = min(max(y + h / 2 - ay, 0), ah)  # level with the step's action output when it can
        _wire(node, (ax, ay + rel_y), (0, rel_y), [src])
        for m, a in enumerate(step.actions):
            attrs = {"qualifier": a.qualifier}
            if a.duration is not None:
                attrs["duration"] = st_text.expr(a.duration)
            if a.indicator:
                attrs["indicator"] = a.indicator
            action = sub(node, "action", localId=self.chart.new_id(), **attrs)
            sub(action, "relPosition", x="0", y=str(m * ACTION_H))
            body = self.inline.get(a.action)
            if body is None:
                sub(action, "reference", name=a.action)
            else:
                _st(sub(action, "inline"), "\n".join(st_text.statements(body.body)))
