"""`plclab runtime` (real time over Modbus TCP) and `plclab sim` (lockstep with the rig in memory).

Exit codes: 0 success; 1 compile errors (file:line:col on stderr), a PLC fault in `sim`, or a
port that cannot be bound; 2 a mistake in the project file or on the command line.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import signal
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, cast

from plant_sim.config import ConfigError, parse_sets
from plant_sim.device import Device as PlantDevice
from plant_sim.iomap import RegisterTable
from plant_sim.iomodule import RegisterIO
from plant_sim.panel import PanelDevice, PanelIOModule
from plant_sim.plant import Plant
from plc_runtime.commands.sweep import SweepError, run_sweep
from plc_runtime.engine.deploys import DeployStore
from plc_runtime.engine.events import (
    DeployFinished,
    DeviceChanged,
    Fault,
    Faulted,
    RetainProblems,
    RuntimeEvent,
)
from plc_runtime.engine.runtime import Runtime, RuntimeStateError, State
from plc_runtime.engine.watch import FileWatcher
from plc_runtime.io.setup import CompiledProgram, lockstep, realtime
from plc_runtime.lang.diagnostics import CompileError, format_diagnostic
from plc_runtime.loader import Application, UnknownVariable
from plc_runtime.project import Project, ProjectError, load_project
from plc_runtime.sim_events import (
    Action,
    Event,
    Events,
    EventsError,
    Exercise,
    PushCart,
    PushRod,
    Result,
    SetVariables,
    WriteRig,
    evaluate,
    load_events,
)

Closer = Callable[[], None]
FROZEN_S = 1.0  # the tag server stops answering when the scan has not published for this long
RIG_PREFIX = "rig."  # a traced name that reads the rig's point (rig.motor), not a program variable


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
    rt.add_argument("--mqtt", metavar="HOST:PORT",
                    help="publish the tags to the MQTT broker at HOST:PORT ([mqtt] host, port; the mqtt "
                    "extra)")  # fmt: skip
    rt.set_defaults(handler=run_runtime)

    sim = subparsers.add_parser(
        "sim",
        help="run a project's program and its rig in lockstep on a virtual clock, writing a trajectory",
        description="Lockstep: the program scans on a virtual clock against the simulated rig in the same "
        "process (deterministic, faster than real time). CSV columns: time_s, x_m, theta_rad (an ECP rig: "
        "its positions), u_volts, setpoint, event, then the --trace variables.",
    )
    sim.add_argument("--project", type=Path, required=True, metavar="FILE", help="project file (.toml)")
    sim.add_argument(
        "--duration", type=float, metavar="S", help="simulated seconds (an exercise file: its duration_s)"
    )
    sim.add_argument("--theta0-deg", type=float, metavar="D", help="initial rod angle (0 upright)")
    sim.add_argument(
        "--csv", type=Path, metavar="OUT", help="write the trajectory, one row per I/O-task scan"
    )
    sim.add_argument(
        "--events",
        type=Path,
        metavar="FILE",
        help="scripted rod pushes, cart pushes, rig and variable writes at simulated times (.json or "
        ".toml, docs/engine.md); an exercise file also grades the run (docs/exercises.md)",
    )
    sim.add_argument(
        "--json", action="store_true", help="print an exercise's grades as JSON instead of text lines"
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
        help="program variables (or the rig's points as rig.NAME) recorded as further CSV columns and "
        "plotted (comma-separated)",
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


@dataclass
class SimRun:
    """One lockstep run: the trajectory (header, one row per I/O-task scan), how it ended, its grades."""

    header: list[str]
    rows: list[tuple]
    state: State
    fault: str | None  # the fault's sentence, with the file and line of its POU where known
    final: str  # the rig's positions (or the panel's outputs) at the end
    results: list[Result]  # the exercise's checks, empty without an exercise


def play(project: Project, script: Events, duration_s: float, overrides: dict, traced: list[str],
         compiled: CompiledProgram | None = None) -> SimRun:  # fmt: skip
    """Run the project's program against its rig for `duration_s` with the script's events, recording
    `traced` (program variables, or the rig's points as rig.NAME) and the exercise's signals.

    ProjectError, CompileError or EventsError (a name the program or the rig lacks) before it runs."""
    exercise = script.exercise
    for check in exercise.checks if exercise else ():
        for measure in (check.of, check.versus):
            if measure is not None and measure.window[1] > duration_s + 1e-9:
                raise EventsError(
                    f"{script.path}: check[{check.index}].window ends at {measure.window[1]:g} s, "
                    f"after the run (--duration {duration_s:g} s)"
                )
    bench = lockstep(project, overrides, compiled)
    runtime, device = bench.runtime, bench.plant
    names = list(dict.fromkeys([*(exercise.signals() if exercise else ()), *traced]))
    try:
        signals = set(exercise.signals() if exercise else ())
        readers = [
            _reader(name, runtime, device, f"{script.path}: " if name in signals else "plclab sim: --trace ")
            for name in names
        ]
        checked = {n for c in exercise.checks for n in c.names()} if exercise else set()
        for name, read in zip(names, readers, strict=True):
            value = read()
            if name in checked and (isinstance(value, str) or not isinstance(value, int | float)):
                raise EventsError(
                    f"{script.path}: {name}: a check measures a number or a boolean, not {value!r}"
                )
        setpoint = project.sim.setpoint
        read_setpoint: Callable[[], Any] = lambda: ""  # noqa: E731
        if setpoint is not None and isinstance(device, PlantDevice):
            try:
                read_setpoint = runtime.getter(setpoint)  # resolved once
            except UnknownVariable as exc:
                raise ProjectError(f"{project.path}: sim.setpoint: {exc}") from None
        end_us = runtime.status()["time_us"] + round(duration_s * 1e6)
        schedule = _schedule(script, runtime, device, end_us, duration_s)
    except BaseException:
        runtime.close()
        raise
    start_us = runtime.status()["time_us"]
    rows: list[tuple] = []
    plant = device.plant if isinstance(device, PlantDevice) else None

    def record(time_us: int) -> None:
        happened = "; ".join(str(e.action) for e in schedule.get(time_us, ()))
        rig = (*plant.trace_values(), plant.volts, read_setpoint()) if plant is not None else ()
        rows.append(((time_us - start_us) / 1e6, *rig, happened, *(read() for read in readers)))

    runtime.start()
    try:
        for at_us, events in schedule.items():
            runtime.run_for((at_us - runtime.status()["time_us"]) / 1e6, on_scan=record)
            for event in events:
                _apply(event.action, runtime, device.io)
        runtime.run_for((end_us - runtime.status()["time_us"]) / 1e6, on_scan=record)
        state, fault = runtime.state, runtime.fault
        final = _final(plant) if plant is not None else _panel_final(device)
        where = _fault_where(fault, runtime.loaded.app) if fault is not None else None
    finally:
        runtime.close()
    rig_columns = [*plant.trace_columns, "u_volts", "setpoint"] if plant is not None else []
    header = ["time_s", *rig_columns, "event", *names]
    results: list[Result] = []
    if exercise is not None:
        first = len(header) - len(names)
        columns = {name: [row[first + i] for row in rows] for i, name in enumerate(names)}
        results = evaluate(exercise, [row[0] for row in rows], columns)
    return SimRun(header, rows, state, where, final, results)


def _reader(name: str, runtime: Runtime, device: PlantDevice | PanelDevice, where: str) -> Callable[[], Any]:
    """How a traced name is read after each scan: a program variable, or rig.NAME the rig's point;
    EventsError led by `where` (the exercise file, or --trace) when neither has it."""
    if name.startswith(RIG_PREFIX):
        point = name[len(RIG_PREFIX) :]
        if point not in {p.name for p in device.io.map.points}:
            raise EventsError(
                f"{where}{name}: the rig has no point {point!r} (plclab plant --rig ... --print-map)"
            )
        return lambda: device.io.read_value(point)
    try:
        return runtime.getter(name)
    except UnknownVariable as exc:
        raise EventsError(f"{where}{name}: {exc}") from None


def _fault_where(fault: Fault, app: Application) -> str:
    """The fault's sentence, led by the file and line of its POU."""
    pou = app.project.pous.get(fault.pou.upper())
    if pou is None or not fault.line:
        return str(fault)
    return f"{pou.span.path}:{fault.line}: {fault}"


def run_sim(args: argparse.Namespace) -> int:
    if args.duration is not None and not args.duration > 0:
        print("plclab sim: --duration must be greater than 0", file=sys.stderr)
        return 2
    if args.sweep:
        return _run_sweep(args)
    try:
        overrides = parse_sets(args.set)
    except ConfigError as err:
        print(f"plclab sim: {err}", file=sys.stderr)
        return 2
    try:
        script = load_events(args.events) if args.events is not None else Events(Path(), ())
    except EventsError as err:
        print(err, file=sys.stderr)
        return 2
    exercise = script.exercise
    duration = args.duration if args.duration is not None else exercise.duration_s if exercise else None
    if duration is None:
        print(
            "plclab sim: --duration S is needed (an exercise file gives its own duration_s)", file=sys.stderr
        )
        return 2
    if args.json and exercise is None:
        print("plclab sim: --json prints an exercise's grades; give --events EXERCISE.toml", file=sys.stderr)
        return 2
    plant_overrides = {k: dict(v) for k, v in (exercise.plant if exercise else {}).items()}
    for section, values in overrides.items():
        plant_overrides.setdefault(section, {}).update(values)
    if args.theta0_deg is not None:
        plant_overrides.setdefault("initial", {})["theta0_deg"] = args.theta0_deg
    traced = [name.strip() for name in args.trace.split(",") if name.strip()]
    try:
        project = load_project(args.project)
        run = play(project, script, duration, plant_overrides, traced)
    except (ProjectError, EventsError) as err:
        print(err, file=sys.stderr)
        return 2
    except CompileError as err:
        print(err, file=sys.stderr)
        return 1
    if args.csv is not None:
        try:
            with open(args.csv, "w", newline="", encoding="utf-8") as f:
                writer = csv.writer(f)
                writer.writerow(run.header)
                writer.writerows(run.rows)
        except OSError as exc:
            print(f"plclab sim: cannot write {args.csv}: {exc.strerror or exc}", file=sys.stderr)
            return 1
    if args.plot is not None:
        problem = _plot(args.plot, run.header, run.rows, f"{project.name} on rig {project.sim.rig}")
        if problem:
            print(f"plclab sim: {problem}", file=sys.stderr)
            return 1
    summary = (
        f"sim: {duration:g} s of {project.name} on rig {project.sim.rig}; final {run.final}; "
        f"PLC {run.state.value}"
        + (f"; {len(script.events)} events" if script.events else "")
        + (f" ({args.csv}: {len(run.rows)} rows)" if args.csv else "")
        + (f" ({args.plot})" if args.plot else "")
    )
    if args.json:
        assert exercise is not None
        print(json.dumps(grades_json(exercise, run), indent=2))
    else:
        print(summary)
        for result in run.results:
            print(_result_line(result))
        if run.results:
            print(f"{exercise.title if exercise else ''}: {sum(r.passed for r in run.results)} of "
                  f"{len(run.results)} criteria passed")  # fmt: skip
    if run.fault is not None:
        print(run.fault, file=sys.stderr)
        return 1
    return 0


def grades_json(exercise: Exercise, run: SimRun) -> dict[str, Any]:
    """`plclab sim --json`: the exercise, how the run ended, each criterion with its value and pass."""
    return {
        "exercise": exercise.title,
        "state": run.state.value,
        "fault": run.fault,
        "checks": [r.as_json() for r in run.results],
        "passed": sum(r.passed for r in run.results),
        "total": len(run.results),
    }


def _result_line(result: Result) -> str:
    value = "no value" if result.value is None else f"{result.value:.6g}"
    c = result.check
    return (
        f"{'PASS' if result.passed else 'FAIL'} {c.name}: {c} = {value} (pass: {c.bounds()}); {c.description}"
    )


def _panel_final(device: PlantDevice | PanelDevice) -> str:
    """The panel's outputs lit at the end, as the summary line gives them."""
    assert isinstance(device, PanelDevice)
    lit = [name for name, on in device.plant.outputs.items() if on]
    return "outputs on: " + (", ".join(lit) or "none")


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
    if args.events is not None or args.theta0_deg is not None or args.set or args.trace or args.json:
        print("plclab sim: --sweep runs without --events, --theta0-deg, --set, --trace and --json "
              "(sweep theta0_deg instead)", file=sys.stderr)  # fmt: skip
        return 2
    if args.duration is None:
        print("plclab sim: --sweep needs --duration S", file=sys.stderr)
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
    script: Events, runtime: Runtime, device: PlantDevice | PanelDevice, end_us: int, duration_s: float
) -> dict[int, list[Event]]:
    """The events by the time of the I/O-task scan they happen at: the first at or after their time.

    Each variable is checked against the program here, and a push against a rig that has none (an
    ECP rig), so a mistake stops the run before it starts."""
    status = runtime.status()
    interval = status["tasks"][status["io_task"]]["interval_us"]
    start = status["time_us"]
    pushes = isinstance(device, PlantDevice) and device.config.spec.family == "cart_pendulum"
    points = {p.name: p for p in device.io.map.points}
    schedule: dict[int, list[Event]] = {}
    for event in script.events:
        where = f"{script.path}: {event.where}"
        if isinstance(event.action, SetVariables):
            for name, value in event.action.values:
                try:
                    runtime.check_write(name, value)
                except (UnknownVariable, ValueError) as exc:
                    raise EventsError(f"{where}.set.{name}: {exc}") from None
        elif isinstance(event.action, WriteRig):
            for name, value in event.action.values:
                point = points.get(name)
                if point is None or not point.table.value[2]:
                    raise EventsError(
                        f"{where}.rig.{name}: not a coil or holding register of the rig "
                        "(plclab plant --rig ... --print-map)"
                    )
                coil = point.table is RegisterTable.COILS
                if not isinstance(value, bool) if coil else not isinstance(value, int | float):
                    expected = "true or false" if coil else "a number"
                    raise EventsError(f"{where}.rig.{name}: expected {expected}, not {value!r}")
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


def _apply(action: Action, runtime: Runtime, io: RegisterIO | PanelIOModule) -> None:
    """What the HMI's operator panel does: the push size into the rig's register, then its trigger coil
    (acted on at the rig's next step); a rig's point written as a master writes it (a button held down,
    read by the program's next input exchange); a variable write, applied at the start of this scan."""
    if isinstance(action, PushRod):
        io.write_value("rod_push_rate", round(action.rate * 1000))
        io.write_value("push_rod", True)
    elif isinstance(action, PushCart):
        io.write_value("cart_push_force", round(action.force * 1000))
        io.write_value("cart_push_duration", round(action.duration * 1000))
        io.write_value("push_cart", True)
    elif isinstance(action, WriteRig):
        for name, value in action.values:
            io.write_value(name, value)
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
        if args.mqtt is not None:
            host, port = _broker_spec(args.mqtt)
            project = dataclasses.replace(
                project, mqtt=dataclasses.replace(project.mqtt, host=host, port=port)
            )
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
    publishers: list[Closer] = []  # the tag server, the OPC UA server and the MQTT publisher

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
        if project.mqtt.on:
            publishers.append(start_mqtt(runtime, project))
    except OSError as exc:
        print(f"plclab runtime: {exc}", file=sys.stderr)
        shut_down()
        return 1
    if project.watch:
        watcher = FileWatcher(runtime, project.programs)
        closers.append(watcher.close)
    for diag in runtime.loaded.app.warnings:
        print(format_diagnostic(diag), file=sys.stderr)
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


def _broker_spec(spec: str) -> tuple[str, int]:
    host, colon, port = spec.rpartition(":")
    if not colon or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ProjectError(f"--mqtt {spec}: write HOST:PORT, e.g. --mqtt 127.0.0.1:1883")
    return host, int(port)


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
            for d in report.diagnostics:
                print(format_diagnostic(d), file=sys.stderr, flush=True)
            for warning in report.warnings:
                print(f"warning: {warning}", file=sys.stderr, flush=True)
        else:
            for d in report.diagnostics:
                print(format_diagnostic(d), file=sys.stderr, flush=True)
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


def start_mqtt(runtime: Runtime, project: Project) -> Closer:
    """The MQTT publisher (docs/mqtt.md): Sparkplug B or JSON to the broker of [mqtt], writes as the
    tag server's. It connects in the background, so a broker that is down delays nothing here.
    OSError when it cannot start (the extra missing, an unreadable password file)."""
    from plc_runtime.server import mqtt_tags
    from plc_runtime.server.opcua_nodeset import CatalogueError, catalogue_path, read_catalogue
    from plc_runtime.server.tagmap import TagSettings

    if not mqtt_tags.available():
        raise OSError("the MQTT publisher needs the mqtt extra: pip install 'plclab[mqtt]'")
    config = project.mqtt
    password = config.password
    if config.password_file is not None:
        try:
            password = config.password_file.read_text(encoding="utf-8").strip()
        except (OSError, UnicodeDecodeError) as exc:
            why = exc.strerror if isinstance(exc, OSError) and exc.strerror else "not UTF-8 text"
            raise OSError(
                f"{project.path}: mqtt.password_file: cannot read {config.password_file} ({why})"
            ) from None
        if config.password_file.stat().st_mode & 0o077:
            print(f"warning: {project.path}: mqtt.password_file: {config.password_file} can be read by other "
                  "users; chmod 600 it", file=sys.stderr)  # fmt: skip
    try:
        catalogue = {name: e.deadband for name, e in read_catalogue(catalogue_path(project.path)).items()}
    except CatalogueError as err:
        print(f"warning: {err}; MQTT takes no deadbands from it", file=sys.stderr)
        catalogue = {}
    known = {entry.path.upper() for entry in runtime.variables()}
    for tag in config.deadband:
        if tag not in known:
            print(f"warning: {project.path}: mqtt.deadband: {tag!r} is no tag", file=sys.stderr)
    edge_node = mqtt_tags.topic_name(config.edge_node or project.name)
    process = mqtt_tags.MqttProcessConfig(
        host=cast(str, config.host), port=config.port, mode=config.mode, group_id=config.group_id,
        edge_node=edge_node, client_id=config.client_id or f"plclab-{edge_node}", username=config.username,
        tls=config.tls, ca_file=str(config.ca_file) if config.ca_file else None, verify=config.verify,
        publish_s=config.publish_ms / 1000, deadband=mqtt_tags.deadbands(catalogue, config.deadband),
        settings=TagSettings.of(project.tags), segment=-1,
    )  # fmt: skip
    server = mqtt_tags.MqttPublisher(process.settings, process, password)
    host, port = server.start()
    runtime.attach(server)
    where = (f"Sparkplug B as spBv1.0/{config.group_id}/+/{edge_node}" if config.mode == "sparkplug"
             else f"JSON under plclab/{edge_node}/")  # fmt: skip
    print(f"runtime: MQTT publisher to {host}:{port}, {where}", flush=True)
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
