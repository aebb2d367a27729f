"""Structured Text tokens: keywords and identifiers (case-insensitive), literals, comments.

Literals are decoded here so the parser sees values: integers (based `16#FF`, with `_`), reals,
durations (`T#1s500ms` as microseconds), TOD/DATE/DT, strings. A `TYPE#` prefix becomes its own
token and the parser reads the literal after it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any

from plc_runtime.lang.diagnostics import Diagnostics, Span
from plc_runtime.lang.extensions import INLINE_C
from plc_runtime.lang.values import TIME_UNITS, parse_date

KEYWORDS = frozenset(
    [
        "PROGRAM",
        "END_PROGRAM",
        "FUNCTION",
        "END_FUNCTION",
        "FUNCTION_BLOCK",
        "END_FUNCTION_BLOCK",
        "TYPE",
        "END_TYPE",
        "STRUCT",
        "END_STRUCT",
        "ARRAY",
        "OF",
        "VAR",
        "VAR_INPUT",
        "VAR_OUTPUT",
        "VAR_IN_OUT",
        "VAR_TEMP",
        "VAR_GLOBAL",
        "VAR_EXTERNAL",
        "END_VAR",
        "RETAIN",
        "NON_RETAIN",
        "CONSTANT",
        "AT",
        "IF",
        "THEN",
        "ELSIF",
        "ELSE",
        "END_IF",
        "CASE",
        "END_CASE",
        "FOR",
        "TO",
        "BY",
        "DO",
        "END_FOR",
        "WHILE",
        "END_WHILE",
        "REPEAT",
        "UNTIL",
        "END_REPEAT",
        "EXIT",
        "CONTINUE",
        "RETURN",
        "CONFIGURATION",
        "END_CONFIGURATION",
        "RESOURCE",
        "END_RESOURCE",
        "ON",
        "TASK",
        "WITH",
        "NOT",
        "AND",
        "OR",
        "XOR",
        "MOD",
        "TRUE",
        "FALSE",
        "STRING",
        "WSTRING",
    ]
)

TIME_PREFIXES = frozenset({"T", "TIME", "LT", "LTIME"})
DATE_PREFIXES = {
    "TOD": "TOD",
    "TIME_OF_DAY": "TOD",
    "D": "DATE",
    "DATE": "DATE",
    "DT": "DT",
    "DATE_AND_TIME": "DT",
}
_DATE_EXAMPLE = {"TOD": "TOD#12:30:15", "DATE": "D#2024-01-15", "DT": "DT#2024-01-15-12:30:00"}

_UNIT_US = {unit.upper(): size for unit, size in TIME_UNITS}
_DURATION = re.compile(r"(-)?((?:\d[\d_]*(?:\.\d+)?(?:ms|us|ns|d|h|m|s)_?)+)", re.IGNORECASE)
_DURATION_PART = re.compile(r"(\d[\d_]*(?:\.\d+)?)(ms|us|ns|d|h|m|s)", re.IGNORECASE)
_NUMBER = re.compile(r"\d[\d_]*(\.\d[\d_]*)?([eE][+-]?\d+)?")
_BASED = re.compile(r"(2|8|16)#([0-9A-Fa-f_]+)")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_DIRECT = re.compile(r"%([IQM])([XBWDL]?)(\*|\d+(?:\.\d+)*)", re.IGNORECASE)
_DATE_BODY = re.compile(r"[0-9:.\-]+")
_OPS = (
    ":=",
    "=>",
    "<=",
    ">=",
    "<>",
    "**",
    "..",
    "(",
    ")",
    "[",
    "]",
    ",",
    ";",
    ":",
    ".",
    "+",
    "-",
    "*",
    "/",
    "=",
    "<",
    ">",
    "&",
    "#",
    "^",
)


@dataclass(frozen=True)
class Token:
    """kind: IDENT, KW, INT, REAL, TIME, DATE, STRING, TYPED (a `TYPE#` prefix), DIRECT, OP or EOF.

    `value` is the upper-case name for IDENT/KW/TYPED, the decoded value for literals and the
    operator text for OP; `text` is the source spelling. `pragmas` are the `{...}` pragmas written
    just before the token (their text between the braces, and where each starts): the parser reads
    the ones it knows, on a declaration, and ignores the others, as the standard allows.
    """

    kind: str
    value: Any  # by kind: str (IDENT, KW, OP, STRING), int, float, TIME in µs, (DATE kind, value)
    text: str
    span: Span
    pragmas: tuple[tuple[str, Span], ...] = ()


def parse_duration(body: str) -> int | None:
    """`1m30s`, `-250ms`, `1.5s` (the part after `T#`) to microseconds; None when malformed."""
    m = _DURATION.fullmatch(body)
    if not m:
        return None
    total = 0.0
    for number, unit in _DURATION_PART.findall(m.group(2)):
        value = float(number.replace("_", ""))
        total += value / 1000 if unit.upper() == "NS" else value * _UNIT_US[unit.upper()]
    us = round(total)
    return -us if m.group(1) else us


def tokenize(source: str, path: str, diags: Diagnostics) -> list[Token]:
    """Split a whole file into tokens; bad characters and unclosed comments become diagnostics."""
    tokens: list[Token] = []
    pragmas: dict[int, list[tuple[str, Span]]] = {}  # index of the token that follows -> its pragmas
    i, line, line_start, n = 0, 1, 0, len(source)

    def span_at(pos: int) -> Span:
        return Span(path, line, pos - line_start + 1)

    while i < n:
        c = source[i]
        if c == "\n":
            line, line_start, i = line + 1, i + 1, i + 1
            continue
        if c in " \t\r\f\v":
            i += 1
            continue
        start = i
        if source.startswith("(*", i) or source.startswith("/*", i):
            close = "*)" if c == "(" else "*/"
            end = source.find(close, i + 2)
            if end < 0:
                diags.error(span_at(i), f"comment is never closed (expected '{close}')", "E100")
                break
            for k in range(i, end):
                if source[k] == "\n":
                    line, line_start = line + 1, k + 1
            i = end + 2
            continue
        if source.startswith("//", i):
            end = source.find("\n", i)
            i = n if end < 0 else end
            continue
        if source.startswith("{{", i):
            end = source.find("}}", i)
            diags.error(span_at(i), INLINE_C, "E005")
            if end < 0:
                break
            for k in range(i, end):
                if source[k] == "\n":
                    line, line_start = line + 1, k + 1
            i = end + 2
            continue
        if c == "{":
            end = source.find("}", i)
            if end < 0:
                diags.error(span_at(i), "pragma is never closed (expected '}')", "E100")
                break
            pragmas.setdefault(len(tokens), []).append((source[i + 1 : end], span_at(i)))
            for k in range(i, end):
                if source[k] == "\n":
                    line, line_start = line + 1, k + 1
            i = end + 1
            continue
        span = span_at(i)
        if c.isalpha() or c == "_":
            m = _IDENT.match(source, i)
            assert m is not None  # a letter or '_' starts a name
            text = m.group()
            upper = text.upper()
            i = m.end()
            if i < n and source[i] == "#":
                if upper in TIME_PREFIXES:
                    m2 = _DURATION.match(source, i + 1)
                    body = m2.group() if m2 else ""
                    us = parse_duration(body) if body else None
                    if us is None:
                        diags.error(
                            span, f"malformed duration literal '{text}#...' (expected e.g. T#1s500ms)", "E100"
                        )
                        us = 0
                    i = i + 1 + len(body)
                    tokens.append(Token("TIME", us, source[start:i], span))
                    continue
                if upper in DATE_PREFIXES:
                    kind = DATE_PREFIXES[upper]
                    m2 = _DATE_BODY.match(source, i + 1)
                    body = m2.group() if m2 else ""
                    i = i + 1 + len(body)
                    us = parse_date(kind, body)
                    if us is None:
                        diags.error(
                            span,
                            f"malformed {kind} literal '{source[start:i]}' (expected e.g. "
                            f"{_DATE_EXAMPLE[kind]})",
                            "E100",
                        )
                        us = 0
                    tokens.append(Token("DATE", (kind, us), source[start:i], span))
                    continue
                i += 1
                tokens.append(Token("TYPED", upper, source[start:i], span))
                continue
            tokens.append(Token("KW" if upper in KEYWORDS else "IDENT", upper, text, span))
            continue
        if c.isdigit():
            m = _BASED.match(source, i)
            if m:
                i = m.end()
                digits = m.group(2).replace("_", "")
                try:
                    value = int(digits, int(m.group(1)))
                except ValueError:
                    diags.error(span, f"malformed base-{m.group(1)} literal '{m.group()}'", "E100")
                    value = 0
                tokens.append(Token("INT", value, m.group(), span))
                continue
            m = _NUMBER.match(source, i)
            assert m is not None  # a digit starts a number
            text = m.group()
            i = m.end()
            clean = text.replace("_", "")
            if m.group(1) or m.group(2):  # 1E3 (integer mantissa with exponent) is a REAL too
                tokens.append(Token("REAL", float(clean), text, span))
            else:
                tokens.append(Token("INT", int(clean), text, span))
            continue
        if c in "'\"":
            end = i + 1
            chars: list[str] = []
            while end < n and source[end] != c and source[end] != "\n":
                if source[end] == "$" and end + 1 < n:
                    esc = source[end + 1]
                    chars.append(
                        {"N": "\n", "L": "\n", "R": "\r", "T": "\t", "P": "\f"}.get(esc.upper(), esc)
                    )
                    end += 2
                    continue
                chars.append(source[end])
                end += 1
            if end >= n or source[end] != c:
                diags.error(
                    span, "string literal is never closed (expected a closing quote on this line)", "E100"
                )
                i = end
                continue
            i = end + 1
            tokens.append(Token("STRING", "".join(chars), source[start:i], span))
            continue
        if c == "%":
            m = _DIRECT.match(source, i)
            if not m:
                diags.error(span, "malformed direct address (expected e.g. %IX0.0, %QW0, %MD2)", "E100")
                i += 1
                continue
            i = m.end()
            tokens.append(Token("DIRECT", m.group().upper(), m.group(), span))
            continue
        for op in _OPS:
            if source.startswith(op, i):
                i += len(op)
                tokens.append(Token("OP", op, op, span))
                break
        else:
            diags.error(span, f"unexpected character {c!r}", "E100")
            i += 1
    tokens.append(Token("EOF", None, "end of file", Span(path, line, i - line_start + 1)))
    for k, written in pragmas.items():
        tokens[k] = replace(tokens[k], pragmas=tuple(written))
    return tokens
