"""The conformance programs and what each expects, and the one process that runs them all.

Each `programs/*.st` is one rule of IEC 61131-3 (or one dialect form), its expectations written in
its own comments:

    (* expect after 3 scans: n = 3; done = TRUE; t = T#20ms; s = 'ab' *)
    (* expect error at 4:10: does not fit in INT *)      a compile error there, naming that
    (* expect warning W002 at 5:6 *)                     accepted with that warning
    (* expect fault: integer division by zero *)         runs, then faults
    (* xfail: what plclab does not do yet *)

`python -m tests.conformance.suite FILE...` runs each file through `plclab exec` (in this one
process, one command line after the other, parsed by the `plclab` parser) and prints one JSON
line per file: its exit code, stdout and stderr.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

PROGRAMS = Path(__file__).resolve().parent / "programs"

_COMMENT = re.compile(r"\(\*(.*?)\*\)", re.DOTALL)
_VALUES = re.compile(r"\bexpect(?: after (\d+) scans?)?:(.*)", re.DOTALL)  # to the comment's end
_ERROR = re.compile(r"\bexpect error at (\d+):(\d+):(.*)")  # to the line's end
_WARNING = re.compile(r"\bexpect warning (W\d{3}) at (\d+):(\d+)")
_FAULT = re.compile(r"\bexpect fault:(.*)")
_XFAIL = re.compile(r"\bxfail:(.*)")


@dataclass
class Case:
    """One conformance program and its expectations."""

    path: Path
    scans: int = 1
    values: dict[str, str] = field(default_factory=dict)  # name -> expected value as written
    errors: list[tuple[int, int, str]] = field(default_factory=list)
    warnings: list[tuple[str, int, int]] = field(default_factory=list)
    fault: str | None = None
    xfail: str | None = None

    @classmethod
    def read(cls, path: Path) -> Case:
        comments = _COMMENT.findall(path.read_text(encoding="utf-8"))
        text = "\n".join(comments)
        case = cls(path)
        for scans, body in (m for c in comments for m in _VALUES.findall(c)):
            case.scans = int(scans or 1)
            for item in body.split(";"):
                if item.strip():
                    name, _, value = item.partition("=")
                    case.values[name.strip()] = value.strip()
        case.errors = [(int(line), int(col), msg.strip()) for line, col, msg in _ERROR.findall(text)]
        case.warnings = [(code, int(line), int(col)) for code, line, col in _WARNING.findall(text)]
        fault = _FAULT.search(text)
        case.fault = fault.group(1).strip() if fault else None
        xfail = _XFAIL.search(text)
        case.xfail = xfail.group(1).strip() if xfail else None
        return case

    def argv(self) -> list[str]:
        args = ["exec", str(self.path), "--cycles", str(self.scans), "--json"]
        return args + (["--print", ",".join(self.values)] if self.values else [])


def expected(text: str) -> object:
    """An expected value as written: TRUE/FALSE, a number (16#FF too), a 'string', else the
    printed text (T#1s500ms, D#2024-01-15, an enumeration value's name)."""
    if text in ("TRUE", "FALSE"):
        return text == "TRUE"
    if text.startswith("'") and text.endswith("'"):
        return text[1:-1]
    base, sharp, digits = text.partition("#")
    if sharp and base in ("2", "8", "16"):
        return int(digits.replace("_", ""), int(base))
    for kind in (int, float):
        with contextlib.suppress(ValueError):
            return kind(text)
    return text


def cases() -> list[Case]:
    return [Case.read(p) for p in sorted(PROGRAMS.glob("*.st"))]


def run(paths: list[str]) -> None:
    from plc_runtime.cli import build_parser

    parser = build_parser()  # once: building the command line takes longer than running a program
    for path in paths:
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            args = parser.parse_args(Case.read(Path(path)).argv())
            rc = int(args.handler(args))
        print(json.dumps({"path": path, "rc": rc, "stdout": out.getvalue(), "stderr": err.getvalue()}))


if __name__ == "__main__":
    run(sys.argv[1:])
