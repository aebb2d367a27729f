"""The tag server's own process (`python -m plc_runtime.server.tag_process`): Modbus TCP over the tags.

Started by server/modbus_tags.py. The runtime hands over the tag map as a message on stdin
(on start and after each deploy) and each published table through shared memory (io/shared.py,
one area per table: generation, length, bytes); this process answers Modbus requests from its
own TagImage, refreshed from those areas at each request, and passes every accepted write back
as a JSON line on stdout. What the server checks itself (function codes, quantities, connections,
its log lines on stderr) is modbus_server's, the same as the plant's. With `frozen_s` set, a
runtime that has not published for that long is frozen and requests wait until it publishes
again. Refusals are Modbus exceptions (02 not a writable tag's address, 03 part of a tag or a
value its type refuses), never a crash. End of file on stdin (the runtime stopped or died)
closes the listener and ends the process.
"""

from __future__ import annotations

import asyncio
import json
import os
import struct
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

from modbus_server.protocol import READS, ModbusTable
from modbus_server.server import DEFAULT_LIMITS, Limits, Server, log_to_stderr
from plc_runtime.io.shared import Area, Segment, helper_config, messages, say
from plc_runtime.modbus_tables import READ_TABLES, Table
from plc_runtime.server.tagimage import TagImage, decode, encode
from plc_runtime.server.tagmap import SERVER_STATUS, TagDef, TagSettings

TABLE_HEAD = struct.Struct("<QQQ")  # generation, bytes, write batches the runtime had taken in
COUNTERS = struct.Struct("<QQQ")  # the server's clients, requests, exceptions (SERVER_STATUS)
COUNTERS_S = 0.05  # how often the server process hands its counters to the runtime
TABLE_BYTES = {table: 65536 * (1 if table.bits else 2) for table in Table}
BEAT = struct.Struct("<d")  # monotonic time of the last publish
SENT = struct.Struct("<Q")  # write batches the server process has written on stdout
# The areas after the tables': written by the runtime, by the server process, by the server process.
BEAT_AREA, SENT_AREA, COUNTERS_AREA = range(len(Table), len(Table) + 3)
HOLD_S = 0.02  # how often a held request looks again whether the runtime publishes
MAP_WAIT_S = 1.0  # how long a request waits for the map its table was published for


def area_sizes() -> list[int]:
    """One area per table, in Table order, big enough for the whole Modbus address range; then
    the heartbeat (the time of the last publish), written by the runtime; then the count of write
    batches, written by the server process, so the scan reads its pipe only when there are some;
    then the server's counters (SERVER_STATUS), written by the server process."""
    return [*(TABLE_HEAD.size + TABLE_BYTES[table] for table in Table), BEAT.size, SENT.size, COUNTERS.size]


@dataclass(frozen=True)
class TagProcessConfig:
    host: str
    port: int
    settings: TagSettings
    segment: int  # file descriptor of the shared memory, inherited
    frozen_s: float | None = None  # no publish for this long: requests wait (a frozen PLC)
    limits: Limits = DEFAULT_LIMITS  # connections and idle timeout ([tags] max_connections, idle_timeout_s)


class SharedTags:
    """The serving side's TagImage, with each table reloaded when the runtime has published it.

    A new map (after a deploy) is taken up with the first table published for it, so until then
    the old map and its values are served, never a new map's tables before their values."""

    def __init__(self, image: TagImage, areas: list[Area], frozen_s: float | None) -> None:
        self.image = image
        *tables, self.beat, self.sent_area, self.counters = areas
        self.areas = dict(zip(Table, tables, strict=True))
        self.loaded = dict.fromkeys(Table, -1)  # sequence of the area loaded last
        self.frozen_s = frozen_s
        self.pending: tuple[list[TagDef], int, str | None] | None = None
        self.sent = 0  # write batches passed to the runtime
        self.echoes: list[tuple[int, Table, int, list]] = []  # (batch, table, address, values)

    def offer(self, tags: list[TagDef], generation: int, error: str | None) -> None:
        self.pending = (tags, generation, error)

    def value(self, tag: TagDef) -> bool | int | float | None:
        """The tag's value as the OPC UA and MQTT servers publish it (TIME in ms, as on the wire),
        or None when the table does not hold it."""
        read = self.image.read(tag.table, tag.address, tag.registers)
        if isinstance(read, int):
            return None
        try:
            value = decode(tag, read)
        except ValueError:
            return None
        return value // 1000 if tag.type == "TIME" else value

    def write(self, table: Table, address: int, values: list) -> int | None:
        """Check and pass on a client's write; until a published table shows the runtime has taken
        it in, reads of that table show the written words (never the value from before the write)."""
        code = self.image.write(table, address, values)
        if writes := self.image.drain_writes():
            self.sent += 1
            self.echoes.append((self.sent, table, address, values))
            say(json.dumps(writes))  # before the answer: the write is with the runtime once acknowledged
            self.sent_area.write(SENT.pack(self.sent))  # after the line: the scan then finds it
        return code

    async def live(self) -> None:
        """Return once the runtime publishes: a frozen runtime (stopped by a debugger, SIGSTOP, a
        hung scan thread) leaves requests unanswered, as a frozen PLC does, never stale values
        answered as if current."""
        if self.frozen_s is None:
            return
        while time.monotonic() - BEAT.unpack(self.beat.read()[1])[0] > self.frozen_s:
            await asyncio.sleep(HOLD_S)

    async def current(self, table: Table) -> None:
        """Refresh `table` before a request. A table published for a map that has not arrived yet
        waits for it (up to MAP_WAIT_S): the runtime sends a map before the tables published for
        it, so it is in the pipe already, and a request just after a start or a deploy is then
        answered from the new map instead of refused as an unknown address."""
        deadline = time.monotonic() + MAP_WAIT_S
        while not self.refresh(table) and time.monotonic() < deadline:
            await asyncio.sleep(HOLD_S)

    def refresh(self, table: Table) -> bool:
        """Load `table` if the runtime has published it since; False when what is published there
        is for a map not received yet (the one before is kept) or was being rewritten."""
        area = self.areas[table]
        seq = area.seq
        if seq in (0, self.loaded[table]):  # never published, or loaded already
            return True
        generation, length, _ = TABLE_HEAD.unpack(area.read(TABLE_HEAD.size)[1])
        if self.pending is not None and generation == self.pending[1]:
            self.image.serve(*self.pending)
            self.pending = None
            self.loaded = dict.fromkeys(Table, -1)
            self.echoes = []
        if generation != self.image.generation:
            return False
        seq, data = area.read(TABLE_HEAD.size + length)
        head_generation, head_length, taken = TABLE_HEAD.unpack_from(data)
        if (head_generation, head_length) != (generation, length):
            return False
        self.image.load(table, data[TABLE_HEAD.size :])
        self.loaded[table] = seq
        self.echoes = [e for e in self.echoes if e[0] > taken or e[1] is not table]
        for _, echo_table, address, values in self.echoes:
            if echo_table is table:
                self.image.echo(table, address, values)
        return True


# modbus_server's tables as the tag image's, matched by the function code that reads each.
TABLES = {table: READ_TABLES[function] for function, (table, _) in READS.items()}


class TagBackend:
    """The shared tags as a modbus_server backend: each request waits for a live runtime and the
    latest table, then reads or writes the image."""

    def __init__(self, tags: SharedTags) -> None:
        self.tags = tags
        self.server: Server | None = None  # whose counters the SERVER_STATUS tags show

    def counters(self) -> dict[str, int]:
        server = self.server
        if server is None:
            return dict.fromkeys(SERVER_STATUS, 0)
        values = (len(server.clients), server.requests, server.exceptions)
        return dict(zip(SERVER_STATUS, values, strict=True))

    async def read(self, table: ModbusTable, address: int, count: int) -> Sequence[int] | int:
        await self.tags.live()
        mine = TABLES[table]
        await self.tags.current(mine)
        if mine is Table.INPUT_REGISTER:  # the counters as they are now, not as last published
            for name, value in self.counters().items():
                tag = self.tags.image.find(name)
                if (
                    tag is not None
                    and tag.address < address + count
                    and address < tag.address + tag.registers
                ):
                    self.tags.image.echo(mine, tag.address, encode(tag, value))
        return self.tags.image.read(mine, address, count)

    async def write(self, table: ModbusTable, address: int, values: list[int]) -> int | None:
        await self.tags.live()
        await self.tags.current(TABLES[table])
        return self.tags.write(TABLES[table], address, values)


async def hand_counters(backend: TagBackend, area: Area) -> None:
    """The counters to the runtime (its `_TAGS.*` status tags for the API), when they change."""
    last: tuple[int, ...] = ()
    while True:
        now = tuple(backend.counters().values())
        if now != last:
            area.write(COUNTERS.pack(*now))
            last = now
        await asyncio.sleep(COUNTERS_S)


async def serve(config: TagProcessConfig, tags: SharedTags) -> None:
    backend = TagBackend(tags)
    server = backend.server = Server(backend, config.host, config.port, config.limits, "tag server")
    try:
        host, port = await server.start()
    except OSError:
        say(f"error cannot listen on {config.host}:{config.port}")
        return
    loop, closed = asyncio.get_running_loop(), asyncio.Event()
    counting = loop.create_task(hand_counters(backend, tags.counters))

    def read_messages() -> None:
        for message in messages():
            kind, generation, map_, error = cast(tuple[str, int, Any, str], message)
            if kind == "map":
                loop.call_soon_threadsafe(tags.offer, map_, generation, error)
        loop.call_soon_threadsafe(closed.set)

    threading.Thread(target=read_messages, name="tag-map", daemon=True).start()
    say(f"bound {host} {port}")
    try:
        await closed.wait()
    finally:
        counting.cancel()
        await server.stop()


def main() -> None:
    log_to_stderr()  # the runtime's stderr: one line per client event, rate-limited
    if hasattr(os, "setpriority"):
        # Normal priority, whatever the runtime's: clients polling as fast as they can must not take
        # the CPU from the scan, the field-device exchange or the plant.
        os.setpriority(os.PRIO_PROCESS, 0, 0)
    config = helper_config()
    assert isinstance(config, TagProcessConfig)
    segment = Segment(area_sizes(), config.segment)
    try:
        asyncio.run(serve(config, SharedTags(TagImage(config.settings), segment.areas, config.frozen_s)))
    finally:
        segment.close()


if __name__ == "__main__":  # run the package's copy, whose classes the pickled config names
    from plc_runtime.server.tag_process import main as package_main

    package_main()
