"""A rig's mechanics on the plant's fixed time grid: RK4, the motor dead zone, end stops, pushes.

No I/O and no clock here: the device layer feeds the applied volts each step, whether it is stepped
by a caller (lockstep) or paced to the wall clock (real time), so both modes run this same code.
"""

from __future__ import annotations

import math

from plant_sim.config import RigConfig
from plant_sim.integrator import rk4_step


class Plant:
    """State (x, theta, x', theta') in m, rad, m/s, rad/s; time counted in whole steps of dt."""

    def __init__(self, config: RigConfig) -> None:
        self.model = config.model
        self.dt = 1.0 / config.sim.rate_hz
        self.x_stop = config.model.x_stop
        self.dead_zone = config.drive.dead_zone_v
        self.initial = config.initial
        self.steps = 0
        self.volts = 0.0
        self.reset()

    @property
    def time(self) -> float:
        """Simulated seconds since start."""
        return self.steps * self.dt

    trace_columns = ("x_m", "theta_rad")  # `plclab sim --csv`'s rig columns

    def trace_values(self) -> tuple[float, ...]:
        """The values of trace_columns now."""
        return self.x, self.theta

    @property
    def state(self) -> tuple[float, float, float, float]:
        return self.x, self.theta, self.x_dot, self.theta_dot

    def reset(self) -> None:
        """Back to the configured initial state, at rest; a cart push in progress is cancelled."""
        self.x = self.initial.x0
        self.theta = math.radians(self.initial.theta0_deg)
        self.x_dot = 0.0
        self.theta_dot = 0.0
        self.push_force = 0.0
        self.push_end = 0

    def push_rod(self, rate_step: float) -> None:
        """An impulse on the rod, given as the step of its angular rate it causes (rad/s)."""
        self.theta_dot += rate_step

    def push_cart(self, force: float, duration: float) -> None:
        """A force pulse on the cart (N) from now for `duration` seconds (at least one step)."""
        if not duration > 0.0:
            raise ValueError(f"a cart push needs a duration > 0 s, not {duration}")
        self.push_force = force
        self.push_end = self.steps + max(1, round(duration / self.dt))

    @property
    def at_stop(self) -> int:
        """-1 or +1 while the cart is against that end stop, else 0."""
        if self.x >= self.x_stop:
            return 1
        return -1 if self.x <= -self.x_stop else 0

    def advance(self, volts: float) -> None:
        """One fixed step with `volts` at the motor terminals."""
        self.volts = volts
        dz = self.dead_zone
        u = volts if dz == 0.0 else (0.0 if abs(volts) <= dz else volts - math.copysign(dz, volts))
        force = self.push_force if self.steps < self.push_end else 0.0
        x, th, xd, thd = rk4_step(
            self.model.accelerations, self.x, self.theta, self.x_dot, self.theta_dot, u, force, self.dt
        )
        stop = self.x_stop
        if x >= stop or x <= -stop:
            # The cart stops dead at the end stop; the rod feels the cart's velocity step.
            x = math.copysign(stop, x)
            if xd * x > 0.0:
                thd += self.model.rod_rate_jump(th, -xd)
                xd = 0.0
        self.x, self.theta, self.x_dot, self.theta_dot = x, th, xd, thd
        self.steps += 1

    def run(self, volts: float, steps: int) -> None:
        """`steps` times advance(volts), the state in locals between them: a lockstep device that
        knows the drive's output for a whole scan interval. advance stays one step without a loop
        (the real-time plant and a caller's own loop); tests/plant/test_lockstep_steps.py holds the
        two equal bit for bit."""
        self.volts = volts
        dz = self.dead_zone
        u = volts if dz == 0.0 else (0.0 if abs(volts) <= dz else volts - math.copysign(dz, volts))
        model, dt, stop = self.model, self.dt, self.x_stop
        accel = model.accelerations
        push_force, push_end = self.push_force, self.push_end
        x, th, xd, thd = self.x, self.theta, self.x_dot, self.theta_dot
        for n in range(self.steps, self.steps + steps):
            force = push_force if n < push_end else 0.0
            x, th, xd, thd = rk4_step(accel, x, th, xd, thd, u, force, dt)
            if x >= stop or x <= -stop:
                # The cart stops dead at the end stop; the rod feels the cart's velocity step.
                x = math.copysign(stop, x)
                if xd * x > 0.0:
                    thd += model.rod_rate_jump(th, -xd)
                    xd = 0.0
        self.x, self.theta, self.x_dot, self.theta_dot = x, th, xd, thd
        self.steps += steps
