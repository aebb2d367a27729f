"""What the engine calls around a scan, and what it hands to the callee.

The engine never imports a server or a concrete driver: both are given to `Runtime` and called
through these protocols. A `Publisher` (the Modbus tag server) is called from the scan thread once
per scan of the I/O task, so it must be quick and must not block:

    writes = publisher.drain_writes()   # before the programs run; each applied like Runtime.write
    ... inputs, programs, outputs ...
    publisher.publish(view)             # after the outputs are written

A `Driver` (plc_runtime.io) moves the process image to and from one field device.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

STATUS = "STATUS"  # VarEntry.section of the runtime's read-only status tags (_PLC.*, _TASK.*, _DEV.*)

if TYPE_CHECKING:
    from plc_runtime.engine.image import ProcessImage
    from plc_runtime.loader import VarEntry


class RuntimeView(Protocol):
    """The runtime as a publisher sees it during `publish`: plain values, no locks to take."""

    @property
    def generation(self) -> int:
        """Changes whenever a deploy replaces the program: getters taken before must be taken again."""

    @property
    def state(self) -> str:
        """ "STOP", "RUN" or "FAULT"."""

    @property
    def time_us(self) -> int:
        """The clock of the scan just finished (µs since the runtime started)."""

    def getter(self, path: str) -> Callable[[], bool | int | float | str]:
        """A zero-argument function reading one elementary variable or status tag, resolved once.

        Values are as stored: BOOL bool, integers int (TIME in µs, enumerations by their integer),
        REAL/LREAL float, STRING str. Raises UnknownVariable for a name that is not elementary.
        """

    def variables(self) -> list[VarEntry]:
        """Every variable, then the status tags (`_TASK.*`, `_DEV.*`, `_PLC.*`, section "STATUS")."""

    @property
    def program(self) -> str | None:
        """The PROGRAM's name when its variables' paths do not start with it; None for a configuration."""

    def stats(self) -> dict[str, dict[str, float]]:
        """Per task: exec_us_* and lateness_us_* (min, mean, p99, max), cycles, overruns."""

    def devices(self) -> dict[str, dict[str, object]]:
        """Per device: ok (bool), state, errors, reconnects, last_error."""


@runtime_checkable
class Publisher(Protocol):
    """Something that mirrors the runtime (the tag server); called from the scan thread."""

    def drain_writes(self) -> list[tuple[str, object]]:
        """Variable writes received since the last call, oldest first (path, value)."""

    def publish(self, view: RuntimeView) -> None:
        """Copy what is needed out of the runtime after the scan's outputs are written."""


@runtime_checkable
class Driver(Protocol):
    """One field device: fills the %I areas it maps before a scan, takes the %Q areas after it.

    `read_inputs` must never leave stale values looking good: while the device is unreachable it
    writes the mapped inputs' safe values (0) and `status()["ok"]` is False.
    """

    name: str

    def start(self) -> None:
        """Begin talking to the device (connect in the background; never raise for comm loss)."""

    def stop(self) -> None:
        """Write the outputs handed over last (the safe ones on stop), then disconnect."""

    def read_inputs(self, image: ProcessImage) -> None: ...

    def write_outputs(self, image: ProcessImage) -> None:
        """Hand over the outputs; a driver may send them now or from its own I/O thread."""

    def flush(self, timeout_s: float) -> bool:
        """Wait until the outputs handed over last reached the device (or the device is down)."""

    def status(self) -> dict[str, object]:
        """ok (bool), state (text), errors, reconnects, last_error (text or ""); called at every
        I/O scan, so a driver may return the same dict (never changed) while nothing changed."""

    def supervise(self, safe: ProcessImage, budget_s: float) -> None:
        """Guard the device against a stalled scan, from outside the runtime's process where it can:
        when no outputs are handed over for `budget_s`, write the %Q values of `safe` to the device
        (as an I/O module does on loss of its master). Given again after every deploy."""

    def stalled(self) -> bool:
        """True, once, after the guard found the scan stalled; it holds the safe outputs until then."""
