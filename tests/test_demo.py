"""`plclab demo` (what `make demo` runs): plant, runtime and HMI come up, answer, and stop cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import httpx
from pymodbus.client import ModbusTcpClient

from plc_runtime.demo import API_PORT, HMI_PORT, HOST, PLANT_PORT, SERVICES, TAG_SERVER_PORT
from tests.conftest import REPO


def wait_for_line(proc: subprocess.Popen, text: str, timeout: float) -> str:
    """Everything printed until a line containing `text` (fails if the demo exits or times out)."""
    seen: list[str] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            raise AssertionError(f"demo exited with {proc.wait()}:\n{''.join(seen)}")
        seen.append(line)
        if text in line:
            return "".join(seen)
    raise AssertionError(f"no '{text}' within {timeout} s:\n{''.join(seen)}")


def test_demo_brings_up_the_bench_and_stops_on_ctrl_c(tmp_path):
    env = {**os.environ, "PLCLAB_HMI_DATA": str(tmp_path / "hmi"), "PLCLAB_HMI_ADMIN_PASSWORD": "demo-pass-1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "plc_runtime.cli", "demo"],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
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
