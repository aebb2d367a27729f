"""`plclab demo` (what `make demo` runs): plant, runtime and HMI come up, answer, and stop cleanly."""

from __future__ import annotations

import contextlib
import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
from pymodbus.client import ModbusTcpClient

from plc_runtime.commands.demo import API_PORT, HMI_PORT, HOST, PLANT_PORT, SERVICES, TAG_SERVER_PORT
from tests.conftest import REPO, wait_for_line


def demo_env(tmp_path) -> dict[str, str]:
    hmi = {"PLCLAB_HMI_DATA": str(tmp_path / "hmi"), "PLCLAB_HMI_ADMIN_PASSWORD": "demo-pass-1"}
    return {**os.environ, **hmi}


def start_demo(tmp_path) -> subprocess.Popen:
    """`plclab demo` without a terminal, its output (stderr too) read line by line."""
    return subprocess.Popen(
        [sys.executable, "-m", "plc_runtime.cli", "demo"],
        cwd=REPO,
        env=demo_env(tmp_path),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def test_demo_brings_up_the_bench_and_stops_on_ctrl_c(tmp_path):
    proc = start_demo(tmp_path)
    try:
        banner = wait_for_line(proc, "Press Ctrl-C to stop.", timeout=90)
        for service in SERVICES:
            assert service.look in banner
        status = httpx.get(f"http://{HOST}:{API_PORT}/api/status", timeout=5).json()
        assert status["state"] == "RUN"
        page = httpx.get(f"http://{HOST}:{HMI_PORT}/", timeout=5)
        assert page.status_code == 200 and "plclab" in page.text
        login = httpx.post(
            f"http://{HOST}:{HMI_PORT}/auth/login",
            json={"username": "admin", "password": "demo-pass-1"},
            timeout=5,
        )
        assert login.status_code == 200 and login.json()["role"] == "admin"
        # the HMI reaches the API's changes with the token file the demo handed it
        run = httpx.post(
            f"http://{HOST}:{HMI_PORT}/api/plc/run",
            headers={"X-CSRF-Token": login.json()["csrf"]},
            cookies=login.cookies,
            timeout=5,
        )
        assert run.status_code == 200 and run.json()["state"] == "RUN", run.text
        assert httpx.post(f"http://{HOST}:{API_PORT}/api/plc/stop", timeout=5).status_code == 401
        for port in (PLANT_PORT, TAG_SERVER_PORT):
            client = ModbusTcpClient(HOST, port=port)
            assert client.connect(), port
            assert not client.read_input_registers(0, count=1).isError(), port
            client.close()
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, rest
    assert "Traceback" not in banner + rest


def read_until(fd: int, text: str, timeout: float) -> str:
    """What a pseudo-terminal shows until `text` appears, or until it closes (then `text` is missing)."""
    seen = b""
    deadline = time.monotonic() + timeout
    while text.encode() not in seen and time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.5)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:  # EIO: every process on the terminal has closed it
                break
            if not chunk:
                break
            seen += chunk
    return seen.decode(errors="replace")


def test_make_demo_then_ctrl_c_on_its_terminal_exits_0_and_says_the_bench_stopped(tmp_path):
    """Ctrl-C on a terminal reaches make too: make must see a clean stop, not report an interrupt."""
    env = demo_env(tmp_path)
    pid, fd = pty.fork()
    if pid == 0:  # the child: a new session whose controlling terminal is the pty, as in a shell
        os.chdir(REPO)
        os.execvpe("make", ["make", "--no-print-directory", "demo"], env)
    try:
        shown = read_until(fd, "Press Ctrl-C to stop.", timeout=90)
        assert "Press Ctrl-C to stop." in shown, shown
        os.write(fd, b"\x03")  # the terminal's interrupt character: SIGINT to its foreground group
        shown += read_until(fd, "\0", timeout=30)  # until every process has closed the terminal
        _, status = os.waitpid(pid, 0)
    finally:
        with contextlib.suppress(ProcessLookupError, ChildProcessError):
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        os.close(fd)
    assert os.waitstatus_to_exitcode(status) == 0, shown
    assert "plclab demo: the bench stopped" in shown
    assert "make: ***" not in shown and "Traceback" not in shown, shown


def test_a_box_that_crashes_ends_the_demo_with_1_naming_the_box(tmp_path):
    proc = start_demo(tmp_path)
    try:
        wait_for_line(proc, "Press Ctrl-C to stop.", timeout=90)
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
        runtime = next(
            int(c)
            for c in children
            if " runtime " in Path(f"/proc/{c}/cmdline").read_text().replace("\0", " ")
        )
        os.kill(runtime, signal.SIGKILL)
        rest, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, rest
    assert "plclab demo: runtime was killed by SIGKILL; stopping the rest" in rest
    assert "the bench stopped" not in rest
