"""The language pipeline in one call: sources → parse → check → generate → `compile()`.

`build` never raises for a user's mistake other than `CompileError`, which carries every
diagnostic; an unexpected failure inside the compiler becomes an "internal compiler error"
diagnostic too, so no Python traceback reaches the user.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import PurePath
from types import CodeType

from plc_runtime.lang import ast, il, ladder, plcopen, sfc
from plc_runtime.lang.check import check
from plc_runtime.lang.codegen import class_name, function_name, generate, library_name
from plc_runtime.lang.diagnostics import CompileError, Diagnostic, Diagnostics, Span
from plc_runtime.lang.model import CheckedProject
from plc_runtime.lang.rtlib import NAMESPACE, Watchdog

FrontEnd = Callable[[str, str, Diagnostics], ast.Unit]
# Source parsers by file suffix (ladder text, PLCopen XML); a file with an unknown suffix is read as
# Structured Text. A POU of a .st or .il file may have an IL body (lang/il.py).
FRONT_ENDS: dict[str, FrontEnd] = {
    ".st": il.parse,
    ".il": il.parse,
    ".ld": ladder.parse,
    ".xml": plcopen.parse,
}


@dataclass
class Compiled:
    """A compiled project: the checked model, the generated Python, its code and live namespace,
    and the warnings it compiled with (W001..., what IEC forbids and other runtimes accept)."""

    project: CheckedProject
    python: str
    namespace: dict
    watchdog: Watchdog
    sources: dict[str, str]
    code: CodeType
    warnings: list[Diagnostic] = field(default_factory=list)

    def pou_class(self, name: str) -> type:
        """The class of a PROGRAM or FUNCTION_BLOCK (construct with `(clock, globals)`)."""
        return self.namespace[class_name(name.upper())]

    def function(self, name: str):
        return self.namespace[function_name(name.upper())]


def analyse(
    sources: Mapping[str, str], library: Mapping[str, type], strict: bool = False
) -> tuple[list[ast.Unit], CheckedProject, Diagnostics]:
    """Parse and check; the diagnostics hold no error when the project can be compiled."""
    diags = Diagnostics(strict=strict)
    units = []
    for path, text in sources.items():
        front_end = FRONT_ENDS.get(PurePath(path).suffix.lower(), il.parse)
        try:
            units.append(front_end(text, path, diags))
        except Exception as exc:  # noqa: BLE001 - reported as a located internal error
            diags.error(
                Span(path, 1, 1),
                f"internal compiler error while parsing ({type(exc).__name__}: {exc})",
                "E999",
            )
    try:
        ladder.lower(units, library, diags)  # ladder boxes need every file's block signatures
        il.lower(units, library, diags)  # and IL's positional CAL arguments
        project = check(units, library, diags)
    except Exception as exc:  # noqa: BLE001
        first = next(iter(sources), "<input>")
        diags.error(
            Span(first, 1, 1), f"internal compiler error while checking ({type(exc).__name__}: {exc})", "E999"
        )
        project = CheckedProject()
    return units, project, diags


def diagnose(
    sources: Mapping[str, str], library: Mapping[str, type], strict: bool = False
) -> list[Diagnostic]:
    """Every compile error and warning of a project, sorted by file and position (empty when
    clean); `strict` reports the warnings as errors."""
    diags = analyse(sources, library, strict)[2]
    if not diags:
        try:
            build(sources, library)
        except CompileError as err:
            diags.items.extend(d for d in err.diagnostics if d.severity == "error")
    return diags.sorted()


def build(sources: Mapping[str, str], library: Mapping[str, type], strict: bool = False) -> Compiled:
    """Compile a project once (per deploy); raises CompileError listing every error and warning
    (`strict`: the warnings are errors); the compiled project keeps its warnings."""
    sources = dict(sources)
    _, project, diags = analyse(sources, library, strict)
    if diags:
        raise CompileError(diags.items, sources)
    try:
        python, starts = generate(project)
        code = compile(python, "<plc program>", "exec")
    except SyntaxError as exc:  # one of Python's own limits, such as 200 nested parentheses
        lines = [line for line, _ in starts]
        at = bisect.bisect_right(lines, exc.lineno or 0) - 1
        span = starts[at][1] if at >= 0 else Span(next(iter(sources), "<input>"), 1, 1)
        message = f"statement too complex to compile ({exc.msg}): split it, e.g. with a temporary variable"
        raise CompileError([Diagnostic.at(span, message, "E013")], sources) from None
    except Exception as exc:  # noqa: BLE001
        raise _internal(project, sources, exc) from exc
    return load(project, python, code, sources, library, diags.sorted())


def load(
    project: CheckedProject,
    python: str,
    code: CodeType,
    sources: dict[str, str],
    library: Mapping[str, type],
    warnings: list[Diagnostic] | None = None,
) -> Compiled:
    """Run the module body of a compiled project (`build`'s last step, or a compile done elsewhere:
    plc_runtime.engine.compiling); raises CompileError if it fails."""
    watchdog = Watchdog()
    namespace = dict(NAMESPACE, _wd=watchdog, __name__="plc_program")
    namespace.update({library_name(name.upper()): cls for name, cls in library.items()})
    namespace.update(sfc.NAMESPACE)  # the step and action blocks charts are lowered to
    try:
        exec(code, namespace)  # noqa: S102 - our own generated code
    except Exception as exc:  # noqa: BLE001
        raise _internal(project, sources, exc) from exc
    return Compiled(project, python, namespace, watchdog, sources, code, warnings or [])


def _internal(project: CheckedProject, sources: Mapping[str, str], exc: Exception) -> CompileError:
    first = next(iter(project.pous.values()), None)
    span = first.span if first else Span(next(iter(sources), "<input>"), 1, 1)
    diag = Diagnostic.at(
        span, f"internal compiler error while generating code ({type(exc).__name__}: {exc})", "E999"
    )
    return CompileError([diag], dict(sources))
