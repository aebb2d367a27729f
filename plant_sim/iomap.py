"""The register map of a rig's I/O module: one description that the I/O module, the Modbus server,
docs/plant-io.md and `plclab plant --print-map` all use.

Addresses are zero-based Modbus addresses in the four tables. 32-bit values take two registers,
high word first (big-endian words), as the runtime's map reads them.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from plant_sim.config import RigConfig


class RegisterTable(Enum):
    """The four Modbus tables; value = (name in messages, short prefix, writable)."""

    COILS = ("coil", "C", True)
    DISCRETE_INPUTS = ("discrete input", "DI", False)
    INPUT_REGISTERS = ("input register", "IR", False)
    HOLDING_REGISTERS = ("holding register", "HR", True)

    @property
    def label(self) -> str:
        return self.value[0]

    @property
    def prefix(self) -> str:
        return self.value[1]

    @property
    def writable(self) -> bool:
        return self.value[2]


class Kind(Enum):
    """How a value is laid out in the table: (name, registers it takes, struct format or None)."""

    BOOL = ("bool", 1, None)
    UINT16 = ("uint16", 1, ">H")
    INT16 = ("int16", 1, ">h")
    INT32 = ("int32", 2, ">i")
    FLOAT32 = ("float32", 2, ">f")

    @property
    def words(self) -> int:
        return self.value[1]

    def encode(self, value: float) -> list[int]:
        """Value -> register words, high word first."""
        layout, registers = _CODECS[self._value_[2]]
        return list(registers.unpack(layout.pack(value)))

    def decode(self, words: list[int]) -> float:
        """Register words (high word first) -> value."""
        layout, registers = _CODECS[self._value_[2]]
        return layout.unpack(registers.pack(*words))[0]


# Each numeric kind's compiled layouts (value <-> bytes, bytes <-> words) by its struct format:
# encoded every scan, so found through the member's plain _value_, not the `value` property.
_CODECS = {
    k.value[2]: (struct.Struct(k.value[2]), struct.Struct(f">{k.value[1]}H")) for k in Kind if k.value[2]
}


@dataclass(frozen=True)
class Point:
    """One I/O point. `lo`..`hi` is the accepted range (in counts) of a writable register."""

    table: RegisterTable
    address: int
    name: str
    kind: Kind
    unit: str
    description: str
    lo: int | None = None
    hi: int | None = None

    @property
    def addresses(self) -> range:
        return range(self.address, self.address + self.kind.words)

    @property
    def tag(self) -> str:
        last = self.address + self.kind.words - 1
        return f"{self.table.prefix}{self.address}" + (f"-{last}" if last != self.address else "")


TRUTH_BASE = 100
TRUTH_POINTS = (
    ("x", "m", "cart position"),
    ("x_dot", "m/s", "cart velocity"),
    ("theta", "rad", "rod angle, not wrapped (0 upright)"),
    ("theta_dot", "rad/s", "rod angular rate"),
    ("volts", "V", "voltage the drive applies to the motor"),
    ("time", "s", "simulated time since start"),
)


@dataclass(frozen=True)
class RegisterMap:
    rig: str
    points: tuple[Point, ...]
    _index: dict[tuple[RegisterTable, int], Point] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        index: dict[tuple[RegisterTable, int], Point] = {}
        for point in self.points:
            for address in point.addresses:
                if (point.table, address) in index:
                    raise ValueError(f"{point.name} overlaps {index[point.table, address].name}")
                index[point.table, address] = point
        object.__setattr__(self, "_index", index)

    def at(self, table: RegisterTable, address: int) -> Point | None:
        """The point covering `address` in `table`, or None."""
        return self._index.get((table, address))

    def point(self, name: str) -> Point:
        return next(p for p in self.points if p.name == name)

    def in_table(self, table: RegisterTable) -> list[Point]:
        return [p for p in self.points if p.table is table]

    def markdown(self) -> str:
        """The map as a Markdown table (docs/plant-io.md embeds exactly this)."""
        lines = [
            f"| {self.rig} | type | unit | access | name | meaning |",
            "|---|---|---|---|---|---|",
        ]
        for p in self.points:
            access = "read/write" if p.table.writable else "read"
            if p.lo is not None:
                access += f" {p.lo}..{p.hi}"
            lines.append(
                f"| {p.tag} | {p.kind.value[0]} | {p.unit} | {access} | {p.name} | {p.description} |"
            )
        return "\n".join(lines) + "\n"


def register_map(config: RigConfig) -> RegisterMap:
    """The full map of `config`'s rig, as its family lays it out."""
    if config.spec.family == "ecp":
        return ecp_register_map(config)
    return cart_pendulum_map(config)


def cart_pendulum_map(config: RigConfig) -> RegisterMap:
    """The cart-pendulum map: its sensors, the motor command, and the points both such rigs have."""
    sensors = config.sensors.sensors()
    points: list[Point] = [
        Point(RegisterTable.COILS, 0, "drive_enable", Kind.BOOL, "", "drive enable; off = 0 V at the motor"),
        Point(
            RegisterTable.COILS,
            1,
            "reset",
            Kind.BOOL,
            "",
            "write 1: rig back to its initial state (self-clearing)",
        ),
        Point(
            RegisterTable.COILS, 2, "push_rod", Kind.BOOL, "", "write 1: push the rod by HR1 (self-clearing)"
        ),
        Point(
            RegisterTable.COILS,
            3,
            "push_cart",
            Kind.BOOL,
            "",
            "write 1: push the cart by HR2 for HR3 (self-clearing)",
        ),
        Point(
            RegisterTable.DISCRETE_INPUTS, 0, "end_stop_neg", Kind.BOOL, "", "cart against the -x end stop"
        ),
        Point(
            RegisterTable.DISCRETE_INPUTS, 1, "end_stop_pos", Kind.BOOL, "", "cart against the +x end stop"
        ),
        Point(
            RegisterTable.DISCRETE_INPUTS,
            2,
            "rod_fell",
            Kind.BOOL,
            "",
            f"rod beyond {config.sensors.rod_fell_deg:g} deg from upright",
        ),
        Point(
            RegisterTable.DISCRETE_INPUTS,
            3,
            "lost_master",
            Kind.BOOL,
            "",
            "no command write within the watchdog time",
        ),
    ]
    address = 0
    for sensor in sensors:
        kind = Kind.UINT16 if sensor.bits == 16 else Kind.INT32
        points.append(
            Point(RegisterTable.INPUT_REGISTERS, address, sensor.name, kind, "counts", sensor.description)
        )
        address += kind.words
    for i, (name, unit, meaning) in enumerate(TRUTH_POINTS):
        points.append(
            Point(
                RegisterTable.INPUT_REGISTERS,
                TRUTH_BASE + 2 * i,
                name,
                Kind.FLOAT32,
                unit,
                f"truth: {meaning}",
            )
        )
    full = round(config.drive.v_max * config.drive.counts_per_volt)
    volt = 1.0 / config.drive.counts_per_volt
    points += [
        Point(
            RegisterTable.HOLDING_REGISTERS,
            0,
            "motor_command",
            Kind.INT16,
            f"{volt:g} V",
            f"motor command, -{config.drive.v_max:g}..+{config.drive.v_max:g} V (positive pushes toward +x)",
            -full,
            full,
        ),
        Point(
            RegisterTable.HOLDING_REGISTERS,
            1,
            "rod_push_rate",
            Kind.INT16,
            "mrad/s",
            "rod push: rate step",
            -32767,
            32767,
        ),
        Point(
            RegisterTable.HOLDING_REGISTERS,
            2,
            "cart_push_force",
            Kind.INT16,
            "mN",
            "cart push: force",
            -32767,
            32767,
        ),
        Point(
            RegisterTable.HOLDING_REGISTERS,
            3,
            "cart_push_duration",
            Kind.UINT16,
            "ms",
            "cart push: duration",
            1,
            65535,
        ),
    ]
    order = list(RegisterTable)
    points.sort(key=lambda p: (order.index(p.table), p.address))
    return RegisterMap(config.name, tuple(points))


def ecp_register_map(config: RigConfig) -> RegisterMap:
    """An ECP rig's map: its encoders, the control-effort DAC, the disturbance input, the truth."""
    model = config.model
    unit = model.disturbance_unit
    milli = {"V": "mV", "N": "mN", "N m": "mN m"}[unit]
    points: list[Point] = [
        Point(RegisterTable.COILS, 0, "drive_enable", Kind.BOOL, "", "drive enable; off = no control effort"),
        Point(
            RegisterTable.COILS,
            1,
            "reset",
            Kind.BOOL,
            "",
            "write 1: rig back to rest at its origin (self-clearing)",
        ),
        Point(
            RegisterTable.COILS,
            2,
            "disturbance_on",
            Kind.BOOL,
            "",
            "disturbance input on: HR3 + HR1 sin(2 pi HR2 t), t from switch-on",
        ),
        Point(
            RegisterTable.DISCRETE_INPUTS,
            0,
            "lost_master",
            Kind.BOOL,
            "",
            "no command write within the watchdog time",
        ),
        Point(RegisterTable.DISCRETE_INPUTS, 1, "at_stop", Kind.BOOL, "", "a mechanical stop is touched"),
    ]
    address = 0
    for encoder in model.encoders():
        kind = Kind.UINT16 if encoder.bits == 16 else Kind.INT32
        points.append(
            Point(RegisterTable.INPUT_REGISTERS, address, encoder.name, kind, "counts", encoder.description)
        )
        address += kind.words
    truth = [
        *zip(model.state_names, model.state_units, model.state_docs, strict=True),
        ("volts", "V", "control effort the DAC applies"),
        ("disturbance", unit, "disturbance input applied"),
        ("time", "s", "simulated time since start"),
    ]
    for i, (name, unit_, meaning) in enumerate(truth):
        points.append(
            Point(
                RegisterTable.INPUT_REGISTERS,
                TRUTH_BASE + 2 * i,
                name,
                Kind.FLOAT32,
                unit_,
                f"truth: {meaning}",
            )
        )
    full = round(config.drive.v_max * config.drive.counts_per_volt)
    points += [
        Point(
            RegisterTable.HOLDING_REGISTERS,
            0,
            "control_effort",
            Kind.INT16,
            "DAC count",
            f"control effort, -{full}..+{full} DAC counts for -{config.drive.v_max:g}..+"
            f"{config.drive.v_max:g} V",
            -full,
            full,
        ),
        Point(
            RegisterTable.HOLDING_REGISTERS,
            1,
            "disturbance_amplitude",
            Kind.INT16,
            milli,
            "disturbance: sine amplitude",
            -32767,
            32767,
        ),
        Point(
            RegisterTable.HOLDING_REGISTERS,
            2,
            "disturbance_frequency",
            Kind.UINT16,
            "mHz",
            "disturbance: sine frequency",
            0,
            65535,
        ),
        Point(
            RegisterTable.HOLDING_REGISTERS,
            3,
            "disturbance_offset",
            Kind.INT16,
            milli,
            "disturbance: constant part",
            -32767,
            32767,
        ),
    ]
    order = list(RegisterTable)
    points.sort(key=lambda p: (order.index(p.table), p.address))
    return RegisterMap(config.name, tuple(points))
