"""`plclab ladder render|export|import`: SVG diagrams of ladder files, and PLCopen XML interchange.

Exit codes: 0 success; 1 an unreadable file or compile errors (reported as `path:line:col`);
2 command-line usage errors (argparse).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from plc_runtime.lang import ast, ladder, plcopen, st_text
from plc_runtime.lang.compiler import analyse
from plc_runtime.lang.diagnostics import CompileError, Diagnostics, format_diagnostics
from plc_runtime.loader import default_library, read_sources
from plc_runtime.views.render import render


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "ladder",
        help="ladder tools: render a .ld file as SVG; PLCopen XML export and import",
        description="Tools for ladder text files (.ld, docs/ladder.md).",
    )
    commands = parser.add_subparsers(title="ladder commands", metavar="COMMAND", required=True)
    draw = commands.add_parser(
        "render",
        help="write an SVG diagram of the rungs of a .ld file",
        description="Draw the rungs of a ladder file between the power rails, with their comments.",
    )
    draw.add_argument("file", type=Path, metavar="FILE")
    draw.add_argument(
        "-o", "--output", type=Path, metavar="OUT.svg", help="the SVG to write (default: FILE with .svg)"
    )
    draw.set_defaults(handler=run_render)

    out = commands.add_parser(
        "export",
        help="write .st/.ld/.xml files as one PLCopen XML project (TC6 v2.01)",
        description="Compile the files and write them as a PLCopen XML project: ladder as LD "
        "diagrams, ST as ST bodies (OpenPLC Editor and Beremiz open it); docs/plcopen.md.",
    )
    out.add_argument("files", nargs="+", type=Path, metavar="FILE")
    out.add_argument(
        "-o", "--output", type=Path, metavar="plc.xml", help="the XML to write (default: stdout)"
    )
    out.set_defaults(handler=run_export)

    imp = commands.add_parser(
        "import",
        help="write a PLCopen XML project (plc.xml) as Structured Text",
        description="Read a PLCopen XML project (LD, FBD and ST bodies), check it, and write it as ST.",
    )
    imp.add_argument("file", type=Path, metavar="plc.xml")
    imp.add_argument("-o", "--output", type=Path, metavar="OUT.st", help="the ST to write (default: stdout)")
    imp.set_defaults(handler=run_import)


def run_render(args: argparse.Namespace) -> int:
    try:
        sources = read_sources([args.file])
    except CompileError as err:
        print(err, file=sys.stderr)
        return 1
    path, text = next(iter(sources.items()))
    diags = Diagnostics()
    unit = ladder.parse(text, path, diags)
    if diags:
        print(format_diagnostics(diags.sorted(), sources), file=sys.stderr)
        return 1
    out = args.output or args.file.with_suffix(".svg")
    out.write_text(render(unit), encoding="utf-8")
    rungs = sum(len(lp.rungs) for lp in unit.ladders)
    print(f"wrote {out} ({rungs} rung{'s' if rungs != 1 else ''})")
    return 0


def _compiled_units(paths: list[Path]) -> list[ast.Unit] | None:
    """The checked units of the files; None after printing their errors."""
    try:
        sources = read_sources(paths)
    except CompileError as err:
        print(err, file=sys.stderr)
        return None
    units, _, diags = analyse(sources, default_library())
    if diags:
        print(format_diagnostics(diags.sorted(), sources), file=sys.stderr)
        return None
    return units


def _write(text: str, output: Path | None) -> None:
    if output is None:
        sys.stdout.write(text)
    else:
        output.write_text(text, encoding="utf-8")
        print(f"wrote {output}", file=sys.stderr)


def run_export(args: argparse.Namespace) -> int:
    units = _compiled_units(args.files)
    if units is None:
        return 1
    _write(plcopen.export(units, default_library(), args.files[0].stem), args.output)
    return 0


def run_import(args: argparse.Namespace) -> int:
    units = _compiled_units([args.file])
    if units is None:
        return 1
    _write(st_text.unit(units[0]), args.output)
    return 0
