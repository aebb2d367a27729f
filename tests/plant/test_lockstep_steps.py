"""A lockstep device runs a scan interval's plant steps at once exactly as it would one by one."""

from __future__ import annotations

import pytest

from plant_sim.config import load_config
from plant_sim.device import Device
from plant_sim.plant import Plant


@pytest.mark.parametrize("rig", ["silva2013", "quanser_ip02"])
def test_a_scan_intervals_steps_at_once_match_them_one_by_one(rig: str, monkeypatch) -> None:
    """Commands, a latched rod push and the drive watchdog tripping inside an interval (a 5 ms
    interval after the last command moves the grid): the same state after every interval, bit for bit."""
    overrides = {"initial": {"theta0_deg": 2.0}}
    batched, single = (Device(load_config(rig, overrides=overrides)) for _ in range(2))
    runs: list[int] = []
    run = Plant.run
    monkeypatch.setattr(
        Plant, "run", lambda self, volts, steps: (runs.append(steps), run(self, volts, steps))
    )
    tripped_inside = False
    for scan in range(60):
        for device in (batched, single):
            if scan < 26:  # the last command at 0.25 s; the watchdog trips 0.1 s later
                device.io.command_volts(4.0 if scan % 7 < 4 else -3.0)
                device.io.write_value("push_rod", scan == 12)
        steps = 5 if scan == 26 else 10
        io, plant = batched.io, batched.plant
        tripped_inside |= io.lost_at(plant.time) != io.lost_at((plant.steps + steps - 1) * plant.dt)
        batched.step(steps * batched.plant.dt)
        for _ in range(steps):
            single.step_once()
        assert batched.plant.state == single.plant.state, scan
        assert batched.io.applied_volts() == single.io.applied_volts(), scan
    assert tripped_inside and 10 in runs  # the intervals without a trigger or a trip ran at once
