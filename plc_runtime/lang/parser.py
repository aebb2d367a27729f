"""Recursive-descent parser for IEC 61131-3 Structured Text, with error recovery.

A syntax error names what was expected and what was found; the parser then skips to the next `;`
(or the end of the enclosing block) and carries on, so one run reports every error in the file.
Nesting past lang/nesting.py's limits is such an error, at the token that passes the limit, so
the parser's own recursion stays far from Python's (binary operators are read by precedence
climbing: one call per nesting level, not one per precedence level).
"""

from __future__ import annotations

import re

from plc_runtime.lang import ast
from plc_runtime.lang.diagnostics import Diagnostics, Extent, Span
from plc_runtime.lang.lexer import Token, tokenize
from plc_runtime.lang.nesting import (
    BLOCKS,
    EXPRESSIONS,
    LOOPS,
    MAX_BLOCK_DEPTH,
    MAX_EXPRESSION_DEPTH,
    MAX_LOOP_DEPTH,
)

SECTION_KINDS = ("VAR", "VAR_INPUT", "VAR_OUTPUT", "VAR_IN_OUT", "VAR_TEMP", "VAR_GLOBAL", "VAR_EXTERNAL")
_POU_END = {"PROGRAM": "END_PROGRAM", "FUNCTION_BLOCK": "END_FUNCTION_BLOCK", "FUNCTION": "END_FUNCTION"}
_BLOCK_ENDS = frozenset(
    [
        "END_IF",
        "ELSIF",
        "ELSE",
        "END_CASE",
        "END_FOR",
        "END_WHILE",
        "UNTIL",
        "END_REPEAT",
        "END_PROGRAM",
        "END_FUNCTION",
        "END_FUNCTION_BLOCK",
    ]
)
_OPENERS = {
    "IF": "END_IF",
    "CASE": "END_CASE",
    "FOR": "END_FOR",
    "WHILE": "END_WHILE",
    "REPEAT": "END_REPEAT",
}
_TOP = frozenset({"PROGRAM", "FUNCTION_BLOCK", "FUNCTION", "TYPE", "CONFIGURATION"})
_COMPARE = ("=", "<>", "<", ">", "<=", ">=")
# CODESYS's symbol attribute on a declaration: how the tag server exports the variable.
_SYMBOL = re.compile(r"\s*attribute\s+'symbol'", re.IGNORECASE)
_SYMBOL_VALUE = re.compile(r"\s*attribute\s+'symbol'\s*:=\s*'(\w*)'\s*", re.IGNORECASE)
SYMBOL_ACCESS = ("read", "readwrite")


class _SyntaxError(Exception):
    def __init__(self, span: Span, message: str) -> None:
        super().__init__(message)
        self.span = span


def describe(tok: Token) -> str:
    """How a token is named in 'expected X, found Y'."""
    if tok.kind == "EOF":
        return "end of file"
    if tok.kind == "KW":
        return f"'{tok.value}'"
    if tok.kind == "IDENT":
        return f"identifier '{tok.text}'"
    if tok.kind == "OP":
        return f"'{tok.value}'"
    return f"'{tok.text}'"


def parse(source: str, path: str, diags: Diagnostics) -> ast.Unit:
    """Parse one file; every error goes to `diags` and the returned tree holds what could be read."""
    parser = _Parser(tokenize(source, path, diags), path, diags)
    unit = parser.unit()
    parser.check_symbols_placed()
    return unit


def parse_expression(text: str, path: str, diags: Diagnostics) -> ast.Expr:
    """Parse one expression that must fill `text`; a mistake goes to `diags` (the result is then
    a FALSE literal, so a caller always has a node)."""
    parser = _Parser(tokenize(text, path, diags), path, diags)
    try:
        expr = parser.expression()
        if parser.tok.kind != "EOF":
            raise parser.fail("the end of the expression")
        return expr
    except _SyntaxError as err:
        parser.error(err)
        return ast.Literal(err.span, False)


class _Parser:
    def __init__(self, tokens: list[Token], path: str, diags: Diagnostics) -> None:
        self.toks = tokens
        self.pos = 0
        self.path = path
        self.diags = diags
        self.symbols_read: set[Span] = set()  # the symbol attributes a declaration took
        self.nesting = 0  # binary() calls open: expression levels being read
        self.blocks = 0  # IF, CASE and loops open around the statement being read
        self.loops = 0

    # ---- token helpers ------------------------------------------------------------------------

    @property
    def tok(self) -> Token:
        return self.toks[self.pos]

    def peek(self, k: int = 1) -> Token:
        return self.toks[min(self.pos + k, len(self.toks) - 1)]

    def advance(self) -> Token:
        tok = self.toks[self.pos]
        if tok.kind != "EOF":
            self.pos += 1
        return tok

    def ended(self, start: Span) -> Extent:
        """`start` stretched to the end of the last token read: the span of what was just parsed."""
        last = self.toks[self.pos - 1] if self.pos else self.tok
        return Extent(start.path, start.line, start.col, last.span.line, last.span.col + len(last.text))

    def at_kw(self, *names: str) -> bool:
        return self.tok.kind == "KW" and self.tok.value in names

    def at_op(self, *ops: str) -> bool:
        return self.tok.kind == "OP" and self.tok.value in ops

    def accept_kw(self, name: str) -> bool:
        if self.at_kw(name):
            self.advance()
            return True
        return False

    def accept_op(self, op: str) -> bool:
        if self.at_op(op):
            self.advance()
            return True
        return False

    def fail(self, expected: str, context: str = "") -> _SyntaxError:
        where = f" {context}" if context else ""
        return _SyntaxError(self.tok.span, f"expected {expected}{where}, found {describe(self.tok)}")

    def expect_kw(self, name: str, context: str = "") -> Token:
        if not self.at_kw(name):
            raise self.fail(f"'{name}'", context)
        return self.advance()

    def expect_op(self, op: str, context: str = "") -> Token:
        if not self.at_op(op):
            raise self.fail(f"'{op}'", context)
        return self.advance()

    def expect_ident(self, what: str = "a name") -> Token:
        if self.tok.kind != "IDENT":
            if self.tok.kind == "KW" and self.tok.value not in _BLOCK_ENDS:
                raise _SyntaxError(
                    self.tok.span,
                    f"expected {what}, found keyword '{self.tok.value}' (keywords cannot be used as names)",
                )
            raise self.fail(what)
        return self.advance()

    def error(self, err: _SyntaxError) -> None:
        message = str(err)
        self.diags.error(err.span, message, "E013" if message in (EXPRESSIONS, BLOCKS, LOOPS) else "E100")

    def skip_past(self, *stops: str) -> None:
        """Skip to just after the next keyword in `stops` (or to end of file)."""
        while self.tok.kind != "EOF" and not self.at_kw(*stops):
            self.advance()
        self.advance()

    # ---- file level ---------------------------------------------------------------------------

    def unit(self) -> ast.Unit:
        unit = self.new_unit()
        while self.tok.kind != "EOF":
            try:
                if self.at_kw(*_POU_END):
                    self.add_pou(unit)
                elif self.at_kw("TYPE"):
                    unit.types.extend(self.type_block())
                elif self.at_kw("CONFIGURATION"):
                    unit.configurations.append(self.configuration())
                else:
                    raise self.fail("PROGRAM, FUNCTION_BLOCK, FUNCTION, TYPE or CONFIGURATION")
            except _SyntaxError as err:
                self.error(err)
                self.advance()
                while self.tok.kind != "EOF" and not self.at_kw(*_TOP):
                    self.advance()
        return unit

    # The two hooks another front end (ladder text) overrides to reuse the top-level loop.
    def new_unit(self) -> ast.Unit:
        return ast.Unit(self.path)

    def add_pou(self, unit: ast.Unit) -> None:
        unit.pous.append(self.pou())

    def pou(self) -> ast.Pou:
        pou, end = self.pou_head()
        if self.at_sfc() and pou.kind != "FUNCTION":
            pou.sfc = self.chart(end, pou)
        else:
            pou.body = self.statements(end, f"{pou.kind} {pou.name}", pou.span)
        return pou

    def pou_head(self) -> tuple[ast.Pou, str]:
        """A POU up to its body (kind, name, return type, VAR sections), and the keyword ending it."""
        start = self.advance()
        kind = start.value
        end = _POU_END[kind]
        name = self.expect_ident(f"the {kind} name").value
        return_type = None
        if kind == "FUNCTION":
            self.expect_op(":", f"and the return type after FUNCTION {name}")
            return_type = self.type_spec()
        sections = self.sections(end)
        return ast.Pou(kind, name, return_type, sections, [], start.span), end

    def sections(self, end: str) -> list[ast.VarSection]:
        result = []
        while self.at_kw(*SECTION_KINDS):
            try:
                result.append(self.var_section())
            except _SyntaxError as err:
                self.error(err)
                self.skip_past("END_VAR", end)
        return result

    def var_section(self) -> ast.VarSection:
        start = self.advance()
        retain = constant = False
        while self.at_kw("RETAIN", "NON_RETAIN", "CONSTANT"):
            word = self.advance().value
            retain = retain or word == "RETAIN"
            constant = constant or word == "CONSTANT"
        decls: list[ast.VarDecl] = []
        while not self.at_kw("END_VAR"):
            if self.tok.kind == "EOF" or self.at_kw(*_TOP, *SECTION_KINDS):
                raise _SyntaxError(
                    self.tok.span,
                    f"expected 'END_VAR' to close the {start.value} section "
                    f"opened at line {start.span.line}, found {describe(self.tok)}",
                )
            try:
                decls.extend(self.var_decl(start.value))
            except _SyntaxError as err:
                self.error(err)
                while self.tok.kind != "EOF" and not self.at_op(";") and not self.at_kw("END_VAR"):
                    self.advance()
                self.accept_op(";")
        self.advance()
        return ast.VarSection(start.value, retain, constant, decls, start.span)

    def var_decl(self, section: str) -> list[ast.VarDecl]:
        symbol = self.symbol(self.tok, section)
        names = [self.expect_ident("a variable name or 'END_VAR'")]
        while self.accept_op(","):
            names.append(self.expect_ident("a variable name"))
        location = None
        if self.accept_kw("AT"):
            if self.tok.kind != "DIRECT":
                raise self.fail("a direct address such as %IX0.0 or %QW0", "after AT")
            location = self.advance().value
        self.expect_op(":", "and the type after the variable name" if len(names) == 1 else "")
        spec = self.type_spec()
        init = self.initializer() if self.accept_op(":=") else None
        self.expect_op(";", "after the declaration")
        return [ast.VarDecl(t.value, spec, init, location, t.span, t.text, symbol) for t in names]

    def symbol(self, tok: Token, section: str) -> str | None:
        """The access of `{attribute 'symbol' := 'read' | 'readwrite'}` written before a declaration."""
        access = None
        for text, span in tok.pragmas:
            if not _SYMBOL.match(text):
                continue
            self.symbols_read.add(span)
            m = _SYMBOL_VALUE.fullmatch(text)
            value = m.group(1).lower() if m else None
            if section == "STRUCT":
                self.diags.error(
                    span, "attribute 'symbol' belongs on a variable's declaration, not a field", "E100"
                )
            elif value not in SYMBOL_ACCESS:
                self.diags.error(
                    span,
                    "attribute 'symbol' is written {attribute 'symbol' := 'readwrite'} or "
                    f"{{attribute 'symbol' := 'read'}}, got {{{text.strip()}}}",
                    "E100",
                )
            else:
                access = value
        return access

    def check_symbols_placed(self) -> None:
        """A symbol attribute that no declaration took would be ignored without a word: say so."""
        for tok in self.toks:
            for text, span in tok.pragmas:
                if _SYMBOL.match(text) and span not in self.symbols_read:
                    where = "just before a variable's declaration (in a VAR section)"
                    self.diags.error(span, f"attribute 'symbol' belongs {where}", "E100")

    def type_spec(self) -> ast.TypeSpec:
        tok = self.tok
        if self.accept_kw("ARRAY"):
            self.expect_op("[", "after ARRAY")
            ranges = [self.range_()]
            while self.accept_op(","):
                ranges.append(self.range_())
            self.expect_op("]", "to close the array bounds")
            self.expect_kw("OF", "after the array bounds")
            return ast.ArrayType(ranges, self.type_spec(), tok.span)
        if self.accept_kw("STRUCT"):
            fields: list[ast.VarDecl] = []
            while not self.accept_kw("END_STRUCT"):
                if self.tok.kind != "IDENT":
                    raise self.fail("a field name or 'END_STRUCT'")
                fields.extend(self.var_decl("STRUCT"))
            return ast.StructType(fields, tok.span)
        if self.at_kw("STRING", "WSTRING"):
            self.advance()
            length = None
            if self.accept_op("[") or (self.at_op("(") and self.advance()):
                length = self.expression()
                if not self.accept_op("]"):
                    self.expect_op(")", "to close the string length")
            return ast.StringType(length, tok.span)
        if self.accept_op("("):
            values: list[tuple[str, ast.Expr | None]] = []
            while True:
                name = self.expect_ident("an enumeration value").value
                values.append((name, self.expression() if self.accept_op(":=") else None))
                if not self.accept_op(","):
                    break
            self.expect_op(")", "to close the enumeration")
            return ast.EnumType(values, tok.span)
        name = self.expect_ident("a type name")
        named = ast.NamedType(name.value, name.span)
        if self.accept_op("("):
            low, high = self.range_()
            self.expect_op(")", "to close the subrange")
            return ast.SubrangeType(named, low, high, tok.span)
        return named

    def range_(self) -> tuple[ast.Expr, ast.Expr]:
        low = self.expression()
        self.expect_op("..", "in the range")
        return low, self.expression()

    def initializer(self) -> ast.Initializer:
        tok = self.tok
        if self.accept_op("["):
            items: list[tuple[int, ast.Initializer | None]] = []
            while True:
                if self.tok.kind == "INT" and self.peek().kind == "OP" and self.peek().value == "(":
                    count = self.advance().value
                    self.advance()
                    items.append((count, self.initializer() if not self.at_op(")") else None))
                    self.expect_op(")", "to close the repeated initial value")
                else:
                    items.append((1, self.initializer()))
                if not self.accept_op(","):
                    break
            self.expect_op("]", "to close the array initial value")
            return ast.ArrayInit(items, tok.span)
        if self.at_op("(") and self.peek().kind == "IDENT" and self.peek(2).value == ":=":
            self.advance()
            fields = []
            while True:
                name = self.expect_ident("a field name")
                self.expect_op(":=", "after the field name")
                fields.append((name.value, self.initializer(), name.span))
                if not self.accept_op(","):
                    break
            self.expect_op(")", "to close the structure initial value")
            return ast.StructInit(fields, tok.span)
        return self.expression()

    def type_block(self) -> list[ast.TypeDecl]:
        start = self.advance()
        decls = []
        while not self.accept_kw("END_TYPE"):
            if self.tok.kind == "EOF" or self.at_kw(*_TOP):
                raise _SyntaxError(
                    self.tok.span,
                    f"expected 'END_TYPE' to close the TYPE block opened at "
                    f"line {start.span.line}, found {describe(self.tok)}",
                )
            try:
                name = self.expect_ident("a type name or 'END_TYPE'")
                self.expect_op(":", "after the type name")
                spec = self.type_spec()
                init = self.initializer() if self.accept_op(":=") else None
                self.expect_op(";", "after the type declaration")
                decls.append(ast.TypeDecl(name.value, spec, init, name.span))
            except _SyntaxError as err:
                self.error(err)
                while self.tok.kind != "EOF" and not self.at_op(";") and not self.at_kw("END_TYPE", *_TOP):
                    self.advance()
                self.accept_op(";")
        return decls

    def configuration(self) -> ast.Configuration:
        start = self.advance()
        name = self.expect_ident("the configuration name").value
        globals_ = self.sections("END_CONFIGURATION")
        resources = []
        loose = ast.Resource("", None, [], [], [], start.span)
        while not self.accept_kw("END_CONFIGURATION"):
            if self.tok.kind == "EOF" or self.at_kw(*(_TOP - {"PROGRAM"})):
                raise _SyntaxError(
                    self.tok.span,
                    "expected 'END_CONFIGURATION' to close CONFIGURATION "
                    f"{name} (line {start.span.line}), found {describe(self.tok)}",
                )
            if self.at_kw("RESOURCE"):
                resources.append(self.resource())
            else:
                self.resource_item(loose)
        if loose.tasks or loose.programs:
            resources.append(loose)
        return ast.Configuration(name, globals_, resources, start.span)

    def resource(self) -> ast.Resource:
        start = self.advance()
        name = self.expect_ident("the resource name").value
        on = self.expect_ident("the processor name after ON").value if self.accept_kw("ON") else None
        res = ast.Resource(name, on, self.sections("END_RESOURCE"), [], [], start.span)
        while not self.accept_kw("END_RESOURCE"):
            if self.tok.kind == "EOF" or self.at_kw("END_CONFIGURATION"):
                raise self.fail("'END_RESOURCE'", f"to close RESOURCE {name}")
            self.resource_item(res)
        return res

    def resource_item(self, res: ast.Resource) -> None:
        start = self.pos
        try:
            if self.at_kw("TASK"):
                res.tasks.append(self.task())
            elif self.at_kw("PROGRAM"):
                res.programs.append(self.program_instance())
            elif self.at_kw(*SECTION_KINDS):
                res.globals.append(self.var_section())
            else:
                raise self.fail("TASK, PROGRAM or END_RESOURCE")
        except _SyntaxError as err:
            self.error(err)
            while self.tok.kind != "EOF" and not self.at_op(";") and not self.at_kw("END_RESOURCE"):
                self.advance()
            if not self.accept_op(";") and self.pos == start:
                self.advance()  # always make progress

    def task(self) -> ast.Task:
        start = self.advance()
        name = self.expect_ident("the task name").value
        props: dict[str, ast.Expr] = {}
        self.expect_op("(", "after the task name")
        while not self.accept_op(")"):
            key = self.expect_ident("INTERVAL, PRIORITY or SINGLE")
            if key.value not in ("INTERVAL", "PRIORITY", "SINGLE"):
                raise _SyntaxError(
                    key.span, f"unknown task property '{key.text}' (expected INTERVAL, PRIORITY or SINGLE)"
                )
            self.expect_op(":=", f"after {key.value}")
            props[key.value] = self.expression()
            self.accept_op(",")
        self.expect_op(";", "after the task declaration")
        return ast.Task(name, props.get("INTERVAL"), props.get("PRIORITY"), props.get("SINGLE"), start.span)

    def program_instance(self) -> ast.ProgramInstance:
        self.advance()
        retain = False
        while self.at_kw("RETAIN", "NON_RETAIN"):
            retain = self.advance().value == "RETAIN"
        name = self.expect_ident("the program instance name")
        task = self.expect_ident("the task name after WITH").value if self.accept_kw("WITH") else None
        self.expect_op(":", "and the program type after the instance name")
        type_name = self.expect_ident("the program type").value
        args = self.arguments() if self.accept_op("(") else []
        self.expect_op(";", "after the program instance")
        return ast.ProgramInstance(name.value, task, type_name, args, retain, name.span)

    # ---- statements ---------------------------------------------------------------------------

    def statements(
        self, end: str, opener: str, opened: Span, closers: tuple[str, ...] = (), case: bool = False
    ) -> list[ast.Stmt]:
        """Statements up to `end`, which is consumed, or up to one of `closers` (left for the caller)."""
        body: list[ast.Stmt] = []
        while True:
            if not closers and self.accept_kw(end):
                return body
            if self.at_kw(*closers) or (case and self.at_case_label()):
                return body
            if self.tok.kind == "EOF" or self.at_kw(*_BLOCK_ENDS, *_TOP):
                raise _SyntaxError(
                    self.tok.span,
                    f"expected '{end}' to close the {opener} at line "
                    f"{opened.line}, found {describe(self.tok)}",
                )
            first = self.tok
            try:
                stmt = self.statement()
                stmt.span = self.ended(stmt.span)
                body.append(stmt)
            except _SyntaxError as err:
                self.error(err)
                self.recover(first)

    def recover(self, first: Token) -> None:
        """Skip the rest of a bad statement: to its `;`, or past the end of a bad block statement."""
        if self.tok.kind == "EOF" or self.at_kw(*_BLOCK_ENDS, *_TOP):
            return
        closer = _OPENERS.get(first.value) if first.kind == "KW" else None
        depth = 0
        while self.tok.kind != "EOF" and not self.at_kw(*_TOP):
            tok = self.advance()
            if closer is None:
                if tok.kind == "OP" and tok.value == ";":
                    return
                if self.at_kw(*_BLOCK_ENDS):
                    return
            elif tok.kind == "KW" and tok.value == first.value:
                depth += 1
            elif tok.kind == "KW" and tok.value == closer:
                if depth == 0:
                    self.accept_op(";")
                    return
                depth -= 1

    def end_statement(self, what: str) -> None:
        if not self.accept_op(";"):
            raise self.fail("';'", f"after {what}")

    def statement(self) -> ast.Stmt:
        tok = self.tok
        if tok.kind != "KW" or tok.value not in _OPENERS:
            return self.simple_statement()
        loop = tok.value in ("FOR", "WHILE", "REPEAT")
        self.blocks += 1
        self.loops += loop
        try:
            if self.blocks > MAX_BLOCK_DEPTH or self.loops > MAX_LOOP_DEPTH:
                self.advance()  # as any error inside the block: recovery skips to its end
                raise _SyntaxError(tok.span, BLOCKS if self.blocks > MAX_BLOCK_DEPTH else LOOPS)
            return self.simple_statement()
        finally:
            self.blocks -= 1
            self.loops -= loop

    def simple_statement(self) -> ast.Stmt:
        tok = self.tok
        if self.accept_op(";"):
            return ast.Empty(tok.span)
        if tok.kind == "KW":
            word = tok.value
            if word == "IF":
                return self.if_()
            if word == "CASE":
                return self.case()
            if word == "FOR":
                return self.for_()
            if word == "WHILE":
                self.advance()
                cond = self.expression()
                self.expect_kw("DO", "after the WHILE condition")
                body = self.statements("END_WHILE", "WHILE", tok.span)
                self.accept_op(";")
                return ast.While(tok.span, cond, body)
            if word == "REPEAT":
                self.advance()
                body = self.statements("UNTIL", "REPEAT", tok.span, closers=("UNTIL",))
                self.expect_kw("UNTIL", f"to close the REPEAT at line {tok.span.line}")
                cond = self.expression()
                self.expect_kw("END_REPEAT", "after the UNTIL condition")
                self.accept_op(";")
                return ast.Repeat(tok.span, body, cond)
            simple = {"EXIT": ast.Exit, "CONTINUE": ast.Continue, "RETURN": ast.Return}.get(word)
            if simple:
                self.advance()
                self.end_statement(word)
                return simple(tok.span)
            raise _SyntaxError(tok.span, f"expected a statement, found {describe(tok)}")
        if self.at_sfc():
            raise _SyntaxError(
                tok.span,
                f"{tok.value} among statements: a body is either ST statements or an SFC chart "
                "(steps, transitions, actions), not both; a chart's statements go in its ACTIONs "
                "and a FUNCTION has no chart",
            )
        if tok.kind != "IDENT":
            raise _SyntaxError(tok.span, f"expected a statement, found {describe(tok)}")
        target = self.postfix()
        if self.at_op(":="):
            self.advance()
            value = self.expression()
            self.end_statement("the assignment")
            return ast.Assign(tok.span, target, value)
        if isinstance(target, ast.Call):
            self.end_statement("the call")
            return ast.CallStmt(tok.span, target)
        if self.at_op("="):
            raise _SyntaxError(self.tok.span, "expected ':=' for an assignment, found '=' (which compares)")
        raise self.fail("':=' or a call '(...)'", f"after '{tok.text}'")

    def if_(self) -> ast.If:
        start = self.advance()
        branches = []
        orelse: list[ast.Stmt] = []
        cond = self.expression()
        self.expect_kw("THEN", "after the IF condition")
        while True:
            body = self.statements("END_IF", "IF", start.span, closers=("ELSIF", "ELSE", "END_IF"))
            branches.append((cond, body))
            if self.accept_kw("ELSIF"):
                cond = self.expression()
                self.expect_kw("THEN", "after the ELSIF condition")
                continue
            if self.accept_kw("ELSE"):
                orelse = self.statements("END_IF", "IF", start.span, closers=("END_IF",))
            self.expect_kw("END_IF", f"to close the IF at line {start.span.line}")
            self.accept_op(";")
            return ast.If(start.span, branches, orelse)

    def at_case_label(self) -> bool:
        tok, nxt = self.tok, self.peek()
        if tok.kind in ("INT", "TYPED") or (tok.kind == "OP" and tok.value == "-" and nxt.kind == "INT"):
            return True
        if tok.kind == "IDENT" and nxt.kind == "OP" and nxt.value == ".":  # `Color.Red:` (CODESYS)
            tok, nxt = self.peek(2), self.peek(3)
        return tok.kind == "IDENT" and nxt.kind == "OP" and nxt.value in (":", ",", "..")

    def case(self) -> ast.Case:
        start = self.advance()
        selector = self.expression()
        self.expect_kw("OF", "after the CASE selector")
        branches = []
        orelse: list[ast.Stmt] = []
        while not self.at_kw("END_CASE", "ELSE"):
            if not self.at_case_label():
                if self.tok.kind == "EOF" or self.at_kw(*_BLOCK_ENDS, *_TOP):
                    raise self.fail("'END_CASE'", f"to close the CASE at line {start.span.line}")
                raise self.fail("a CASE label such as '1:', '2..5:' or 'RED:'")
            labels = [self.case_label()]
            while self.accept_op(","):
                labels.append(self.case_label())
            self.expect_op(":", "after the CASE label")
            body = self.statements("END_CASE", "CASE", start.span, closers=("ELSE", "END_CASE"), case=True)
            branches.append((labels, body))
        if self.accept_kw("ELSE"):
            orelse = self.statements("END_CASE", "CASE", start.span, closers=("END_CASE",))
        self.expect_kw("END_CASE", f"to close the CASE at line {start.span.line}")
        self.accept_op(";")
        return ast.Case(start.span, selector, branches, orelse)

    def case_label(self) -> ast.CaseLabel:
        low = self.unary()
        return ast.CaseLabel(low, self.unary() if self.accept_op("..") else None)

    def for_(self) -> ast.For:
        start = self.advance()
        var = self.expect_ident("the FOR control variable")
        self.expect_op(":=", "after the FOR control variable")
        first = self.expression()
        self.expect_kw("TO", "in the FOR statement")
        last = self.expression()
        step = self.expression() if self.accept_kw("BY") else None
        self.expect_kw("DO", "in the FOR statement")
        body = self.statements("END_FOR", "FOR", start.span)
        self.accept_op(";")
        return ast.For(start.span, ast.Name(var.span, var.value, var.text), first, last, step, body)

    # ---- sequential function charts (IEC 61131-3 sec. 6.7, textual form of annex B) -----------
    # STEP, INITIAL_STEP, TRANSITION, ACTION and their END_ words are read as SFC keywords where an
    # element can start (a name follows them); elsewhere they stay names, so programs that call a
    # variable `step` keep compiling (docs/st-language.md, SFC).

    def at_sfc(self) -> bool:
        """Whether an SFC element starts here: `STEP name`, `INITIAL_STEP name`, `ACTION name`,
        `TRANSITION FROM`, `TRANSITION name` or `TRANSITION (PRIORITY := ...)`."""
        tok, nxt = self.tok, self.peek()
        if tok.kind != "IDENT" or tok.value not in _SFC_ELEMENTS:
            return False
        if nxt.kind == "IDENT":
            return True
        return (
            tok.value == "TRANSITION"
            and nxt.kind == "OP"
            and nxt.value == "("
            and self.peek(2).kind == "IDENT"
            and self.peek(2).value == "PRIORITY"
        )

    def at_word(self, word: str) -> bool:
        return self.tok.kind == "IDENT" and self.tok.value == word

    def expect_word(self, word: str, context: str) -> Token:
        if not self.at_word(word):
            raise self.fail(f"'{word}'", context)
        return self.advance()

    def chart(self, end: str, pou: ast.Pou) -> ast.Sfc:
        """The elements of a POU body written in SFC, up to and including `end`."""
        sfc = ast.Sfc([], [], [], self.tok.span)
        while not self.accept_kw(end):
            if self.tok.kind == "EOF" or self.at_kw(*_TOP, *_BLOCK_ENDS):
                raise self.fail(f"'{end}'", f"to close {pou.kind} {pou.name}")
            try:
                if not self.at_sfc():
                    raise self.fail(
                        f"INITIAL_STEP, STEP, TRANSITION, ACTION or '{end}'",
                        "in a chart (its statements go in ACTIONs)",
                    )
                word = self.tok.value
                if word in ("STEP", "INITIAL_STEP"):
                    sfc.steps.append(self.step())
                elif word == "TRANSITION":
                    sfc.transitions.append(self.transition())
                else:
                    sfc.actions.append(self.action())
            except _SyntaxError as err:
                self.error(err)
                self.advance()
                while self.tok.kind != "EOF" and not self.at_sfc() and not self.at_kw(end, *_TOP):
                    self.advance()
        return sfc

    def step(self) -> ast.Step:
        start = self.advance()
        name = self.expect_ident(f"the name of the {start.value}")
        self.expect_op(":", f"after {start.value} {name.text}")
        actions: list[ast.ActionAssociation] = []
        while not self.at_word("END_STEP"):
            if self.tok.kind != "IDENT" or self.at_sfc():
                raise self.fail(f"an action association such as 'A1(N);' or 'END_STEP' in step {name.text}")
            actions.append(self.association())
        self.advance()
        self.accept_op(";")
        return ast.Step(name.value, start.value == "INITIAL_STEP", actions, start.span)

    def association(self) -> ast.ActionAssociation:
        """`A1(N);`, `A2(L, T#2s);`, `A3(D, T#1s, Ind);`, `A4();` (N): the qualifier, for the timed ones
        a duration (a TIME literal or variable), then an indicator variable."""
        name = self.advance()
        self.expect_op("(", f"after the action name '{name.text}'")
        qualifier, duration, indicator = "N", None, None
        if self.tok.kind == "IDENT":
            qualifier = self.advance().value
        elif not self.at_op(")"):
            raise self.fail("an action qualifier (N, R, S, L, D, P, P0, P1, SD, DS or SL)")
        if self.accept_op(","):
            if qualifier in TIMED_QUALIFIERS or self.tok.kind == "TIME":
                duration = self.expression()
                if self.accept_op(","):
                    indicator = self.expect_ident("an indicator variable").value
            else:
                indicator = self.expect_ident("an indicator variable").value
        self.expect_op(")", f"to close the action association of '{name.text}'")
        span = self.ended(name.span)
        self.expect_op(";", f"after the action association of '{name.text}'")
        return ast.ActionAssociation(name.value, qualifier, duration, indicator, span)

    def step_list(self, what: str) -> list[str]:
        if not self.accept_op("("):
            return [self.expect_ident(f"the {what} step").value]
        names = [self.expect_ident(f"a {what} step").value]
        while self.accept_op(","):
            names.append(self.expect_ident(f"a {what} step").value)
        self.expect_op(")", f"to close the {what} steps")
        return names

    def transition(self) -> ast.Transition:
        start = self.advance()
        name = None
        if self.tok.kind == "IDENT" and not self.at_word("FROM"):
            name = self.advance().value
        priority = None
        if self.accept_op("("):
            self.expect_word("PRIORITY", "in the transition's '(PRIORITY := n)'")
            self.expect_op(":=", "after PRIORITY")
            if self.tok.kind != "INT":
                raise self.fail("a priority (a whole number, lower first)")
            priority = self.advance().value
            self.expect_op(")", "after the priority")
        self.expect_word("FROM", "in the transition (TRANSITION FROM s1 TO s2 := condition;)")
        sources = self.step_list("source")
        self.expect_kw("TO", "after the transition's source steps")
        targets = self.step_list("target")
        condition, body = None, []
        if self.accept_op(":="):
            condition = self.expression()
            self.expect_op(";", "after the transition condition")
        elif self.at_op(":") and name is not None:
            self.advance()
            body = self.sfc_statements("END_TRANSITION", f"TRANSITION {name}", start.span)
        else:
            raise self.fail(
                "':= condition;'" + (" or ': statements assigning the transition'" if name else ""),
                "after the target steps",
            )
        if condition is not None:
            self.expect_word("END_TRANSITION", "after the transition condition")
        self.accept_op(";")
        return ast.Transition(name, sources, targets, priority, condition, body, start.span)

    def action(self) -> ast.Action:
        start = self.advance()
        name = self.expect_ident("the action name")
        self.expect_op(":", f"after ACTION {name.text}")
        body = self.sfc_statements("END_ACTION", f"ACTION {name.text}", start.span)
        self.accept_op(";")
        return ast.Action(name.value, body, start.span)

    def sfc_statements(self, end: str, opener: str, opened: Span) -> list[ast.Stmt]:
        """Statements up to the name-like keyword `end` (END_ACTION, END_TRANSITION), consumed."""
        body: list[ast.Stmt] = []
        while not self.at_word(end):
            if self.tok.kind == "EOF" or self.at_kw(*_BLOCK_ENDS, *_TOP) or self.at_sfc():
                raise _SyntaxError(
                    self.tok.span,
                    f"expected '{end}' to close the {opener} at line {opened.line}, "
                    f"found {describe(self.tok)}",
                )
            first = self.tok
            try:
                stmt = self.statement()
                stmt.span = self.ended(stmt.span)
                body.append(stmt)
            except _SyntaxError as err:
                self.error(err)
                self.recover(first)
        self.advance()
        return body

    # ---- expressions (IEC precedence, lowest first) -------------------------------------------

    def expression(self) -> ast.Expr:
        return self.binary(0)

    _LEVELS = (
        ("OR",),
        ("XOR",),
        ("AND", "&"),
        ("=", "<>"),
        ("<", ">", "<=", ">="),
        ("+", "-"),
        ("*", "/", "MOD"),
        ("**",),
    )
    _LEVEL_OF = {op: level for level, ops in enumerate(_LEVELS) for op in ops}

    def binary(self, level: int) -> ast.Expr:
        """The operators of precedence `level` and above, left-associative."""
        self.nesting += 1
        try:
            if self.nesting > MAX_EXPRESSION_DEPTH:
                raise _SyntaxError(self.tok.span, EXPRESSIONS)
            left = self.unary()
            while self.tok.kind in ("KW", "OP") and self._LEVEL_OF.get(self.tok.value, -1) >= level:
                op_tok = self.advance()
                op = "AND" if op_tok.value == "&" else op_tok.value
                right = self.binary(self._LEVEL_OF[op_tok.value] + 1)
                left = ast.Binary(self.ended(op_tok.span), op, left, right)
            return left
        finally:
            self.nesting -= 1

    def unary(self) -> ast.Expr:
        """Prefix operators (read in a loop, however many), then a primary expression."""
        signs: list[Token] = []
        while self.at_op("-", "+") or (self.at_kw("NOT") and not self.operator_function()):
            signs.append(self.advance())
        node = self.primary()
        for tok in reversed(signs):
            if (
                tok.value == "-"
                and isinstance(node, ast.Literal)
                and isinstance(node.value, int | float)
                and not isinstance(node.value, bool)
                and node.type_name is None
            ):
                node = ast.Literal(self.ended(tok.span), -node.value)
            else:
                node = ast.Unary(self.ended(tok.span), tok.value, node)
        return node

    def primary(self) -> ast.Expr:
        tok = self.tok
        if tok.kind in ("INT", "REAL", "STRING"):
            self.advance()
            return ast.Literal(self.ended(tok.span), tok.value)
        if tok.kind == "TIME":
            self.advance()
            return ast.Literal(self.ended(tok.span), tok.value, "TIME")
        if tok.kind == "DATE":
            self.advance()
            return ast.Literal(self.ended(tok.span), tok.value[1], tok.value[0])
        if tok.kind == "TYPED":
            self.advance()
            return self.typed_literal(tok)
        if self.at_kw("TRUE", "FALSE"):
            self.advance()
            return ast.Literal(self.ended(tok.span), tok.value == "TRUE", "BOOL")
        if self.accept_op("("):
            inner = self.expression()
            self.expect_op(")", "to close the parenthesis")
            return inner
        if tok.kind == "IDENT" or self.operator_function():
            return self.postfix()
        if tok.kind == "DIRECT":
            raise _SyntaxError(
                tok.span,
                f"direct address {tok.value} used in code: declare a variable "
                f"'name AT {tok.value} : type;' and use its name",
            )
        raise self.fail("an expression")

    def operator_function(self) -> bool:
        """An operator keyword called as a function: `AND(a, b)`, `MOD(x, 3)`, `NOT(IN := b)`
        (`NOT(b)` stays the operator on a parenthesis, which means the same)."""
        nxt = self.peek()
        if not (self.at_kw(*_OPERATOR_KEYWORDS) and nxt.kind == "OP" and nxt.value == "("):
            return False
        formal = self.peek(2).kind == "IDENT" and self.peek(3).kind == "OP" and self.peek(3).value == ":="
        return self.tok.value != "NOT" or formal

    def typed_literal(self, prefix: Token) -> ast.Expr:
        tok = self.tok
        if tok.kind == "IDENT":
            self.advance()
            return ast.EnumValue(self.ended(prefix.span), prefix.value, tok.value)
        sign = -1 if self.accept_op("-") else 1
        if sign == 1:
            self.accept_op("+")
        tok = self.tok
        if tok.kind in ("INT", "REAL"):
            self.advance()
            return ast.Literal(self.ended(prefix.span), sign * tok.value, prefix.value)
        if self.at_kw("TRUE", "FALSE"):
            self.advance()
            return ast.Literal(self.ended(prefix.span), tok.value == "TRUE", prefix.value)
        if tok.kind == "STRING":
            self.advance()
            return ast.Literal(self.ended(prefix.span), tok.value, prefix.value)
        raise self.fail("a literal value", f"after '{prefix.text}'")

    def postfix(self) -> ast.Expr:
        tok = self.advance()
        node: ast.Expr = ast.Name(self.ended(tok.span), tok.value, tok.text)
        while True:
            if self.at_op("."):
                dot = self.advance()
                field_tok = self.tok
                if field_tok.kind == "INT":  # bit access `word.3`
                    self.advance()
                    node = ast.Member(self.ended(dot.span), node, str(field_tok.value))
                    continue
                name = self.expect_ident("a member name after '.'")
                node = ast.Member(self.ended(name.span), node, name.value)
            elif self.at_op("["):
                self.advance()
                indices = [self.expression()]
                while self.accept_op(","):
                    indices.append(self.expression())
                self.expect_op("]", "to close the index")
                node = ast.Index(self.ended(tok.span), node, indices)
            elif self.at_op("("):
                self.advance()
                node = ast.Call(tok.span, node, self.arguments())
                node.span = self.ended(tok.span)
            else:
                return node

    def arguments(self) -> list[ast.Arg]:
        """After '(' up to and including ')'."""
        args: list[ast.Arg] = []
        if self.accept_op(")"):
            return args
        while True:
            tok, nxt = self.tok, self.peek()
            if tok.kind == "IDENT" and nxt.kind == "OP" and nxt.value in (":=", "=>"):
                self.advance()
                self.advance()
                value = self.expression()
                args.append(ast.Arg(tok.value, value, nxt.value == "=>", self.ended(tok.span)))
            else:
                value = self.expression()
                args.append(ast.Arg(None, value, False, self.ended(tok.span)))
            if self.accept_op(")"):
                return args
            if not self.accept_op(","):
                raise self.fail("',' or ')'", "in the argument list")


_OPERATOR_KEYWORDS = ("AND", "OR", "XOR", "NOT", "MOD")
_SFC_ELEMENTS = frozenset({"STEP", "INITIAL_STEP", "TRANSITION", "ACTION"})
QUALIFIERS = ("N", "R", "S", "L", "D", "P", "P0", "P1", "SD", "DS", "SL")
TIMED_QUALIFIERS = frozenset({"L", "D", "SD", "DS", "SL"})

# For the other front ends (ladder .ld, PLCopen XML) that reuse the declaration and expression grammar.
Parser = _Parser
ParseError = _SyntaxError
TOP_LEVEL = _TOP
