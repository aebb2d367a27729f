"""The tag server process's side of the shared tables: a new map is served only with its values."""

from __future__ import annotations

import asyncio

from plc_runtime.io.shared import Segment
from plc_runtime.loader import load_sources
from plc_runtime.server.modbus_tags import TagServer
from plc_runtime.server.tag_process import SharedTags, area_sizes
from plc_runtime.server.tagimage import ILLEGAL_ADDRESS, TagImage
from plc_runtime.server.tagmap import Table
from tests.server.plc import InstanceView

HR = Table.HOLDING_REGISTER
OLD = "PROGRAM P VAR a AT %MW0 : INT := 7; END_VAR END_PROGRAM"
NEW = "PROGRAM P VAR b AT %MW0 : INT := 8; c AT %MW1 : INT := 9; END_VAR END_PROGRAM"


def view(source: str, generation: int) -> InstanceView:
    v = InstanceView(load_sources({"p.st": source}).instantiate())
    v.generation = generation
    return v


def test_a_new_map_is_served_from_the_first_tables_published_for_it():
    runtime_side = TagServer()
    segment = Segment(area_sizes())
    runtime_side._segment = segment
    runtime_side._helper = _Pipe()
    served = SharedTags(TagImage(), segment.areas, None)
    try:
        assert served.image.read(HR, 1024, 1) == ILLEGAL_ADDRESS  # nothing published yet
        runtime_side.publish(view(OLD, 1))
        _, generation, tags, error = runtime_side._helper.sent[-1]
        served.offer(tags, generation, error)
        served.refresh(HR)
        assert served.image.read(HR, 1024, 1) == [7]
        # The new map reaches the server before the runtime has published the tables for it:
        new = view(NEW, 2)
        runtime_side.image.publish(new)
        served.offer(runtime_side.image.tags, 2, None)
        served.refresh(HR)
        assert served.image.read(HR, 1024, 1) == [7]  # the old map and its values, not zeros
        assert served.image.read(HR, 1025, 1) == ILLEGAL_ADDRESS
        runtime_side.publish(new)
        served.refresh(HR)
        assert served.image.read(HR, 1024, 2) == [8, 9]
    finally:
        runtime_side._segment = runtime_side._helper = None
        segment.close()


def test_a_read_after_a_write_shows_the_written_value_until_the_runtime_has_taken_it_in(capfd):
    runtime_side = TagServer()
    segment = Segment(area_sizes())
    runtime_side._segment = segment
    runtime_side._helper = pipe = _Pipe()
    served = SharedTags(TagImage(), segment.areas, None)
    plc = view(OLD, 1)
    try:
        runtime_side.publish(plc)
        _, generation, tags, error = pipe.sent[-1]
        served.offer(tags, generation, error)
        served.refresh(HR)
        assert served.write(HR, 1024, [42]) is None
        pipe.lines_out.append(capfd.readouterr().out.strip())  # the batch the server passed on
        runtime_side.publish(plc)  # a scan that began before the write was taken in
        served.refresh(HR)
        assert served.image.read(HR, 1024, 1) == [42]  # the write, not the value from before it
        assert runtime_side.drain_writes() == [("A", 42)]
        plc.instance.write("A", 43)  # what the scan made of it
        runtime_side.publish(plc)
        served.refresh(HR)
        assert served.image.read(HR, 1024, 1) == [43] and served.echoes == []
    finally:
        runtime_side._segment = runtime_side._helper = None
        segment.close()


def test_a_request_between_the_tables_and_their_map_waits_for_the_map():
    """The runtime sends a map, then publishes its tables; a request served after the tables but
    before the map's message was read (just after a start, or a deploy) waits for the map instead
    of answering from the map before (at a start: none, every address refused)."""
    runtime_side = TagServer()
    segment = Segment(area_sizes())
    runtime_side._segment = segment
    runtime_side._helper = pipe = _Pipe()
    served = SharedTags(TagImage(), segment.areas, None)
    try:
        runtime_side.publish(view(OLD, 1))
        assert not served.refresh(HR)  # published for generation 1, whose map is still in the pipe
        _, generation, tags, error = pipe.sent[-1]

        async def request() -> list[int] | int:
            asyncio.get_running_loop().call_later(0.05, served.offer, tags, generation, error)
            await served.current(HR)
            return served.image.read(HR, 1024, 1)

        assert asyncio.run(request()) == [7]
        assert served.refresh(HR)
    finally:
        runtime_side._segment = runtime_side._helper = None
        segment.close()


class _Pipe:
    """Stands for the server process's pipes: records the map messages, hands over write lines."""

    def __init__(self) -> None:
        self.sent: list[tuple] = []
        self.lines_out: list[str] = []

    def send(self, message: tuple) -> None:
        self.sent.append(message)

    def lines(self) -> list[str]:
        out, self.lines_out = self.lines_out, []
        return out
