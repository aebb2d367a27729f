"""The in-memory driver: a plant_sim I/O module in the same process, for lockstep.

Same mapping, same register image and refusals as over Modbus TCP, exchanged synchronously in
the scan, so a lockstep run is deterministic.
"""

from __future__ import annotations

from collections.abc import Callable

from plant_sim.iomodule import RegisterError, RegisterIO
from plant_sim.panel import PanelIOModule
from plc_runtime.engine.image import ProcessImage
from plc_runtime.io.blocks import blocks
from plc_runtime.modbus_tables import Table
from plc_runtime.project import FieldDevice


class MemoryDriver:
    def __init__(self, device: FieldDevice, io: RegisterIO | PanelIOModule, image: ProcessImage) -> None:
        self.name = device.name
        self.io = io
        ins, outs = blocks(device, image)
        read: dict[Table, Callable[[int, int], list[bool] | list[int]]] = {
            Table.COIL: io.read_coils,
            Table.DISCRETE_INPUT: io.read_discrete_inputs,
            Table.INPUT_REGISTER: io.read_input_registers,
            Table.HOLDING_REGISTER: io.read_holding_registers,
        }
        write = {Table.COIL: io.write_coils, Table.HOLDING_REGISTER: io.write_holding_registers}
        self._ins = [(block, read[block.table]) for block in ins]  # resolved once, not every scan
        self._outs = [(block, write[block.table]) for block in outs]
        self.errors = 0
        self.last_error = ""
        self._status = self._make_status()

    def start(self) -> None:
        pass

    def stop(self) -> None:
        pass

    def flush(self, timeout_s: float) -> bool:
        return True

    def supervise(self, safe: ProcessImage, budget_s: float) -> None:
        """Nothing to guard: the rig only moves when the lockstep scan advances it."""

    def stalled(self) -> bool:
        return False

    def read_inputs(self, image: ProcessImage) -> None:
        for block, read in self._ins:
            try:
                block.to_image(read(block.address, block.count))
            except RegisterError as exc:
                self._refused(exc)
                block.clear()

    def write_outputs(self, image: ProcessImage) -> None:
        for block, write in self._outs:
            try:
                write(block.address, block.from_image())
            except RegisterError as exc:
                self._refused(exc)

    def _refused(self, exc: RegisterError) -> None:
        self.errors += 1
        self.last_error = f"exception {exc.code}: {exc}"
        self._status = self._make_status()

    def status(self) -> dict[str, object]:
        """The same dict until a request is refused: the runtime checks it after every I/O scan."""
        return self._status

    def _make_status(self) -> dict[str, object]:
        return {
            "ok": True,
            "state": "in memory",
            "errors": self.errors,
            "reconnects": 0,
            "last_error": self.last_error,
        }
