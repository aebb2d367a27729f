"""Source positions and compile errors, shared by every front end (.st, .ld, PLCopen XML).

A front end reports each mistake as a `Diagnostic` and keeps going; `format_diagnostic` prints the
`path:line:col: error: message` form with the source line and a caret under the column. The code
(E001...) and the end of the span travel in the diagnostic (the engineering API's JSON shows them).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Span:
    """Where a construct starts in its source file (line and column counted from 1)."""

    path: str
    line: int
    col: int


@dataclass(frozen=True)
class Extent(Span):
    """A span whose end is known too: the construct ends just before `end_line:end_col`. The
    parser gives one to each expression, argument and statement; a token has a plain Span (the
    lexer makes one per token, so it stays as small as it can be)."""

    end_line: int = field(default=0, compare=False)
    end_col: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Diagnostic:
    """One user-facing compile error at a source position. `code` names its kind (E001...,
    docs/st-language.md); `end_line:end_col` is where the construct ends (0 when not known)."""

    path: str
    line: int
    col: int
    message: str
    severity: str = "error"
    code: str = field(default="", compare=False)  # the kind is told by the message; these add to it
    end_line: int = field(default=0, compare=False)
    end_col: int = field(default=0, compare=False)

    @classmethod
    def at(cls, span: Span, message: str, code: str = "", severity: str = "error") -> Diagnostic:
        if isinstance(span, Extent):
            return cls(span.path, span.line, span.col, message, severity, code, span.end_line, span.end_col)
        return cls(span.path, span.line, span.col, message, severity, code)


@dataclass
class Diagnostics:
    """Collects the diagnostics of one compilation; duplicates at the same position are dropped.
    A warning (W001...) is what other runtimes accept and IEC 61131-3 forbids: the program still
    compiles, unless `strict` makes every warning an error (`plclab check --strict`)."""

    items: list[Diagnostic] = field(default_factory=list)
    strict: bool = False
    _seen: set[Diagnostic] = field(default_factory=set, repr=False)

    def error(self, span: Span, message: str, code: str = "") -> None:
        self._add(Diagnostic.at(span, message, code))

    def warning(self, span: Span, message: str, code: str) -> None:
        self._add(Diagnostic.at(span, message, code, "error" if self.strict else "warning"))

    def _add(self, diag: Diagnostic) -> None:
        if diag not in self._seen:
            self._seen.add(diag)
            self.items.append(diag)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "error"]

    def __bool__(self) -> bool:
        """Whether there is an error (warnings do not stop a compilation)."""
        return any(d.severity == "error" for d in self.items)

    def sorted(self) -> list[Diagnostic]:
        return sorted(self.items, key=lambda d: (d.path, d.line, d.col))


class CompileError(Exception):
    """Raised by the public entry points when a program has errors; carries all of them."""

    def __init__(self, diagnostics: Iterable[Diagnostic], sources: dict[str, str] | None = None) -> None:
        self.diagnostics = sorted(diagnostics, key=lambda d: (d.path, d.line, d.col))
        self.sources = sources or {}
        super().__init__(format_diagnostics(self.diagnostics, self.sources))


def format_diagnostic(diag: Diagnostic, source: str | None = None) -> str:
    """`path:line:col: error: message`, then the offending source line and a caret under the column;
    a warning's (or, strict, an error's) dialect rule follows the message: `... [W002]`."""
    rule = f" [{diag.code}]" if diag.code.startswith("W") else ""
    head = f"{diag.path}:{diag.line}:{diag.col}: {diag.severity}: {diag.message}{rule}"
    if source is None:
        return head
    lines = source.splitlines()
    if not 1 <= diag.line <= len(lines):
        return head
    text = lines[diag.line - 1].expandtabs(1)
    return f"{head}\n    {text}\n    {' ' * (diag.col - 1)}^"


def format_diagnostics(diags: Iterable[Diagnostic], sources: dict[str, str]) -> str:
    return "\n".join(format_diagnostic(d, sources.get(d.path)) for d in diags)
