"""`plclab check` and `plclab exec`: compile ST files, and run a program on a virtual clock.

Exit codes: 0 success; 1 compile errors, a run-time fault, or a bad script or variable name
(each reported as one clear message on stderr); 2 command-line usage errors (argparse).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from plc_runtime.engine.watchdog import ScanWatchdog
from plc_runtime.lang.diagnostics import CompileError, format_diagnostics
from plc_runtime.loader import (
    Instance,
    PlcFault,
    UnknownVariable,
    check_files,
    load_files,
    read_sources,
)
from plc_runtime.project import Project


class _UserError(Exception):
    """A mistake in the command's input, reported as its message and exit code 1."""


def register(subparsers: argparse._SubParsersAction) -> None:
    check = subparsers.add_parser(
        "check",
        help="compile IEC 61131-3 ST files and report every error",
        description="Parse and check ST files; exit 0 when clean or with warnings only, 1 with errors.",
    )
    check.add_argument("files", nargs="+", metavar="FILE")
    check.add_argument(
        "--strict",
        action="store_true",
        help="report what IEC 61131-3 forbids and other runtimes accept (the warnings) as errors",
    )
    check.set_defaults(handler=run_check)

    run = subparsers.add_parser(
        "exec",
        help="run an ST program for some scans on a virtual clock",
        description="Compile the files, instantiate a PROGRAM or CONFIGURATION and run it on a virtual "
        "clock, either N cycles or a JSON script of write/run/read steps.",
    )
    run.add_argument("files", nargs="+", metavar="FILE")
    run.add_argument(
        "--program", metavar="NAME", help="PROGRAM or CONFIGURATION to run (default: the only one)"
    )
    mode = run.add_mutually_exclusive_group(required=True)
    mode.add_argument("--cycles", type=int, metavar="N", help="run N scans, the first at t=0")
    mode.add_argument(
        "--script",
        type=Path,
        metavar="STEPS.json",
        help='JSON list of {"write": {var: value}}, {"run": {"time_us": T}}, {"read": [var, ...]}',
    )
    run.add_argument(
        "--cycle-ms",
        type=float,
        default=Project.task_interval_us / 1000,
        metavar="MS",
        help=f"scan period for --cycles ({Project.task_interval_us / 1000:g}, the default task interval)",
    )
    run.add_argument("--print", dest="print_vars", metavar="a,b.c", help="variables to print after --cycles")
    run.add_argument("--json", action="store_true", help="print one JSON object per read (TIME as T#...)")
    run.add_argument(
        "--strict",
        action="store_true",
        help="refuse what IEC 61131-3 forbids and other runtimes accept (the warnings, printed first)",
    )
    run.add_argument(
        "--budget-ms",
        type=float,
        default=1000.0,
        metavar="MS",
        help="watchdog: longest a single scan may run (1000)",
    )
    run.set_defaults(handler=run_exec)


def run_check(args: argparse.Namespace) -> int:
    diags = check_files(args.files, strict=args.strict)
    errors = sum(d.severity == "error" for d in diags)
    warnings = f", {_count(len(diags) - errors, 'warning')}" if len(diags) > errors else ""
    if diags:
        try:
            sources = read_sources([d.path for d in diags if Path(d.path).is_file()])
        except CompileError:
            sources = {}
        print(format_diagnostics(diags, sources), file=sys.stderr)
    if not errors:
        print(f"ok: {_count(len(args.files), 'file')}, no errors{warnings}")
        return 0
    print(f"{_count(errors, 'error')}{warnings}", file=sys.stderr)
    return 1


def _count(n: int, what: str) -> str:
    return f"{n} {what}{'s' if n != 1 else ''}"


def run_exec(args: argparse.Namespace) -> int:
    try:
        app = load_files(args.files, strict=args.strict)
    except CompileError as err:
        print(err, file=sys.stderr)
        return 1
    if app.warnings:
        print(format_diagnostics(app.warnings, app.compiled.sources), file=sys.stderr)
    budget = args.budget_ms / 1000.0
    watchdog = ScanWatchdog(ScanWatchdog.poll_for(budget))
    try:
        plc = app.instantiate(args.program)
        scan = partial(_scan, plc, watchdog, budget)
        if args.cycles is not None:
            if args.cycles < 0:
                raise _UserError("--cycles must be 0 or more")
            names = [n.strip() for n in (args.print_vars or "").split(",") if n.strip()]
            for name in names:  # fail on a bad name before running anything
                plc.read(name)
            period_us = round(args.cycle_ms * 1000)
            for k in range(args.cycles):
                scan(k * period_us)
            if names:
                _emit(plc, names, args.json)
        else:
            _run_script(plc, _load_script(args.script), args.json, scan)
    except PlcFault as fault:
        print(_fault_text(app, fault), file=sys.stderr)
        return 1
    except (UnknownVariable, ValueError, _UserError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    finally:
        watchdog.close()
    return 0


def _scan(plc: Instance, watchdog: ScanWatchdog, budget_s: float, time_us: int) -> None:
    """One scan timed by the watchdog: a loop still running after `budget_s` ends in a PlcFault."""
    watchdog.begin(budget_s, plc.watchdog)
    try:
        plc.scan(time_us)
    finally:
        watchdog.end()


def _fault_text(app, fault: PlcFault) -> str:
    pou = app.project.pous.get(fault.pou)
    path = pou.span.path if pou is not None else "<program>"
    return f"{path}:{fault.line}: fault in {fault.pou}: {fault.cause}"


def _load_script(path: Path) -> list[dict[str, Any]]:
    try:
        steps = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise _UserError(f"cannot read script {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise _UserError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from None
    if not isinstance(steps, list):
        raise _UserError(f"{path}: the script must be a JSON list of steps")
    for k, step in enumerate(steps, 1):
        if not (isinstance(step, dict) and len(step) == 1 and next(iter(step)) in ("write", "run", "read")):
            raise _UserError(
                f'{path}: step {k} must be one of {{"write": {{...}}}}, {{"run": '
                f'{{"time_us": T}}}} or {{"read": [...]}}, got {json.dumps(step)}'
            )
        kind, body = next(iter(step.items()))
        if kind == "write" and not isinstance(body, dict):
            raise _UserError(f'{path}: step {k}: "write" takes an object of variable: value')
        if kind == "read" and not (isinstance(body, list) and all(isinstance(n, str) for n in body)):
            raise _UserError(f'{path}: step {k}: "read" takes a list of variable names')
        if kind == "run" and not (
            isinstance(body, dict)
            and isinstance(body.get("time_us"), int)
            and not isinstance(body.get("time_us"), bool)
        ):
            raise _UserError(f'{path}: step {k}: "run" takes {{"time_us": <integer microseconds>}}')
    return steps


def _run_script(
    plc: Instance, steps: list[dict[str, Any]], as_json: bool, scan: Callable[[int], None]
) -> None:
    for step in steps:
        kind, body = next(iter(step.items()))
        if kind == "write":
            for name, value in body.items():
                plc.write(name, value)
        elif kind == "run":
            scan(body["time_us"])
        else:
            _emit(plc, body, as_json)


def _emit(plc: Instance, names: list[str], as_json: bool) -> None:
    values = {name: plc.read_text(name) for name in names}
    if as_json:
        print(json.dumps(values), flush=True)
        return
    for name, value in values.items():
        text = ("TRUE" if value else "FALSE") if isinstance(value, bool) else value
        print(f"{name} = {text}", flush=True)
