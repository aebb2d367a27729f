"""The same program balancing the rod in real time: `plclab plant` and `plclab runtime` as processes.

The runtime drives the rig over Modbus TCP on the wall clock; the test is a third party on the
wire, as an operator's SCADA would be: the rod has fallen before the runtime starts, so the test
resets the rig and presses Start through the runtime's tag server, then watches the rig's truth
registers for 30 s.
"""

from __future__ import annotations

import json
import math
import queue
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

from pymodbus.client import ModbusTcpClient

from .rig import PROGRAM, PROJECT, ROOT

BALANCE_S = 30.0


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


def project_copy(tmp_path: Path) -> Path:
    """ladder_programs/silva2013.toml with free tag and API ports and no files written in the repo."""
    text = PROJECT.read_text()
    changes = [
        (r'programs = \["silva2013.st"\]', f"programs = [{json.dumps(str(PROGRAM))}]"),
        (r'file = "silva2013.retain.json"', f"file = {json.dumps(str(tmp_path / 'retain.json'))}"),
        (r"port = 5502", f"port = {free_port()}"),
        (r"port = 8000", f"port = {free_port()}"),
        (r'(run = "BENCH".*\n)', r"\1watch = false\n"),
        (r"writable = \[", 'writable = ["pendulum.AutoStart", '),  # the test clears it over Modbus
    ]
    for pattern, replacement in changes:
        text, n = re.subn(pattern, replacement, text, count=1)
        assert n == 1, f"{PROJECT} changed: {pattern!r} not found"
    path = tmp_path / "silva2013.toml"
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


def test_the_rod_stays_balanced_for_30_s_in_real_time(tmp_path):
    project = project_copy(tmp_path)
    tag = tags(project)
    start_coil = tag["PENDULUM.START"]["address"]
    bob1_coil = tag["PENDULUM.BOB1"]["address"]
    rod_pot = tag["PENDULUM.IN_HASTE_ANALOGICA"]["address"]
    cause_register = tag["PENDULUM.STOPCAUSE"]["address"]  # 4: a scan gap (the machine is too loaded)
    plant = Process(
        "plant", "--rig", "silva2013", "--port", "0", "--theta0-deg", "2", log=tmp_path / "plant.err"
    )
    runtime = None
    try:
        host, port = plant.wait_for(r"listening on (\S+):(\d+)").groups()
        rig = ModbusTcpClient(host, port=int(port), timeout=5)
        assert rig.connect()
        deadline = time.monotonic() + 10.0
        while not rig.read_discrete_inputs(2, count=1, device_id=1).bits[0]:  # no PLC yet: the rod falls
            assert time.monotonic() < deadline, "the rod did not fall without a controller"
            time.sleep(0.05)

        runtime = Process(
            "runtime",
            "--project",
            str(project),
            "--device",
            f"plant={host}:{port}",
            log=tmp_path / "runtime.err",
        )
        tag_host, tag_port = runtime.wait_for(r"tag server \(Modbus TCP\) on (\S+):(\d+)").groups()
        runtime.wait_for(r" RUN;")
        plc = ModbusTcpClient(tag_host, port=int(tag_port), timeout=5)
        assert plc.connect()
        time.sleep(0.5)
        assert not plc.read_coils(bob1_coil, count=1, device_id=1).bits[0]  # hanging rod: no start
        assert truth(rig)["volts"] == 0.0

        auto_coil = tag["PENDULUM.AUTOSTART"]["address"]
        plc.write_coil(auto_coil, False, device_id=1)  # (so that it is the Start below that starts)
        rig.write_coil(1, True, device_id=1)  # reset: the rod back at 2 degrees, at rest ...
        deadline = time.monotonic() + 5.0  # the program's inputs are one I/O exchange old: wait
        while not 4790 <= plc.read_input_registers(rod_pot, count=1, device_id=1).registers[0] <= 4830:
            assert time.monotonic() < deadline, "the program never saw the rod at 2 degrees"  # 4809
            time.sleep(0.005)
        plc.write_coil(start_coil, True, device_id=1)  # ... and the operator presses Start
        time.sleep(0.1)
        plc.write_coil(start_coil, False, device_id=1)
        t0 = truth(rig)["time"]
        samples, fell, opened = [], False, None
        while True:
            sample = truth(rig)
            samples.append(sample)
            fell = fell or rig.read_discrete_inputs(2, count=1, device_id=1).bits[0]
            if opened is None and not plc.read_coils(bob1_coil, count=1, device_id=1).bits[0]:
                cause = plc.read_holding_registers(cause_register, count=1, device_id=1).registers[0]
                opened = f"the loop opened at {sample['time'] - t0:.2f} s, StopCause = {cause}"
            if sample["time"] - t0 > BALANCE_S or runtime.proc.poll() is not None:
                break
            time.sleep(0.02)
        rig.close()
        plc.close()
    finally:
        runtime_code = runtime.stop() if runtime is not None else None
        plant.stop()
    assert runtime_code == 0, runtime.errors()
    assert samples[-1]["time"] - t0 > BALANCE_S
    settled = [abs(s["theta"]) for s in samples if s["time"] - t0 > 3.0]
    travel = max(abs(s["x"]) for s in samples)
    print(f"max |theta| after 3 s {math.degrees(max(settled)):.3f} deg, max |x| {travel * 100:.2f} cm")
    print("".join(runtime.output))  # the runtime's scan statistics, shown with pytest -s
    assert opened is None, opened
    assert max(settled) < 0.0174533  # 1 degree, from 3 s after Start to the end
    assert travel < 0.15 and not fell
