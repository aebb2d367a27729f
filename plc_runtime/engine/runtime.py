"""The scan-cycle runtime: tasks on absolute deadlines, STOP/RUN/FAULT, forcing, retain, online change.

One scan of a task: (I/O task only) drivers fill %I → copy %I/%M into the program → apply queued
writes and forces → run the task's programs (RUN only) → forces again → copy %Q/%M out →
(I/O task only) drivers take %Q, publishers publish. In STOP and FAULT the cycle keeps running
without the programs, so inputs stay fresh, queued writes apply and %Q holds its safe values.

The parts it is built from, each readable alone: plan.py (the project compiled and planned before
a runtime exists: `Runtime.from_project` = `Runtime(plan(project))`), scheduler.py (which task
scans next, for both clocks), access.py (variables by name: reads, checked writes, forces, status
tags), events.py (what subscribers receive), watchdog.py (the one scan timer), image.py (the
process image and the copies), retain.py (RETAIN snapshots and files), deploys.py, compiling.py.
Real time: every task of the program shares one scan thread, which sleeps until SPIN_S before the
scheduler's next deadline and spins the rest. Lockstep: no thread; `step`/`run_for` run the due
scans on a virtual clock and advance the world (the plant) to each scan's time first.

Other threads may call every public method. Reads are lock-free (a value read mid-scan may be
from before or after that scan's assignment); writes and forces are checked at once and queued
for the next scan; deploy, restart and stop take the scan lock, so they happen between scans.
"""

from __future__ import annotations

import gc
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from plc_runtime.engine import program as programs
from plc_runtime.engine import retain as retain_store
from plc_runtime.engine.access import StatusTags, Variables, status_tags
from plc_runtime.engine.compiling import CompileBusy, CompileWorker
from plc_runtime.engine.deploys import Deployed, DeployStore
from plc_runtime.engine.events import (
    DeployFinished,
    DeployReport,
    DeviceChanged,
    Fault,
    Faulted,
    Forced,
    Released,
    RetainProblems,
    RuntimeEvent,
    State,
    StateChanged,
)
from plc_runtime.engine.hooks import Driver, Publisher
from plc_runtime.engine.image import ProcessImage, codec, copy_in, copy_out
from plc_runtime.engine.plan import Plan, compile_here, instantiate, plan, unknown_run
from plc_runtime.engine.scheduler import ScheduledTask, Scheduler
from plc_runtime.engine.stats import StatsRecorder, TaskStats
from plc_runtime.engine.watchdog import ScanWatchdog
from plc_runtime.lang.diagnostics import CompileError, Diagnostic
from plc_runtime.lang.model import Location
from plc_runtime.lang.rtlib import PlcFault
from plc_runtime.loader import UnknownVariable, VarEntry
from plc_runtime.project import Project
from plc_runtime.statedir import StateDirError

__all__ = ["DeployReport", "Fault", "PublishView", "Runtime", "RuntimeStateError", "State"]

# Sleep until SPIN_S before a deadline, then spin: Linux sleeps overshoot by 0.1-0.5 ms.
SPIN_S = 0.0003
# The GIL hand-over period (Python's default is 5 ms) bounds how long another thread delays a scan
# (benchmarks/bench_scan.py under load: p99 lateness 0.2-0.9 ms at 50 µs, 0.4-1.9 ms at 200 µs).
SWITCH_INTERVAL_S = 0.00005
# Nice value of the runtime's other threads: not preempted by other processes while holding the GIL.
SERVER_NICE = -10
FLUSH_S = 0.5  # how long stop/fault waits for the safe outputs to reach the devices


class RuntimeStateError(RuntimeError):
    """An action the current state does not allow (e.g. start() in FAULT)."""


LOCKSTEP_MIN_WATCHDOG_S = 0.5  # wall-clock floor of a lockstep scan's watchdog budget
# Floor of the stalled-scan budget: a shared 2-core VM stalled the scan thread of a healthy runtime
# for 134 and 214 ms (disk writeback after a package install, other builds beside it); a budget
# below that would FAULT a PLC that is not stalled.
STALL_FLOOR_US = 500_000


class Runtime:
    """A planned program running against its drivers, in real time or in lockstep.

    Build one with `Runtime.from_project(project, ...)`, or `Runtime(plan(project, deploys), ...)`
    to look at the plan first. Drivers, added with `add_driver` before `start`, move the process
    image to the field devices (plc_runtime.io.setup builds them from the project); `advance(dt_s)`,
    lockstep only, moves the simulated world forward before each scan.
    """

    def __init__(
        self, plan: Plan, *, lockstep: bool = False, advance: Callable[[float], None] | None = None
    ) -> None:
        self.project = plan.project
        self.lockstep = lockstep
        self._drivers: list[Driver] = []
        self._advance = advance
        self._publishers: list[Publisher] = []
        self._publisher_status: StatusTags = {}
        self._subscribers: list[Callable[[RuntimeEvent], None]] = []
        self.image = plan.image
        self.clock = plan.clock
        self._lock = threading.RLock()  # held by the scan thread during a scan
        self.state = State.STOP
        self.fault: Fault | None = None
        self.generation = plan.generation
        self._notes: list[str] = list(plan.notes)  # the runtime's own warnings; the program's are in _loaded
        self._deploy_lock = threading.Lock()  # one deploy at a time (the API and the file watcher)
        # Real time: compiles once the scan runs happen in worker processes (engine/compiling.py).
        self._compiler = None if lockstep else CompileWorker()
        self._device_status: dict[str, dict[str, Any]] = {}  # as of the last I/O scan
        self.scheduling = "lockstep" if lockstep else "normal"
        self._opened = False
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0_ns = time.perf_counter_ns()
        self._last_io_us = -1  # scan-clock time of the last I/O scan (real time; -1: none yet)
        self._stall_budget = (0, 0)  # (budget, watchdog) µs, set by _supervise with the tasks
        self._world_us = 0
        self._now_us = 0
        self._deploys = plan.deploys
        self.booted: Deployed | None = plan.booted  # the deploy booted; None: the program files
        self._kept_retain = plan.kept_retain  # the last deploy's RETAIN values
        self._sources, self._loaded = plan.sources, plan.loaded
        self._scheduler = Scheduler(first_at_once=lockstep)
        self._watchdog: ScanWatchdog | None = None  # threads start in open()
        self._retain_writer: retain_store.RetainWriter | None = None
        self._install_tasks(self._loaded)
        self._access = Variables(self.image, self._emit, self._note)
        self._access.install(self._loaded, self._build_status_tags())
        self._last_retain = 0.0
        self._view = PublishView(self)

    @classmethod
    def from_project(
        cls,
        project: Project,
        *,
        lockstep: bool = False,
        advance: Callable[[float], None] | None = None,
        deploys: DeployStore | None = None,
    ) -> Runtime:
        """The project's program planned (plan.py) and a runtime built from it. With `deploys`,
        every accepted deploy is kept there and the runtime boots the last one while the program
        files on disk are as it found them. Raises CompileError when the program does not compile
        or `run` names nothing in it."""
        return cls(plan(project, deploys), lockstep=lockstep, advance=advance)

    @property
    def _tasks(self) -> list[ScheduledTask]:
        return self._scheduler.tasks

    @property
    def _io_task(self) -> ScheduledTask:
        assert self._scheduler.io_task is not None  # installed in __init__
        return self._scheduler.io_task

    # ---- lifecycle -------------------------------------------------------------------------------

    def start(self) -> None:
        """STOP → RUN (first call: connect the drivers, restore RETAIN, start the scan thread)."""
        with self._lock:
            if self.state is State.FAULT:
                raise RuntimeStateError(f"the PLC is in FAULT ({self.fault}); restart() to leave it")
            self.open()
            if self.state is State.STOP:
                self._set_state(State.RUN)

    def stop(self) -> None:
        """RUN → STOP: outputs to their safe values at once, RETAIN saved."""
        with self._lock:
            if self.state is State.RUN:
                self._set_state(State.STOP)
                self._safe_outputs()
                self._save_retain()
        self._flush()

    def restart(self) -> None:
        """Leave STOP or FAULT: fresh variables (RETAIN ones keep their values), statistics reset, RUN."""
        with self._lock:
            retained = self._retain_snapshot().values
            self._swap(instantiate(self.project, self._loaded.app, self.clock, self.image))
            refused = retain_store.restore(self._loaded.instance, {k: v for k, (_, v) in retained.items()})
            for note in refused:
                self._note(note)
            self.fault = None
            for task in self._tasks:
                task.stats.reset()
            self.open()
            self._set_state(State.RUN)

    def close(self) -> None:
        """Stop for good: safe outputs written, RETAIN saved, threads and connections closed."""
        with self._lock:
            if self.state is State.RUN:
                self._set_state(State.STOP)
            self._safe_outputs()
        self._closing.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        self._flush()
        for driver in self._drivers:
            driver.stop()
        if self._watchdog is not None:
            self._watchdog.close()
        if self._retain_writer is not None:
            self._retain_writer.close(self._retain_snapshot())
        if self._compiler is not None:
            self._compiler.close()

    def open(self) -> None:
        """Connect the drivers, restore RETAIN and start the scan thread, in STOP (start() does it too)."""
        if self._opened:
            return
        self._opened = True
        if not self.lockstep:
            self._realtime_process()  # first: the threads started below inherit its priority
        priority = (
            0 if self.lockstep or not self.project.realtime_priority else self.project.realtime_priority + 1
        )
        self._watchdog = ScanWatchdog(self._watchdog_poll_s(), min(priority, 99))
        if self.project.retain.file is not None:
            self._retain_writer = retain_store.RetainWriter(self.project.retain.file)
        self._restore_file()
        for driver in self._drivers:
            driver.start()
            self._device_status[driver.name] = driver.status()
        self._supervise()
        if not self.lockstep:
            self._thread = threading.Thread(target=self._loop, name="plc-scan", daemon=True)
            self._thread.start()

    # ---- status ------------------------------------------------------------------------------------

    def status(self) -> dict[str, Any]:
        return {
            "state": self.state.value,
            "fault": None if self.fault is None else self.fault.as_json(),
            "mode": "lockstep" if self.lockstep else "realtime",
            "scheduling": self.scheduling,
            "program": self._loaded.instance.name,
            "booted": self.boot_status(),
            "time_us": self._now_us,
            "generation": self.generation,
            "tasks": {
                t.plan.name: {
                    "interval_us": t.plan.interval_us,
                    "watchdog_us": t.plan.watchdog_us,
                    "priority": t.plan.priority,
                }
                for t in self._tasks
            },  # fmt: skip
            "io_task": self._io_task.plan.name,
            "devices": self.devices(),
            "forced": len(self._access.forces),
            "warnings": self.warnings,
        }

    def boot_status(self) -> dict[str, Any]:
        """Which program the runtime booted: the last deploy (its time and generation) or the files."""
        deployed = self.booted
        return {
            "source": "files" if deployed is None else "deploy",
            "time": None if deployed is None else deployed.time,
            "generation": None if deployed is None else deployed.generation,
            "message": "the program files" if deployed is None else str(deployed),
        }

    def stats(self) -> dict[str, TaskStats]:
        return {t.plan.name: t.stats.snapshot() for t in self._tasks}

    def recorders(self) -> dict[str, StatsRecorder]:
        """The live statistics recorders by task (samples for benchmarks: `recent(n)`)."""
        return {t.plan.name: t.stats for t in self._tasks}

    def devices(self) -> dict[str, dict[str, Any]]:
        return {d.name: dict(d.status()) for d in self._drivers}  # copies: the scan keeps its own

    def subscribe(self, callback: Callable[[RuntimeEvent], None]) -> Callable[[], None]:
        """Call `callback(event)` on state changes, faults, deploys, device status, retain problems,
        forces and refused writes (the dataclasses of engine/events.py).

        Called from the thread where the event happens (often the scan thread): return quickly,
        e.g. hand the event to an event loop with call_soon_threadsafe."""
        self._subscribers.append(callback)
        return lambda: self._subscribers.remove(callback) if callback in self._subscribers else None

    @property
    def warnings(self) -> list[str]:
        """The program's (tasks that do not run, ...) and the runtime's (scheduling, retain, ...)."""
        return [*self._loaded.warnings, *self._notes]

    def add_driver(self, driver: Driver) -> None:
        """A field device's driver; its status tags appear as _DEV.<NAME>.OK/ERRORS/RECONNECTS."""
        with self._lock:
            self._drivers.append(driver)
            self._access.install(self._loaded, self._build_status_tags())
            if self._opened:
                driver.start()
                self._supervise()

    def attach(self, publisher: Publisher, status: StatusTags | None = None) -> None:
        """Call the publisher once per scan of the I/O task (see plc_runtime.engine.hooks); `status`:
        read-only status tags it keeps itself (the tag server's `_TAGS.*`), listed and read after
        the runtime's own."""
        with self._lock:
            self._publishers.append(publisher)
            if status:
                self._publisher_status.update(status)
                self._access.install(self._loaded, self._build_status_tags())

    @property
    def view(self) -> PublishView:
        return self._view

    @property
    def loaded(self) -> programs.Loaded:
        """The running program: its compiled application and instance, replaced whole by a deploy
        (for views that read the program objects themselves, such as the live ladder view)."""
        return self._loaded

    # ---- programs and online change ------------------------------------------------------------------

    def sources(self) -> dict[str, str]:
        return dict(self._sources)

    def validate(self, sources: Mapping[str, str], *, wait: bool = True) -> list[Diagnostic]:
        """Compile errors and warnings of the sources (files not given keep their running text);
        empty when clean, no error among them when they would deploy.

        `wait=False`: CompileBusy instead of waiting while another compile runs (real time)."""
        merged = {**self._sources, **sources}
        try:
            if self._compiling_apart:
                assert self._compiler is not None
                try:
                    return self._compiler.check(merged, self.project.run, self.project.strict, wait)
                except UnknownVariable as exc:
                    raise unknown_run(self.project, exc, merged) from None
            return list(self._load(merged).app.warnings)
        except CompileError as err:
            return err.diagnostics

    def deploy(self, sources: Mapping[str, str], *, wait: bool = True) -> DeployReport:
        """Compile, then swap between two scans keeping every variable whose name and type still match.

        Files not given keep their running text. On errors nothing changes and the report lists them.
        `wait=False`: CompileBusy instead of waiting while another compile or deploy runs.
        """
        if not self._deploy_lock.acquire(blocking=wait):
            raise CompileBusy("a deploy is running; try again when it has finished")
        try:
            disk = self._deploys.disk(self._sources) if self._deploys is not None else {}  # started from
            merged = {**self._sources, **sources}
            try:
                loaded = self._load(merged, wait)
            except CompileError as err:
                report = DeployReport(False, err.diagnostics, generation=self.generation)
            else:
                with self._lock:
                    kept, reset = programs.transfer(self._loaded.instance, loaded.instance)
                    self._swap(loaded)
                    self._sources = merged
                    snapshot = self._retain_snapshot()  # the values at the swap
                    deployed = Deployed(snapshot.time, self.generation, merged, disk, snapshot)
                not_kept = self._keep(deployed)
                warnings = [*loaded.warnings, *not_kept]
                report = DeployReport(
                    True, list(loaded.app.warnings), kept, reset, warnings, deployed.generation
                )
        finally:
            self._deploy_lock.release()
        self._emit(DeployFinished(report))
        return report

    def _keep(self, deployed: Deployed) -> list[str]:
        """Persist an accepted deploy (outside the scan lock: the disk never delays a scan); the
        warning when it cannot be kept. The running program is the deployed one either way."""
        if self._deploys is None:
            return []
        try:
            self._deploys.save(deployed)
        except StateDirError as exc:
            return [
                f"the deploy runs but is not kept for a restart ({exc}); "
                "a restart boots the previous deploy or the program files"
            ]
        return []

    @property
    def _compiling_apart(self) -> bool:
        """Compile in a worker process: real time, once the scan thread may be running."""
        return self._compiler is not None and self._opened

    def _load(self, sources: Mapping[str, str], wait: bool = True) -> programs.Loaded:
        """Compile (in the worker once the scan may be running) and instantiate."""
        if not self._compiling_apart:
            return compile_here(self.project, sources, self.clock, self.image)
        assert self._compiler is not None
        try:
            app = self._compiler.build(sources, self.project.run, self.project.strict, wait)
            return instantiate(self.project, app, self.clock, self.image)
        except UnknownVariable as exc:
            raise unknown_run(self.project, exc, sources) from None

    def _swap(self, loaded: programs.Loaded) -> None:
        """Make `loaded` the running program (caller holds the scan lock)."""
        self._loaded = loaded
        self._install_tasks(loaded)
        self._access.install(loaded, self._build_status_tags())
        self.generation += 1
        if self._opened:
            self._supervise()

    def _install_tasks(self, loaded: programs.Loaded) -> None:
        note = self._scheduler.install(loaded.tasks, loaded.bindings, self.project.io_task)
        if note is not None:
            self._note(note)
        if self._watchdog is not None:
            self._watchdog.poll_s = self._watchdog_poll_s()

    # ---- variables (engine/access.py) -------------------------------------------------------------

    def variables(self) -> list[VarEntry]:
        """Every program variable, then the read-only status tags (section "STATUS")."""
        return self._access.variables()

    @property
    def program(self) -> str | None:
        """The running PROGRAM's name when its variables' paths do not start with it (a project of
        one program); None for a CONFIGURATION, whose paths start with the program instances' names."""
        instance = self._loaded.instance
        return instance.name if instance.relative else None

    def read(self, path: str) -> Any:
        """A variable, a status tag (`_TASK.MAIN.CYCLES`) or a direct address (`%QW0`), as plain Python."""
        return self._access.read(path)

    def read_all(self) -> dict[str, Any]:
        return self._access.read_all()

    def write(self, path: str, value: Any) -> None:
        """Check now (UnknownVariable / ValueError), apply at the start of the next scan."""
        self._access.writes.append(self._access.checked(path, value))

    def check_write(self, path: str, value: Any) -> None:
        """Raise what write() would (UnknownVariable / ValueError) without writing: a script checked first."""
        self._access.checked(path, value)

    def force(self, path: str, value: Any) -> None:
        """Hold a variable at `value` (before and after the programs run) until released."""
        path, value = self._access.force_target(path, value)
        with self._lock:
            self._access.hold(path, value)
        self._emit(Forced(path, value))

    def release(self, path: str) -> None:
        key = self._access.forced_key(path)
        with self._lock:
            self._access.drop(key)
        self._emit(Released(key))

    def forced(self) -> dict[str, Any]:
        return dict(self._access.forces)

    def getter(self, path: str) -> Callable[[], Any]:
        """A fast reader of one elementary variable or status tag (see hooks.RuntimeView.getter)."""
        return self._access.getter(path)

    # ---- the scan ----------------------------------------------------------------------------------------

    def _cycle(self, task: ScheduledTask, time_us: int) -> None:
        """One scan of `task` at scan-clock time `time_us` (caller holds the scan lock)."""
        io = task is self._io_task
        self._now_us = time_us
        self.clock.now_us = time_us
        if io:
            self._inputs(task, time_us)
        copy_in(task.ins)
        access = self._access
        if access.writes or (io and self._publishers):
            access.apply_writes(self._publishers if io else (), self.state is State.RUN)
        if self.state is State.RUN:
            forces = access.force_plan
            for set_, value in forces:
                set_(value)
            self._run_programs(task, time_us)
            if self.state is State.RUN:
                for set_, value in forces:
                    set_(value)
                copy_out(task.outs)
        if io:
            self._outputs()

    def _inputs(self, task: ScheduledTask, time_us: int) -> None:
        """The I/O task's scan begins: the devices' inputs into %I, then the stalled-scan check."""
        for driver in self._drivers:
            driver.read_inputs(self.image)
        if not self.lockstep:
            self._check_stall(task, time_us)

    def _outputs(self) -> None:
        """The I/O task's scan ends: %Q to the devices, their status, the publishers, RETAIN when due."""
        for driver in self._drivers:
            driver.write_outputs(self.image)
        self._check_devices()
        for publisher in self._publishers:
            publisher.publish(self.view)
        if self._retain_writer is not None and self.state is State.RUN:
            now = time.monotonic()
            if now - self._last_retain >= self.project.retain.period_s:
                self._last_retain = now
                self._save_retain()

    def _watchdog_poll_s(self) -> float:
        return ScanWatchdog.poll_for(self._scheduler.shortest_watchdog_us() / 1e6)

    def _run_programs(self, task: ScheduledTask, time_us: int) -> None:
        instance = self._loaded.instance
        watchdog = self._watchdog
        assert watchdog is not None  # open() ran
        budget_s = task.plan.watchdog_us / 1e6
        if self.lockstep:  # no deadline to keep: only a runaway loop, not a loaded machine, may fault
            budget_s = max(budget_s, LOCKSTEP_MIN_WATCHDOG_S)
        watchdog.begin(budget_s, instance.watchdog)
        try:
            instance.scan(time_us, task=task.plan.programs)
        except PlcFault as fault:
            watchdog.end()
            self._enter_fault(fault.pou, fault.line, fault.cause, task, time_us)
            return
        if watchdog.end():
            cause = f"watchdog: the scan took longer than its {budget_s * 1000:g} ms budget"
            self._enter_fault(instance.name, 0, cause, task, time_us)

    def _enter_fault(self, pou: str, line: int, cause: str, task: ScheduledTask, time_us: int) -> None:
        self.fault = Fault(pou, line, cause, task.plan.name, time.time(), time_us)
        self._set_state(State.FAULT)
        self._safe_outputs()
        self._emit(Faulted(self.fault))

    def _safe_outputs(self) -> None:
        """Every %Q to its safe value, handed to the devices at once."""
        self._fill_safe(self.image)
        for driver in self._drivers:
            driver.write_outputs(self.image)

    def _fill_safe(self, image: ProcessImage) -> None:
        """Every %Q of `image` to 0 or to the project's [safe_outputs] value (in the bound variable's
        encoding): what stop, fault and the devices' stall guard write."""
        image.clear("Q")
        for text, value in self.project.safe_outputs.items():
            loc = Location.parse(text)
            binding = self._loaded.bindings.by_address.get(text)
            encode = (
                binding.encode
                if binding
                else codec("LREAL" if isinstance(value, float) else "LINT", loc.size)[1]
            )
            image.set(loc, encode(value))

    # ---- scan-gap supervision -------------------------------------------------------------------------

    def _stall_budget_us(self) -> tuple[int, int]:
        """(budget, watchdog): the I/O task's scans start one interval apart, and a scan may run up
        to its watchdog, so a gap longer than the interval plus the longest watchdog, and at least
        STALL_FLOOR_US, is a stall."""
        watchdog = self._scheduler.longest_watchdog_us()
        return max(self._io_task.plan.interval_us + watchdog, STALL_FLOOR_US), watchdog

    def _supervise(self) -> None:
        """Give every device the safe outputs and the stall budget (after open and each deploy)."""
        if self.lockstep:
            return
        safe = ProcessImage()
        self._fill_safe(safe)
        self._stall_budget = self._stall_budget_us()  # read by every I/O scan's _check_stall
        for driver in self._drivers:
            driver.supervise(safe, self._stall_budget[0] / 1e6)

    def _check_stall(self, task: ScheduledTask, time_us: int) -> None:
        """At the start of an I/O scan: FAULT if this scan came too long after the last one (the
        scan thread was stalled: the GIL held by another thread, the process stopped), or a device's
        exchange found no outputs coming and has written the safe ones itself."""
        guarded = [d.name for d in self._drivers if d.stalled()]
        gap_us = time_us - self._last_io_us if self._last_io_us >= 0 else 0
        self._last_io_us = time_us
        budget_us, watchdog_us = self._stall_budget
        if (guarded or gap_us > budget_us) and self.state is State.RUN:
            cause = (
                f"no scan for {gap_us / 1000:.0f} ms (watchdog {watchdog_us / 1000:g} ms): "
                "the scan thread was stalled"
            )
            if guarded:
                cause += f"; device {', '.join(guarded)} wrote its safe outputs"
            self._enter_fault(self._loaded.instance.name, 0, cause, task, time_us)

    def _flush(self) -> None:
        for driver in self._drivers:
            driver.flush(FLUSH_S)

    def _check_devices(self) -> None:
        for driver in self._drivers:
            status = driver.status()
            before = self._device_status.get(driver.name)
            if status is before:  # a driver returns the same dict while nothing changed
                continue
            self._device_status[driver.name] = status
            if before is None or before["ok"] != status["ok"]:
                self._emit(DeviceChanged(driver.name, status))

    def _set_state(self, state: State) -> None:
        if state is not self.state:
            self.state = state
            self._emit(StateChanged(state))

    def _note(self, warning: str) -> None:
        if warning not in self._notes:
            self._notes.append(warning)

    def _emit(self, event: RuntimeEvent) -> None:
        for callback in list(self._subscribers):
            try:
                callback(event)
            except Exception as exc:  # noqa: BLE001 - a subscriber must not stop the scan
                self._note(f"event subscriber failed: {exc}")

    # ---- real time ----------------------------------------------------------------------------------------

    def _realtime_process(self) -> None:
        """Process-wide settings of real time, made once from the thread that opens the runtime.

        The scan thread needs the GIL as soon as it wakes. A shorter switch interval bounds how long
        a running thread keeps it; a higher priority (nice) for the threads created from here on
        (drivers, and the servers when they are started after `open`) keeps a thread that holds
        the GIL from being preempted by other processes; gc.freeze() takes the objects of start-up
        out of the collector's work, so a full collection in any thread is short."""
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        gc.freeze()
        if self.project.realtime_priority and hasattr(os, "setpriority"):
            try:
                os.setpriority(os.PRIO_PROCESS, 0, SERVER_NICE)
            except OSError as exc:
                self._note(f"runtime threads keep their nice value ({SERVER_NICE}: {exc.strerror})")

    def _raise_priority(self) -> None:
        """SCHED_FIFO for the scan thread, so a busy machine does not delay its wake-ups (Linux)."""
        priority = self.project.realtime_priority
        if not priority or not hasattr(os, "sched_setscheduler"):
            self.scheduling = "normal"
            return
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            self.scheduling = f"SCHED_FIFO {priority}"
        except OSError as exc:
            self.scheduling = "normal"
            self._note(f"scan thread keeps normal scheduling (SCHED_FIFO {priority}: {exc.strerror})")

    def _loop(self) -> None:
        self._raise_priority()
        spin_ns = int(SPIN_S * 1e9)
        closing, scheduler, t0 = self._closing, self._scheduler, self._t0_ns
        perf = time.perf_counter_ns
        while not closing.is_set():
            task, due_us = scheduler.next((perf() - t0) // 1000)
            deadline = t0 + due_us * 1000
            remaining = deadline - perf()
            if remaining > spin_ns and closing.wait((remaining - spin_ns) / 1e9):
                break
            while perf() < deadline:
                pass
            with self._lock:
                if task not in scheduler.tasks:  # replaced by a deploy while waiting
                    continue
                wake = perf()
                running = self.state is State.RUN
                self._cycle(task, (wake - t0) // 1000)
                end = perf()
            overran = scheduler.done(task, (end - t0) / 1000)
            if running:
                task.stats.record((end - wake) / 1000, (wake - deadline) / 1000)
                task.stats.overruns += overran
                task.stats.settle(end / 1e9)  # perf_counter's seconds: after the scan, not in it

    # ---- lockstep -----------------------------------------------------------------------------------------

    def step(self, dt_s: float | None = None) -> int:
        """Lockstep: advance the virtual clock by dt_s (None: to the next scan time, running its scans)."""
        if dt_s is None:
            return self._run_until(self._scheduler.next(self._now_us)[1], True, None)
        return self.run_for(dt_s)

    def run_for(self, seconds: float, on_scan: Callable[[int], None] | None = None) -> int:
        """Lockstep: run every scan due in the next `seconds` of virtual time; returns the scan count.

        `on_scan(time_us)` is called after each scan of the I/O task (e.g. to record a trajectory)."""
        return self._run_until(self._now_us + round(seconds * 1e6), False, on_scan)

    def _run_until(self, end_us: int, inclusive: bool, on_scan: Callable[[int], None] | None) -> int:
        if not self.lockstep:
            raise RuntimeStateError("step/run_for drive a lockstep runtime; this one runs in real time")
        self.open()
        scans = 0
        scheduler = self._scheduler
        while True:
            task, due_us = scheduler.next(self._now_us)
            if due_us > end_us or (due_us == end_us and not inclusive):
                break
            self._advance_world(due_us)
            with self._lock:
                running = self.state is State.RUN
                started = time.perf_counter_ns()
                self._cycle(task, due_us)
                if running:  # p99 is computed when a snapshot asks for it, not every 0.25 s here
                    task.stats.record((time.perf_counter_ns() - started) / 1000, 0.0)
            scheduler.done(task, due_us)  # no virtual time passes in a scan: never an overrun
            scans += 1
            if on_scan is not None and task is scheduler.io_task:
                on_scan(self._now_us)
        self._advance_world(end_us)
        self._now_us = end_us
        return scans

    def _advance_world(self, to_us: int) -> None:
        if to_us > self._world_us:
            if self._advance is not None:
                self._advance((to_us - self._world_us) / 1e6)
            self._world_us = to_us

    # ---- retain (engine/retain.py) ---------------------------------------------------------------------

    def _retain_snapshot(self) -> retain_store.Snapshot:
        return retain_store.snapshot_of(self._loaded.instance)

    def _save_retain(self) -> None:
        if self._retain_writer is None:
            return
        self._retain_writer.submit(self._retain_snapshot())
        if self._retain_writer.error:
            self._note(self._retain_writer.error)

    def _restore_file(self) -> None:
        """RETAIN values from the newer of the [retain] file and the last deploy's snapshot."""
        if self.project.retain.file is None:
            return
        instance = self._loaded.instance
        problems, refused = retain_store.restore_newest(instance, self.project.retain.file, self._kept_retain)
        for note in [*refused, *problems]:
            self._note(note)
        if problems:
            self._emit(RetainProblems(problems))

    # ---- status tags --------------------------------------------------------------------------------------

    def _device_field(self, name: str, key: str, kind: Callable[[Any], Any]) -> Any:
        """A field of a device's status as of the last I/O scan (one status() per device and scan)."""
        status = self._device_status.get(name)
        if status is None:
            status = self._device_status[name] = next(d for d in self._drivers if d.name == name).status()
        return kind(status[key])

    def _build_status_tags(self) -> StatusTags:
        devices = [d.name for d in self._drivers]
        tags = status_tags(lambda: self.state, self._tasks, devices, self._device_field)
        return {**tags, **self._publisher_status}


class PublishView:
    """The hooks.RuntimeView a publisher receives: the runtime's fast readers, stats as plain numbers."""

    def __init__(self, runtime: Runtime) -> None:
        self._rt = runtime

    @property
    def generation(self) -> int:
        return self._rt.generation

    @property
    def state(self) -> str:
        return self._rt.state.value

    @property
    def time_us(self) -> int:
        return self._rt._now_us

    def getter(self, path: str) -> Callable[[], Any]:
        return self._rt.getter(path)

    def variables(self) -> list[VarEntry]:
        return self._rt.variables()

    @property
    def program(self) -> str | None:
        return self._rt.program

    def stats(self) -> dict[str, dict[str, float]]:
        return {name: s.as_dict() for name, s in self._rt.stats().items()}

    def devices(self) -> dict[str, dict[str, Any]]:
        return self._rt.devices()
