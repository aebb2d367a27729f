"""The rig's I/O module: the register image a PLC reads and writes, with or without Modbus.

The Modbus server forwards requests here; a lockstep runtime calls the same methods in memory, so
addresses, counts, the drive watchdog and the trigger coils behave identically in both. Time comes
from an injected clock: simulated time in lockstep, the monotonic clock in real time.
"""

from __future__ import annotations

import math
import random
import struct
from collections.abc import Callable, Sequence

from plant_sim.config import RigConfig
from plant_sim.iomap import Kind, Point, RegisterMap, RegisterTable, register_map
from plant_sim.plant import Plant
from plant_sim.sensors import LinearSensor, Quantity

TRIGGERS = ("reset", "push_rod", "push_cart")
# One register of a read: the point's name, whether it is a bit, its encoder, the word within it.
ReadStep = tuple[str, bool, Callable[[float], list[int]], int]


class RegisterError(Exception):
    """A request the I/O module refuses; `code` is the Modbus exception code it answers with."""

    code = 4


class IllegalAddress(RegisterError):
    code = 2


class IllegalValue(RegisterError):
    code = 3


def request_points(register_map: RegisterMap, table: RegisterTable, address: int, count: int) -> list[Point]:
    """The point under each address of a request, or IllegalAddress naming the first gap."""
    if count < 1:
        raise IllegalValue(f"a {table.label} request needs a count >= 1, not {count}")
    points = []
    for a in range(address, address + count):
        point = register_map.at(table, a)
        if point is None:
            raise IllegalAddress(
                f"{table.label} {a} does not exist on the {register_map.rig} I/O module "
                f"(see plclab plant --rig {register_map.rig} --print-map)"
            )
        points.append(point)
    return points


class RegisterIO:
    """The register image of an I/O module over its map: reads through `readers` (by point name),
    the command register with its watchdog, the drive-enable coil; subclasses act on the rest.

    `command` is the name of the holding register whose value / counts_per_volt the drive applies."""

    command = "motor_command"

    def __init__(self, register_map: RegisterMap, config: RigConfig, clock: Callable[[], float]) -> None:
        self.map = register_map
        self.clock = clock
        self.watchdog_s = config.drive.watchdog_s
        self.counts_per_volt = config.drive.counts_per_volt
        self.enabled = config.drive.enabled_on_start
        self.pending: set[str] = set()
        self.holding: dict[str, int] = {}
        self._noise = config.sensors.noise_counts
        self._rng = random.Random(config.sensors.noise_seed)
        self._last_command = -math.inf
        self._command_volts = 0.0
        self._readers: dict[str, Callable[[], float]] = {}
        self._requests: dict[tuple[RegisterTable, int, int], tuple[Point, ...]] = {}
        self._plans: dict[tuple[RegisterTable, int, int], tuple[ReadStep, ...]] = {}

    def _check_readers(self) -> None:
        missing = {p.name for p in self.map.points} - set(self._readers)
        if missing:
            raise RuntimeError(f"no reader for map points {sorted(missing)}")

    # -- the drive ---------------------------------------------------------------------------------

    def lost_master(self) -> bool:
        """True when no motor command was written within the watchdog time (also before the first)."""
        return self.lost_at(self.clock())

    def lost_at(self, now: float) -> bool:
        """lost_master at clock time `now`, without a further command written before it."""
        return self.watchdog_s > 0.0 and now - self._last_command > self.watchdog_s

    def applied_volts(self) -> float:
        """What the drive applies now: the last command, or 0 V when disabled or the master is lost."""
        if not self.enabled or self.lost_master():
            return 0.0
        return self._command_volts

    def _sample_noise(self) -> float:
        return self._rng.gauss(0.0, self._noise) if self._noise else 0.0

    # -- the register API, keyed like the Modbus tables ---------------------------------------------

    def read_coils(self, address: int, count: int = 1) -> list[bool]:
        return [bool(v) for v in self._read(RegisterTable.COILS, address, count)]

    def read_discrete_inputs(self, address: int, count: int = 1) -> list[bool]:
        return [bool(v) for v in self._read(RegisterTable.DISCRETE_INPUTS, address, count)]

    def read_input_registers(self, address: int, count: int = 1) -> list[int]:
        return self._read(RegisterTable.INPUT_REGISTERS, address, count)

    def read_holding_registers(self, address: int, count: int = 1) -> list[int]:
        return self._read(RegisterTable.HOLDING_REGISTERS, address, count)

    def write_coils(self, address: int, values: Sequence[bool]) -> None:
        points = self._points(RegisterTable.COILS, address, len(values))
        for point, value in zip(points, values, strict=True):
            self._write_coil(point.name, bool(value))

    def _write_coil(self, name: str, value: bool) -> None:
        """The drive-enable coil holds its state; every other coil is a trigger latched until serviced."""
        if name == "drive_enable":
            self.enabled = value
        elif value:
            self.pending.add(name)
        else:
            self.pending.discard(name)

    def write_holding_registers(self, address: int, values: Sequence[int]) -> None:
        """Raw 16-bit words, as on the wire. All are checked before any is applied."""
        points = self._points(RegisterTable.HOLDING_REGISTERS, address, len(values))
        decoded = []
        for point, word in zip(points, values, strict=True):
            if not isinstance(word, int) or not 0 <= word <= 0xFFFF:
                raise IllegalValue(f"{point.tag} ({point.name}): {word!r} is not a 16-bit register word")
            value = int(point.kind.decode([word]))
            if point.lo is not None and point.hi is not None and not point.lo <= value <= point.hi:
                raise IllegalValue(f"{point.tag} ({point.name}): {value} is outside {point.lo}..{point.hi}")
            decoded.append((point.name, value))
        for name, value in decoded:
            self.holding[name] = value
            if name == self.command:
                self._command_volts = value / self.counts_per_volt
                self._last_command = self.clock()

    # -- by name, decoded (convenience for tests, tools and in-memory drivers) -----------------------

    def read_value(self, name: str) -> float:
        """A point's decoded value (counts, or engineering units for truth floats), read as a master would."""
        point = self.map.point(name)
        if point.kind is Kind.BOOL:
            return bool(self._read(point.table, point.address, 1)[0])
        return point.kind.decode(self._read(point.table, point.address, point.kind.words))

    def write_value(self, name: str, value: float) -> None:
        """Write a coil, or a holding register in its counts, as a master would."""
        point = self.map.point(name)
        if point.table is RegisterTable.COILS:
            self.write_coils(point.address, [bool(value)])
        elif point.table is RegisterTable.HOLDING_REGISTERS:
            try:
                words = point.kind.encode(int(value))
            except struct.error:
                raise IllegalValue(
                    f"{point.tag} ({name}): {value} does not fit a {point.kind.value[0]}"
                ) from None
            self.write_holding_registers(point.address, words)
        else:
            raise IllegalAddress(f"{point.tag} ({name}) is a read-only {point.table.label}")

    def command_volts(self, volts: float) -> None:
        """Write the command in volts (rounded to whole counts; same path as a Modbus write)."""
        self.write_value(self.command, round(volts * self.counts_per_volt))

    # -- internals -----------------------------------------------------------------------------------

    def _points(self, table: RegisterTable, address: int, count: int) -> tuple[Point, ...]:
        """The request's points, looked up once per (table, address, count): the map never changes
        and a master repeats the same few requests every scan. A refused request is not kept."""
        key = (table, address, count)
        points = self._requests.get(key)
        if points is None:
            points = self._requests[key] = tuple(request_points(self.map, table, address, count))
        return points

    def _read(self, table: RegisterTable, address: int, count: int) -> list[int]:
        """Each address's reader is called in order (a noisy sensor draws once per register read)."""
        key = (table, address, count)
        plan = self._plans.get(key)
        if plan is None:
            points = self._points(table, address, count)
            plan = self._plans[key] = tuple(
                (p.name, p.kind is Kind.BOOL, p.kind.encode, a - p.address)
                for a, p in zip(range(address, address + count), points, strict=True)
            )
        readers = self._readers
        words: dict[str, list[int]] = {}
        out = []
        for name, boolean, encode, offset in plan:
            value = readers[name]()
            if boolean:
                out.append(int(value))
                continue
            encoded = words.get(name)
            if encoded is None:
                encoded = words[name] = encode(value)
            out.append(encoded[offset])
        return out


class IOModule(RegisterIO):
    """Sensor counts (IR), motor command and push sizes (HR), drive/trigger coils (C), status (DI).

    Trigger coils (reset, push_rod, push_cart) latch when written 1 and are acted on, and cleared, at
    the next plant step, as a field device services its command word once per cycle."""

    def __init__(self, config: RigConfig, plant: Plant, clock: Callable[[], float]) -> None:
        super().__init__(register_map(config), config, clock)
        self.plant = plant
        self._fell = math.radians(config.sensors.rod_fell_deg)
        self.holding = {
            "motor_command": 0,
            "rod_push_rate": round(config.push.rod_rate * 1000.0),
            "cart_push_force": round(config.push.cart_force * 1000.0),
            "cart_push_duration": round(config.push.cart_duration * 1000.0),
        }
        readers: dict[str, Callable[[], float]] = {
            "drive_enable": lambda: self.enabled,
            "end_stop_neg": lambda: plant.at_stop < 0,
            "end_stop_pos": lambda: plant.at_stop > 0,
            "rod_fell": lambda: abs((plant.theta + math.pi) % (2.0 * math.pi) - math.pi) > self._fell,
            "lost_master": self.lost_master,
            "x": lambda: plant.x,
            "x_dot": lambda: plant.x_dot,
            "theta": lambda: plant.theta,
            "theta_dot": lambda: plant.theta_dot,
            "volts": lambda: plant.volts,
            "time": lambda: plant.time,
        }

        def latched(name: str) -> Callable[[], float]:
            return lambda: name in self.pending

        def held(name: str) -> Callable[[], float]:
            return lambda: self.holding[name]

        def counts(sensor: LinearSensor, quantity: Callable[[], float]) -> Callable[[], float]:
            return lambda: sensor.counts(quantity(), self._sample_noise())

        for name in TRIGGERS:
            readers[name] = latched(name)
        for name in self.holding:
            readers[name] = held(name)
        for sensor in config.sensors.sensors():
            quantity = (
                (lambda: plant.x) if sensor.quantity is Quantity.CART_POSITION else (lambda: plant.theta)
            )
            readers[sensor.name] = counts(sensor, quantity)
        self._readers = readers
        self._check_readers()

    def service(self) -> float:
        """Once per plant step: act on latched trigger coils, then return the volts the drive applies."""
        if self.pending:
            pending, self.pending = self.pending, set()
            if "reset" in pending:
                self.plant.reset()
            if "push_rod" in pending:
                self.plant.push_rod(self.holding["rod_push_rate"] / 1000.0)
            if "push_cart" in pending:
                self.plant.push_cart(
                    self.holding["cart_push_force"] / 1000.0, self.holding["cart_push_duration"] / 1000.0
                )
        return self.applied_volts()
