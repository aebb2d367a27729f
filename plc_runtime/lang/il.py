"""Instruction List (IEC 61131-3 2nd edition, sec. 3.2): IL bodies read and lowered to ST statements.

An IL body is a list of instructions, one a line (`label: OPERATOR[modifiers] operand`), working on
the current result (CR). It is read into `Instruction`s here (in .st and .il files by `parse`, whose
parser takes a POU body for IL when it starts like IL, as MatIEC decides; in PLCopen XML by
`read_body`) and lowered by `lower`, next to the ladder's lowering, to the ST statements the checker
and code generator already know, so every type rule and error of ST applies and points at the IL line.

The CR is kept as the ST expression it stands for (`LD a  ADD b  ST c` is `c := a + b;`), so its type
is whatever the checker gives that expression: the type follows the last load, a comparison makes it
BOOL. A store that changes what the CR reads makes the CR the stored variable; where the CR must
outlive a write that changes it (S, R) or cross a label, it is kept in a hidden VAR_TEMP (`_IL_...`).
Labels and jumps become a state machine over the label blocks: a WHILE around a CASE on a hidden
block number, a jump setting it and continuing the loop, so backward jumps loop (under the watchdog)
and forward ones skip, whatever their pattern.
"""

from __future__ import annotations

import copy
import dataclasses
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

from plc_runtime.lang import ast, ladder
from plc_runtime.lang.diagnostics import Diagnostics, Extent, Span
from plc_runtime.lang.lexer import Token, tokenize
from plc_runtime.lang.parser import TOP_LEVEL, ParseError, Parser
from plc_runtime.lang.types import ELEMENTARY, common

HIDDEN_PREFIX = "_IL_"
_PC = f"{HIDDEN_PREFIX}BLOCK"

# Operators taking one operand and the CR, with the ST operator each is.
_BINARY = {
    "AND": "AND",
    "&": "AND",
    "OR": "OR",
    "XOR": "XOR",
    "ADD": "+",
    "SUB": "-",
    "MUL": "*",
    "DIV": "/",
    "MOD": "MOD",
    "GT": ">",
    "GE": ">=",
    "EQ": "=",
    "NE": "<>",
    "LE": "<=",
    "LT": "<",
}
_COMPARISONS = frozenset({">", ">=", "=", "<>", "<=", "<"})
_NEGATABLE = frozenset({"LD", "ST", "AND", "&", "OR", "XOR"})  # LDN, STN, ANDN, &N, ORN, XORN
_CONDITIONAL = frozenset({"JMP", "CAL", "RET"})  # JMPC, JMPCN, ...
# The function block input operators: `CU C1` is `CAL C1(CU := CR)`; S and R are too on a block
# instance, and LD on an instance of a block with an LD input (CTD, CTUD).
INPUT_OPERATORS = frozenset({"S1", "R1", "CLK", "CU", "CD", "PV", "IN", "PT"})
_PLAIN = frozenset({"LD", "ST", "S", "R", "NOT", "JMP", "CAL", "RET", *_BINARY, *INPUT_OPERATORS})
_SFC_WORDS = frozenset({"INITIAL_STEP", "STEP", "TRANSITION", "ACTION"})  # a chart's body, not IL
_CONVERSION = re.compile(r"^(?:\w+_)?TO_(\w+)$")


@dataclass
class Instruction:
    """One IL instruction. `op` is the operator without modifiers (LD, ST, AND, JMP, ...), ")" for
    the end of a deferred operation, or FUNCTION for a function called as an operator (`name`)."""

    op: str
    span: Extent
    negate: bool = False  # the N modifier
    cond: str = ""  # "C" or "CN"
    deferred: bool = False  # the ( modifier: `AND( ... )`
    operand: ast.Expr | None = None
    operands: list[ast.Expr] = field(default_factory=list)  # a function's inputs after the CR
    call: ast.Call | None = None  # CAL's instance with its arguments, or a function's formal call
    name: str = ""  # a jump's label, a function's name, an input operator's parameter
    spelling: str = ""  # the label or function as written, for messages


@dataclass
class Label:
    name: str  # upper case, as names are compared
    spelling: str
    span: Span


Line = Instruction | Label


@dataclass
class IlPou(ast.Pou):
    """A POU whose body is written in IL: `il` as written (the PLCopen exporter writes it back),
    `code` as read; `lower` fills `body` and adds the hidden variables in `hidden`."""

    il: str = ""
    code: list[Line] = field(default_factory=list)
    hidden: ast.VarSection | None = None
    lowered: bool = False


def il_pou(pou: ast.Pou, text: str, code: list[Line]) -> IlPou:
    """The POU `pou` (head read) with an IL body."""
    head = {f.name: getattr(pou, f.name) for f in dataclasses.fields(ast.Pou)}
    return IlPou(**head, il=text, code=code)


def user_sections(pou: ast.Pou) -> list[ast.VarSection]:
    """The sections as written: without the hidden variables of an IL body."""
    hidden = pou.hidden if isinstance(pou, IlPou) else None
    return [s for s in pou.sections if s is not hidden]


# ---- reading ------------------------------------------------------------------------------------


def parse(source: str, path: str, diags: Diagnostics) -> ast.Unit:
    """Read a .st or .il file: Structured Text, where a POU's body may be IL."""
    parser = _FileParser(tokenize(source, path, diags), path, diags, source)
    unit = parser.unit()
    parser.check_symbols_placed()
    return unit


def starts_il(toks: list[Token], k: int) -> bool:
    """Whether a POU body starting at `toks[k]` is IL: an IL operator and its operand (`LD x`,
    `LD -1`), one alone (`RET`), a label (`start:`), or a function's formal call with no `;` after
    it (`LIMIT(MN := 0, IN := x, MX := 9)`). Anything else is ST, so that a mistake in ST (`x = 1`,
    `x S= b;`, `foo bar;`, CODESYS's `EXTENDS`) is reported as ST; a chart (`INITIAL_STEP`,
    `STEP`, ...) is not IL."""
    first, second = toks[k], toks[min(k + 1, len(toks) - 1)]
    if first.kind != "IDENT" or first.value in _SFC_WORDS:
        return False
    if second.kind == "OP" and second.value == "(":
        depth = 0
        for j in range(k + 1, len(toks)):
            depth += {"(": 1, ")": -1}.get(toks[j].value, 0) if toks[j].kind == "OP" else 0
            if depth == 0:
                after = toks[min(j + 1, len(toks) - 1)]
                return not (after.kind == "OP" and after.value == ";")
        return False
    if second.kind == "OP" and second.value not in (":", "-", "+"):
        return False
    return (second.kind == "OP" and second.value == ":") or _modifiers(first.value)[0] != "FUNCTION"


class _FileParser(Parser):
    def __init__(self, tokens: list[Token], path: str, diags: Diagnostics, source: str) -> None:
        super().__init__(tokens, path, diags)
        self.lines = source.splitlines(keepends=True)

    def pou(self) -> ast.Pou:
        start = self.pos
        pou, end = self.pou_head()
        if not starts_il(self.toks, self.pos):
            self.pos = start  # an ST (or SFC) body: read as the ST parser reads it
            return super().pou()
        first = self.pos
        while self.tok.kind != "EOF" and not self.at_kw(end, *TOP_LEVEL):
            self.advance()
        body = self.toks[first : self.pos]
        text = self.text_between(body[0].span, self.tok.span) if body else ""
        if not self.accept_kw(end):
            self.diags.error(
                self.tok.span,
                f"expected '{end}' to close the {pou.kind} at line {pou.span.line}, found "
                f"{'end of file' if self.tok.kind == 'EOF' else repr(self.tok.text)}",
                "E100",
            )
        return il_pou(pou, text, read(body, self.path, self.diags))

    def text_between(self, first: Span, end: Span) -> str:
        """The body as written, comments kept: from its first instruction (with the indentation
        before it) to the END_ keyword."""
        lines = self.lines[first.line - 1 : end.line]
        lines[-1] = lines[-1][: end.col - 1]
        indent = lines[0][: first.col - 1]
        lines[0] = lines[0][first.col - 1 :] if indent.strip() else lines[0]
        return "".join(lines).rstrip()


def read_body(pou: ast.Pou, text: str, span: Span, path: str, diags: Diagnostics) -> IlPou:
    """An IL body written in an XML element at `span` (PLCopen `<IL>`), positions kept."""
    padded = "\n" * (span.line - 1) + " " * (span.col - 1) + text
    tokens = tokenize(padded, path, diags)[:-1]
    return il_pou(pou, text, read(tokens, path, diags))


def read(tokens: list[Token], path: str, diags: Diagnostics) -> list[Line]:
    """The instructions and labels of an IL body's tokens (without the END_ keyword)."""
    return _IlReader(tokens, path, diags).lines()


class _IlReader:
    def __init__(self, tokens: list[Token], path: str, diags: Diagnostics) -> None:
        self.toks = tokens
        self.path = path
        self.diags = diags
        self.pos = 0

    def lines(self) -> list[Line]:
        out: list[Line] = []
        while self.pos < len(self.toks):
            tok = self.toks[self.pos]
            nxt = self.toks[self.pos + 1] if self.pos + 1 < len(self.toks) else None
            if tok.kind == "IDENT" and nxt is not None and nxt.kind == "OP" and nxt.value == ":":
                out.append(Label(tok.value, tok.text, tok.span))
                self.pos += 2
                continue
            end = self.instruction_end(self.pos)
            try:
                out.append(self.instruction(self.toks[self.pos : end]))
            except ParseError as err:
                self.diags.error(err.span, str(err), "E140")
            self.pos = end
        return out

    def instruction_end(self, start: int) -> int:
        """Just past the last token of the instruction starting at `start`: the end of its line, or
        of the line where a parenthesis opened on it closes (a call's arguments over lines). The `(`
        of a deferred operation (`AND(`) opens instructions of their own, on the lines after it."""
        word, size = self.word(start)
        deferred = _modifiers(word)[0] in _BINARY and self.is_op(start + size, "(")
        line = self.toks[start].span.line
        depth, k = 0, start
        while k < len(self.toks) and (depth > 0 or self.toks[k].span.line == line):
            tok = self.toks[k]
            if tok.kind == "OP" and tok.value == "(" and not (deferred and k == start + size):
                depth += 1
            elif tok.kind == "OP" and tok.value == ")" and depth > 0:
                depth -= 1
                line = tok.span.line
            k += 1
        return k

    def is_op(self, k: int, value: str) -> bool:
        return k < len(self.toks) and self.toks[k].kind == "OP" and self.toks[k].value == value

    def word(self, k: int) -> tuple[str, int]:
        """The operator written at `k` (upper case; `&N` joined) and how many tokens it takes."""
        tok = self.toks[k]
        if tok.kind == "OP" and tok.value == "&":
            nxt = self.toks[k + 1] if k + 1 < len(self.toks) else None
            adjacent = nxt is not None and nxt.span.line == tok.span.line and nxt.span.col == tok.span.col + 1
            if adjacent and nxt is not None and nxt.kind == "IDENT" and nxt.value == "N":
                return "&N", 2
            return "&", 1
        if tok.kind in ("IDENT", "KW"):
            return tok.value, 1
        return (")", 1) if tok.kind == "OP" and tok.value == ")" else ("", 1)

    def instruction(self, toks: list[Token]) -> Instruction:
        head = toks[0]
        word, size = self.word(self.pos)
        extent = _extent(toks)
        if not word:
            raise ParseError(head.span, f"expected an IL operator or a label, found '{head.text}'")
        op, negate, cond = _modifiers(word)
        rest = toks[size:]
        ins = Instruction(op, extent, negate, cond)
        if op == "FUNCTION":
            if head.kind != "IDENT":
                raise ParseError(head.span, f"'{head.text}' is not an IL operator")
            ins.name = head.value
            opens = rest and rest[0].kind == "OP" and rest[0].value == "("
            if opens and rest[0].span.col == head.span.col + len(head.text):
                ins.call = self.call(toks, head)
            else:
                ins.operands = self.operand_list(rest, head)
            return ins
        if op in _BINARY and rest and rest[0].kind == "OP" and rest[0].value == "(":
            ins.deferred = True
            rest = rest[1:]
            if rest:
                ins.operand = self.operand(rest, head)
            return ins
        if op == ")":
            if rest:
                raise ParseError(rest[0].span, "expected the end of the line after ')'")
            return ins
        if op == "NOT" or op == "RET":
            if rest:
                raise ParseError(rest[0].span, f"{word} takes no operand")
            return ins
        if not rest:
            raise ParseError(head.span, f"{word} needs an operand")
        if op == "JMP":
            if len(rest) != 1 or rest[0].kind != "IDENT":
                raise ParseError(rest[0].span, f"{word} needs a label, found '{rest[0].text}'")
            ins.name, ins.spelling = rest[0].value, rest[0].text
            return ins
        if op == "CAL":
            ins.call = self.call(rest, head)
            return ins
        ins.operand = self.operand(rest, head)
        if op in ("ST", "S", "R", *INPUT_OPERATORS) and not isinstance(
            ins.operand, ast.Name | ast.Member | ast.Index
        ):
            raise ParseError(ins.operand.span, f"{word} needs a variable to write, not an expression")
        return ins

    def parser(self, toks: list[Token]) -> Parser:
        last = toks[-1]
        end = Span(self.path, last.span.line, last.span.col + len(last.text))
        eof = Token("EOF", None, "end of line", end)
        return Parser([*toks, eof], self.path, self.diags)

    def trailing(self, p: Parser, head: Token) -> ParseError:
        found = p.tok.text
        return ParseError(p.tok.span, f"expected the end of the {head.text} instruction, found '{found}'")

    def operand(self, toks: list[Token], head: Token) -> ast.Expr:
        p = self.parser(toks)
        value = p.expression()
        if p.tok.kind != "EOF":
            raise self.trailing(p, head)
        return value

    def operand_list(self, toks: list[Token], head: Token) -> list[ast.Expr]:
        if not toks:
            return []
        p = self.parser(toks)
        values = [p.expression()]
        while p.accept_op(","):
            values.append(p.expression())
        if p.tok.kind != "EOF":
            raise ParseError(p.tok.span, f"expected ',' or the end of the {head.text} instruction")
        return values

    def call(self, toks: list[Token], head: Token) -> ast.Call:
        """`fb`, `fb(IN := x, PT := T#1s)` or `fb(x, T#1s)`: an instance (or function) and arguments."""
        p = self.parser(toks)
        if p.tok.kind != "IDENT":
            raise ParseError(p.tok.span, f"{head.text} needs a function block instance, found '{p.tok.text}'")
        target = p.postfix()
        if p.tok.kind != "EOF":
            raise self.trailing(p, head)
        if isinstance(target, ast.Call):
            return target
        return ast.Call(target.span, target, [])


def _modifiers(word: str) -> tuple[str, bool, str]:
    """The operator of a written operator word, its N modifier and its C/CN modifier."""
    if word in _PLAIN or word == ")":
        return word, False, ""
    for base in _CONDITIONAL:
        if word == base + "C":
            return base, False, "C"
        if word == base + "CN":
            return base, False, "CN"
    if word.endswith("N") and word[:-1] in _NEGATABLE:
        return word[:-1], True, ""
    return "FUNCTION", False, ""


def _extent(toks: list[Token]) -> Extent:
    first, last = toks[0].span, toks[-1].span
    return Extent(first.path, first.line, first.col, last.line, last.col + len(toks[-1].text))


# ---- lowering -----------------------------------------------------------------------------------


def lower(units: list[ast.Unit], library: Mapping[str, type], diags: Diagnostics) -> None:
    """Fill the body of every IL POU with its ST statements (block signatures name the positional
    arguments of `CAL fb(x, y)`)."""
    pous = [p for u in units for p in u.pous if isinstance(p, IlPou) and not p.lowered]
    if not pous:
        return
    sigs = ladder.signatures(units, library)
    for pou in pous:
        _IlLowering(pou, sigs, diags).run()
        pou.lowered = True


class _NoResult(Exception):
    """The CR is used where there is none; reported at the instruction."""


@dataclass
class _Deferred:
    ins: Instruction
    outer: ast.Expr


class _IlLowering:
    def __init__(self, pou: IlPou, sigs: Mapping[str, ladder.Signature], diags: Diagnostics) -> None:
        self.pou = pou
        self.sigs = sigs
        self.diags = diags
        self.types = {d.name: d.type for s in pou.sections for d in s.decls}
        self.hidden: list[ast.VarDecl] = []
        self.cr: ast.Expr | None = None
        self.lost = ""  # why there is no CR, when a write took it away
        self.stack: list[_Deferred] = []
        self.out: list[ast.Stmt] = []
        self.blocks: list[list[Instruction]] = [[]]
        self.labels: dict[str, int] = {}
        self.carried: dict[int, ast.TypeSpec | None] = {}  # blocks entered with a CR: its type

    def run(self) -> None:
        label_spans: dict[str, Label] = {}
        for line in self.pou.code:
            if isinstance(line, Label):
                if line.name in self.labels:
                    first = label_spans[line.name].span
                    message = f"label '{line.spelling}' is already defined (first at line {first.line})"
                    self.diags.error(line.span, message, "E141")
                    continue
                self.labels[line.name] = len(self.blocks)
                label_spans[line.name] = line
                self.blocks.append([])
            else:
                self.blocks[-1].append(line)
        for ins in self.instructions():
            if ins.op == "JMP" and ins.name not in self.labels:
                self.diags.error(ins.span, f"JMP to label '{ins.spelling}', which is not defined", "E141")
        if len(self.blocks) == 1:
            self.pou.body = self.block(0)
        else:
            self.pou.body = self.state_machine(label_spans)
        if self.hidden:
            section = ast.VarSection("VAR_TEMP", False, False, self.hidden, self.pou.span)
            self.pou.sections.append(section)
            self.pou.hidden = section

    def instructions(self) -> Iterator[Instruction]:
        for block in self.blocks:
            yield from block

    # ---- control flow ---------------------------------------------------------------------------

    def state_machine(self, label_spans: dict[str, Label]) -> list[ast.Stmt]:
        span = self.pou.span
        for k in self.needing():
            self.carried[k] = None
        branches = []
        for k in range(len(self.blocks)):
            branches.append(([ast.CaseLabel(ast.Literal(span, k), None)], self.block(k)))
        names = {k: label_spans[name] for name, k in self.labels.items()}
        for k, spec in self.carried.items():
            if spec is None:
                self.diags.error(
                    names[k].span,
                    f"the current result carried into label '{names[k].spelling}' is of a type that cannot "
                    "be told from the instructions before it: load a value (LD) after the label",
                    "E140",
                )
                return []  # its uses would only repeat this error
            self.hide(self.carrier(k), spec)
        self.hide(_PC, ast.NamedType("DINT", span))
        pc = ast.Name(span, _PC)
        case = ast.Case(span, pc, branches, [])
        # A watchdog fault of a backward jump names the first label's line.
        first = min((label.span for label in label_spans.values()), key=lambda s: s.line, default=span)
        loop = ast.While(first, _true(span), [case])
        return [ast.Assign(span, pc, ast.Literal(span, 0)), loop]

    def needing(self) -> set[int]:
        """The label blocks whose first use of the CR comes before a load: entered with a CR."""
        need: set[int] = set()
        changed = True
        while changed:
            changed = False
            for k in range(1, len(self.blocks)):
                if k not in need and self.uses_first(k, need):
                    need.add(k)
                    changed = True
        return need

    def uses_first(self, k: int, need: set[int]) -> bool:
        for ins in self.blocks[k]:
            if ins.op == "LD" or (ins.op == "FUNCTION" and ins.call is not None):
                return False
            if ins.op == "JMP" and not ins.cond:
                return self.labels.get(ins.name, -1) in need
            if ins.op == "RET" and not ins.cond:
                return False
            if ins.op not in ("CAL", "RET") or ins.cond:
                return True
        return k + 1 < len(self.blocks) and k + 1 in need

    def carrier(self, k: int) -> str:
        return f"{HIDDEN_PREFIX}CR{k}"

    def goto(self, k: int, span: Span) -> list[ast.Stmt]:
        """Continue at block `k`, carrying the CR if it needs one."""
        out: list[ast.Stmt] = []
        if k in self.carried:
            cr = self.need("the jump")
            self.carried[k] = _wider(self.carried[k], _infer(cr, self.types))
            out.append(ast.Assign(span, ast.Name(span, self.carrier(k)), copy.deepcopy(cr)))
        out.append(ast.Assign(span, ast.Name(span, _PC), ast.Literal(span, k)))
        return out

    def block(self, k: int) -> list[ast.Stmt]:
        self.out = []
        self.cr = ast.Name(self.pou.span, self.carrier(k)) if k in self.carried else None
        self.lost = "" if k == 0 else "no current result is carried into this label: load a value (LD) first"
        self.stack = []
        ended = False
        for ins in self.blocks[k]:
            try:
                ended = self.instruction(ins)
            except _NoResult as err:
                self.diags.error(ins.span, str(err), "E140")
        for deferred in self.stack:
            self.diags.error(deferred.ins.span, "this parenthesis is never closed: end it with ')'", "E140")
        if len(self.blocks) > 1 and not ended:
            last = self.blocks[k][-1].span if self.blocks[k] else self.pou.span
            if k + 1 < len(self.blocks):
                try:
                    self.out += self.goto(k + 1, last)
                except _NoResult as err:
                    self.diags.error(last, str(err), "E140")
            else:
                self.out.append(ast.Exit(last))
        return self.out

    # ---- the instructions -----------------------------------------------------------------------

    def need(self, what: str) -> ast.Expr:
        if self.cr is None:
            raise _NoResult(self.lost or f"there is no current result for {what}: load a value (LD) first")
        return self.cr

    def value(self, ins: Instruction) -> ast.Expr:
        """A fresh copy of the CR for one more use (the checker annotates each node it visits)."""
        return copy.deepcopy(self.need(_written(ins)))

    def instruction(self, ins: Instruction) -> bool:
        """Lower one instruction; True when it ends its block (JMP, RET)."""
        if self.stack and ins.op in ("JMP", "RET"):
            self.diags.error(ins.span, f"{ins.op} inside a parenthesis: close it with ')' first", "E141")
            return False
        op = ins.op
        if op == "LD" and not ins.negate and self.is_instance(ins.operand, "LD"):
            self.input(ins, "LD")  # `LD down`: the load input operator of a CTD or CTUD
        elif op == "LD":
            self.set(_not(ins.span, ins.operand) if ins.negate else ins.operand)
        elif op == "ST":
            self.store(ins)
        elif op in ("S", "R"):
            self.set_reset(ins)
        elif op in INPUT_OPERATORS:
            self.input(ins, op)
        elif op == "NOT":
            self.set(_not(ins.span, self.need("NOT")))
        elif op in _BINARY:
            self.binary(ins)
        elif op == ")":
            self.close(ins)
        elif op == "FUNCTION":
            self.function(ins)
        elif op == "CAL":
            self.cal(ins)
        elif op == "JMP":
            return self.jump(ins)
        elif op == "RET":
            self.when(ins, [ast.Return(ins.span)])
            if not ins.cond:
                self.cr, self.lost = None, "no instruction after RET runs: put a label before it"
                return True
        return False

    def set(self, value: ast.Expr | None) -> None:
        self.cr = value
        self.lost = ""

    def when(self, ins: Instruction, body: list[ast.Stmt]) -> None:
        """`body`, under the C or CN modifier's condition on the CR."""
        if not ins.cond:
            self.out += body
            return
        cond = self.value(ins)
        self.out.append(ast.If(ins.span, [(_not(ins.span, cond) if ins.cond == "CN" else cond, body)], []))

    def store(self, ins: Instruction) -> None:
        assert ins.operand is not None
        target = ins.operand
        value = self.value(ins)
        self.out.append(ast.Assign(ins.span, target, _not(ins.span, value) if ins.negate else value))
        if _root(target) in _names(self.need("ST")):  # the CR read what was just written
            stored = copy.deepcopy(target)
            self.set(_not(ins.span, stored) if ins.negate else stored)

    def set_reset(self, ins: Instruction) -> None:
        assert ins.operand is not None
        target = ins.operand
        if self.is_instance(target):  # `R c1`: the block's input operator (the checker knows R)
            self.input(ins, ins.op)
            return
        if _root(target) in _names(self.need(ins.op)):  # keep the CR, which the write changes
            name = f"{HIDDEN_PREFIX}SR{len(self.hidden)}"
            self.hide(name, ast.NamedType("BOOL", ins.span))
            self.out.append(ast.Assign(ins.span, ast.Name(ins.span, name), self.value(ins)))
            self.set(ast.Name(ins.span, name))
        written = ast.Assign(ins.span, copy.deepcopy(target), ast.Literal(ins.span, ins.op == "S", "BOOL"))
        self.out.append(ast.If(ins.span, [(self.value(ins), [written])], []))

    def input(self, ins: Instruction, param: str) -> None:
        """`CU c1`: the block called with the CR as that input."""
        assert ins.operand is not None
        self.call(ins, ast.Call(ins.span, ins.operand, [ast.Arg(param, self.value(ins), False, ins.span)]))

    def binary(self, ins: Instruction) -> None:
        outer = self.need(_written(ins))
        if ins.deferred:
            self.stack.append(_Deferred(ins, outer))
            self.cr = ins.operand
            self.lost = f"there is no current result inside '{_written(ins)}(': load a value (LD) first"
            return
        assert ins.operand is not None
        self.set(self.combine(ins, outer, ins.operand))

    def close(self, ins: Instruction) -> None:
        if not self.stack:
            raise _NoResult("')' closes no parenthesis")
        deferred = self.stack.pop()
        inner = self.need("')'")
        self.set(self.combine(deferred.ins, deferred.outer, inner, ins.span))

    def combine(self, ins: Instruction, left: ast.Expr, right: ast.Expr, end: Span | None = None) -> ast.Expr:
        span = ins.span
        if end is not None:
            span = Extent(span.path, span.line, span.col, end.line, getattr(end, "end_col", end.col))
        if ins.negate:
            right = _not(span, right)
        return ast.Binary(span, _BINARY[ins.op], left, right)

    def function(self, ins: Instruction) -> None:
        if ins.call is not None:  # formal: the arguments are all given, the CR is not one
            self.set(ins.call)
            return
        first = self.need(f"'{ins.name}' (its first input)")
        callee = ast.Name(ins.span, ins.name)
        rest = [ast.Arg(None, o, False, o.span) for o in ins.operands]
        args = [ast.Arg(None, first, False, ins.span), *rest]
        self.set(ast.Call(ins.span, callee, args))

    def cal(self, ins: Instruction) -> None:
        assert ins.call is not None
        call = ins.call
        positional = [a for a in call.args if a.name is None]
        if positional and isinstance(call.callee, ast.Name):
            call = self.named(call)
        self.call(ins, call)

    def named(self, call: ast.Call) -> ast.Call:
        """`CAL fb(x, y)`: the arguments given to the block's inputs, then outputs, in order."""
        assert isinstance(call.callee, ast.Name)
        spec = self.types.get(call.callee.name)
        sig = self.sigs.get(spec.name) if isinstance(spec, ast.NamedType) else None
        if sig is None or any(a.name is not None for a in call.args):
            return call  # the checker says what is wrong
        params = [*((n, False) for n, _ in sig.inputs), *((n, True) for n, _ in sig.outputs)]
        if len(call.args) > len(params):
            return call
        given = params[: len(call.args)]
        args = [ast.Arg(name, a.value, out, a.span) for a, (name, out) in zip(call.args, given, strict=True)]
        return ast.Call(call.span, call.callee, args)

    def call(self, ins: Instruction, call: ast.Call) -> None:
        self.when(ins, [ast.CallStmt(ins.span, call)])
        written = {_root(call.callee)} | {_root(a.value) for a in call.args if a.output}
        if self.cr is not None and written & _names(self.cr):
            self.cr = None
            self.lost = (
                f"the current result read what the call at line {ins.span.line} changed: "
                "load it again (LD) after the call"
            )

    def jump(self, ins: Instruction) -> bool:
        target = self.labels.get(ins.name)
        if target is None:
            return False
        body = [*self.goto(target, ins.span), ast.Continue(ins.span)]
        self.when(ins, body)
        if ins.cond:
            return False
        self.cr, self.lost = None, "no instruction after JMP runs: put a label before it"
        return True

    def is_instance(self, target: ast.Expr | None, param: str = "") -> bool:
        """Whether `target` is a block instance (with the input `param`, if given: `LD down`)."""
        spec = self.types.get(target.name) if isinstance(target, ast.Name) else None
        sig = self.sigs.get(spec.name) if isinstance(spec, ast.NamedType) else None
        return sig is not None and (not param or any(name == param for name, _ in sig.inputs))

    def hide(self, name: str, spec: ast.TypeSpec) -> None:
        self.hidden.append(ast.VarDecl(name, spec, None, None, self.pou.span))


def _written(ins: Instruction) -> str:
    return ins.op + ("N" if ins.negate else "") + ins.cond + ("(" if ins.deferred else "")


def _true(span: Span) -> ast.Literal:
    return ast.Literal(span, True, "BOOL")


def _not(span: Span, value: ast.Expr | None) -> ast.Expr:
    assert value is not None
    return ast.Unary(span, "NOT", value)


def _root(e: ast.Expr) -> str:
    while isinstance(e, ast.Member | ast.Index):
        e = e.base
    return e.name if isinstance(e, ast.Name) else ""


def _names(e: object) -> set[str]:
    """Every variable an expression reads."""
    found: set[str] = set()

    def walk(node: object) -> None:
        if isinstance(node, ast.Name):
            found.add(node.name)
        if isinstance(node, ast.Expr | ast.Arg):
            for f in dataclasses.fields(node):
                walk(getattr(node, f.name))
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(e)
    return found


def _wider(a: ast.TypeSpec | None, b: ast.TypeSpec | None) -> ast.TypeSpec | None:
    """The type both widen to, as the checker widens an operation's operands (else the first)."""
    if isinstance(a, ast.NamedType) and isinstance(b, ast.NamedType):
        wider = common(ELEMENTARY[a.name], ELEMENTARY[b.name])
        return ast.NamedType(wider.name, a.span) if wider is not None else a
    return a or b


def _infer(e: ast.Expr, types: Mapping[str, ast.TypeSpec]) -> ast.TypeSpec | None:
    """The type of a CR as far as the POU's declarations tell it (for a hidden variable)."""
    if isinstance(e, ast.Literal):
        if isinstance(e.value, bool):
            return ast.NamedType("BOOL", e.span)
        if e.type_name in ELEMENTARY:
            return ast.NamedType(e.type_name, e.span)
        return ast.StringType(None, e.span) if isinstance(e.value, str) else None
    if isinstance(e, ast.Name):
        spec = types.get(e.name)
        elementary = isinstance(spec, ast.NamedType) and spec.name in ELEMENTARY
        return spec if elementary or isinstance(spec, ast.StringType) else None
    if isinstance(e, ast.Index) and isinstance(e.base, ast.Name):
        array = types.get(e.base.name)
        if isinstance(array, ast.ArrayType) and isinstance(array.element, ast.NamedType):
            return array.element if array.element.name in ELEMENTARY else None
        return None
    if isinstance(e, ast.Unary):
        return _infer(e.operand, types)
    if isinstance(e, ast.Binary):
        if e.op in _COMPARISONS:
            return ast.NamedType("BOOL", e.span)
        return _wider(_infer(e.left, types), _infer(e.right, types))
    if isinstance(e, ast.Call) and isinstance(e.callee, ast.Name):
        m = _CONVERSION.match(e.callee.name)
        if m and m.group(1) in ELEMENTARY:
            return ast.NamedType(m.group(1), e.span)
    return None
