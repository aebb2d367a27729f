"""Shared pytest fixtures."""

from __future__ import annotations

import os
import subprocess
import sys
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
