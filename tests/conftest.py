"""Shared pytest fixtures."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from modbus_server.server import DEPRECATION, report_pymodbus_deprecations

REPO = Path(__file__).resolve().parent.parent
# A pymodbus deprecation is an error here (pyproject.toml's filterwarnings) and in every process the
# tests start, which inherit this environment: a server process that makes one dies at its start.
PYMODBUS_DEPRECATIONS = f"error:{DEPRECATION}:DeprecationWarning"
os.environ["PYTHONWARNINGS"] = ",".join(
    filter(None, (os.environ.get("PYTHONWARNINGS"), PYMODBUS_DEPRECATIONS))
)
report_pymodbus_deprecations()


@pytest.fixture
def run_plclab():
    """Run the real `plclab` command line in a subprocess, from the repository root."""

    def run(*args: str, timeout: float = 60.0, **kwargs) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "plc_runtime.cli", *args],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=timeout,
            **kwargs,
        )

    return run


def wait_for_line(proc: subprocess.Popen, text: str, timeout: float) -> str:
    """Everything `proc` printed until a line containing `text` (fails if it exits or times out)."""
    seen: list[str] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            command = " ".join(map(str, proc.args[2:4]))
            raise AssertionError(f"{command} exited with {proc.wait()}:\n{''.join(seen)}")
        seen.append(line)
        if text in line:
            return "".join(seen)
    raise AssertionError(f"no '{text}' within {timeout} s:\n{''.join(seen)}")
