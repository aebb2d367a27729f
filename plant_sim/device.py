"""The field device: a rig's plant and its I/O module, run in lockstep or in real time.

Lockstep: the caller owns time and calls step(dt); the watchdog reads simulated time. Real time:
run_realtime() paces the same step_once() to the monotonic clock with absolute deadlines (no drift),
and the watchdog reads the monotonic clock.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from typing import Any

from plant_sim.config import RigConfig
from plant_sim.ecp import EcpIOModule, StatePlant
from plant_sim.iomodule import IOModule, RegisterIO
from plant_sim.plant import Plant

MAX_LAG_S = 0.1  # real time: further behind than this, the plant skips ahead instead of catching up


class Paced:
    """A plant on its fixed time grid: stepped by a caller (lockstep) or paced to the monotonic clock.

    `advance` runs one plant step (the I/O module's service included); the rigs' devices share this."""

    def __init__(self, rate_hz: float, advance: Callable[[], None]) -> None:
        self.rate_hz = rate_hz
        self._advance = advance
        self.overruns = 0
        self._owed = 0.0  # plant steps owed to lockstep callers, fraction of a step carried over

    def step_once(self) -> None:
        """One plant step: the I/O module services its coils and drive, the plant advances."""
        self._advance()

    def step(self, dt: float) -> None:
        """Advance simulated time by dt, in whole plant steps (a remainder carries over to the next call)."""
        if dt < 0.0:
            raise ValueError(f"step(dt) needs dt >= 0, not {dt}")
        self._owed += dt * self.rate_hz
        whole = int(self._owed + 1e-9)
        self._owed -= whole
        self._steps(whole)

    def _steps(self, n: int) -> None:
        """n plant steps one at a time (a device whose input holds over them may run them at once)."""
        advance = self._advance
        for _ in range(n):
            advance()

    async def run_realtime(self, stop: asyncio.Event) -> None:
        """Step at the plant rate on the monotonic clock until `stop` is set.

        Deadlines are absolute (start + n*dt); a wake-up that is late runs the steps that are due. If
        the process falls more than MAX_LAG_S behind, it skips ahead and counts an overrun."""
        dt = 1.0 / self.rate_hz
        start = time.monotonic()
        done = 0
        while not stop.is_set():
            due = int((time.monotonic() - start) / dt)
            if due - done > MAX_LAG_S / dt:
                self.overruns += 1
                start += (due - done) * dt
                due = done
            while done < due:
                self.step_once()
                done += 1
            await asyncio.sleep(max(0.0, start + (done + 1) * dt - time.monotonic()))


class Device(Paced):
    """`Device(config)` runs in lockstep on simulated time; pass `clock=time.monotonic` for real time."""

    def __init__(self, config: RigConfig, clock: Callable[[], float] | None = None) -> None:
        self.config = config
        self._lockstep = clock is None  # the I/O module's clock is the plant's own time
        clock = clock or (lambda: self.plant.time)
        # Any: a cart-pendulum Plant (x, theta, pushes) or an ECP StatePlant (state vector), by family.
        self.plant: Any
        if config.spec.family == "ecp":
            ecp_plant = StatePlant(config)
            ecp_io = EcpIOModule(config, ecp_plant, clock)
            self.plant = ecp_plant
            self.io: RegisterIO = ecp_io
            super().__init__(
                config.sim.rate_hz, lambda: ecp_plant.advance(ecp_io.service(), ecp_io.disturbance_now())
            )
        else:
            plant = Plant(config)
            io = IOModule(config, plant, clock)
            self.plant, self.io = plant, io
            super().__init__(config.sim.rate_hz, lambda: plant.advance(io.service()))

    def _steps(self, n: int) -> None:
        """Lockstep, cart-pendulum: with no trigger latched and the watchdog not tripping within
        the n steps, the drive's volts hold over them and the plant runs them at once."""
        io, plant = self.io, self.plant
        if (
            self._lockstep
            and n > 1
            and not io.pending
            and isinstance(plant, Plant)
            # the clock at the first and the last step's service: lost_at is monotonic in time
            and io.lost_at(plant.time) == io.lost_at((plant.steps + n - 1) * plant.dt)
        ):
            plant.run(io.applied_volts(), n)
            return
        super()._steps(n)

    @property
    def time(self) -> float:
        return self.plant.time

    # Physical actions through the Python API (the trigger coils do the same through the registers).

    def reset(self) -> None:
        self.plant.reset()

    def push_rod(self, rate_step: float) -> None:
        """An impulse on the rod, given as the angular-rate step it causes (rad/s)."""
        self.plant.push_rod(rate_step)

    def push_cart(self, force: float, duration: float) -> None:
        """A force pulse on the cart: `force` N for `duration` s from now."""
        self.plant.push_cart(force, duration)
