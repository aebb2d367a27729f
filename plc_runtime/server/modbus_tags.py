"""The runtime's Modbus TCP tag server: modbus_server in its own process, fed from the scan's TagImage.

The engine's scan thread calls `publish` and `drain_writes` (it is the engine's `Publisher`):
publish packs the tables (server/tagimage.py) and copies them into shared memory, and hands the
tag map over after each deploy; drain_writes takes the writes the server process has accepted.
The server process (server/tag_process.py) answers every request, so Modbus clients polling as
fast as they can cost the scan's process nothing. plant_sim/server.py fronts its I/O module with
the same modbus_server; neither imports the other (plant_sim imports nothing of plc_runtime and
the runtime does not depend on the simulator).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from functools import partial

from modbus_server.server import DEFAULT_LIMITS, Limits
from plc_runtime.engine.hooks import RuntimeView
from plc_runtime.io.shared import Helper, Segment, start_helper
from plc_runtime.modbus_tables import Table
from plc_runtime.server.tag_process import (
    BEAT,
    BEAT_AREA,
    COUNTERS,
    COUNTERS_AREA,
    SENT_AREA,
    TABLE_HEAD,
    TagProcessConfig,
    area_sizes,
)
from plc_runtime.server.tagimage import TagImage
from plc_runtime.server.tagmap import SERVER_STATUS, TagDef, TagSettings

STOP_TIMEOUT_S = 10.0
TABLE_AREA = {table: i for i, table in enumerate(Table)}  # the server process's area of each table


class TagServerError(OSError):
    """The tag server could not listen on its address."""


class TagServer:
    """The tag server: `start(host, port)` serves the image until `stop()`; port 0 picks a free port.

    `publish_s`: the values are refreshed at most this often (0: at every publish call, i.e. every
    scan of the I/O task); a new program's map is published at once. With a period, a refresh that
    is due is spread over the next publish calls, one table each (coils, discrete inputs, input
    registers, holding registers, those with tags), so no scan pays for the whole image: each
    table is still taken whole from one scan, and a Modbus request reads one table.
    `frozen_s`: when nothing has been published for that long, requests wait unanswered until the
    next publish, as a frozen PLC's would (None: always answer, e.g. for a server published by
    hand). `limits`: clients at a time and their idle timeout.
    """

    def __init__(
        self,
        settings: TagSettings | None = None,
        frozen_s: float | None = None,
        publish_s: float = 0.0,
        limits: Limits = DEFAULT_LIMITS,
    ) -> None:
        self.image = TagImage(settings, {name: get for name, (_, get) in self.status_tags().items()})
        self.frozen_s = frozen_s
        self.publish_s = publish_s
        self.limits = limits
        self._published = -publish_s
        self._due: list[Table] = []  # the tables of the refresh under way, the next one last
        self.address: tuple[str, int] | None = None
        self._helper: Helper | None = None
        self._segment: Segment | None = None
        self._sent: int | None = None  # generation of the map the server process has
        self._taken = 0  # write batches drained: applied by the time of the next publish
        self._sent_seq = 0  # sequence of the server process's count of write batches, read last
        self._counters: tuple[int, ...] = (0, 0, 0)  # the server process's, as read last

    @property
    def tags(self) -> list[TagDef]:
        """The map served now (empty until the first publish)."""
        return self.image.tags

    def publish(self, view: RuntimeView) -> None:
        if view.generation != self.image.generation or not self.publish_s:
            self._due = []
            self._published = time.monotonic()
            self._read_counters()
            self.image.publish(view)
            self._hand_over()
            return
        if not self._due:
            now = time.monotonic()
            if now - self._published < self.publish_s:
                return
            self._published = now
            self._read_counters()
            self._due = self.image.tables()[::-1]
            if not self._due:
                self._beat()
                return
        table = self._due.pop()
        self.image.publish(view, (table,))
        self._hand_over((table,))

    def _read_counters(self) -> None:
        """The server process's counters, once per refresh (a write in progress: the last read stands)."""
        if self._segment is not None:
            got = self._segment.areas[COUNTERS_AREA].try_read()
            if got is not None:
                self._counters = COUNTERS.unpack(got[1])

    def drain_writes(self) -> list[tuple[str, object]]:
        if self._helper is None or self._segment is None:
            return []
        seq = self._segment.areas[SENT_AREA].seq  # no syscall on a scan without writes
        if seq == self._sent_seq:
            return []
        self._sent_seq = seq
        writes: list[tuple[str, object]] = []
        lines = self._helper.lines()
        self._taken += len(lines)  # each line is one batch of writes (tag_process.SharedTags.write)
        for line in lines:
            try:
                writes.extend(self._writes_of(json.loads(line)))
            except (ValueError, TypeError):
                continue  # not a line of writes (nothing else is written there): never stop a scan
        return writes

    def _writes_of(self, message: object) -> list[tuple[str, object]]:
        """The (path, value) writes of one line from the server process: a JSON list of pairs."""
        return [(name, value) for name, value in message]  # type: ignore[attr-defined]

    def _hand_over(self, tables: tuple[Table, ...] = tuple(Table)) -> None:
        """`tables` as published last to the server process (and the map, when it is new)."""
        generation = self.image.generation
        if self._helper is None or self._segment is None or generation is None:
            return
        if generation != self._sent:
            self._helper.send(("map", generation, self.image.tags, self.image.error))
            self._sent = generation
            tables = tuple(Table)
        areas = self._segment.areas
        for table in tables:
            raw = self.image.raw(table)
            areas[TABLE_AREA[table]].write(TABLE_HEAD.pack(generation, len(raw), self._taken) + raw)
        self._beat()

    def _beat(self) -> None:
        if self._segment is not None:
            self._segment.areas[BEAT_AREA].write(BEAT.pack(time.monotonic()))

    def status_tags(self) -> dict[str, tuple[str, Callable[[], int]]]:
        """The server process's counters as read-only status tags (`Runtime.attach`): clients
        connected, requests and exceptions answered since the start (0 while it is not running),
        as of the last publish."""
        return {
            name: (kind, partial(self._counter, i)) for i, (name, kind) in enumerate(SERVER_STATUS.items())
        }

    def _counter(self, index: int) -> int:
        return self._counters[index]

    def start(self, host: str = "127.0.0.1", port: int = 5502) -> tuple[str, int]:
        """Listen and return the bound (host, port); TagServerError when the address cannot be used."""
        if self._helper is not None:
            raise RuntimeError("the tag server is already running")
        helper, segment, answer = start_helper(
            "plc_runtime.server.tag_process",
            "tag server",
            area_sizes(),
            lambda fd: TagProcessConfig(host, port, self.image.settings, fd, self.frozen_s, self.limits),
        )
        if not answer.startswith("bound "):
            helper.close(STOP_TIMEOUT_S)
            segment.close()
            raise TagServerError(
                f"tag server: cannot listen on {host}:{port} (the port is in use, or {host} is not an "
                "address of this host); choose another port in the project's [tags] table"
            )
        _, bound_host, bound_port = answer.split()
        self._helper, self._segment, self._sent, self._taken = helper, segment, None, 0
        self._sent_seq = 0
        self._hand_over()  # published before start: served at once
        self.address = (bound_host, int(bound_port))
        return self.address

    def stop(self) -> None:
        """Close the listener and every connection, and end the server process."""
        if self._helper is None or self._segment is None:
            return
        self._helper.close(STOP_TIMEOUT_S)
        self._segment.close()
        self._helper = self._segment = None
        self.address = None
        self._counters = (0, 0, 0)
