"""The LD elements of an exported body on a grid: contacts, coils, blocks, variables and wires.

`layout.py` decides what to draw for each ladder instruction; this module only places elements,
numbers them (`localId`, `executionOrderId` in the order they are created) and writes each
connection with its end positions, routed with right angles so editors draw straight wires.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from plc_runtime.lang import ast, st_text
from plc_runtime.lang.plcopen.tree import NS, sub

ROW, STEP, BLOCK_W, VAR_W = 40, 60, 100, 80


@dataclass(frozen=True)
class Source:
    """An output point wires start from: the element, its pin (blocks) and where it is on the page.

    A wire to another row turns at `bend` when given (the line that closes a branch, or just after
    a block pin below the rung), else just before the input it goes to (a branch opening). A wire
    that is an empty branch path runs along its `lane` (opening x, row y)."""

    ref: str
    formal: str
    x: int
    y: int
    bend: int | None = None
    lane: tuple[int, int] | None = None


@dataclass
class Box:
    """A <block> to draw: its pins in order, the pin the rung feeds, and what the other pins hold."""

    type_name: str
    instance: str | None
    inputs: list[str]
    outputs: list[str]
    power_in: str
    values: dict[str, ast.Expr] = field(default_factory=dict)  # input pin -> inVariable expression
    targets: dict[str, ast.Expr] = field(default_factory=dict)  # output pin -> outVariable expression


@dataclass
class Drawn:
    """A drawn block: its output points by pin, the x where the rung goes on, its height."""

    outputs: dict[str, Source]
    right: int
    height: int


class Canvas:
    """One <LD> body being filled; id 1 is the left power rail."""

    def __init__(self) -> None:
        self.ld = ET.Element(f"{{{NS}}}LD")
        self.ids = 1
        self.order = 0

    def new_id(self) -> str:
        self.ids += 1
        return str(self.ids)

    def next_order(self) -> str:
        self.order += 1
        return str(self.order)

    def wire(self, point: ET.Element, sources: list[Source], rel_y: int, x: int, y: int) -> None:
        """Connect `sources` to an input point at `rel_y` in its element, at (x, y) on the page."""
        sub(point, "relPosition", x="0", y=str(rel_y))
        for src in sources:
            attrs = {"formalParameter": src.formal} if src.formal else {}
            link = sub(point, "connection", refLocalId=src.ref, **attrs)
            turn = x - 10 if src.bend is None else src.bend
            points = [(x, y)]
            if src.lane is not None:
                points += [(turn, y), (turn, src.lane[1]), src.lane, (src.lane[0], src.y)]
            elif src.y != y:
                points += [(turn, y), (turn, src.y)]
            for px, py in [*points, (src.x, src.y)]:
                sub(link, "position", x=str(px), y=str(py))

    def contact(self, operand: ast.Expr, negated: bool, sources: list[Source], x: int, y: int) -> Source:
        attrs = {"negated": str(negated).lower(), "edge": "none"}
        return self._element("contact", operand, sources, x, y, attrs)

    def coil(self, operand: ast.Expr, storage: str, sources: list[Source], x: int, y: int) -> Source:
        attrs = {"negated": "false", "storage": storage, "executionOrderId": self.next_order()}
        return self._element("coil", operand, sources, x, y, attrs)

    def _element(
        self, tag: str, operand: ast.Expr, sources: list[Source], x: int, y: int, attrs: dict[str, str]
    ) -> Source:
        key = self.new_id()
        node = sub(self.ld, tag, localId=key, height="20", width="30", **attrs)
        sub(node, "position", x=str(x), y=str(y))
        self.wire(sub(node, "connectionPointIn"), sources, 10, x, y + 10)
        sub(sub(node, "connectionPointOut"), "relPosition", x="30", y="10")
        ET.SubElement(node, f"{{{NS}}}variable").text = st_text.expr(operand)
        return Source(key, "", x + 30, y + 10)

    def in_variable(self, value: ast.Expr, x: int, y: int) -> Source:
        """An inVariable holding `value`, its output at (x + VAR_W, y)."""
        key = self.new_id()
        var = sub(self.ld, "inVariable", localId=key, height="30", width=str(VAR_W), negated="false")
        sub(var, "position", x=str(x), y=str(y - 15))
        sub(sub(var, "connectionPointOut"), "relPosition", x=str(VAR_W), y="15")
        ET.SubElement(var, f"{{{NS}}}expression").text = st_text.expr(value)
        return Source(key, "", x + VAR_W, y)

    def out_variable(self, target: ast.Expr, source: Source, x: int) -> None:
        attrs = {"height": "30", "width": str(VAR_W), "executionOrderId": self.next_order()}
        var = sub(self.ld, "outVariable", localId=self.new_id(), negated="false", **attrs)
        sub(var, "position", x=str(x), y=str(source.y - 15))
        self.wire(sub(var, "connectionPointIn"), [source], 15, x, source.y)
        ET.SubElement(var, f"{{{NS}}}expression").text = st_text.expr(target)

    def block(self, box: Box, feed: list[Source], x: int, y: int) -> Drawn:
        """The block with its first pins on row `y`, inVariables to its left, outVariables right."""
        rows = max(len(box.inputs), len(box.outputs))
        bx, key = x + (VAR_W + 10 if box.values else 20), self.new_id()
        attrs = {"typeName": box.type_name, **({"instanceName": box.instance} if box.instance else {})}
        block = sub(self.ld, "block", localId=key, **attrs, height=str(ROW * rows + 10), width=str(BLOCK_W))
        block.set("executionOrderId", self.next_order())
        sub(block, "position", x=str(bx), y=str(y - 10))
        holder = sub(block, "inputVariables")
        for k, pin in enumerate(box.inputs):
            pin_y = y + 10 + k * ROW
            sources = feed if pin == box.power_in else []
            if pin in box.values:
                sources = [self.in_variable(box.values[pin], x, pin_y)]
            point = sub(sub(holder, "variable", formalParameter=pin), "connectionPointIn")
            self.wire(point, sources, 20 + k * ROW, bx, pin_y)
        sub(block, "inOutVariables")
        holder = sub(block, "outputVariables")
        outputs = {}
        for k, pin in enumerate(box.outputs):
            point = sub(sub(holder, "variable", formalParameter=pin), "connectionPointOut")
            sub(point, "relPosition", x=str(BLOCK_W), y=str(20 + k * ROW))
            outputs[pin] = Source(key, pin, bx + BLOCK_W, y + 10 + k * ROW, bx + BLOCK_W + 10 if k else None)
        for pin, target in box.targets.items():
            self.out_variable(target, outputs[pin], bx + BLOCK_W + 20)
        right = bx + BLOCK_W + (VAR_W + 60 if box.targets else 40)
        return Drawn(outputs, right, ROW * rows + 20)
