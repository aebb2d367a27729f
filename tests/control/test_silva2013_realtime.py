"""The same program balancing the rod in real time: `plclab plant` and `plclab runtime` as processes.

The runtime drives the rig over Modbus TCP on the wall clock; the test is a third party on the
wire, as an operator's SCADA would be: the rod has fallen before the runtime starts, so the test
resets the rig and presses Start through the runtime's tag server, then watches the rig's truth
registers for 30 s.
"""

from __future__ import annotations

import math
import time

import pytest

from .realtime import bench, hold, project_copy, tags, truth
from .rig import PROJECT

BALANCE_S = 30.0


@pytest.mark.realtime
def test_the_rod_stays_balanced_for_30_s_in_real_time(tmp_path):
    project = project_copy(PROJECT, tmp_path, [
        (r'(run = "BENCH".*\n)', r"\1watch = false\n"),
        (r"writable = \[", 'writable = ["pendulum.AutoStart", '),  # the test clears it over Modbus
    ])  # fmt: skip
    tag = tags(project)
    start_coil = tag["PENDULUM.START"]["address"]
    bob1_coil = tag["PENDULUM.BOB1"]["address"]
    rod_pot = tag["PENDULUM.IN_HASTE_ANALOGICA"]["address"]
    cause_register = tag["PENDULUM.STOPCAUSE"]["address"]  # 4: a scan gap (the machine is too loaded)
    auto_coil = tag["PENDULUM.AUTOSTART"]["address"]
    with bench(tmp_path, "silva2013", 2, project) as b:
        assert not b.plc.read_coils(bob1_coil, count=1, device_id=1).bits[0]  # hanging rod: no start
        assert truth(b.rig)["volts"] == 0.0
        b.plc.write_coil(auto_coil, False, device_id=1)  # (so that it is the Start below that starts)
        b.rig.write_coil(1, True, device_id=1)  # reset: the rod back at 2 degrees, at rest ...
        deadline = time.monotonic() + 5.0  # the program's inputs are one I/O exchange old: wait
        while not 4790 <= b.plc.read_input_registers(rod_pot, count=1, device_id=1).registers[0] <= 4830:
            assert time.monotonic() < deadline, "the program never saw the rod at 2 degrees"  # 4809
            time.sleep(0.005)
        b.plc.write_coil(start_coil, True, device_id=1)  # ... and the operator presses Start
        time.sleep(0.1)
        b.plc.write_coil(start_coil, False, device_id=1)

        def loop_open(t: float) -> str | None:
            if b.plc.read_coils(bob1_coil, count=1, device_id=1).bits[0]:
                return None
            cause = b.plc.read_holding_registers(cause_register, count=1, device_id=1).registers[0]
            return f"the loop opened at {t:.2f} s, StopCause = {cause}"

        held = hold(b, BALANCE_S, loop_open)
    print(f"max |theta| after 3 s {math.degrees(held.worst_angle(3.0)):.3f} deg, "
          f"max |x| {held.travel() * 100:.2f} cm")  # fmt: skip
    print("".join(b.runtime.output))  # the runtime's scan statistics, shown with pytest -s
    assert held.duration() > BALANCE_S
    assert held.opened is None, held.opened
    assert held.worst_angle(3.0) < math.radians(1.0)  # from 3 s after Start to the end
    assert held.travel() < 0.15 and not held.fell
