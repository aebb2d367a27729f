"""`plclab demo`: start plant, runtime and HMI as separate processes, as on a real bench.

Each box is its own process talking over TCP (see docs/architecture.md), started in dependency
order, each waited for until its port answers before the next one starts, and stopped in the
reverse order (the runtime writes its safe outputs to a plant that still listens). Ctrl-C or
SIGTERM is a stop the user asked for: exit 0. A box that ends by itself is a crash: exit 1, naming
the box and how it ended (its own reason is the last thing it printed).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

from plc_runtime.project import Project, ProjectError, load_project
from plc_runtime.statedir import API_TOKEN, FILE_MODE, open_state, write_private

HOST = "127.0.0.1"
PLANT_PORT = 5020
TAG_SERVER_PORT = 5502
API_PORT = 8000
HMI_PORT = 8080
DEFAULT_PROJECT = "ladder_programs/silva2013.toml"


@dataclass(frozen=True)
class Service:
    name: str
    command: str
    argv: tuple[str, ...]
    port: int
    look: str


SERVICES: tuple[Service, ...] = (
    Service(
        "plant",
        "plant",
        ("--rig", "silva2013", "--host", HOST, "--port", str(PLANT_PORT)),
        PLANT_PORT,
        f"plant I/O module (Modbus TCP) at {HOST}:{PLANT_PORT}; its map: plclab plant --print-map",
    ),
    Service(
        "runtime",
        "runtime",
        ("--project", DEFAULT_PROJECT),
        API_PORT,
        f"PLC tag server (Modbus TCP) at {HOST}:{TAG_SERVER_PORT}, engineering API at http://{HOST}:{API_PORT}/docs",
    ),
    Service(
        "hmi",
        "hmi",
        (
            "--plc",
            f"{HOST}:{TAG_SERVER_PORT}",
            "--api",
            f"http://{HOST}:{API_PORT}",
            "--plant",
            f"{HOST}:{PLANT_PORT}",
            "--port",
            str(HMI_PORT),
        ),
        HMI_PORT,
        f"SCADA HMI at http://{HOST}:{HMI_PORT}/ (user admin; its first start prints the password)",
    ),
)


def services(project: str = DEFAULT_PROJECT) -> tuple[Service, ...]:
    """SERVICES with the runtime running `project`, and the HMI reading that runtime's API token.

    The runtime writes its token file before its API port answers, and the HMI starts after that
    port answers, so the file is there. Raises ProjectError for a project file that does not load.
    """
    token = load_project(project).state / API_TOKEN
    chosen = []
    for s in SERVICES:
        if s.name == "runtime":
            s = replace(s, argv=("--project", project))
        elif s.name == "hmi":
            s = replace(s, argv=(*s.argv, "--api-token-file", str(token)))
        chosen.append(s)
    return tuple(chosen)


LOOPBACK = ("127.0.0.1", "localhost", "::1")


def broker(project: Project) -> list[str] | None:
    """The mosquitto command line of the broker the project's [mqtt] names on this host, or None.

    As a plant's broker: no anonymous clients, the project's user with its password_file's
    password (made here, random, at the first start: there is no default password), on loopback.
    Its files are in `<state>/mosquitto/`. ProjectError when that cannot be done."""
    mqtt = project.mqtt
    if not mqtt.on or mqtt.host not in LOOPBACK:
        return None
    where = f"{project.path}: mqtt"
    if not mqtt.username or mqtt.password_file is None:
        raise ProjectError(f"{where}: the demo's broker needs username and password_file")
    program = shutil.which("mosquitto") or (
        "/usr/sbin/mosquitto" if os.access("/usr/sbin/mosquitto", os.X_OK) else None
    )
    if program is None or shutil.which("mosquitto_passwd") is None:
        raise ProjectError(f"{where}: the demo's broker is mosquitto: sudo apt-get install mosquitto")
    if not mqtt.password_file.exists():
        open_state(mqtt.password_file.parent)
        write_private(mqtt.password_file, secrets.token_urlsafe(18).encode() + b"\n")
    folder = open_state(project.state / "mosquitto")
    passwords = folder / "passwd"
    password = mqtt.password_file.read_text(encoding="utf-8").strip()
    write_private(passwords, f"{mqtt.username}:{password}\n".encode())
    subprocess.run(["mosquitto_passwd", "-U", str(passwords)], check=True, capture_output=True)  # hashed
    config = folder / "mosquitto.conf"
    lines = [f"listener {mqtt.port} {mqtt.host}", "allow_anonymous false", f"password_file {passwords}",
             "persistence false", "log_dest stderr", "log_type error", "log_type warning"]  # fmt: skip
    if os.geteuid() == 0:
        lines.append("user root")  # else it drops to the user mosquitto, who cannot read the files
    write_private(config, ("\n".join(lines) + "\n").encode())
    passwords.chmod(FILE_MODE)
    return [program, "-c", str(config)]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="start plant + runtime + HMI with the pendulum program",
        description=__doc__,
    )
    parser.add_argument(
        "--duration", type=float, default=None, metavar="S", help="stop everything after S seconds"
    )
    parser.add_argument(
        "--project",
        default=DEFAULT_PROJECT,
        metavar="FILE",
        help=f"project file the runtime runs ({DEFAULT_PROJECT})",
    )
    parser.set_defaults(handler=run)


def port_answers(port: int, host: str = HOST) -> bool:
    """True when something listens on host:port."""
    try:
        with socket.create_connection((host, port), timeout=0.2):
            return True
    except OSError:
        return False


def wait_for_port(port: int, timeout: float, proc: subprocess.Popen, host: str = HOST) -> bool:
    """True once something listens on host:port; False if the process died or time ran out."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        if port_answers(port, host):
            return True
        time.sleep(0.1)
    return False


def stop_all(procs: dict[str, subprocess.Popen]) -> None:
    """Each box in the reverse order of its start: SIGTERM, then SIGKILL after 5 s."""
    for proc in reversed(procs.values()):
        if proc.poll() is None:
            proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def how_it_ended(returncode: int) -> str:
    if returncode < 0:
        with contextlib.suppress(ValueError):
            return f"was killed by {signal.Signals(-returncode).name}"
    return f"exited with code {returncode}"


@contextlib.contextmanager
def terminal_of_our_own() -> Iterator[None]:
    """Make the demo the terminal's foreground process group while it runs.

    Ctrl-C then reaches the demo alone, not `make` around it (which would report the demo's clean
    stop as an interrupted build) nor the boxes (which the demo stops itself, in order). Does
    nothing without a terminal, or when the demo already leads its group (started by a shell).
    """
    try:
        ours = os.isatty(0) and os.tcgetpgrp(0) == os.getpgrp() != os.getpid()
    except OSError:
        ours = False
    if not ours:
        yield
        return
    before = os.getpgrp()
    os.setpgid(0, 0)
    _give_terminal(os.getpgrp())
    try:
        yield
    finally:
        _give_terminal(before)


def _give_terminal(group: int) -> None:
    """tcsetpgrp from what may be a background group: SIGTTOU would stop us, so it is ignored meanwhile."""
    previous = signal.signal(signal.SIGTTOU, signal.SIG_IGN)
    try:
        with contextlib.suppress(OSError):
            os.tcsetpgrp(0, group)
    finally:
        signal.signal(signal.SIGTTOU, previous)


def stop_asked(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    return supervise("plclab demo", "the bench", lambda procs: _start_and_watch(args, procs))


def supervise(command: str, what: str, start_and_watch: Callable[[dict[str, subprocess.Popen]], int]) -> int:
    """Run `start_and_watch(procs)` until it returns or the user stops it (Ctrl-C, SIGTERM), then stop
    every process it started, in the order started, and say so; its exit code, 0 for a stop asked."""
    signal.signal(signal.SIGTERM, stop_asked)
    procs: dict[str, subprocess.Popen] = {}
    with terminal_of_our_own():
        try:
            code = start_and_watch(procs)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: a stop the user asked for
            code = 0
            print(f"\n{command}: stopping {what}", flush=True)
        for sig in (signal.SIGINT, signal.SIGTERM):  # a second Ctrl-C does not cut the stop short
            signal.signal(sig, signal.SIG_IGN)
        stop_all(procs)
    if code == 0:
        print(f"{command}: {what} stopped", flush=True)
    return code


def _start_and_watch(args: argparse.Namespace, procs: dict[str, subprocess.Popen]) -> int:
    """Start the boxes into `procs`, then watch them until --duration, or 1 when one fails."""
    try:
        chosen = services(args.project)
    except ProjectError as err:
        print(f"plclab demo: {err}")
        return 2
    project = load_project(args.project)
    try:
        mosquitto = broker(project)
    except (ProjectError, OSError) as err:
        print(f"plclab demo: {err}")
        return 2
    ports = [s.port for s in chosen] + ([project.mqtt.port] if mosquitto else [])
    for port in ports:  # else wait_for_port would take whatever listens there for the service
        if port_answers(port):
            print(f"plclab demo: port {port} is already in use; stop what listens there first")
            return 1
    if mosquitto is not None:  # first: the runtime's publisher finds it at its first try
        procs["broker"] = proc = subprocess.Popen(mosquitto, stdin=subprocess.DEVNULL, process_group=0)
        if not wait_for_port(project.mqtt.port, 30.0, proc):
            print(f"plclab demo: the MQTT broker did not start (command: {' '.join(mosquitto)})")
            return 1
    for service in chosen:
        argv = [sys.executable, "-m", "plc_runtime.cli", service.command, *service.argv]
        # no stdin: the services never prompt (the HMI's first start prints a password instead);
        # a group of its own: Ctrl-C reaches the demo, which stops the boxes in order
        procs[service.name] = proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, process_group=0)
        if not wait_for_port(service.port, 30.0, proc):
            print(f"plclab demo: {service.name} did not start (command: {' '.join(argv[2:])})")
            return 1
    print("\nplclab demo is running:")
    if mosquitto is not None:
        mqtt = project.mqtt
        print(f"  {'broker':8s} MQTT broker (mosquitto) at {mqtt.host}:{mqtt.port}; user {mqtt.username}, "
              f"password in {mqtt.password_file} (docs/mqtt.md)")  # fmt: skip
    for service in chosen:
        print(f"  {service.name:8s} {service.look}")
    print("Press Ctrl-C to stop.\n", flush=True)
    deadline = None if args.duration is None else time.monotonic() + args.duration
    while deadline is None or time.monotonic() < deadline:
        for name, proc in procs.items():
            if proc.poll() is not None:
                print(f"plclab demo: {name} {how_it_ended(proc.returncode)}; stopping the rest")
                return 1
        time.sleep(0.2)
    return 0
