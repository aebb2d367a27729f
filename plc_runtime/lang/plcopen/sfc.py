"""PLCopen XML `<SFC>` bodies, the POU's `<actions>` and `<transitions>`, read into `ast.Sfc`.

A chart is a graph like an LD body: each element has a `localId`, each input lists the elements
wired to it (`connection refLocalId`). A transition's source steps are found walking up its input
(through a selection divergence, or each input of a simultaneous convergence), its target steps
walking down its output (through a selection convergence, each branch of a simultaneous
divergence, a jump to the step it names). Conditions are inline ST, a reference to one of the
POU's `<transitions>`, or an LD/FBD network wired into the condition (`graph.py`). An inline action
becomes an action named `<STEP>_INLINE<n>`, as Beremiz names it when it compiles the chart.
Problems are E121 at the element (docs/plcopen.md, SFC).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from plc_runtime.lang import ast
from plc_runtime.lang.diagnostics import Diagnostics, Span
from plc_runtime.lang.lexer import tokenize
from plc_runtime.lang.parser import ParseError, Parser
from plc_runtime.lang.plcopen.graph import Graph
from plc_runtime.lang.plcopen.tree import Incomplete, Node

Box = tuple[float, float, float, float]
INLINE = "_INLINE"  # an inline action of step S is S_INLINE1, S_INLINE2, ...
MAX_BRANCHES = 100  # divergences or convergences in a row between a transition and its steps (or a loop)
_CHART = frozenset(
    {
        "step",
        "transition",
        "selectionDivergence",
        "selectionConvergence",
        "simultaneousDivergence",
        "simultaneousConvergence",
        "jumpStep",
        "actionBlock",
    }
)


@dataclass
class Texts:
    """How the reader turns text into AST: `expr` and `statements` parse at an element's position."""

    path: str
    diags: Diagnostics
    expr: Callable[[str, Span], ast.Expr]
    statements: Callable[[str, Span], list[ast.Stmt]]


def read_chart(pou_node: Node, body: Node, pou: ast.Pou, texts: Texts) -> ast.Sfc:
    """The SFC body `body` of `pou_node` as a chart; every problem goes to `texts.diags` (E121)."""
    return _ChartReader(pou_node, body, pou, texts).sfc()


def _position(node: Node) -> Box | None:
    """Where the element is drawn: (x, y, width, height)."""
    pos = node.child("position")
    if pos is None:
        return None
    return (pos.number("x", 0), pos.number("y", 0), node.number("width", 0), node.number("height", 0))


def _inputs(node: Node) -> list[Node]:
    """The `connection`s of the element's own inputs (a convergence has several)."""
    return [c for point in node.all("connectionPointIn") for c in point.all("connection")]


class _ChartReader:
    def __init__(self, pou_node: Node, body: Node, pou: ast.Pou, texts: Texts) -> None:
        self.pou_node = pou_node
        self.body = body
        self.pou = pou
        self.texts = texts
        self.nodes = {n.attrs["localId"]: n for n in body.children if "localId" in n.attrs}
        self.after: dict[str, list[Node]] = {}  # localId -> the chart elements wired to its output
        for n in body.children:
            if n.tag in _CHART:
                for link in _inputs(n):
                    self.after.setdefault(link.attrs.get("refLocalId", ""), []).append(n)
        self.graph: Graph | None = None
        self.inline: dict[str, ast.Action] = {}  # the actions written inside action blocks
        self.used: set[str] = set()  # the named transitions referenced so far

    def error(self, node: Node, message: str) -> None:
        self.texts.diags.error(node.span, message, "E121")

    def sfc(self) -> ast.Sfc:
        layout: dict[str, Box] = {}
        actions = self.pou_actions()
        steps: dict[str, ast.Step] = {}
        for node in self.body.children:
            if node.tag == "step":
                name = node.need("name").upper()
                steps[name] = ast.Step(name, node.attrs.get("initialStep") == "true", [], node.span)
                if (at := _position(node)) is not None:
                    layout[f"step {name}"] = at
            elif node.tag == "macroStep":
                self.error(node, "a <macroStep> is not supported: draw its steps in the chart itself")
        for node in self.body.all("actionBlock"):
            owner = self.step_of(node)
            step = steps.get(owner.need("name").upper()) if owner is not None else None
            if step is not None:
                self.associations(node, step)
                if (at := _position(node)) is not None:
                    layout.setdefault(f"actions {step.name}", at)
        transitions = self.transitions(layout)
        inline = [
            self.inline[a.action] for st in steps.values() for a in st.actions if a.action in self.inline
        ]
        chart_actions = [*actions.values(), *inline]  # the POU's actions, then the inline ones by step
        sfc = ast.Sfc(list(steps.values()), transitions, chart_actions, self.body.span)
        sfc.layout = layout
        return sfc

    # ---- actions -------------------------------------------------------------------------------

    def pou_actions(self) -> dict[str, ast.Action]:
        """The POU's `<actions>`: each an ST, LD or FBD body."""
        found: dict[str, ast.Action] = {}
        for node in self.pou_node.path("actions", "action"):
            name = node.need("name").upper()
            found[name] = ast.Action(name, self.body_statements(node, f"action '{name}'"), node.span)
        return found

    def body_statements(self, holder: Node, what: str) -> list[ast.Stmt]:
        body = holder.child("body")
        lang = body.children[0] if body is not None and body.children else None
        if lang is None:
            self.error(holder, f"{what} has no <body>")
            return []
        if lang.tag == "ST":
            return self.texts.statements(lang.content(), lang.span)
        if lang.tag in ("LD", "FBD"):
            return Graph(self.texts.expr, self.texts.diags, self.pou, lang).statements()
        self.error(lang, f"{what} has a {lang.tag} body (ST, LD and FBD are supported)")
        return []

    def step_of(self, block: Node) -> Node | None:
        links = _inputs(block)
        step = self.nodes.get(links[0].attrs.get("refLocalId", "")) if len(links) == 1 else None
        if step is None or step.tag != "step":
            self.error(block, "an <actionBlock> must be wired to one step")
            return None
        return step

    def associations(self, block: Node, step: ast.Step) -> None:
        for node in block.all("action"):
            qualifier = node.attrs.get("qualifier", "N").upper()  # the checker knows them (E134)
            text = node.attrs.get("duration", "").strip()
            duration = self.texts.expr(text, node.span) if text else None
            ref, inline = node.child("reference"), node.child("inline")
            if ref is not None:
                name = ref.need("name").upper()
            elif inline is not None:
                count = sum(a.action.startswith(step.name + INLINE) for a in step.actions)
                name = f"{step.name}{INLINE}{count + 1}"
                lang = inline.children[0] if inline.children else None
                if lang is None or lang.tag != "ST":
                    self.error(inline, f"an inline action of step {step.name} must be ST")
                    continue
                self.inline[name] = ast.Action(
                    name, self.texts.statements(lang.content(), lang.span), inline.span
                )
            else:
                raise Incomplete(node, "a <reference> or an <inline> body")
            indicator = node.attrs.get("indicator", "").upper() or None
            step.actions.append(ast.ActionAssociation(name, qualifier, duration, indicator, node.span))

    # ---- transitions ---------------------------------------------------------------------------

    def transitions(self, layout: dict[str, Box]) -> list[ast.Transition]:
        """In document order, the order Beremiz compiles them in (and so tries a divergence's
        branches in); each with its source and target steps."""
        named = {n.need("name").upper(): n for n in self.pou_node.path("transitions", "transition")}
        result: list[ast.Transition] = []
        for node in self.body.all("transition"):
            sources = self.before(node)
            targets = self.targets(node, layout, len(result))
            priority = int(node.number("priority")) if "priority" in node.attrs else None
            name, condition, body = self.condition(node, named)
            if (at := _position(node)) is not None:
                layout[f"transition {len(result)}"] = at
            result.append(ast.Transition(name, sources, targets, priority, condition, body, node.span))
        return result

    def before(self, transition: Node) -> list[str]:
        links = _inputs(transition)
        if not links:
            self.error(transition, "this <transition> has no step wired to its input")
            return []
        steps: list[str] = []
        for link in links:
            steps += self.up(link, transition, 0)
        return steps

    def up(self, link: Node, transition: Node, depth: int) -> list[str]:
        """The steps at the end of a connection, walking up to the transition's sources."""
        node = self.nodes.get(link.attrs.get("refLocalId", ""))
        if node is None:
            self.error(link, f"connection to unknown element {link.attrs.get('refLocalId')}")
            return []
        if node.tag == "step":
            return [node.need("name").upper()]
        if node.tag in ("selectionDivergence", "simultaneousConvergence"):
            if depth >= MAX_BRANCHES:
                self.error(transition, f"divergences and convergences chained deeper than {MAX_BRANCHES}")
                return []
            return [s for up in _inputs(node) for s in self.up(up, transition, depth + 1)]
        if node.tag == "transition":
            return []  # reported at the transition above: it leads to a transition
        self.error(transition, f"this <transition> follows a <{node.tag}>; a transition follows steps")
        return []

    def targets(self, transition: Node, layout: dict[str, Box], index: int) -> list[str]:
        before = len(self.texts.diags.items)
        found = self.down(transition, transition, layout, index, 0)
        if not found and len(self.texts.diags.items) == before:
            self.error(transition, "this <transition> leads to no step")
        return found

    def down(self, node: Node, transition: Node, layout: dict[str, Box], index: int, depth: int) -> list[str]:
        """The steps below an element's output, walking down from the transition."""
        result: list[str] = []
        for nxt in self.after.get(node.attrs["localId"], []):
            if nxt.tag == "step":
                result.append(nxt.need("name").upper())
            elif nxt.tag == "jumpStep":
                target = nxt.need("targetName").upper()
                result.append(target)
                if (at := _position(nxt)) is not None:
                    layout[f"jump {index} {target}"] = at
            elif nxt.tag in ("selectionConvergence", "simultaneousDivergence"):
                if depth >= MAX_BRANCHES:
                    self.error(transition, f"divergences and convergences chained deeper than {MAX_BRANCHES}")
                    return result
                result += self.down(nxt, transition, layout, index, depth + 1)
            elif nxt.tag != "actionBlock":
                self.error(
                    transition, f"this <transition> leads to a <{nxt.tag}>; a transition leads to steps"
                )
        return result

    def condition(
        self, node: Node, named: dict[str, Node]
    ) -> tuple[str | None, ast.Expr | None, list[ast.Stmt]]:
        """(name, condition, body); a `negated` condition is NOT the condition, unnamed."""
        name, condition, body = self.written(node, named)
        holder = node.child("condition")
        if holder is None or holder.attrs.get("negated") != "true":
            return name, condition, body
        if condition is None:
            self.error(holder, f"a negated condition must be an expression; transition '{name}' assigns it")
            return name, condition, body
        return None, ast.Unary(holder.span, "NOT", condition), []

    def written(
        self, node: Node, named: dict[str, Node]
    ) -> tuple[str | None, ast.Expr | None, list[ast.Stmt]]:
        """(name, condition, body): inline ST, a named transition of the POU, or a wired network."""
        cond = node.child("condition")
        part = cond.children[0] if cond is not None and cond.children else None
        if part is None:
            self.error(node, "this <transition> has no <condition>")
            return None, ast.Literal(node.span, False, "BOOL"), []
        if part.tag == "inline":
            lang = part.children[0] if part.children else None
            if lang is None or lang.tag != "ST":
                self.error(part, "an inline transition condition must be ST")
                return None, ast.Literal(part.span, False, "BOOL"), []
            return None, self.texts.expr(lang.content().strip(), lang.span), []
        if part.tag == "reference":
            name = part.need("name").upper()
            target = named.get(name)
            if target is None:
                known = ", ".join(named) or "none"
                self.error(part, f"no transition '{name}' among the POU's <transitions> ({known})")
                return name, ast.Literal(part.span, False, "BOOL"), []
            condition, body = self.named(name, target)
            if condition is not None and name in self.used:  # used again: the same condition, unnamed
                return None, condition, []
            self.used.add(name)
            return name, condition, body
        if part.tag == "connectionPointIn":
            if self.graph is None:
                self.graph = Graph(self.texts.expr, self.texts.diags, self.pou, self.body)
            return None, self.graph.into(part, part.span), []
        self.error(part, f"a transition condition cannot be a <{part.tag}>")
        return None, ast.Literal(part.span, False, "BOOL"), []

    def named(self, name: str, node: Node) -> tuple[ast.Expr | None, list[ast.Stmt]]:
        """A `<transitions>` entry: ST `:= expr;` (as Beremiz saves it), an expression, or an
        LD/FBD network that only feeds a coil or variable of the transition's name (as Beremiz
        reads one) is the condition; ST statements, or any other network, assign the name."""
        body = node.child("body")
        lang = body.children[0] if body is not None and body.children else None
        if lang is not None and lang.tag == "ST":
            text = lang.content().strip()
            if text.startswith(":="):
                return self.texts.expr(text[2:].strip().removesuffix(";"), lang.span), []
            if _is_expression(text, self.texts.path):
                return self.texts.expr(text, lang.span), []
        statements = self.body_statements(node, f"transition '{name}'")
        match statements:
            case [ast.Assign(target=ast.Name(name=assigned), value=value)] if lang is not None and (
                lang.tag != "ST" and assigned == name
            ):
                return value, []
        return None, statements


def _is_expression(text: str, path: str) -> bool:
    """Whether `text` is one ST expression (tried without reporting anything)."""
    quiet = Diagnostics()
    parser = Parser(tokenize(text, path, quiet), path, quiet)
    try:
        parser.expression()
    except ParseError:
        return False
    return parser.tok.kind == "EOF" and not quiet
