"""A bench in real time for the tests: `plclab plant` and `plclab runtime` as processes over Modbus TCP.

The test is a third party on the wire, as an operator's SCADA would be: it reads the rig's truth
registers and talks to the program through the runtime's tag server.
"""

from __future__ import annotations

import contextlib
import json
import queue
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from pymodbus.client import ModbusTcpClient

ROOT = Path(__file__).resolve().parents[2]


class Process:
    """A `plclab` subcommand as a child process; its stdout lines are collected as they come."""

    def __init__(self, *args: str, log: Path) -> None:
        self.log = log
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "plc_runtime.cli", *args],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=log.open("w"),
            text=True,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: list[str] = []
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.output.append(line)
            self.lines.put(line)

    def wait_for(self, pattern: str, timeout: float = 30.0) -> re.Match:
        """The first stdout line matching `pattern`; fails with the process's stderr otherwise."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            match = re.search(pattern, line)
            if match:
                return match
        raise AssertionError(f"{' '.join(self.proc.args[2:])}: no line like {pattern!r}; {self.errors()}")

    def errors(self) -> str:
        return self.log.read_text()

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.reader.join(5)
        return self.proc.returncode


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def project_copy(source: Path, tmp_path: Path, changes: list[tuple[str, str]]) -> Path:
    """`source` rewritten into tmp_path by `changes` (pattern, replacement), each of which must apply:
    the program named by its absolute path, free tag and API ports, the retain file in tmp_path."""
    text = source.read_text()
    programs = f'programs = ["{source.stem}.st"]'
    changes = [
        (re.escape(programs), f"programs = [{json.dumps(str(source.with_suffix('.st')))}]"),
        (rf'file = "{source.stem}.retain.json"', f"file = {json.dumps(str(tmp_path / 'retain.json'))}"),
        (r"port = 5502", f"port = {free_port()}"),
        (r"port = 8000", f"port = {free_port()}"),
        *changes,
    ]
    for pattern, replacement in changes:
        text, n = re.subn(pattern, replacement, text, count=1)
        assert n == 1, f"{source} changed: {pattern!r} not found"
    path = tmp_path / source.name
    path.write_text(text)
    return path


def tags(project: Path) -> dict[str, dict]:
    out = subprocess.run(
        [sys.executable, "-m", "plc_runtime.cli", "tags", str(project), "--format", "json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    return {t["name"]: t for t in json.loads(out)["tags"]}


def truth(client: ModbusTcpClient) -> dict[str, float]:
    words = client.read_input_registers(100, count=12, device_id=1).registers
    values = [struct.unpack(">f", struct.pack(">HH", *words[i : i + 2]))[0] for i in range(0, 12, 2)]
    return dict(zip(("x", "x_dot", "theta", "theta_dot", "volts", "time"), values, strict=True))


def fallen(rig: ModbusTcpClient) -> bool:
    return rig.read_discrete_inputs(2, count=1, device_id=1).bits[0]


@dataclass
class Bench:
    """The rig's and the tag server's clients, and the runtime's process."""

    rig: ModbusTcpClient
    plc: ModbusTcpClient
    runtime: Process


@contextlib.contextmanager
def bench(tmp_path: Path, rig: str, theta0_deg: float, project: Path) -> Iterator[Bench]:
    """The rig served with its pendulum fallen (no PLC yet), then the runtime on `project` in RUN.

    On leaving, both processes are stopped and the runtime must have exited cleanly (code 0).
    """
    plant = Process("plant", "--rig", rig, "--port", "0", "--theta0-deg", f"{theta0_deg:g}",
                    log=tmp_path / "plant.err")  # fmt: skip
    runtime = None
    try:
        host, port = plant.wait_for(r"listening on (\S+):(\d+)").groups()
        rig_client = ModbusTcpClient(host, port=int(port), timeout=5)
        assert rig_client.connect()
        deadline = time.monotonic() + 10.0
        while not fallen(rig_client):
            assert time.monotonic() < deadline, "the pendulum did not fall without a controller"
            time.sleep(0.05)
        runtime = Process("runtime", "--project", str(project), "--device", f"plant={host}:{port}",
                          log=tmp_path / "runtime.err")  # fmt: skip
        tag_host, tag_port = runtime.wait_for(r"tag server \(Modbus TCP\) on (\S+):(\d+)").groups()
        runtime.wait_for(r" RUN;")
        plc = ModbusTcpClient(tag_host, port=int(tag_port), timeout=5)
        assert plc.connect()
        time.sleep(0.5)
        yield Bench(rig_client, plc, runtime)
        rig_client.close()
        plc.close()
    finally:
        code = runtime.stop() if runtime is not None else None
        plant.stop()
    assert code == 0, runtime.errors()


@dataclass
class Hold:
    """What the rig's truth registers showed while the program held the pendulum."""

    t0: float  # the rig's time when the watch began
    samples: list[dict[str, float]]
    fell: bool
    opened: str | None  # how the program's loop opened, if it did

    def worst_angle(self, after_s: float) -> float:
        """The largest |theta| from `after_s` after the start to the end (rad)."""
        return max(abs(s["theta"]) for s in self.samples if s["time"] - self.t0 > after_s)

    def travel(self) -> float:
        return max(abs(s["x"]) for s in self.samples)

    def duration(self) -> float:
        return self.samples[-1]["time"] - self.t0


def hold(bench: Bench, seconds: float, loop_open: Callable[[float], str | None]) -> Hold:
    """Watch the rig for `seconds` of its own time, or until the runtime exits.

    `loop_open(t)` is asked each sample (t since the start) and says why the program's loop is open,
    or None while it is closed; the first answer is kept.
    """
    t0 = truth(bench.rig)["time"]
    samples: list[dict[str, float]] = []
    fell, opened = False, None
    while True:
        sample = truth(bench.rig)
        samples.append(sample)
        fell = fell or fallen(bench.rig)
        opened = opened or loop_open(sample["time"] - t0)
        if sample["time"] - t0 > seconds or bench.runtime.proc.poll() is not None:
            return Hold(t0, samples, fell, opened)
        time.sleep(0.02)
