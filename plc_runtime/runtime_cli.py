"""`plclab runtime` (real time over Modbus TCP) and `plclab sim` (lockstep with the rig in memory).

Exit codes: 0 success; 1 compile errors (file:line:col on stderr), a PLC fault in `sim`, or a
port that cannot be bound; 2 a mistake in the project file or on the command line.
"""

from __future__ import annotations

import argparse
import csv
import math
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path

from plc_runtime.engine.deploys import DeployStore
from plc_runtime.engine.runtime import Runtime, State
from plc_runtime.engine.watch import FileWatcher
from plc_runtime.io.setup import lockstep, realtime
from plc_runtime.lang.diagnostics import CompileError
from plc_runtime.loader import UnknownVariable
from plc_runtime.project import Project, ProjectError, load_project

Closer = Callable[[], None]
FROZEN_S = 1.0  # the tag server stops answering when the scan has not published for this long


def register(subparsers: argparse._SubParsersAction) -> None:
    rt = subparsers.add_parser(
        "runtime",
        help="run a project's programs in real time against its field devices (Modbus TCP)",
        description="Compile the project's programs and scan them in real time; serve the tags over "
        "Modbus TCP and the engineering API over HTTP until SIGINT or SIGTERM (docs/engine.md).",
    )
    rt.add_argument("--project", type=Path, required=True, metavar="FILE", help="project file (.toml)")
    rt.add_argument("--device", action="append", default=[], metavar="NAME=HOST:PORT",
                    help="move a device of the project to another address (repeatable)")  # fmt: skip
    rt.add_argument(
        "--host", metavar="H", help="bind the tag server and the API to H (project default 127.0.0.1)"
    )
    rt.add_argument("--stopped", action="store_true", help="start in STOP instead of RUN")
    rt.set_defaults(handler=run_runtime)

    sim = subparsers.add_parser(
        "sim",
        help="run a project's program and its rig in lockstep on a virtual clock, writing a trajectory",
        description="Lockstep: the program scans on a virtual clock against the simulated rig in the same "
        "process (deterministic, faster than real time). "
        "CSV columns: time_s, x_m, theta_rad, u_volts, setpoint.",
    )
    sim.add_argument("--project", type=Path, required=True, metavar="FILE", help="project file (.toml)")
    sim.add_argument("--duration", type=float, required=True, metavar="S", help="simulated seconds")
    sim.add_argument("--theta0-deg", type=float, metavar="D", help="initial rod angle (0 upright)")
    sim.add_argument(
        "--csv", type=Path, metavar="OUT", help="write the trajectory, one row per I/O-task scan"
    )
    sim.set_defaults(handler=run_sim)


def run_sim(args: argparse.Namespace) -> int:
    if not args.duration > 0:
        print("plclab sim: --duration must be greater than 0", file=sys.stderr)
        return 2
    overrides = {} if args.theta0_deg is None else {"initial": {"theta0_deg": args.theta0_deg}}
    try:
        project = load_project(args.project)
        bench = lockstep(project, overrides)
    except ProjectError as err:
        print(err, file=sys.stderr)
        return 2
    except CompileError as err:
        print(err, file=sys.stderr)
        return 1
    runtime, plant = bench.runtime, bench.plant.plant
    setpoint = project.sim.setpoint
    if setpoint is not None:
        try:
            runtime.read(setpoint)
        except UnknownVariable as exc:
            print(f"{project.path}: sim.setpoint: {exc}", file=sys.stderr)
            return 2
    rows: list[tuple] = []

    def record(time_us: int) -> None:
        sp = runtime.read(setpoint) if setpoint is not None else ""
        rows.append((time_us / 1e6, plant.x, plant.theta, plant.volts, sp))

    runtime.start()
    try:
        runtime.run_for(args.duration, on_scan=record)
        state = runtime.state
    finally:
        runtime.close()
    if args.csv is not None:
        try:
            with open(args.csv, "w", newline="", encoding="utf-8") as f:
                writer = csv.writer(f)
                writer.writerow(["time_s", "x_m", "theta_rad", "u_volts", "setpoint"])
                writer.writerows(rows)
        except OSError as exc:
            print(f"plclab sim: cannot write {args.csv}: {exc.strerror or exc}", file=sys.stderr)
            return 1
    print(
        f"sim: {args.duration:g} s of {project.name} on rig {project.sim.rig}; final x = {plant.x:+.4f} m, "
        f"theta = {math.degrees(plant.theta):+.2f} deg; PLC {state.value}"
        + (f" ({args.csv}: {len(rows)} rows)" if args.csv else "")
    )
    if state is State.FAULT:
        print(str(runtime.fault), file=sys.stderr)
        return 1
    return 0


def run_runtime(args: argparse.Namespace) -> int:
    try:
        project = load_project(args.project)
        for spec in args.device:
            name, host, port = _device_spec(spec)
            project = project.with_device_address(name, host, port)
        if args.host:
            project = project.with_host(args.host)
        runtime = realtime(project, DeployStore(project.state, project.path.parent))
    except ProjectError as err:
        print(err, file=sys.stderr)
        return 2
    except CompileError as err:
        print(err, file=sys.stderr)
        return 1
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    runtime.open()  # first: the servers' threads inherit the runtime's scheduling (docs/engine.md)
    closers: list[Closer] = []
    try:
        for starter in (start_tag_server, start_api):
            closers.append(starter(runtime, project))
    except OSError as exc:
        print(f"plclab runtime: {exc}", file=sys.stderr)
        for close in reversed(closers):
            close()
        runtime.close()
        return 1
    if project.watch:
        watcher = FileWatcher(runtime, project.programs)
        closers.append(watcher.close)
    for warning in runtime.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    runtime.subscribe(_print_event)
    if not args.stopped:
        runtime.start()
    tasks = ", ".join(f"{n} every {t.interval_us / 1000:g} ms" for n, t in runtime.stats().items())
    booted = runtime.boot_status()["message"]
    print(
        f"runtime: {project.name} ({runtime.status()['program']}) {runtime.state.value}; tasks: {tasks}; "
        f"booted {booted}",
        flush=True,
    )
    stop.wait()
    for close in reversed(closers):
        close()
    runtime.close()
    for name, s in runtime.stats().items():
        figures = f"exec p99 {s.exec_us_p99:.0f} us, lateness p99 {s.lateness_us_p99:.0f} us"
        print(f"runtime: task {name}: {s.cycles} scans, {s.overruns} overruns, {figures}")
    return 0


def _device_spec(spec: str) -> tuple[str, str, int]:
    name, sep, address = spec.partition("=")
    host, colon, port = address.rpartition(":")
    if not sep or not colon or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ProjectError(f"--device {spec}: write NAME=HOST:PORT, e.g. --device plant=127.0.0.1:5020")
    return name, host, int(port)


def _print_event(event: dict) -> None:
    kind = event["event"]
    if kind == "fault":
        print(f"runtime: {event['fault']['message']}", file=sys.stderr, flush=True)
    elif kind == "device":
        state = "ok" if event["ok"] else f"lost ({event['last_error']})"
        print(f"runtime: device {event['device']} {state}", file=sys.stderr, flush=True)
    elif kind == "deploy":
        if event["ok"]:
            print(
                f"runtime: deployed; kept {len(event['kept'])}, reset {event['reset'] or 'none'}", flush=True
            )
            for warning in event["warnings"]:
                print(f"warning: {warning}", file=sys.stderr, flush=True)
        else:
            for d in event["diagnostics"]:
                print(
                    f"{d['path']}:{d['line']}:{d['col']}: error: {d['message']}", file=sys.stderr, flush=True
                )
            print("runtime: deploy refused; the running program is unchanged", file=sys.stderr, flush=True)
    elif kind == "retain":
        for problem in event["problems"]:
            print(f"warning: {problem}", file=sys.stderr, flush=True)


# ---- the network faces (imported here, so that `plclab sim` does not load the servers) ---------------


def start_tag_server(runtime: Runtime, project: Project) -> Closer:
    """The Modbus TCP tag server (docs/tag-server.md), published once per I/O-task scan."""
    from plc_runtime.server.modbus_tags import TagServer
    from plc_runtime.server.tagmap import TagSettings, WordOrder

    settings = TagSettings(WordOrder(project.tags.word_order))
    server = TagServer(settings, frozen_s=FROZEN_S, publish_s=project.tags.publish_ms / 1000)
    host, port = server.start(project.tags.host, project.tags.port)
    runtime.attach(server)
    print(f"runtime: tag server (Modbus TCP) on {host}:{port}", flush=True)
    return server.stop


def start_api(runtime: Runtime, project: Project) -> Closer:
    """The engineering API (docs/engineering-api.md); it prints its own address."""
    from plc_runtime.server import api

    return api.serve(runtime, project.api.host, project.api.port)
