"""One Modbus TCP connection per device: bounded polling, writes on the same link, reconnect with backoff.

The HMI must never disturb the PLC: one connection, one request at a time, reads on absolute
deadlines at the configured period (a late cycle is skipped, never caught up with a burst), and a
lost link retried from 0.1 s doubling up to 5 s.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from pymodbus.client import AsyncModbusTcpClient
from pymodbus.exceptions import ModbusException

from hmi_web.errors import Unreachable
from hmi_web.tagdb import BIT_TABLES, ReadBlock, Tag, TagDB

log = logging.getLogger("hmi_web.poller")
# The client's read of each table (function codes 01, 02, 04, 03), by the tag lists' table names.
READERS = {
    "coil": "read_coils",
    "discrete_input": "read_discrete_inputs",
    "input_register": "read_input_registers",
    "holding_register": "read_holding_registers",
}
BACKOFF_MIN_S = 0.1
BACKOFF_MAX_S = 5.0


class DeviceError(Unreachable):
    """A request the device did not answer or refused; the message names the device."""


def now_ms() -> int:
    return time.time_ns() // 1_000_000


@dataclass(frozen=True)
class HostPort:
    host: str
    port: int

    @classmethod
    def parse(cls, text: str, default_port: int) -> HostPort:
        host, _, port = text.rpartition(":") if ":" in text else (text, "", "")
        try:
            return cls(host or "127.0.0.1", int(port) if port else default_port)
        except ValueError:
            raise ValueError(f"{text!r} is not HOST:PORT") from None

    def __str__(self) -> str:
        return f"{self.host}:{self.port}"


# Called after each poll cycle (or link change) with the device name and the tags that changed.
Listener = Callable[[str, list[Tag]], None]


class DevicePoller:
    """Polls one device's blocks of the TagDB and serializes writes with the reads."""

    def __init__(
        self,
        name: str,
        endpoint: HostPort,
        db: TagDB,
        period_ms: int,
        timeout_ms: int,
        listener: Listener,
        stale_ms: int | None = None,
    ) -> None:
        self.name = name
        self.endpoint = endpoint
        self.db = db
        self.period_ms = period_ms
        self.stale_ms = stale_ms or 2 * period_ms
        self.listener = listener
        self.timeout_s = timeout_ms / 1000
        self.client: AsyncModbusTcpClient | None = None  # made in run(): it needs the running loop
        self.connected = False
        self.known = False  # the link's state is known: a first attempt failed, or a first cycle was read
        self.stopped = False
        self._lock = asyncio.Lock()

    def stop(self) -> None:
        """Make run() end at its next step even where pymodbus swallows the task's cancellation."""
        self.stopped = True

    async def run(self) -> None:
        """Until cancelled: connect, poll every period, mark the link lost and reconnect on failure."""
        backoff = BACKOFF_MIN_S
        client = self.client = AsyncModbusTcpClient(
            self.endpoint.host, port=self.endpoint.port, timeout=self.timeout_s, retries=0, reconnect_delay=0
        )
        try:
            # pymodbus may turn a cancellation inside a request into a ModbusException or a timeout,
            # so the loops test `stopped` too: stopping the HMI never waits on a reconnect cycle.
            while not self.stopped:
                if not await self._connect(client):
                    await asyncio.sleep(backoff)
                    backoff = min(backoff * 2, BACKOFF_MAX_S)
                    continue
                backoff = BACKOFF_MIN_S
                try:
                    await self._poll_forever()
                except (TimeoutError, DeviceError, ModbusException, OSError) as exc:
                    log.warning("%s at %s: %s", self.name, self.endpoint, exc)
                self._lost(client)
        finally:
            client.close()

    async def _connect(self, client: AsyncModbusTcpClient) -> bool:
        try:
            ok = await client.connect()
        except (ModbusException, OSError):
            ok = False
        if not ok:
            self._lost(client)
        return ok

    def _lost(self, client: AsyncModbusTcpClient) -> None:
        client.close()
        was = self.connected
        self.connected = False
        self.known = True
        changed = self.db.refresh_quality(self.name, False, self.stale_ms, now_ms())
        if changed or was:
            self.listener(self.name, changed)

    async def _poll_forever(self) -> None:
        watch = asyncio.create_task(self._watch_stale())
        try:
            await self._cycles()
        finally:
            watch.cancel()

    async def _watch_stale(self) -> None:
        """While a read is outstanding, its blocks go stale once their last good read is stale_ms old.

        A cycle that completes has just read every block, so staleness is judged here, beside the
        reads, and never from how long a successful cycle took.
        """
        while True:
            await asyncio.sleep(self.stale_ms / 2000)
            if self.connected:
                changed = self.db.refresh_quality(self.name, True, self.stale_ms, now_ms())
                if changed:
                    self.listener(self.name, changed)

    async def _cycles(self) -> None:
        period = self.period_ms / 1000
        deadline = time.monotonic()
        while not self.stopped:
            changed: list[Tag] = []
            seen = now_ms()  # the cycle's time: a change carries it, so one batch shares one time
            for block in list(self.db.blocks.get(self.name, ())):
                words = await self._read(block)
                # The link is up once the device answered, not at the TCP connect: the kernel accepts
                # connections for a frozen (SIGSTOPped) process whose reads then time out. Before
                # its first value is stored, so a tag seen with a value can be written.
                self.connected = self.known = True
                changed += self.db.update(block, words, now_ms(), seen)
            self.connected = self.known = True  # a device with no blocks answers the connect only
            self.listener(self.name, changed)
            deadline += period
            delay = deadline - time.monotonic()
            if delay < 0:
                deadline = time.monotonic()
                delay = 0
            await asyncio.sleep(delay)

    async def _read(self, block: ReadBlock) -> Sequence[int] | Sequence[bool]:
        method = getattr(self.client, READERS[block.table])
        async with self._lock:
            response = await method(block.start, count=block.count)
        if response.isError():
            raise DeviceError(
                f"{block.table} {block.start}..{block.start + block.count - 1} refused "
                f"(exception {getattr(response, 'exception_code', '?')})"
            )
        return response.bits[: block.count] if block.table in BIT_TABLES else response.registers

    async def write(self, table: str, address: int, value: bool | list[int]) -> None:
        """Write a coil or registers; DeviceError names the device when it refuses or does not answer."""
        if not self.connected or self.client is None:
            raise DeviceError(f"the {self.name} at {self.endpoint} is not connected")
        try:
            async with self._lock:
                if table == "coil":
                    response = await self.client.write_coil(address, bool(value))
                elif isinstance(value, list):
                    response = await self.client.write_registers(address, value)
                else:
                    raise TypeError(f"registers are written from a list of words, not {value!r}")
        except (TimeoutError, ModbusException, OSError) as exc:
            raise DeviceError(
                f"the {self.name} at {self.endpoint} did not answer the write ({exc})"
            ) from None
        if response.isError():
            code = getattr(response, "exception_code", "?")
            raise DeviceError(f"the {self.name} refused the write to {table} {address} (exception {code})")
