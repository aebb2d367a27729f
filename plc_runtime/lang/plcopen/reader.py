"""PLCopen XML (TC6 v2.01) import: `plc.xml` projects as OpenPLC Editor and Beremiz save them.

The file becomes the same AST as ST: data types, POUs (interface and body), global variables,
configurations, resources and tasks. ST bodies go through the ST parser, IL bodies through
lang/il.py; LD and FBD bodies are graphs of contacts, coils, blocks and variables joined by
connections, lowered to ST statements by `graph.py`. Positions in errors are the XML element's
line and column.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from plc_runtime.lang import ast, il
from plc_runtime.lang.diagnostics import Diagnostics, Span
from plc_runtime.lang.lexer import tokenize
from plc_runtime.lang.parser import ParseError, Parser
from plc_runtime.lang.plcopen.graph import Graph
from plc_runtime.lang.plcopen.tree import POU_KINDS, SECTIONS, Incomplete, Node, read_xml

_STRINGS = {"string": "STRING", "wstring": "WSTRING"}


def parse(source: str, path: str, diags: Diagnostics) -> ast.Unit:
    """Read one PLCopen XML project into a unit; every problem goes to `diags`."""
    unit = ast.Unit(path)
    root = read_xml(source, path, diags)
    if root is None:
        return unit
    if root.tag != "project":
        diags.error(
            root.span, f"not a PLCopen XML project: the root element is <{root.tag}>, not <project>", "E120"
        )
        return unit
    reader = _Reader(path, diags)
    for dt in root.path("types", "dataTypes", "dataType"):
        base = dt.child("baseType")
        with reader.element():
            if base is not None and (spec := reader.type_spec(base)) is not None:
                unit.types.append(ast.TypeDecl(dt.need("name").upper(), spec, reader.initial(dt), dt.span))
    for pou in root.path("types", "pous", "pou"):
        with reader.element():
            unit.pous.append(reader.pou(pou))
    for conf in root.path("instances", "configurations", "configuration"):
        with reader.element():
            unit.configurations.append(reader.configuration(conf))
    return unit


class _Reader:
    def __init__(self, path: str, diags: Diagnostics) -> None:
        self.path = path
        self.diags = diags

    @contextlib.contextmanager
    def element(self) -> Iterator[None]:
        """Read one data type, POU or configuration; an incomplete element skips it, reported."""
        try:
            yield
        except Incomplete as err:
            self.diags.error(err.node.span, str(err), "E120")

    # ---- text through the ST parser -----------------------------------------------------------

    def parser(self, text: str, span: Span) -> Parser:
        """An ST parser whose positions fall on the element that holds `text`."""
        padded = "\n" * (span.line - 1) + " " * (span.col - 1) + text
        return Parser(tokenize(padded, self.path, self.diags), self.path, self.diags)

    def expr(self, text: str, span: Span) -> ast.Expr:
        p = self.parser(text, span)
        try:
            value = p.expression()
            if p.tok.kind != "EOF":
                raise p.fail("the end of the expression")
            return value
        except ParseError as err:
            p.error(err)
            return ast.Literal(span, False, "BOOL")

    def statements(self, text: str, span: Span) -> list[ast.Stmt]:
        p = self.parser(text + "\nEND_PROGRAM", span)
        try:
            return p.statements("END_PROGRAM", "ST body", span)
        except ParseError as err:
            p.error(err)
            return []

    # ---- types and variables ------------------------------------------------------------------

    def type_spec(self, holder: Node) -> ast.TypeSpec | None:
        """The type inside a <type> or <baseType> element."""
        node = holder.children[0] if holder.children else None
        if node is None:
            self.diags.error(holder.span, "missing type", "E120")
            return None
        if node.tag == "derived":
            return ast.NamedType(node.need("name").upper(), node.span)
        if node.tag in _STRINGS:
            length = node.attrs.get("length")
            return ast.StringType(
                ast.Literal(node.span, node.number("length")) if length else None, node.span
            )
        if node.tag == "array":
            base = node.child("baseType")
            element = self.type_spec(base) if base is not None else None
            ranges = [
                (self.expr(d.need("lower"), d.span), self.expr(d.need("upper"), d.span))
                for d in node.all("dimension")
            ]
            return ast.ArrayType(ranges, element, node.span) if element is not None else None
        if node.tag == "enum":
            values: list[tuple[str, ast.Expr | None]] = [
                (v.need("name").upper(), None) for v in node.path("values", "value")
            ]
            return ast.EnumType(values, node.span)
        if node.tag == "struct":
            return ast.StructType(
                [d for v in node.all("variable") for d in [self.variable(v)] if d], node.span
            )
        if node.tag in ("subrangeSigned", "subrangeUnsigned"):
            rng, base = node.child("range"), node.child("baseType")
            named = self.type_spec(base) if base is not None else None
            if rng is None or not isinstance(named, ast.NamedType):
                self.diags.error(node.span, "a subrange needs <range> and an elementary <baseType>", "E120")
                return None
            low, high = self.expr(rng.need("lower"), rng.span), self.expr(rng.need("upper"), rng.span)
            return ast.SubrangeType(named, low, high, node.span)
        if node.tag.isupper() or node.tag in ("TIME_OF_DAY", "DATE_AND_TIME"):
            return ast.NamedType(node.tag.upper(), node.span)
        self.diags.error(node.span, f"type <{node.tag}> is not supported", "E120")
        return None

    def initial(self, holder: Node) -> ast.Initializer | None:
        init = holder.child("initialValue")
        return self.value(init.children[0]) if init is not None and init.children else None

    def value(self, node: Node) -> ast.Initializer:
        if node.tag == "arrayValue":
            items: list[tuple[int, ast.Initializer | None]] = [
                (int(v.number("repeatCount", 1)), self.value(v.children[0]) if v.children else None)
                for v in node.all("value")
            ]
            return ast.ArrayInit(items, node.span)
        if node.tag == "structValue":
            return ast.StructInit(
                [(v.need("member").upper(), self.value(v.children[0]), v.span) for v in node.all("value")],
                node.span,
            )
        return self.expr(node.attrs.get("value", ""), node.span)

    def variable(self, var: Node) -> ast.VarDecl | None:
        holder = var.child("type")
        spec = self.type_spec(holder) if holder is not None else None
        if spec is None:
            return None
        name = var.need("name")
        return ast.VarDecl(name.upper(), spec, self.initial(var), var.attrs.get("address"), var.span, name)

    def sections(self, holder: Node) -> list[ast.VarSection]:
        result = []
        for node in holder.children:
            kind = SECTIONS.get(node.tag)
            if kind is None:
                continue
            decls = [d for v in node.all("variable") if (d := self.variable(v)) is not None]
            retain = node.attrs.get("retain") == "true"
            constant = node.attrs.get("constant") == "true"
            result.append(ast.VarSection(kind, retain, constant, decls, node.span))
        return result

    # ---- POUs ---------------------------------------------------------------------------------

    def pou(self, node: Node) -> ast.Pou:
        kind = POU_KINDS.get(node.attrs.get("pouType", ""), "PROGRAM")
        interface = node.child("interface")
        sections = self.sections(interface) if interface is not None else []
        return_type = None
        if kind == "FUNCTION" and interface is not None and (rt := interface.child("returnType")) is not None:
            return_type = self.type_spec(rt)
        pou = ast.Pou(kind, node.need("name").upper(), return_type, sections, [], node.span)
        body = next(iter(node.path("body")), None)
        lang = body.children[0] if body is not None and body.children else None
        if lang is None:
            return pou
        text = lang.child("p") or lang  # a text body's <xhtml:p>, whose lines the positions count
        if lang.tag == "ST":
            pou.body = self.statements(text.text, text.span)
        elif lang.tag in ("LD", "FBD"):
            pou.body = Graph(self.expr, self.diags, pou, lang).statements()
        elif lang.tag == "IL":
            return il.read_body(pou, text.text, text.span, self.path, self.diags)
        else:
            message = f"{lang.tag} bodies are not supported (ST, IL, LD and FBD are)"
            self.diags.error(lang.span, message, "E120")
        return pou

    # ---- configurations -----------------------------------------------------------------------

    def configuration(self, node: Node) -> ast.Configuration:
        resources = []
        for res in node.all("resource"):
            tasks, programs = [], []
            for task in res.all("task"):
                interval = task.attrs.get("interval")
                tasks.append(
                    ast.Task(
                        task.need("name").upper(),
                        self.expr(interval, task.span) if interval else None,
                        ast.Literal(task.span, int(task.number("priority", 0))),
                        None,
                        task.span,
                    )
                )
                programs += [self.instance(p, task.need("name").upper()) for p in task.all("pouInstance")]
            programs += [self.instance(p, None) for p in res.all("pouInstance")]
            resources.append(
                ast.Resource(res.need("name").upper(), None, self.sections(res), tasks, programs, res.span)
            )
        return ast.Configuration(node.need("name").upper(), self.sections(node), resources, node.span)

    def instance(self, node: Node, task: str | None) -> ast.ProgramInstance:
        return ast.ProgramInstance(
            node.need("name").upper(), task, node.need("typeName").upper(), [], False, node.span
        )
