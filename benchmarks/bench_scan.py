"""Scan timing of the runtime in real time: wake-up lateness and execution time per task.

The seed program (ladder_programs/silva2013.toml) runs against `plclab plant` over Modbus TCP
(the plant in its own process), with the tag server attached, at 1, 2, 5 and 10 ms task
intervals; each interval idle, then while CLIENTS Modbus clients (each its own process) read
REGISTERS holding registers from the tag server as fast as they can. Every scan's figures are
collected (not only the engine's p99 window); the task watchdog is WATCHDOG_MS. Before them, each
interval measures the machine's floor ("bare"): a thread with the scan thread's scheduling and
wait (SCHED_FIFO, sleep then spin) that does no work; its "overruns" are wake-ups more than one
interval late, stalls that no program could have kept its deadline through. "steal" is the time the
hypervisor ran something else while this machine's CPUs had work (from /proc/stat; 0 on bare
metal), in ms per second of the case summed over the CPUs. Target: at 2 ms, p99
lateness under 0.5 ms and no overrun over 10 minutes, idle and under load; against the floor of
the same run, "p99/bare" (the runtime's p99 lateness over the bare thread's) within 1.2 and no
"+overruns" (overruns beyond the bare thread's count). Execution at 2 ms: p50 <= 50 µs, p99 <=
200 µs; `--profile` shows where a scan's time goes, step by step:

    .venv/bin/python benchmarks/bench_scan.py                          # 20 s per case, every interval
    .venv/bin/python benchmarks/bench_scan.py --intervals 2 --seconds 600   # the 10-minute target
    .venv/bin/python benchmarks/bench_scan.py --intervals 2 --profile        # per-step time, idle
    .venv/bin/python benchmarks/bench_scan.py --intervals 2 --load idle --mqtt 10   # then with MQTT

With --mqtt the second case of each interval is idle with the MQTT publisher attached (docs/mqtt.md):
Sparkplug B every MS (`--mqtt MS`, 100 by default; 10 is the shortest) to a mosquitto the bench
starts on a free loopback port, read by a subscriber in this process; its "req/s" column counts
the DDATA messages received per second.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import multiprocessing as mp
import os
import re
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from pymodbus.client import ModbusTcpClient

from plc_runtime.engine import runtime as runtime_module
from plc_runtime.engine.runtime import SPIN_S, Runtime
from plc_runtime.io.setup import realtime
from plc_runtime.project import Endpoint, Retain, TaskSettings, load_project
from plc_runtime.server.modbus_tags import TagServer
from plc_runtime.server.tagmap import TagSettings

REPO = Path(__file__).resolve().parent.parent
PROJECT = REPO / "ladder_programs" / "silva2013.toml"
WARMUP_S = 2.0
# A stall of the machine longer than the default watchdog (10 intervals: 20 ms at 2 ms, and this VM
# stalls a bare thread for 40 ms now and then) would end the run in FAULT: measure it as an overrun.
WATCHDOG_MS = 1000.0
SAMPLE_S = 0.5


def steal_ms() -> float | None:
    """CPU time taken by the hypervisor so far, summed over the CPUs (None off Linux)."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
    except OSError:
        return None
    return int(fields[8]) * 1000 / os.sysconf("SC_CLK_TCK") if len(fields) > 8 else None


def stolen(before: float | None, seconds: float) -> float | None:
    """ms of steal per second since `before` (a steal_ms() reading)."""
    after = steal_ms()
    return None if before is None or after is None else (after - before) / seconds


def start_plant() -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "plc_runtime.cli", "plant", "--rig", "silva2013", "--port", "0"],
        cwd=REPO, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    match = re.search(r"listening on [\d.]+:(\d+)", proc.stdout.readline())
    if not match:
        proc.kill()
        raise SystemExit("bench_scan: plclab plant did not start")
    return proc, int(match.group(1))


@dataclasses.dataclass
class Broker:
    """A mosquitto on a free loopback port with one user, and a subscriber counting DDATA messages."""

    proc: subprocess.Popen
    port: int
    password: str
    folder: tempfile.TemporaryDirectory
    publish_ms: float
    client: object = None
    received: int = 0

    def count(self, *_: object) -> None:
        self.received += 1

    @classmethod
    def start(cls, publish_ms: float) -> Broker:
        program = shutil.which("mosquitto") or "/usr/sbin/mosquitto"
        folder = tempfile.TemporaryDirectory(prefix="bench-mqtt-")
        base, password = Path(folder.name), secrets.token_urlsafe(12)
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        (base / "passwd").write_text(f"bench:{password}\n")
        subprocess.run(["mosquitto_passwd", "-U", str(base / "passwd")], check=True)
        (base / "m.conf").write_text(
            f"listener {port} 127.0.0.1\nallow_anonymous false\npassword_file {base / 'passwd'}\n"
            + ("user root\n" if os.geteuid() == 0 else "")
        )
        proc = subprocess.Popen([program, "-c", str(base / "m.conf")], stderr=subprocess.DEVNULL)
        broker = cls(proc, port, password, folder, publish_ms)
        import paho.mqtt.client as mqtt

        client = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2)
        client.username_pw_set("bench", password)
        client.on_connect = lambda c, *_: c.subscribe("spBv1.0/bench/DDATA/#")
        client.on_message = broker.count
        for _ in range(50):
            with contextlib.suppress(OSError):
                client.connect("127.0.0.1", port)
                break
            time.sleep(0.1)
        client.loop_start()
        broker.client = client
        return broker

    def attach(self, runtime: Runtime, settings: TagSettings):
        from plc_runtime.server.mqtt_tags import MqttProcessConfig, MqttPublisher

        config = MqttProcessConfig(
            "127.0.0.1", self.port, "sparkplug", "bench", "scan", "bench-scan", "bench", False, None, True,
            self.publish_ms / 1000, {}, settings, -1,
        )  # fmt: skip
        publisher = MqttPublisher(settings, config, self.password)
        publisher.start()
        runtime.attach(publisher)
        return publisher

    def stop(self) -> None:
        self.client.loop_stop()  # type: ignore[attr-defined]  # a paho Client (imported with --mqtt only)
        self.proc.terminate()
        self.proc.wait(10)
        self.folder.cleanup()


def poll(port: int, address: int, count: int, stop, done) -> None:
    """A client process: read `count` holding registers from `address` until `stop` is set."""
    if hasattr(os, "setpriority"):
        os.setpriority(os.PRIO_PROCESS, 0, 0)  # an ordinary process, not one of the runtime's threads
    client = ModbusTcpClient("127.0.0.1", port=port, timeout=2)
    client.connect()
    n = 0
    while not stop.is_set():
        if client.read_holding_registers(address, count=count).isError():
            raise SystemExit(f"bench_scan: the tag server refused HR {address}+{count}")
        n += 1
    client.close()
    done.value = n


def readable_block(port: int, count: int) -> int:
    """A holding-register address from which `count` registers can be read in one request."""
    client = ModbusTcpClient("127.0.0.1", port=port, timeout=2)
    client.connect()
    try:
        for address in (8192, 1024, 0):
            if not client.read_holding_registers(address, count=count).isError():
                return address
    finally:
        client.close()
    raise SystemExit(f"bench_scan: no {count} consecutive holding registers to poll")


def _project(plant_port: int, interval_ms: float):
    project = load_project(PROJECT).with_device_address("plant", "127.0.0.1", plant_port)
    return dataclasses.replace(
        project,
        retain=Retain(),
        tags=Endpoint(port=0),
        tasks={
            name: TaskSettings(round(interval_ms * 1000), round(WATCHDOG_MS * 1000))
            for name in ("CONTROL", "MAIN")
        },
    )


def run_case(
    plant_port: int,
    interval_ms: float,
    seconds: float,
    clients: int,
    registers: int,
    broker: Broker | None = None,
) -> dict:
    project = _project(plant_port, interval_ms)
    runtime = realtime(project)
    runtime.open()
    settings = TagSettings.of(project.tags)
    server = TagServer(settings, publish_s=project.tags.publish_ms / 1000)
    _, tag_port = server.start("127.0.0.1", 0)
    runtime.attach(server)
    publisher = broker.attach(runtime, settings) if broker is not None else None
    runtime.start()
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    workers = []
    try:
        time.sleep(WARMUP_S)
        if clients:
            address = readable_block(tag_port, registers)
            for _ in range(clients):
                done = ctx.Value("q", 0)
                proc = ctx.Process(target=poll, args=(tag_port, address, registers, stop, done), daemon=True)
                proc.start()
                workers.append((proc, done))
            time.sleep(1.0)  # the clients connect and reach full speed
        received = broker.received if broker is not None else 0
        result = _measure(runtime, seconds, clients, workers, stop)
        if broker is not None:
            result["rate"] = (broker.received - received) / seconds
        return result
    finally:
        stop.set()
        for proc, _ in workers:
            proc.join(10)
        runtime.close()
        server.stop()
        if publisher is not None:
            publisher.stop()


STEPS = ("device inputs", "copy in", "writes", "program", "copy out", "device outputs",
         "device status", "tag publish", "tag refresh", "tag hand-over")  # fmt: skip


def timed(store: list[int], fn):
    """`fn` that adds its own time (ns) to `store` at each call."""
    perf = time.perf_counter_ns

    def wrapper(*args, **kwargs):
        start = perf()
        try:
            return fn(*args, **kwargs)
        finally:
            store.append(perf() - start)

    return wrapper


def profile_case(plant_port: int, interval_ms: float, seconds: float) -> dict[str, np.ndarray]:
    """Where a scan's time goes: each step of the cycle wrapped in a timer (about 0.3 µs each).
    Returns µs per step and scan."""
    project = _project(plant_port, interval_ms)
    runtime = realtime(project)
    runtime.open()
    server = TagServer(TagSettings.of(project.tags), publish_s=project.tags.publish_ms / 1000)
    server.start("127.0.0.1", 0)
    runtime.attach(server)
    times: dict[str, list[int]] = {step: [] for step in STEPS}
    saved = runtime_module.copy_in, runtime_module.copy_out
    try:
        (driver,) = runtime._drivers
        driver.read_inputs = timed(times["device inputs"], driver.read_inputs)
        driver.write_outputs = timed(times["device outputs"], driver.write_outputs)
        runtime._check_devices = timed(times["device status"], runtime._check_devices)
        runtime._access.apply_writes = timed(times["writes"], runtime._access.apply_writes)
        runtime._run_programs = timed(times["program"], runtime._run_programs)
        server.publish = timed(times["tag publish"], server.publish)
        server.image.publish = timed(times["tag refresh"], server.image.publish)
        server._hand_over = timed(times["tag hand-over"], server._hand_over)
        runtime_module.copy_in = timed(times["copy in"], saved[0])
        runtime_module.copy_out = timed(times["copy out"], saved[1])
        runtime.start()
        time.sleep(WARMUP_S)
        for store in times.values():
            store.clear()
        time.sleep(seconds)
        runtime.stop()
    finally:
        runtime_module.copy_in, runtime_module.copy_out = saved
        runtime.close()
        server.stop()
    return {step: np.array(v) / 1000 if v else np.zeros(1) for step, v in times.items()}


def bare_case(interval_ms: float, seconds: float, priority: int) -> dict:
    """The machine's floor: the scan thread's wait (sleep to SPIN_S before the deadline, then spin)
    at its priority, with nothing to run; lateness of every wake-up, late by an interval = overrun."""
    interval = round(interval_ms * 1e6)
    late: list[int] = []
    scheduling = ["normal"]

    def loop() -> None:
        with contextlib.suppress(OSError, AttributeError):
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            scheduling[0] = f"SCHED_FIFO {priority}"
        perf, spin = time.perf_counter_ns, round(SPIN_S * 1e9)
        deadline = perf() + interval
        end = deadline + round(seconds * 1e9)
        while deadline < end:
            remaining = deadline - perf()
            if remaining > spin:
                time.sleep((remaining - spin) / 1e9)
            while perf() < deadline:
                pass
            late.append(perf() - deadline)
            deadline += interval
            while deadline <= perf():  # missed deadlines are skipped, as the engine does
                deadline += interval

    thread = threading.Thread(target=loop, name="bare-scan")
    start, steal0 = time.monotonic(), steal_ms()
    thread.start()
    thread.join()
    steal = stolen(steal0, time.monotonic() - start)
    lates = np.array(late) / 1000
    return {
        "scans": len(lates),
        "overruns": int((lates >= interval / 1000).sum()),
        "late": np.percentile(lates, [50, 99, 100]),
        "scheduling": scheduling[0],
        "steal": steal,
    }


def _measure(runtime: Runtime, seconds: float, clients: int, workers: list, stop) -> dict:
    ((task, recorder),) = runtime.recorders().items()
    execs, lates = [], []
    seen, overruns0 = recorder.cycles, recorder.overruns
    start, steal0 = time.monotonic(), steal_ms()
    while time.monotonic() - start < seconds:
        time.sleep(SAMPLE_S)
        cycles = recorder.cycles
        e, late = recorder.recent(cycles - seen)
        execs.append(e)
        lates.append(late)
        seen = cycles
    elapsed = time.monotonic() - start
    stop.set()
    for proc, _ in workers:
        proc.join(10)
    requests = sum(done.value for _, done in workers)
    e, late = np.concatenate(execs), np.concatenate(lates)
    return {
        "task": task,
        "scans": len(e),
        "overruns": recorder.overruns - overruns0,
        "late": np.percentile(late, [50, 99, 100]),
        "exec": np.percentile(e, [50, 99, 100]),
        "rate": requests / elapsed,
        "steal": stolen(steal0, elapsed),
        "state": runtime.state.value,
        "device": runtime.read(f"_DEV.{runtime.project.devices[0].name.upper()}.OK"),
        "scheduling": runtime.scheduling,
    }


def cell(steal: float | None) -> str:
    return "-" if steal is None else f"{steal:.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--intervals", default="1,2,5,10", help="task intervals in ms (1,2,5,10)")
    parser.add_argument("--seconds", type=float, default=20.0, help="measured seconds per case (20)")
    parser.add_argument("--clients", type=int, default=5, help="Modbus clients of the loaded case (5)")
    parser.add_argument("--registers", type=int, default=100, help="holding registers per request (100)")
    parser.add_argument("--load", choices=("both", "idle", "loaded"), default="both")
    parser.add_argument("--profile", action="store_true", help="per-step time of the scan (first interval)")
    parser.add_argument("--mqtt", type=float, nargs="?", const=100.0, metavar="MS",
                        help="idle, then idle with the MQTT publisher publishing every MS (100)")  # fmt: skip
    args = parser.parse_args()
    plant, plant_port = start_plant()
    if args.profile:
        try:
            ms = float(args.intervals.split(",")[0])
            steps = profile_case(plant_port, ms, args.seconds)
        finally:
            plant.terminate()
            plant.wait(10)
        print(f"per-step time of the scan at {ms:g} ms, idle, {args.seconds:g} s "
              f"({len(steps['program'])} scans, load average {os.getloadavg()[0]:.1f}); µs")  # fmt: skip
        print(f"{'step':>16}  {'calls':>7}  {'p50':>7}  {'p99':>7}  {'mean':>7}")
        for step, v in steps.items():
            p50, p99 = np.percentile(v, [50, 99])
            print(f"{step:>16}  {len(v):7}  {p50:7.1f}  {p99:7.1f}  {v.mean():7.1f}")
        return
    loads = {"both": (0, args.clients), "idle": (0,), "loaded": (args.clients,)}[args.load]
    broker = Broker.start(args.mqtt) if args.mqtt else None
    if broker is not None:
        loads = (0, -1)  # -1: idle with the MQTT publisher
    print(f"seed program {PROJECT.relative_to(REPO)} against plclab plant over Modbus TCP, "
          f"{args.seconds:g} s per case; times in µs")  # fmt: skip
    header = (
        "interval",
        "load",
        "scans",
        "overruns",
        "late p50",
        "p99",
        "max",
        "exec p50",
        "p99",
        "max",
        "req/s",
        "steal",
        "p99/bare",
        "+overruns",
    )
    print("  ".join(f"{h:>9}" for h in header))
    try:
        for ms in (float(x) for x in args.intervals.split(",")):
            floor = bare_case(ms, args.seconds, load_project(PROJECT).realtime_priority)
            cells = [f"{ms:g} ms", "bare", floor["scans"], floor["overruns"],
                     *(f"{v:.0f}" for v in floor["late"]), "-", "-", "-", "-",
                     cell(floor["steal"])]  # fmt: skip
            print("  ".join(f"{c:>9}" for c in cells), flush=True)
            for clients in loads:
                mqtt = broker if clients < 0 else None
                r = run_case(plant_port, ms, args.seconds, max(clients, 0), args.registers, mqtt)
                load = "mqtt" if mqtt else f"{clients}x{args.registers}" if clients else "idle"
                cells = [f"{ms:g} ms", load, r["scans"], r["overruns"], *(f"{v:.0f}" for v in r["late"]),
                         *(f"{v:.0f}" for v in r["exec"]), f"{r['rate']:.0f}",
                         cell(r["steal"]), f"{r['late'][1] / max(floor['late'][1], 1):.2f}",
                         max(0, r["overruns"] - floor["overruns"])]  # fmt: skip
                note = (
                    ""
                    if r["state"] == "RUN" and r["device"]
                    else f"  ({r['state']}, device ok {r['device']})"
                )
                print("  ".join(f"{c:>9}" for c in cells) + note, flush=True)
        print(f"scan thread scheduling: {r['scheduling']}")
    finally:
        plant.terminate()
        plant.wait(10)
        if broker is not None:
            broker.stop()


if __name__ == "__main__":
    main()
