"""The silva2013 bench in lockstep: the project's runtime scanning against the rig in memory.

This is `plclab sim`'s bench (plc_runtime.io.setup.lockstep on ladder_programs/silva2013.toml):
the engine's own scan cycle, in-memory driver and virtual clock, with a trace recorded after every
scan. Tag writes and forces go through the runtime, as the HMI's would.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from plc_runtime.io.setup import lockstep
from plc_runtime.loader import load_files
from plc_runtime.project import Retain, load_project

ROOT = Path(__file__).resolve().parents[2]
PROGRAM = ROOT / "ladder_programs" / "silva2013.st"
PROJECT = ROOT / "ladder_programs" / "silva2013.toml"
LADDER_PROJECT = ROOT / "ladder_programs" / "silva2013_ladder.toml"  # the same bench, silva2013.ld
PREFIX = "pendulum."  # the program instance of CONFIGURATION BENCH
_APP = None


def application():
    """The program alone (no I/O), for reading its constants and gains."""
    global _APP
    if _APP is None:
        _APP = load_files([PROGRAM])
    return _APP


@dataclass
class Trace:
    """One row per scan: the plant as the scan read it, and what the scan wrote."""

    t: list[float] = field(default_factory=list)
    x: list[float] = field(default_factory=list)
    theta: list[float] = field(default_factory=list)
    volts: list[float] = field(default_factory=list)  # applied by the drive up to this scan
    motor: list[int] = field(default_factory=list)
    setpoint: list[float] = field(default_factory=list)

    def after(self, t0: float, name: str) -> list:
        return [v for t, v in zip(self.t, getattr(self, name), strict=True) if t >= t0 - 1e-9]


class Rig:
    """The lockstep bench of the project at `path`; `theta0_deg` and `overrides` go over its [sim.plant]."""

    def __init__(self, theta0_deg: float = 0.0, overrides: dict | None = None, path: Path = PROJECT) -> None:
        # No retain file in the repo, and a scan budget for a loaded machine: the engine's watchdog
        # is wall-clock time even in lockstep, where it would fault a deterministic run.
        project = dataclasses.replace(load_project(path), retain=Retain(None), watchdog_factor=1000.0)
        bench = lockstep(project, {"initial": {"theta0_deg": theta0_deg}, **(overrides or {})})
        self.runtime = bench.runtime
        self.device = bench.plant
        self.period = self.runtime.status()["tasks"]["CONTROL"]["interval_us"] / 1e6
        self.trace = Trace()
        self.runtime.start()

    def read(self, name: str):
        return self.runtime.read(PREFIX + name)

    def write(self, name: str, value) -> None:
        """Applied at the start of the next scan."""
        self.runtime.write(PREFIX + name, value)

    def force(self, name: str, value) -> None:
        self.runtime.force(PREFIX + name, value)

    def release(self, name: str) -> None:
        self.runtime.release(PREFIX + name)

    def _record(self, time_us: int) -> None:
        p, tr = self.device.plant, self.trace
        tr.t.append(time_us / 1e6)
        tr.x.append(p.x)
        tr.theta.append(p.theta)
        tr.volts.append(p.volts)
        tr.motor.append(self.read("motor"))
        tr.setpoint.append(self.read("Setpoint"))

    def run(self, seconds: float) -> Trace:
        self.runtime.run_for(seconds, on_scan=self._record)
        if self.runtime.fault is not None:
            raise AssertionError(str(self.runtime.fault))
        return self.trace

    def scan(self) -> None:
        self.run(self.period)

    def close(self) -> None:
        self.runtime.close()


def degrees(values: list[float]) -> list[float]:
    return [math.degrees(v) for v in values]
