"""`plclab sim --sweep`: a grid of lockstep runs in parallel processes, one summary row per run.

Each swept NAME takes START:STOP:STEP (STOP included when the steps reach it). A name is one of
`theta0_deg` (the rod's initial angle), `push_rod` (a rod push of that many rad/s, PUSH_AT_S into
the run), `interval_ms` (every task's interval) or a program variable (a gain such as
`pendulum.K1`, written before the first scan as the HMI writes a tag). The program is compiled
once per process and instantiated afresh for every run, so a run costs its scans and its plant.
The stability region of a controller is the picture a trainee and an instructor want: `--plot`
draws it (one swept name: balanced and settling time against it; two: the grid).
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
import multiprocessing as mp
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TypeVar

from plant_sim.device import Device as PlantDevice
from plant_sim.plant import Plant
from plant_sim.rigs import RIGS
from plc_runtime.engine.runtime import State
from plc_runtime.io.setup import CompiledProgram, lockstep
from plc_runtime.loader import UnknownVariable, load_sources, read_sources
from plc_runtime.project import Project, TaskSettings

PUSH_AT_S = 1.0  # when a swept rod push happens
SETTLED_RAD = math.radians(1.0)  # |theta| within this is settled
FINAL_S = 1.0  # balanced: the PLC in RUN and |theta| settled over the run's last second
MAX_RUNS = 100_000
PLANT_KEYS = {"theta0_deg": ("initial", "theta0_deg")}
HEADER = ["balanced", "settling_s", "peak_abs_x_m", "peak_abs_u_v", "state"]
J = TypeVar("J")
R = TypeVar("R")


class SweepError(ValueError):
    """A --sweep that cannot run; the message is one sentence naming the flag and the value."""


@dataclass(frozen=True)
class Axis:
    name: str
    values: tuple[float, ...]


def parse_axis(text: str) -> Axis:
    """NAME=START:STOP:STEP -> the values, STOP included when the steps reach it."""
    name, eq, spec = text.partition("=")
    parts = spec.split(":")
    if not eq or not name.strip() or len(parts) != 3:
        raise SweepError(f"--sweep {text}: expected NAME=START:STOP:STEP, e.g. theta0_deg=-10:10:1")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise SweepError(f"--sweep {text}: START, STOP and STEP must be numbers") from None
    if not all(math.isfinite(v) for v in (start, stop, step)) or step <= 0 or stop < start:
        raise SweepError(f"--sweep {text}: needs STEP > 0 and STOP >= START")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > MAX_RUNS:
        raise SweepError(f"--sweep {text}: {count} values, more than {MAX_RUNS}")
    return Axis(name.strip(), tuple(round(start + i * step, 12) for i in range(count)))


@dataclass(frozen=True)
class SweepJob:
    project: Project
    duration_s: float
    values: tuple[tuple[str, float], ...]
    tasks: tuple[str, ...]  # the program's task names (what interval_ms sets)


_COMPILED: dict[Path, CompiledProgram] = {}  # per process: the program compiled once


def compiled(project: Project) -> CompiledProgram:
    if project.path not in _COMPILED:
        sources = read_sources(project.programs)
        _COMPILED[project.path] = CompiledProgram(sources, load_sources(sources))
    return _COMPILED[project.path]


def check(project: Project, axes: list[Axis]) -> tuple[str, ...]:
    """Every swept name known before anything runs (SweepError naming it otherwise); the task names."""
    bench = lockstep(project, compiled=compiled(project))
    tasks = tuple(t.name for t in bench.runtime.loaded.tasks)
    for axis in axes:
        if axis.name in PLANT_KEYS or axis.name in ("push_rod", "interval_ms"):
            if axis.name == "interval_ms" and min(axis.values) <= 0:
                raise SweepError("--sweep interval_ms: intervals must be greater than 0")
            continue
        try:
            bench.runtime.check_write(axis.name, axis.values[0])
        except (UnknownVariable, ValueError) as exc:
            raise SweepError(
                f"--sweep {axis.name}: not theta0_deg, push_rod, interval_ms or a writable variable ({exc})"
            ) from None
    bench.runtime.close()
    return tasks


def run_one(job: SweepJob) -> list[object]:
    """One lockstep run: the summary row (the swept values, then HEADER)."""
    values = dict(job.values)
    project = job.project
    overrides: dict[str, dict[str, float]] = {}
    for name, (section, key) in PLANT_KEYS.items():
        if name in values:
            overrides.setdefault(section, {})[key] = values[name]
    if "interval_ms" in values:
        interval_us = round(values["interval_ms"] * 1000)
        project = dataclasses.replace(project, tasks={
            n: TaskSettings(interval_us, round(interval_us * project.watchdog_factor)) for n in job.tasks
        })  # fmt: skip
    bench = lockstep(project, overrides, compiled(project))
    device = bench.plant
    assert isinstance(device, PlantDevice) and isinstance(device.plant, Plant)  # run_sweep checked the rig
    runtime, plant = bench.runtime, device.plant
    for name, value in values.items():
        if name not in PLANT_KEYS and name not in ("push_rod", "interval_ms"):
            runtime.write(name, value)
    peak_x = peak_u = 0.0
    last_out = 0.0  # the last time |theta| was out of the settled band
    t0 = runtime.status()["time_us"]

    def record(time_us: int) -> None:
        nonlocal peak_x, peak_u, last_out
        peak_x, peak_u = max(peak_x, abs(plant.x)), max(peak_u, abs(plant.volts))
        if abs(plant.theta) > SETTLED_RAD:
            last_out = (time_us - t0) / 1e6

    runtime.start()
    try:
        if "push_rod" in values and job.duration_s > PUSH_AT_S:
            runtime.run_for(PUSH_AT_S, on_scan=record)
            device.push_rod(values["push_rod"])
            runtime.run_for(job.duration_s - PUSH_AT_S, on_scan=record)
        else:
            runtime.run_for(job.duration_s, on_scan=record)
        state = runtime.state
    finally:
        runtime.close()
    balanced = state is State.RUN and last_out <= job.duration_s - FINAL_S
    settling = f"{last_out:.3f}" if balanced else ""
    return [*values.values(), int(balanced), settling, f"{peak_x:.4f}", f"{peak_u:.3f}", state.value]


def run_pool(work: Callable[[J], R], items: list[J], jobs: int) -> list[R]:
    """`work` on every item, `jobs` processes at a time, the results in the items' order (a sweep's
    runs, `plclab grade`'s submissions). Fork on Linux: what the parent compiled is there already."""
    if jobs == 1 or len(items) < 2:
        return [work(item) for item in items]
    context = mp.get_context("fork" if sys.platform == "linux" else "spawn")
    with ProcessPoolExecutor(min(jobs, len(items)), mp_context=context) as pool:
        return list(pool.map(work, items, chunksize=max(1, len(items) // (jobs * 8))))


def run_sweep(project: Project, duration_s: float, specs: list[str], jobs: int, out: IO[str],
              plot: Path | None) -> int:  # fmt: skip
    """Every combination of the swept values, `jobs` processes at a time; rows in grid order."""
    rig = RIGS.get(project.sim.rig)
    if rig is None or rig.family != "cart_pendulum":
        raise SweepError(
            f"{project.path}: --sweep runs the cart-pendulum rigs (silva2013, quanser_ip02), "
            f"not {project.sim.rig}"
        )
    axes = [parse_axis(s) for s in specs]
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise SweepError(f"--sweep: a name is swept twice ({', '.join(names)})")
    if plot is not None and len(axes) > 2:
        raise SweepError("--plot draws one or two swept names, not more")
    if jobs < 1:
        raise SweepError(f"--jobs: needs 1 or more processes, not {jobs}")
    tasks = check(project, axes)
    grid = [SweepJob(project, duration_s, tuple(zip(names, combo, strict=True)), tasks)
            for combo in itertools.product(*(a.values for a in axes))]  # fmt: skip
    if len(grid) > MAX_RUNS:
        raise SweepError(f"--sweep: {len(grid)} runs, more than {MAX_RUNS}")
    rows = run_pool(run_one, grid, jobs)
    writer = csv.writer(out)
    writer.writerow([*names, *HEADER])
    writer.writerows(rows)
    if plot is not None:
        draw(axes, rows, plot)
    return 0


def draw(axes: list[Axis], rows: list[list[object]], path: Path) -> None:
    """The stability region: balanced runs by their settling time, the others marked apart."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SweepError("--plot needs matplotlib: pip install 'plclab[design]'") from None
    n = len(axes)
    settle = [float(str(r[n + 1])) if r[n] else math.nan for r in rows]
    fig, ax = plt.subplots(figsize=(7, 5))
    if n == 1:
        xs = [float(str(r[0])) for r in rows]
        ax.plot(xs, settle, "o-", label="settling time (balanced runs)")
        ax.plot([x for x, r in zip(xs, rows, strict=True) if not r[1]],
                [0.0] * sum(1 for r in rows if not r[1]), "rx", label="not balanced")  # fmt: skip
        ax.set_xlabel(axes[0].name)
        ax.set_ylabel("settling time (s)")
        ax.legend()
    else:
        import numpy as np

        grid = np.array(settle).reshape(len(axes[0].values), len(axes[1].values))
        mesh = ax.pcolormesh(axes[1].values, axes[0].values, grid, shading="nearest")
        fig.colorbar(mesh, ax=ax, label="settling time (s); blank: not balanced")
        ax.set_xlabel(axes[1].name)
        ax.set_ylabel(axes[0].name)
    ax.set_title("stability region")
    try:
        fig.savefig(path)
    except OSError as exc:
        raise SweepError(f"--plot: cannot write {path}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
