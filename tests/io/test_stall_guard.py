"""A stalled scan thread: the device's exchange writes the safe outputs, the runtime then faults.

The stall is real: a thread of the runtime's process (this test's) holds the GIL in one C call,
libc's usleep called through ctypes.PyDLL (which, unlike ctypes.CDLL, keeps the GIL), as Python's
compile() of a large program or any other long C call would. The device is a real `plclab plant`,
watched by a separate process that polls its motor register, so the watch goes on while every
thread of the runtime's process is stopped.
"""

from __future__ import annotations

import ctypes
import subprocess
import sys
import time

from plc_runtime.engine import State
from plc_runtime.io.setup import realtime
from plc_runtime.project import load_project
from tests.engine.conftest import BENCH, write_project

from .test_modbus_driver import plant, plant_volts, wait_for  # noqa: F401 - the plant fixture

SAFE_MV = 7  # [safe_outputs] of the motor command: not 0, so the test sees the project's value
HOLD_S = 1.5  # far longer than the stall budget (10 ms interval + 100 ms watchdog, at least 0.5 s)

WATCH = """
import sys, time
from pymodbus.client import ModbusTcpClient
client = ModbusTcpClient("127.0.0.1", port=int(sys.argv[1]), timeout=1)
assert client.connect()
print("ready", flush=True)
last = None
while True:
    value = client.read_holding_registers(0, count=1).registers[0]
    if value != last:
        print(time.monotonic(), value, flush=True)
        last = value
    time.sleep(0.005)
"""


def hold_gil(seconds: float) -> None:
    ctypes.PyDLL(None).usleep(int(seconds * 1e6))


def test_a_scan_stalled_by_a_held_gil_gets_safe_outputs_from_the_exchange_then_faults(plant, tmp_path):  # noqa: F811
    port = plant()
    body = f'[safe_outputs]\n"%QW0" = {SAFE_MV}\n'
    rt = realtime(load_project(write_project(tmp_path, BENCH, body, port=port, timeout=0.3)))
    watch = subprocess.Popen([sys.executable, "-c", WATCH, str(port)], stdout=subprocess.PIPE, text=True)
    try:
        assert watch.stdout.readline().strip() == "ready"
        rt.start()
        assert wait_for(lambda: plant_volts(port)[0] == 1000)
        start = time.monotonic()
        hold_gil(HOLD_S)
        end = time.monotonic()
        assert wait_for(lambda: rt.state is State.FAULT, timeout=2)
        time.sleep(0.1)
        watch.kill()
        changes = [line.split() for line in watch.stdout.read().splitlines()]
    finally:
        watch.kill()
        watch.wait()
        rt.close()
    safe_at = [float(t) for t, v in changes if int(v) == SAFE_MV and float(t) > start]
    assert safe_at and safe_at[0] < end, changes  # the device went safe while the scan was stalled
    assert int(changes[-1][1]) == SAFE_MV  # and stayed safe: the runtime is in FAULT
    cause = rt.fault.cause
    assert "no scan for" in cause and "(watchdog 100 ms): the scan thread was stalled" in cause, cause
    assert "device plant wrote its safe outputs" in cause
    assert rt.status()["fault"]["message"].endswith(cause)
