"""`plclab classroom`: N benches on one machine, each a plant and a runtime of its own (docs/classroom.md).

Every bench has its own loopback ports, its own folder under the classroom folder (its copy of the
project and its programs, its state directory with its API token, its retain file) and is started
and stopped as `plclab demo` starts and stops its boxes. A bench whose plant or runtime ends by
itself is reported by name and its other box stopped; the other benches keep running, since one
trainee's crash must not stop the lab. Ctrl-C or SIGTERM stops every bench: exit 0. The benches
file (`benches.json` in the classroom folder) says where each bench answers, for an HMI or a script.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import socket
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import tomli_w

from plc_runtime.commands.demo import (
    DEFAULT_PROJECT,
    HOST,
    how_it_ended,
    port_answers,
    stop_all,
    supervise,
    wait_for_port,
)
from plc_runtime.project import Project, ProjectError, load_project
from plc_runtime.statedir import API_TOKEN, StateDirError, open_state, replace_file

DEFAULT_DIR = "classroom"
BENCHES_FILE = "benches.json"
MAX_BENCHES = 100
START_TIMEOUT_S = 120.0  # a runtime compiles its programs before its API answers; 30 of them share the CPUs
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")  # a trainee's name is also a folder's


class ClassroomError(ValueError):
    """A classroom that cannot be set up as asked: one sentence naming the option or the file."""


@dataclass
class Bench:
    """One trainee's bench: where it answers and where its files are (a row of the benches file)."""

    name: str
    plant_port: int
    tag_server_port: int
    api_port: int
    project_file: str
    state_dir: str
    token_file: str
    status: str = "starting"  # starting, running, or what ended it
    pids: dict[str, int] = field(default_factory=dict)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "classroom",
        help="start N benches (plant + runtime each) on loopback ports, one per trainee",
        description=__doc__,
    )
    parser.add_argument("--benches", type=int, required=True, metavar="N", help="how many benches")
    parser.add_argument(
        "--project",
        default=DEFAULT_PROJECT,
        metavar="FILE",
        help=f"project every bench runs ({DEFAULT_PROJECT})",
    )
    parser.add_argument(
        "--base-port",
        type=int,
        metavar="P",
        help="consecutive ports from P: bench k (from 0) gets plant P+3k, tag server P+3k+1, API P+3k+2 "
        "(default: free ports)",
    )
    parser.add_argument(
        "--names", metavar="A,B,C", help="the trainees' names, one per bench (default bench01, bench02, ...)"
    )
    parser.add_argument(
        "--host",
        default=HOST,
        metavar="H",
        help=f"bind every bench's tag server and API to H ({HOST}; a lab network is 0.0.0.0 behind its "
        "firewall); the plants stay on loopback",
    )
    parser.add_argument(
        "--dir",
        default=DEFAULT_DIR,
        metavar="DIR",
        help=f"the classroom folder, one folder per bench ({DEFAULT_DIR})",
    )
    parser.set_defaults(handler=run)


def bench_names(count: int, names: str | None) -> list[str]:
    """The trainees' names from --names, or bench01..benchNN; ClassroomError for a wrong list."""
    if not 1 <= count <= MAX_BENCHES:
        raise ClassroomError(f"--benches: a classroom has 1 to {MAX_BENCHES} benches, got {count}")
    if names is None:
        return [f"bench{k + 1:02d}" for k in range(count)]
    chosen = [n.strip() for n in names.split(",")]
    if len(chosen) != count:
        raise ClassroomError(f"--names: {count} benches need {count} names, got {len(chosen)}")
    for name in chosen:
        if not NAME.fullmatch(name):
            raise ClassroomError(
                f"--names: {name!r} is not a name (letters, digits, '_', '.', '-'; up to 64)"
            )
    if len(set(chosen)) != len(chosen):
        raise ClassroomError("--names: two benches have the same name")
    return chosen


def choose_ports(count: int, base: int | None) -> list[tuple[int, int, int]]:
    """(plant, tag server, API) ports per bench: consecutive from `base`, else free ones the OS gives."""
    if base is None:
        held = []
        try:  # every socket held open until all are chosen, so no port is given twice
            for _ in range(3 * count):
                s = socket.socket()
                s.bind((HOST, 0))
                held.append(s)
            ports = [s.getsockname()[1] for s in held]
        finally:
            for s in held:
                s.close()
    else:
        if not 1024 <= base <= 65535 - 3 * count + 1:
            raise ClassroomError(
                f"--base-port: {count} benches need ports {base}..{base + 3 * count - 1} in 1024..65535"
            )
        ports = list(range(base, base + 3 * count))
        for port in ports:  # else wait_for_port would take whatever listens there for a bench
            if port_answers(port):
                raise ClassroomError(
                    f"--base-port: port {port} is already in use; stop what listens there first"
                )
    return [(ports[3 * k], ports[3 * k + 1], ports[3 * k + 2]) for k in range(count)]


def bench_project(project: Project, folder: Path, bench: Bench, host: str) -> None:
    """Write the bench's own project file into `folder`: the project with its programs copied beside
    it (once: a trainee's edited copy is kept), its state and retain files in the folder, its plant
    device on a loopback port, its tag server and API on the bench's ports on `host`. [opcua] and
    [mqtt] are left out: their port or client identity is one per host."""
    data = tomllib.loads(project.path.read_text(encoding="utf-8"))
    plant = plant_device(project)
    for device in data["devices"]:
        if device["name"] == plant:
            device.update(host=HOST, port=bench.plant_port)
    copies = []
    for program in project.programs:
        if program.name in copies:
            raise ClassroomError(f"{project.path}: programs: two programs are named {program.name}")
        if not (folder / program.name).exists():  # a trainee's program from an earlier lesson stays
            try:
                shutil.copy2(program, folder / program.name)
            except OSError as err:
                raise ClassroomError(f"{project.path}: programs: {program}: {err.strerror or err}") from None
        copies.append(program.name)
    data["programs"] = copies
    data["state_dir"] = "state"
    if project.retain.file is not None:
        data["retain"]["file"] = project.retain.file.name
    data["tags"] = {**data.get("tags", {}), "host": host, "port": bench.tag_server_port}
    data["api"] = {**data.get("api", {}), "host": host, "port": bench.api_port}
    data.pop("opcua", None)
    data.pop("mqtt", None)
    header = f"# Bench {bench.name} of a plclab classroom: {project.path.resolve()} on this bench's ports.\n"
    replace_file(Path(bench.project_file), (header + tomli_w.dumps(data)).encode())


def plant_device(project: Project) -> str:
    """The device the plant stands for: [sim] device, else the first (ProjectError when there is none)."""
    if not project.devices:
        raise ProjectError(f"{project.path}: devices: a bench's runtime needs the plant as a device")
    return project.device(project.sim.device or project.devices[0].name).name


def set_up(args: argparse.Namespace) -> tuple[Project, Path, list[Bench]]:
    """The classroom folder with one folder per bench, each bench's project file written in it."""
    names = bench_names(args.benches, args.names)
    project = load_project(args.project)
    plant_device(project)
    ports = choose_ports(args.benches, args.base_port)
    root = open_state(Path(args.dir).resolve())  # private: it holds every bench's API token
    benches = []
    for name, (plant, tags, api) in zip(names, ports, strict=True):
        folder = open_state(root / name)
        state = folder / "state"
        bench = Bench(
            name, plant, tags, api, str(folder / project.path.name), str(state), str(state / API_TOKEN)
        )
        bench_project(project, folder, bench, args.host)
        benches.append(bench)
    return project, root, benches


def write_benches(root: Path, project: Project, host: str, benches: list[Bench]) -> None:
    """The benches file, replaced whole at each change of a bench's status."""
    data = {"project": str(project.path.resolve()), "host": host, "plant_host": HOST,
            "benches": [asdict(b) for b in benches]}  # fmt: skip
    replace_file(root / BENCHES_FILE, (json.dumps(data, indent=2) + "\n").encode())


def run(args: argparse.Namespace) -> int:
    # the runtimes stop first (they write their safe outputs), then the plants: the order started
    return supervise("plclab classroom", "the benches", lambda procs: _start_and_watch(args, procs))


def _start_and_watch(args: argparse.Namespace, procs: dict[str, subprocess.Popen]) -> int:
    """Start every bench into `procs` (all plants, then all runtimes), then watch them until Ctrl-C."""
    try:
        project, root, benches = set_up(args)
    except (ClassroomError, ProjectError, StateDirError, OSError) as err:
        print(f"plclab classroom: {err}")
        return 2
    cli = [sys.executable, "-m", "plc_runtime.cli"]
    for bench in benches:
        plant = ["plant", "--rig", project.sim.rig, "--host", HOST, "--port", str(bench.plant_port)]
        procs[f"{bench.name} plant"] = subprocess.Popen(
            [*cli, *plant], stdin=subprocess.DEVNULL, process_group=0
        )
    _wait_started(benches, procs, "plant", lambda b: b.plant_port, HOST)
    for bench in benches:
        if bench.status != "starting":
            continue
        runtime = [*cli, "runtime", "--project", bench.project_file]
        procs[f"{bench.name} runtime"] = subprocess.Popen(runtime, stdin=subprocess.DEVNULL, process_group=0)
    reach = HOST if args.host in ("0.0.0.0", "::") else args.host  # all addresses: loopback is one
    _wait_started(benches, procs, "runtime", lambda b: b.api_port, reach)
    for bench in benches:
        bench.pids = {box: procs[f"{bench.name} {box}"].pid for box in ("plant", "runtime")
                      if f"{bench.name} {box}" in procs}  # fmt: skip
        if bench.status == "starting":
            bench.status = "running"
    write_benches(root, project, args.host, benches)
    running = [b for b in benches if b.status == "running"]
    print(f"\nplclab classroom: {len(running)} of {len(benches)} benches running {project.path.name} "
          f"in {root} (benches file: {root / BENCHES_FILE})")  # fmt: skip
    print(f"  {'name':12s} {'plant':>6s} {'tags':>6s} {'API':>6s}  token file")
    for b in benches:
        where = b.token_file if b.status == "running" else f"not running: {b.status}"
        print(f"  {b.name:12s} {b.plant_port:6d} {b.tag_server_port:6d} {b.api_port:6d}  {where}")
    print(f"Tag servers and APIs on {args.host}, plants on {HOST}. Press Ctrl-C to stop.\n", flush=True)
    while running:
        for bench in list(running):
            ended = [box for box in ("plant", "runtime") if procs[f"{bench.name} {box}"].poll() is not None]
            if ended:
                box = ended[0]
                bench.status = f"{box} {how_it_ended(procs[f'{bench.name} {box}'].returncode)}"
                running.remove(bench)
                write_benches(root, project, args.host, benches)
                print(f"plclab classroom: bench {bench.name}: {bench.status}; stopping its other box, "
                      "the other benches keep running", flush=True)  # fmt: skip
                stop_all({k: p for k, p in procs.items() if k.startswith(f"{bench.name} ")})
        time.sleep(0.2)
    print("plclab classroom: no bench is left running")
    return 1


def _wait_started(
    benches: list[Bench],
    procs: dict[str, subprocess.Popen],
    box: str,
    port: Callable[[Bench], int],
    host: str,
) -> None:
    """Wait for each starting bench's `box` to answer on host:its port; a bench whose box does not is
    reported, marked with why and its boxes stopped, and the others go on."""
    for bench in benches:
        if bench.status != "starting":
            continue
        proc = procs[f"{bench.name} {box}"]
        if not wait_for_port(port(bench), START_TIMEOUT_S, proc, host):
            bench.status = f"{box} did not start" + (
                f" ({how_it_ended(proc.returncode)})" if proc.poll() is not None else ""
            )
            print(f"plclab classroom: bench {bench.name}: {bench.status}; the others go on", flush=True)
            stop_all({k: p for k, p in procs.items() if k.startswith(f"{bench.name} ")})
