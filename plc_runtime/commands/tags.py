"""`plclab tags PROJECT`: the tag map of a project, as CSV or JSON, a FUXA device list, a Node-RED flow
or the OPC UA server's address space as a NodeSet2 document, for SCADA import.

The map comes from the same runtime variables and function as the running tag server's, so an
import matches what `plclab runtime` serves. Exit codes: 0 written; 1 a bad project, compile errors
(file:line:col) or an unwritable output, each reported on stderr; 2 usage errors (argparse).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from plc_runtime.io.setup import realtime
from plc_runtime.lang.diagnostics import CompileError
from plc_runtime.project import ProjectError, load_project
from plc_runtime.server.opcua_nodeset import (
    CatalogueError,
    catalogue_path,
    engineering,
    nodeset,
    read_catalogue,
)
from plc_runtime.server.tagmap import (
    TagMapError,
    TagSettings,
    fuxa_skipped,
    tag_map,
    to_csv,
    to_fuxa,
    to_json,
    to_node_red,
    unmatched_patterns,
)

FORMATS = ("csv", "json", "fuxa", "node-red", "opcua-nodeset")


def register(subparsers: argparse._SubParsersAction) -> None:
    tags = subparsers.add_parser(
        "tags",
        help="print the tag map of a project (CSV, JSON, a FUXA device, a Node-RED flow, an OPC UA NodeSet2)",
        description="Compile the project's programs and print every tag the runtime's Modbus server "
        "exports: name, type, access, table, address, Modicon address, registers, OPC UA node id, "
        "Sparkplug metric; or the same map as a FUXA device list or a Node-RED flow to import "
        "(docs/tag-server.md), or the OPC UA server's address space as a NodeSet2 XML document "
        "(docs/opcua.md).",
    )
    tags.add_argument("project", type=Path, metavar="PROJECT", help="project file (.toml)")
    tags.add_argument("--format", choices=FORMATS, default="csv", help="output format (csv)")
    tags.add_argument("--output", type=Path, metavar="FILE", help="write to FILE instead of stdout")
    tags.set_defaults(handler=run_tags)


def run_tags(args: argparse.Namespace) -> int:
    try:
        project = load_project(args.project)
        runtime = realtime(project)
    except (ProjectError, CompileError) as err:
        print(err, file=sys.stderr)
        return 1
    try:
        settings = TagSettings.of(project.tags)
        tags = tag_map(runtime.variables(), settings, runtime.program)
        endpoint = (project.name, project.tags.host, project.tags.port)
        if args.format == "csv":
            text = to_csv(tags, settings)
        elif args.format == "json":
            text = to_json(tags, settings)
        elif args.format == "node-red":
            text = to_node_red(tags, settings, *endpoint)
        elif args.format == "opcua-nodeset":
            try:
                catalogue = read_catalogue(catalogue_path(project.path))
            except CatalogueError as err:
                print(f"warning: {err}; the nodes have no units from it", file=sys.stderr)
                catalogue = {}
            text = nodeset(tags, engineering(runtime.variables(), catalogue), project.name)
        else:
            text = to_fuxa(tags, settings, *endpoint)
            if skipped := fuxa_skipped(tags):
                print(
                    f"warning: {project.path}: tags.word_order: FUXA has no low_first 64-bit type; "
                    f"{len(skipped)} tags left out of the export ({', '.join(skipped[:3])}, ...)",
                    file=sys.stderr,
                )
        for pattern in unmatched_patterns(runtime.variables(), settings.writable):
            print(f"warning: {project.path}: tags.writable: {pattern!r} matches no variable", file=sys.stderr)
    except TagMapError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    finally:
        runtime.close()
    if args.output is None:
        sys.stdout.write(text)
        return 0
    try:
        args.output.write_text(text, encoding="utf-8")
    except OSError as exc:
        print(f"error: cannot write {args.output}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    return 0
