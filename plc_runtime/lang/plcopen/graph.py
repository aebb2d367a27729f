"""LD and FBD bodies: graphs of elements joined by connections, lowered to ST statements.

Each coil, output variable, function-block call and enabled function is a statement, run in
execution order (`executionOrderId`, else top to bottom, left to right); a block is called before
anything that reads its outputs. Everything else is an expression read where its value is used (a
contact, a function without EN). Power that goes on from an element run as a statement (a coil's
output, an ENO) is kept in a `_LINK<id>` temporary as it was when the element ran, as the rung
power is kept in ladder. The rules, element by element: docs/plcopen.md.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable, Iterator

from plc_runtime.lang import ast
from plc_runtime.lang.diagnostics import Diagnostics, Span
from plc_runtime.lang.functions import lookup
from plc_runtime.lang.nesting import MAX_EXPRESSION_DEPTH
from plc_runtime.lang.plcopen.tree import Node

_SIDE_EFFECTS = ("coil", "outVariable", "inOutVariable", "block")
# FBD operator blocks, which ST writes as operators (extensible: IN1 op IN2 op ...)
_OPERATORS = {
    "ADD": "+",
    "SUB": "-",
    "MUL": "*",
    "DIV": "/",
    "MOD": "MOD",
    "AND": "AND",
    "OR": "OR",
    "XOR": "XOR",
}
# comparisons, also written as operators (extensible: IN1 op IN2 AND IN2 op IN3 ...)
_COMPARES = {"GT": ">", "GE": ">=", "EQ": "=", "NE": "<>", "LT": "<", "LE": "<="}
_NUMBERED = re.compile(r"IN(\d+)")


def _connections(node: Node) -> Iterator[Node]:
    for child in node.children:
        if child.tag == "connection":
            yield child
        yield from _connections(child)


def _true(span: Span) -> ast.Expr:
    return ast.Literal(span, True, "BOOL")


def _false(span: Span) -> ast.Expr:
    return ast.Literal(span, False, "BOOL")


def _is_true(value: ast.Expr | None) -> bool:
    """No EN, or EN on the rail: the block runs unconditionally."""
    return value is None or (isinstance(value, ast.Literal) and value.value is True)


def _numbered(args: list[ast.Arg]) -> list[ast.Arg] | None:
    """`IN1 := a, IN2 := b, ...` in the order of their numbers; None when the names are others."""
    found: list[tuple[int, ast.Arg]] = []
    for a in args:
        m = _NUMBERED.fullmatch(a.name or "")
        if m is None:
            return None
        found.append((int(m.group(1)), a))
    return [a for _, a in sorted(found, key=lambda f: f[0])] if args else None


def _call(kind: str, args: list[ast.Arg], span: Span) -> ast.Call:
    fn = lookup(kind)
    ordered = _numbered(args) if fn is not None and fn.extensible else None
    if ordered is not None:  # formal IN3 and up are not names ST accepts: pass them by position
        args = [ast.Arg(None, a.value, False, a.span) for a in ordered]
    return ast.Call(span, ast.Name(span, kind), args)


class Graph:
    """One LD or FBD body: its elements by localId, and what reads each output."""

    def __init__(
        self, expr: Callable[[str, Span], ast.Expr], diags: Diagnostics, pou: ast.Pou, body: Node
    ) -> None:
        self.expr = expr
        self.diags = diags
        self.pou = pou
        self.nodes = {n.need("localId"): n for n in body.children if "localId" in n.attrs}
        self.connectors = {n.attrs.get("name"): n for n in body.children if n.tag == "connector"}
        self.out: list[ast.Stmt] = []
        self.done: set[str] = set()
        self.active: set[str] = set()  # elements being evaluated, to report loops of connections
        self.too_deep = False
        self.edges: list[ast.VarDecl] = []
        self.contacts: dict[str, ast.Expr] = {}
        self.links: dict[str, str] = {}
        self.temps: list[ast.VarDecl] = []
        # localId -> output pin -> the elements wired to it (the right rail reads nothing)
        self.readers: dict[str, dict[str, list[Node]]] = {}
        for n in body.children:
            if n.tag != "rightPowerRail":
                for c in _connections(n):
                    pins = self.readers.setdefault(c.attrs.get("refLocalId", ""), {})
                    pins.setdefault(c.attrs.get("formalParameter", "").upper(), []).append(n)

    def statements(self) -> list[ast.Stmt]:
        def order(n: Node) -> tuple[float, float, float]:
            pos = n.child("position")
            y, x = (pos.number("y"), pos.number("x")) if pos is not None else (0, 0)
            return (n.number("executionOrderId", 0), y, x)

        for node in sorted((n for n in self.nodes.values() if n.tag in _SIDE_EFFECTS), key=order):
            self.emit(node)
        if self.edges:
            self.pou.sections.append(ast.VarSection("VAR", False, False, self.edges, self.pou.span))
        if self.temps:
            self.pou.sections.append(ast.VarSection("VAR_TEMP", False, False, self.temps, self.pou.span))
        return self.out

    # ---- values flowing into a connection point -----------------------------------------------

    def into(self, holder: Node | None, span: Span) -> ast.Expr:
        """The value at a <connectionPointIn>: the OR of everything wired to it."""
        links = holder.all("connection") if holder is not None else []
        if not links:
            self.diags.error(span, "input not connected", "E120")
            return _false(span)
        value = self.source(links[0])
        for link in links[1:]:
            value = ast.Binary(link.span, "OR", value, self.source(link))
        return value

    def source(self, link: Node) -> ast.Expr:
        ref = self.nodes.get(link.attrs.get("refLocalId", ""))
        if ref is None:
            self.diags.error(
                link.span, f"connection to unknown element {link.attrs.get('refLocalId')}", "E120"
            )
            return _false(link.span)
        return self.output(ref, link.attrs.get("formalParameter", "").upper())

    def output(self, node: Node, formal: str) -> ast.Expr:
        key = node.attrs.get("localId", "")
        if len(self.active) >= MAX_EXPRESSION_DEPTH:  # read recursively: the chain's length is the depth
            if not self.too_deep:  # once: the elements further down the chain would repeat it
                self.too_deep = True
                self.diags.error(
                    node.span, f"elements chained deeper than {MAX_EXPRESSION_DEPTH} connections", "E120"
                )
            return self.variable(node, "negatedOut") if node.tag == "inOutVariable" else _false(node.span)
        if node.tag == "inOutVariable":  # the variable, once its input is stored: feedback reads it
            self.emit(node)
            return self.variable(node, "negatedOut")
        if key in self.active:
            self.diags.error(
                node.span, f"<{node.tag}> {key} feeds itself through a loop of connections", "E120"
            )
            return _false(node.span)
        self.active.add(key)
        try:
            return self.value(node, formal)
        finally:
            self.active.discard(key)

    def value(self, node: Node, formal: str) -> ast.Expr:
        span, tag = node.span, node.tag
        if tag == "leftPowerRail":
            return _true(span)
        if tag == "inVariable":
            return self.variable(node, "negated")
        if tag == "contact":
            power = self.into(node.child("connectionPointIn"), span)
            contact = self.contact(node)
            return contact if _is_true(power) else ast.Binary(span, "AND", power, contact)
        if tag == "coil":
            return self.kept(node)
        if tag == "continuation":
            connector = self.connectors.get(node.attrs.get("name"))
            if connector is not None:
                return self.into(connector.child("connectionPointIn"), span)
        if tag == "block" and "instanceName" in node.attrs:
            if formal == "ENO":
                return self.kept(node)
            self.emit(node)
            return ast.Member(span, self.instance(node), formal)
        if tag == "block":
            return self.kept(node) if formal == "ENO" else self.function_output(node)
        self.diags.error(span, f"<{tag}> cannot drive a connection here", "E120")
        return _false(span)

    def variable(self, node: Node, negated: str) -> ast.Expr:
        """The expression of an in- or in-out variable, NOT when its `negated` attribute says so."""
        value = self.expr(node.need_child("expression").content(), node.span)
        return ast.Unary(node.span, "NOT", value) if node.attrs.get(negated) == "true" else value

    def kept(self, node: Node) -> ast.Expr:
        """The power out of a coil or an ENO: as it was when the element ran (TRUE on the rail)."""
        self.emit(node)
        link = self.links.get(node.need("localId"))
        return ast.Name(node.span, link) if link else _true(node.span)

    def keep(self, node: Node, power: ast.Expr, pin: str | None = None) -> ast.Expr:
        """Store the power in `_LINK<id>` when something reads it (at `pin`: ENO) after the element ran."""
        key = node.need("localId")
        pins = self.readers.get(key, {})
        if _is_true(power) or not pins or (pin is not None and pin not in pins):
            return power
        link = self.links[key] = f"_LINK{key}"
        self.temps.append(ast.VarDecl(link, ast.NamedType("BOOL", node.span), None, None, node.span))
        self.out.append(ast.Assign(node.span, ast.Name(node.span, link), power))
        return ast.Name(node.span, link)

    def contact(self, node: Node) -> ast.Expr:
        """The contact's variable, read through one edge detector per contact when it has an edge."""
        key = node.need("localId")
        if key not in self.contacts:
            self.contacts[key] = self.contact_value(node)
        return copy.deepcopy(self.contacts[key])

    def contact_value(self, node: Node) -> ast.Expr:
        span = node.span
        var = self.edge(node, self.expr(node.need_child("variable").content(), span))
        return ast.Unary(span, "NOT", var) if node.attrs.get("negated") == "true" else var

    def edge(self, node: Node, value: ast.Expr) -> ast.Expr:
        """`value` through a hidden R_TRIG/F_TRIG `_EDGE<n>` when `node` has `edge="rising/falling"`
        (a contact, or a block's input), called where the value is first read."""
        edge, span = node.attrs.get("edge", "none"), node.span
        if edge not in ("rising", "falling"):
            return value
        name = f"_EDGE{len(self.edges) + 1}"
        kind = "R_TRIG" if edge == "rising" else "F_TRIG"
        self.edges.append(ast.VarDecl(name, ast.NamedType(kind, span), None, None, span))
        call = ast.Call(span, ast.Name(span, name), [ast.Arg("CLK", value, False, span)])
        self.out.append(ast.CallStmt(span, call))
        return ast.Member(span, ast.Name(span, name), "Q")

    # ---- blocks -------------------------------------------------------------------------------

    def instance(self, node: Node) -> ast.Expr:
        return self.expr(node.need("instanceName"), node.span)

    def inputs(self, node: Node) -> tuple[ast.Expr | None, list[ast.Arg]]:
        """The EN value (None when not wired) and the other inputs as formal arguments."""
        enable, args = None, []
        for var in node.path("inputVariables", "variable"):
            formal = var.need("formalParameter").upper()
            point = var.child("connectionPointIn")
            if point is None or not point.all("connection"):
                continue
            value = self.into(point, var.span)
            if var.attrs.get("negated") == "true":
                value = ast.Unary(var.span, "NOT", value)
            value = self.edge(var, value)
            if formal == "EN":
                enable = value
            else:
                args.append(ast.Arg(formal, value, False, var.span))
        return enable, args

    def enabled(self, node: Node) -> bool:
        return any(
            v.attrs.get("formalParameter", "").upper() == "EN" and any(True for _ in _connections(v))
            for v in node.path("inputVariables", "variable")
        )

    def targets(self, node: Node) -> list[tuple[str, Node]]:
        """(output pin, outVariable) for each outVariable wired to this block's output alone."""
        return [
            (pin, reader)
            for pin, readers in self.readers.get(node.attrs.get("localId", ""), {}).items()
            for reader in readers
            if pin != "ENO" and reader.tag == "outVariable" and len(list(_connections(reader))) == 1
        ]

    def runs(self, node: Node) -> bool:
        """A function (no instance) is a statement when its EN is wired and its ENO is read, an
        output goes to an outVariable, or nothing reads it; otherwise an expression where read."""
        pins = self.readers.get(node.attrs.get("localId", ""), {})
        return self.enabled(node) and (not pins or "ENO" in pins or bool(self.targets(node)))

    def function_output(self, node: Node) -> ast.Expr:
        """A function's result where it is read: EN AND the result when EN is wired (a compare)."""
        enable, args = self.inputs(node)
        value = self.function(node.need("typeName").upper(), args, node.span)
        return value if enable is None or _is_true(enable) else ast.Binary(node.span, "AND", enable, value)

    def function(self, kind: str, args: list[ast.Arg], span: Span) -> ast.Expr:
        """The call, with the operator blocks, compares and MOVE written as ST writes them."""
        values = [a.value for a in _numbered(args) or args]
        if kind in _OPERATORS and values and not any(a.output for a in args):
            value = values[0]
            for v in values[1:]:
                value = ast.Binary(v.span, _OPERATORS[kind], value, v)
            return value
        if kind in _COMPARES and len(values) >= 2 and not any(a.output for a in args):
            pairs = [
                ast.Binary(span, _COMPARES[kind], a, copy.deepcopy(b))
                for a, b in zip(values, values[1:], strict=False)
            ]
            value = pairs[0]
            for pair in pairs[1:]:
                value = ast.Binary(span, "AND", value, pair)
            return value
        if kind in ("NOT", "MOVE") and len(args) == 1 and not args[0].output:
            return ast.Unary(span, "NOT", values[0]) if kind == "NOT" else values[0]
        return _call(kind, args, span)

    # ---- statements ---------------------------------------------------------------------------

    def emit(self, node: Node) -> None:
        """The statement of a coil, output variable, block call or enabled function, once."""
        key = node.need("localId")
        if key in self.done:
            return
        self.done.add(key)
        self.active.add(key)
        try:
            if node.tag == "block" and "instanceName" in node.attrs:
                self.call(node)
            elif node.tag == "block":
                if self.runs(node):
                    self.run_function(node)
            elif node.tag == "outVariable":
                self.assign(node)
            elif node.tag == "inOutVariable":
                self.store(node)
            else:
                self.coil(node)
        finally:
            self.active.discard(key)

    def call(self, node: Node) -> None:
        enable, args = self.inputs(node)
        call = ast.CallStmt(node.span, ast.Call(node.span, self.instance(node), args))
        if enable is None or _is_true(enable):
            self.out.append(call)
        else:
            self.out.append(ast.If(node.span, [(self.keep(node, enable, "ENO"), [call])], []))

    def run_function(self, node: Node) -> None:
        """`IF en THEN target := F(...); END_IF;` for the outVariables it feeds (docs/plcopen.md)."""
        span, kind = node.span, node.need("typeName").upper()
        enable, args = self.inputs(node)
        if enable is not None:
            enable = self.keep(node, enable, "ENO")
        targets = self.targets(node)
        self.done.update(ov.need("localId") for _, ov in targets)
        binds = [
            ast.Arg(pin, self.expr(ov.need_child("expression").content(), ov.span), True, ov.span)
            for pin, ov in targets
            if pin not in ("", "OUT")
        ]
        results = [ov for pin, ov in targets if pin in ("", "OUT")]
        body: list[ast.Stmt] = []
        for k, ov in enumerate(results):
            value = self.function(kind, copy.deepcopy(args) + (binds if k == 0 else []), span)
            body.append(ast.Assign(ov.span, self.expr(ov.need_child("expression").content(), ov.span), value))
        if not results and (binds or node.attrs.get("localId") not in self.readers):
            body = [ast.CallStmt(span, _call(kind, args + binds, span))]
        if body:
            self.out += body if enable is None or _is_true(enable) else [ast.If(span, [(enable, body)], [])]

    def assign(self, node: Node) -> None:
        span = node.span
        links = node.path("connectionPointIn", "connection")
        feeder = self.nodes.get(links[0].attrs.get("refLocalId", "")) if len(links) == 1 else None
        if (
            feeder is not None
            and feeder.tag == "block"
            and "instanceName" not in feeder.attrs
            and self.runs(feeder)
        ):
            self.emit(feeder)  # the function writes this variable when it runs
            return
        power = self.into(node.child("connectionPointIn"), span)
        target = self.expr(node.need_child("expression").content(), span)
        self.out.append(ast.Assign(span, target, power))

    def store(self, node: Node) -> None:
        """An in-out variable wired on its input: `var := in` (NOT in with `negatedIn`), then read."""
        point = node.child("connectionPointIn")
        if point is None or not point.all("connection"):
            return
        span = node.span
        power = self.into(point, span)
        value = ast.Unary(span, "NOT", power) if node.attrs.get("negatedIn") == "true" else power
        self.out.append(ast.Assign(span, self.variable(node, ""), value))

    def coil(self, node: Node) -> None:
        span = node.span
        power = self.keep(node, self.into(node.child("connectionPointIn"), span))
        target = self.expr(node.need_child("variable").content(), span)
        storage = node.attrs.get("storage", "none")
        if storage in ("set", "reset"):
            store = ast.Assign(span, target, ast.Literal(span, storage == "set", "BOOL"))
            self.out.append(ast.If(span, [(power, [store])], []))
        else:
            value = ast.Unary(span, "NOT", power) if node.attrs.get("negated") == "true" else power
            self.out.append(ast.Assign(span, target, value))
