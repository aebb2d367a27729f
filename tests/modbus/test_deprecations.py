"""A pymodbus deprecation fails the tests: in this process and in every process they start."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from pymodbus.datastore import ModbusDeviceContext

from tests.conftest import PYMODBUS_DEPRECATIONS, REPO

DEPRECATED = "from pymodbus.datastore import ModbusDeviceContext; ModbusDeviceContext()"


def test_a_deprecated_pymodbus_call_is_an_error_in_the_tests():
    with pytest.raises(DeprecationWarning, match="^pymodbus deprecation: ModbusDeviceContext.* deprecated"):
        ModbusDeviceContext()


def test_a_server_process_started_by_the_tests_dies_of_a_deprecated_pymodbus_call():
    assert PYMODBUS_DEPRECATIONS in os.environ["PYTHONWARNINGS"]
    code = f"import modbus_server.server; {DEPRECATED}"
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 1
    assert "DeprecationWarning: pymodbus deprecation: ModbusDeviceContext" in result.stderr
    fine = subprocess.run([sys.executable, "-c", "import modbus_server.server"], cwd=REPO, timeout=60)
    assert fine.returncode == 0
