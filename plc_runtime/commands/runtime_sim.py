"""`plclab runtime` (real time over Modbus TCP) and `plclab sim` (lockstep with the rig in memory).

Exit codes: 0 success; 1 compile errors (file:line:col on stderr), a PLC fault in `sim`, or a
port that cannot be bound; 2 a mistake in the project file or on the command line.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import signal
import sys
import threading
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from plant_sim.cli import parse_sets
from plant_sim.config import ConfigError
from plant_sim.device import Device as PlantDevice
from plant_sim.iomodule import RegisterIO
from plant_sim.plant import Plant
from plc_runtime.commands.sweep import SweepError, run_sweep
from plc_runtime.engine.deploys import DeployStore
from plc_runtime.engine.events import DeployFinished, DeviceChanged, Faulted, RetainProblems, RuntimeEvent
from plc_runtime.engine.runtime import Runtime, RuntimeStateError, State
from plc_runtime.engine.watch import FileWatcher
from plc_runtime.io.setup import lockstep, realtime
from plc_runtime.lang.diagnostics import CompileError
from plc_runtime.loader import UnknownVariable
from plc_runtime.project import Project, ProjectError, load_project
from plc_runtime.sim_events import (
    Action,
    Event,
    Events,
    EventsError,
    PushCart,
    PushRod,
    SetVariables,
    load_events,
)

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
    rt.add_argument("--opcua", type=int, metavar="PORT",
                    help="serve the tags over OPC UA on PORT ([opcua] port; the opcua extra)")  # fmt: skip
    rt.set_defaults(handler=run_runtime)

    sim = subparsers.add_parser(
        "sim",
        help="run a project's program and its rig in lockstep on a virtual clock, writing a trajectory",
        description="Lockstep: the program scans on a virtual clock against the simulated rig in the same "
        "process (deterministic, faster than real time). CSV columns: time_s, x_m, theta_rad (an ECP rig: "
        "its positions), u_volts, setpoint, event, then the --trace variables.",
    )
    sim.add_argument("--project", type=Path, required=True, metavar="FILE", help="project file (.toml)")
    sim.add_argument("--duration", type=float, required=True, metavar="S", help="simulated seconds")
    sim.add_argument("--theta0-deg", type=float, metavar="D", help="initial rod angle (0 upright)")
    sim.add_argument(
        "--csv", type=Path, metavar="OUT", help="write the trajectory, one row per I/O-task scan"
    )
    sim.add_argument(
        "--events",
        type=Path,
        metavar="FILE",
        help="scripted rod pushes, cart pushes and variable writes at simulated times (.json or .toml, "
        "docs/engine.md)",
    )
    sim.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one rig parameter over the project's [sim.plant] (repeatable), as plclab plant "
        "--set, e.g. model.l_t=0.07",
    )
    sim.add_argument(
        "--trace",
        metavar="A,B.C",
        default="",
        help="program variables recorded as further CSV columns and plotted (comma-separated)",
    )
    sim.add_argument(
        "--plot",
        type=Path,
        metavar="OUT.png",
        help="draw the run: one panel per column against time; with --sweep, its stability region "
        "(needs matplotlib, the design extra)",
    )
    sim.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="NAME=START:STOP:STEP",
        help="run a grid of scenarios instead of one (repeatable): theta0_deg, push_rod (rad/s, 1 s "
        "into the run), interval_ms or a program variable; one summary row per run, to --csv or stdout",
    )
    sim.add_argument("--jobs", type=int, default=1, metavar="N", help="a sweep's processes at a time (1)")
    sim.set_defaults(handler=run_sim)


def run_sim(args: argparse.Namespace) -> int:
    if not args.duration > 0:
        print("plclab sim: --duration must be greater than 0", file=sys.stderr)
        return 2
    if args.sweep:
        return _run_sweep(args)
    try:
        overrides = parse_sets(args.set)
    except ConfigError as err:
        print(f"plclab sim: {err}", file=sys.stderr)
        return 2
    if args.theta0_deg is not None:
        overrides.setdefault("initial", {})["theta0_deg"] = args.theta0_deg
    try:
        project = load_project(args.project)
        script = load_events(args.events) if args.events is not None else Events(Path(), ())
        bench = lockstep(project, overrides)
    except (ProjectError, EventsError) as err:
        print(err, file=sys.stderr)
        return 2
    except CompileError as err:
        print(err, file=sys.stderr)
        return 1
    if not isinstance(bench.plant, PlantDevice):
        print(
            f"{project.path}: plclab sim records a cart and rod; rig {project.sim.rig} has none "
            "(its lockstep runs are the exercise's graded scenarios, docs/tutorial.md)",
            file=sys.stderr,
        )
        return 2
    runtime, plant = bench.runtime, bench.plant.plant
    setpoint = project.sim.setpoint
    if setpoint is not None:
        try:
            runtime.read(setpoint)
        except UnknownVariable as exc:
            print(f"{project.path}: sim.setpoint: {exc}", file=sys.stderr)
            return 2
    traced = [name.strip() for name in args.trace.split(",") if name.strip()]
    for name in traced:
        try:
            runtime.read(name)
        except UnknownVariable as exc:
            print(f"plclab sim: --trace {name}: {exc}", file=sys.stderr)
            return 2
    end_us = runtime.status()["time_us"] + round(args.duration * 1e6)
    try:
        pushes = bench.plant.config.spec.family == "cart_pendulum"
        schedule = _schedule(script, runtime, end_us, args.duration, pushes)
    except EventsError as err:
        print(err, file=sys.stderr)
        return 2
    rows: list[tuple] = []
    read_setpoint = runtime.getter(setpoint) if setpoint is not None else lambda: ""  # resolved once

    def record(time_us: int) -> None:
        sp = read_setpoint()
        happened = "; ".join(str(e.action) for e in schedule.get(time_us, ()))
        rows.append(
            (
                time_us / 1e6,
                *plant.trace_values(),
                plant.volts,
                sp,
                happened,
                *(runtime.read(n) for n in traced),
            )
        )

    runtime.start()
    try:
        for at_us, events in schedule.items():
            runtime.run_for((at_us - runtime.status()["time_us"]) / 1e6, on_scan=record)
            for event in events:
                _apply(event.action, runtime, bench.plant.io)
        runtime.run_for((end_us - runtime.status()["time_us"]) / 1e6, on_scan=record)
        state = runtime.state
    finally:
        runtime.close()
    header = ["time_s", *plant.trace_columns, "u_volts", "setpoint", "event", *traced]
    if args.csv is not None:
        try:
            with open(args.csv, "w", newline="", encoding="utf-8") as f:
                writer = csv.writer(f)
                writer.writerow(header)
                writer.writerows(rows)
        except OSError as exc:
            print(f"plclab sim: cannot write {args.csv}: {exc.strerror or exc}", file=sys.stderr)
            return 1
    if args.plot is not None:
        problem = _plot(args.plot, header, rows, f"{project.name} on rig {project.sim.rig}")
        if problem:
            print(f"plclab sim: {problem}", file=sys.stderr)
            return 1
    print(
        f"sim: {args.duration:g} s of {project.name} on rig {project.sim.rig}; final {_final(plant)}; "
        f"PLC {state.value}"
        + (f"; {len(script.events)} events" if script.events else "")
        + (f" ({args.csv}: {len(rows)} rows)" if args.csv else "")
        + (f" ({args.plot})" if args.plot else "")
    )
    if state is State.FAULT:
        print(str(runtime.fault), file=sys.stderr)
        return 1
    return 0


def _plot(path: Path, header: list[str], rows: list[tuple], title: str) -> str | None:
    """One panel per numeric column against time; the problem in one sentence, or None."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib import pyplot
    except ImportError:
        return "--plot needs matplotlib: pip install 'plclab[design]'"
    numeric = [
        (i, name)
        for i, name in enumerate(header)
        if i > 0 and rows and all(isinstance(r[i], int | float) and not isinstance(r[i], bool) for r in rows)
    ]
    t = [r[0] for r in rows]
    fig, axes = pyplot.subplots(
        len(numeric), 1, sharex=True, figsize=(8, 1.6 * len(numeric) + 1), squeeze=False
    )
    for ax, (i, name) in zip(axes[:, 0], numeric, strict=True):
        ax.plot(t, [r[i] for r in rows], linewidth=0.9)
        ax.set_ylabel(name, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time_s")
    axes[0, 0].set_title(title)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=100)
    except OSError as exc:
        return f"cannot write {path}: {exc.strerror or exc}"
    finally:
        pyplot.close(fig)
    return None


def _final(plant: Any) -> str:
    """The rig's positions at the end, as the summary line gives them."""
    if isinstance(plant, Plant):  # the ecp505's positions are x_m and theta_rad too
        return f"x = {plant.x:+.4f} m, theta = {math.degrees(plant.theta):+.2f} deg"
    return ", ".join(
        f"{c} = {v:+.5g}" for c, v in zip(plant.trace_columns, plant.trace_values(), strict=True)
    )


def _run_sweep(args: argparse.Namespace) -> int:
    if args.events is not None or args.theta0_deg is not None or args.set or args.trace:
        print("plclab sim: --sweep runs without --events, --theta0-deg, --set and --trace "
              "(sweep theta0_deg instead)", file=sys.stderr)  # fmt: skip
        return 2
    try:
        project = load_project(args.project)
        if args.csv is None:
            return run_sweep(project, args.duration, args.sweep, args.jobs, sys.stdout, args.plot)
        with open(args.csv, "w", newline="", encoding="utf-8") as out:
            return run_sweep(project, args.duration, args.sweep, args.jobs, out, args.plot)
    except (ProjectError, SweepError) as err:
        print(err, file=sys.stderr)
        return 2
    except CompileError as err:
        print(err, file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"plclab sim: cannot write {args.csv}: {exc.strerror or exc}", file=sys.stderr)
        return 1


def _schedule(
    script: Events, runtime: Runtime, end_us: int, duration_s: float, pushes: bool = True
) -> dict[int, list[Event]]:
    """The events by the time of the I/O-task scan they happen at: the first at or after their time.

    Each variable is checked against the program here, and a push against a rig that has none (an
    ECP rig), so a mistake stops the run before it starts."""
    status = runtime.status()
    interval = status["tasks"][status["io_task"]]["interval_us"]
    start = status["time_us"]
    schedule: dict[int, list[Event]] = {}
    for event in script.events:
        where = f"{script.path}: {event.where}"
        if isinstance(event.action, SetVariables):
            for name, value in event.action.values:
                try:
                    runtime.check_write(name, value)
                except (UnknownVariable, ValueError) as exc:
                    raise EventsError(f"{where}.set.{name}: {exc}") from None
        elif not pushes:
            raise EventsError(
                f"{where}: this rig has no pushes (an ECP rig is disturbed through its registers)"
            )
        at_us = start + -(-round(event.time_s * 1e6) // interval) * interval
        if at_us >= end_us:
            raise EventsError(
                f"{where}.time_s: {event.time_s:g} s is after the last scan of the run "
                f"(--duration {duration_s:g} s)"
            )
        schedule.setdefault(at_us, []).append(event)
    return schedule


def _apply(action: Action, runtime: Runtime, io: RegisterIO) -> None:
    """What the HMI's operator panel does: the push size into the rig's register, then its trigger coil
    (acted on at the rig's next step); a variable write, applied at the start of this scan."""
    if isinstance(action, PushRod):
        io.write_value("rod_push_rate", round(action.rate * 1000))
        io.write_value("push_rod", True)
    elif isinstance(action, PushCart):
        io.write_value("cart_push_force", round(action.force * 1000))
        io.write_value("cart_push_duration", round(action.duration * 1000))
        io.write_value("push_cart", True)
    else:
        for name, value in action.values:
            runtime.write(name, value)


def run_runtime(args: argparse.Namespace) -> int:
    try:
        project = load_project(args.project)
        for spec in args.device:
            name, host, port = _device_spec(spec)
            project = project.with_device_address(name, host, port)
        if args.opcua is not None:
            if not 0 <= args.opcua <= 65535:
                raise ProjectError(f"--opcua {args.opcua}: a TCP port is 0..65535")
            project = dataclasses.replace(project, opcua=dataclasses.replace(project.opcua, port=args.opcua))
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
    # closed before the runtime; the tag server after it, since every scan publishes to it until the
    # scan thread has stopped
    closers: list[Closer] = []
    publishers: list[Closer] = []  # the tag server and the OPC UA server

    def shut_down() -> None:
        for close in reversed(closers):
            close()
        runtime.close()
        for stop_publisher in publishers:
            stop_publisher()

    try:
        publishers.append(start_tag_server(runtime, project))
        closers.append(start_api(runtime, project))
        if project.opcua.port is not None:
            publishers.append(start_opcua(runtime, project))
    except OSError as exc:
        print(f"plclab runtime: {exc}", file=sys.stderr)
        shut_down()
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
    shut_down()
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


def _print_event(event: RuntimeEvent) -> None:
    if isinstance(event, Faulted):
        print(f"runtime: {event.fault}", file=sys.stderr, flush=True)
    elif isinstance(event, DeviceChanged):
        state = "ok" if event.status["ok"] else f"lost ({event.status['last_error']})"
        print(f"runtime: device {event.device} {state}", file=sys.stderr, flush=True)
    elif isinstance(event, DeployFinished):
        report = event.report
        if report.ok:
            print(f"runtime: deployed; kept {len(report.kept)}, reset {report.reset or 'none'}", flush=True)
            for warning in report.warnings:
                print(f"warning: {warning}", file=sys.stderr, flush=True)
        else:
            for d in report.diagnostics:
                print(f"{d.path}:{d.line}:{d.col}: error: {d.message}", file=sys.stderr, flush=True)
            print("runtime: deploy refused; the running program is unchanged", file=sys.stderr, flush=True)
    elif isinstance(event, RetainProblems):
        for problem in event.problems:
            print(f"warning: {problem}", file=sys.stderr, flush=True)


# ---- the network faces (imported here, so that `plclab sim` does not load the servers) ---------------


def start_tag_server(runtime: Runtime, project: Project) -> Closer:
    """The Modbus TCP tag server (docs/tag-server.md), published once per I/O-task scan."""
    from modbus_server.server import Limits
    from plc_runtime.server.modbus_tags import TagServer
    from plc_runtime.server.tagmap import TagSettings, unmatched_patterns

    settings = TagSettings.of(project.tags)
    for pattern in unmatched_patterns(runtime.variables(), settings.writable):
        print(f"warning: {project.path}: tags.writable: {pattern!r} matches no variable", file=sys.stderr)
    limits = Limits(project.tags.max_connections, project.tags.idle_timeout_s)
    server = TagServer(settings, frozen_s=FROZEN_S, publish_s=project.tags.publish_ms / 1000, limits=limits)
    host, port = server.start(project.tags.host, project.tags.port)
    runtime.attach(server, server.status_tags())
    print(f"runtime: tag server (Modbus TCP) on {host}:{port}", flush=True)
    return server.stop


def start_opcua(runtime: Runtime, project: Project) -> Closer:
    """The OPC UA server (docs/opcua.md): the tags as nodes, writes as the tag server's; the
    engineering API's token is its password. OSError when it cannot start."""
    from plc_runtime.server import api, opcua_tags
    from plc_runtime.server.opcua_nodeset import CatalogueError, catalogue_path, read_catalogue
    from plc_runtime.server.tagmap import TagSettings

    if not opcua_tags.available():
        raise OSError("the OPC UA server needs the opcua extra: pip install 'plclab[opcua]'")
    try:
        catalogue = read_catalogue(catalogue_path(project.path))
    except CatalogueError as err:
        print(f"warning: {err}; the OPC UA nodes have no units from it", file=sys.stderr)
        catalogue = {}
    config = project.opcua
    server = opcua_tags.OpcUaServer(
        TagSettings.of(project.tags), project.state, api.load_token(project.state).value, project.name,
        anonymous=config.anonymous, allow_none="None" in config.security, publish_s=config.publish_ms / 1000,
        catalogue=catalogue, control=partial(_control, runtime),
    )  # fmt: skip
    host, port = server.start(config.host, config.port or 0)
    runtime.attach(server)
    print(f"runtime: OPC UA server on opc.tcp://{host}:{port}/plclab/", flush=True)
    return server.stop


def _control(runtime: Runtime, method: str, user: str) -> str | None:
    """An OPC UA session's Run, Stop or Restart, as POST /api/plc/run|stop|restart does it (refused
    in FAULT but Restart), logged with the session's user; None when done, else why not."""
    refused = f"cannot {method.lower()}: the PLC is in FAULT ({runtime.fault}); call Restart to leave it"
    try:
        if runtime.state is State.FAULT and method != "Restart":
            raise RuntimeStateError(refused)
        {"Run": runtime.start, "Stop": runtime.stop, "Restart": runtime.restart}[method]()
    except RuntimeStateError:  # in FAULT, or gone into it meanwhile
        print(f"runtime: OPC UA: {user!r} called {method}: refused, {refused}", file=sys.stderr, flush=True)
        return refused
    print(f"runtime: OPC UA: {user!r} called {method}; the PLC is {runtime.state.value}", flush=True)
    return None


def start_api(runtime: Runtime, project: Project) -> Closer:
    """The engineering API (docs/engineering-api.md) with the project's token, made before the port
    answers (so whoever waits for the port finds the token file); it prints its own address."""
    from plc_runtime.server import api

    return api.serve(runtime, api.load_token(project.state))
