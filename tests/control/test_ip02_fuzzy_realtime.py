"""The fuzzy program holding the IP02 pendulum in real time: `plclab plant` and `plclab runtime` as
processes over Modbus TCP on the wall clock, the test a third party on the wire as a SCADA would be.

The pendulum has fallen before the runtime starts, so the test disarms the controller, resets the rig
(the pendulum back at 3 degrees, at rest, falling again at once) and arms it with the activation
angle at 10 degrees, through the runtime's tag server; then it watches the rig's truth registers
for 30 s.
"""

from __future__ import annotations

import math
import struct

import pytest

from .ip02 import FUZZY
from .realtime import bench, hold, project_copy, tags, truth

BALANCE_S = 30.0


@pytest.mark.realtime
def test_the_fuzzy_program_holds_the_pendulum_for_30_s_in_real_time(tmp_path):
    project = project_copy(FUZZY, tmp_path, [(r"(programs = \[.*\])", r"\1\nwatch = false")])
    tag = tags(project)
    armed, enabled = tag["ARMED"]["address"], tag["ENABLED"]["address"]
    activation, cause = tag["ACTIVATIONDEG"]["address"], tag["STOPCAUSE"]["address"]
    with bench(tmp_path, "quanser_ip02", 3, project) as b:
        assert not b.plc.read_coils(enabled, count=1, device_id=1).bits[0]  # fallen: the loop is open
        assert truth(b.rig)["volts"] == 0.0
        b.plc.write_registers(activation, list(struct.unpack(">HH", struct.pack(">f", 10.0))), device_id=1)
        b.plc.write_coil(armed, False, device_id=1)
        b.rig.write_coil(1, True, device_id=1)  # reset: the pendulum at 3 degrees, at rest, falling ...
        b.plc.write_coil(armed, True, device_id=1)  # ... and the controller armed: it catches it

        def loop_open(t: float) -> str | None:
            if t <= 1.0 or b.plc.read_coils(enabled, count=1, device_id=1).bits[0]:
                return None
            why = b.plc.read_holding_registers(cause, count=1, device_id=1).registers[0]
            return f"the loop opened at {t:.2f} s, StopCause = {why}"

        held = hold(b, BALANCE_S, loop_open)
    print(f"max |alpha| after 3 s {math.degrees(held.worst_angle(3.0)):.3f} deg, "
          f"max |x| {held.travel() * 100:.2f} cm")  # fmt: skip
    print("".join(b.runtime.output))  # the runtime's scan statistics, shown with pytest -s
    assert held.duration() > BALANCE_S
    assert held.opened is None, held.opened
    assert held.worst_angle(3.0) < math.radians(3.0)  # held (the 1 degree figures are lockstep's)
    assert held.travel() < 0.25 and not held.fell
