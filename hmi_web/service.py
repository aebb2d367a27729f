"""The running HMI: pollers, tag database, historian, alarms, users and audit wired together.

Everything runs on one asyncio loop. After each poll cycle of a device the poller calls
`on_poll`, which records the trended tags, evaluates the alarms and hands the changes to every
subscribed WebSocket client as one batch, encoded once for all of them (merged per client when a
client falls behind, so a slow browser gets the latest values, not a backlog). The HTTP routes
(hmi_web/routes/) only read this state and call its write paths.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
from collections.abc import Coroutine
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hmi_web.alarms import Alarms, builtin_points, points_from
from hmi_web.audit import Audit
from hmi_web.config import Config
from hmi_web.engineering import EngineeringClient, Rig, UpstreamError, rig_tags
from hmi_web.historian import open_historian
from hmi_web.poller import DevicePoller, HostPort, now_ms
from hmi_web.retry import Backoff, LinkLog
from hmi_web.store import open_db
from hmi_web.tagdb import DeviceTag, Quality, Tag, TagDB, TagListError, load_tag_list
from hmi_web.throttle import LoginThrottle, Policy
from hmi_web.users import Users

log = logging.getLogger("hmi_web")
PLC_GAP = 32  # unused addresses read through in one request (the tag server reads them as 0)
RIG_GAP = 0  # the rig's map refuses reads across gaps
STATUS_PERIOD_S = 1.0
FLUSH_PERIOD_S = 1.0
STOP_TIMEOUT_S = 3.0
PLC_STATES = {0: "STOP", 1: "RUN", 2: "FAULT"}
MAX_BATCHES = 8  # a client further behind has its pending batches merged into one


@dataclass(frozen=True)
class Settings:
    plc: HostPort
    api: str | None
    plant: HostPort | None
    tags_file: Path | None
    config: Config
    data: Path
    api_token_file: Path | None = None  # the runtime's API token (PLCLAB_API_TOKEN overrides it)


def encode(message: dict[str, Any]) -> str:
    """A WebSocket message as text, spelled as Starlette's send_json spells it."""
    return json.dumps(message, ensure_ascii=False, separators=(",", ":"))


@dataclass(eq=False)
class Batch:
    """One poll's changed tags, encoded at most once however many clients send it.

    The message names the good quality and the time of the poll once; a tag is sent as its value
    alone when it has both, and with its own `q` and `t` otherwise (stale, lost, or an earlier
    poll's in a merged batch): half the bytes of every tag spelled out."""

    tags: dict[str, dict[str, Any]]
    t: int
    _text: str | None = None

    def text(self) -> str:
        if self._text is None:
            t, good = self.t, str(Quality.GOOD)
            tags = {
                name: {"v": s["v"]} if s["t"] == t and s["q"] == good else s for name, s in self.tags.items()
            }
            self._text = encode({"type": "tags", "q": good, "t": t, "tags": tags})
        return self._text


@dataclass(eq=False)
class Subscriber:
    """One WebSocket client's pending updates: the batches it has not sent yet, shared with the
    other clients. A client sends each batch's one encoding, in order, so every change reaches it;
    one that falls more than MAX_BATCHES behind has them merged into one message of its own (the
    latest state of every tag that changed), so a slow client holds a bounded backlog."""

    batches: list[Batch] = field(default_factory=list)
    alarms: list[dict[str, Any]] | None = None
    plc: dict[str, Any] | None = None
    event: asyncio.Event = field(default_factory=asyncio.Event)

    def push(self, batch: Batch) -> None:
        self.batches.append(batch)
        if len(self.batches) > MAX_BATCHES:
            self.batches = [merged(self.batches)]
        self.event.set()

    def take(self) -> list[str]:
        messages = [batch.text() for batch in self.batches]
        self.batches = []
        if self.alarms is not None:
            messages.append(encode({"type": "alarms", "alarms": self.alarms}))
            self.alarms = None
        if self.plc is not None:
            messages.append(encode({"type": "plc", "plc": self.plc}))
            self.plc = None
        return messages


def merged(batches: list[Batch]) -> Batch:
    """The batches as one, oldest first, so each tag keeps its latest state."""
    tags: dict[str, dict[str, Any]] = {}
    for batch in batches:
        tags.update(batch.tags)
    return Batch(tags, batches[-1].t)


class Hmi:
    def __init__(self, settings: Settings) -> None:
        self.settings = settings
        config = settings.config
        self.db = TagDB()
        store = open_db(settings.data / "hmi.sqlite", "")
        self.users = Users(store, config.idle_min * 60)
        self.audit = Audit(store)
        self.throttle = LoginThrottle(settings.data / "hmi.sqlite", Policy.of(config))
        self.historian = open_historian(config, settings.data)
        self.alarms = Alarms(
            store, builtin_points(settings.plant is not None, config.mimic.kind) + points_from(config.alarms)
        )
        self.engineering = EngineeringClient(settings.api, settings.api_token_file) if settings.api else None
        self.api_link = LinkLog(log, f"the engineering API at {settings.api} answers again")
        self.subscribers: set[Subscriber] = set()
        self.plc_poller = DevicePoller(
            "plc", settings.plc, self.db, config.plc_ms, config.timeout_ms, self.on_poll, config.stale_ms
        )
        self.pollers = [self.plc_poller]
        self.rig: Rig | None = None
        if settings.plant is not None:
            self.db.set_device("rig", rig_tags(config.mimic.kind), config.display, RIG_GAP)
            rig_poller = DevicePoller(
                "rig",
                settings.plant,
                self.db,
                config.plant_ms,
                config.timeout_ms,
                self.on_poll,
                config.stale_ms,
            )
            self.pollers.append(rig_poller)
            self.rig = Rig(rig_poller)
        self.api_status: dict[str, Any] | None = None
        self.plc = self._plc_state()
        self._tasks: list[asyncio.Task] = []
        self._spawned: set[asyncio.Task] = set()

    # ---- life ----------------------------------------------------------------------------------------

    async def start(self) -> None:
        self._tasks = [asyncio.create_task(self._start_plc()), asyncio.create_task(self._flush_loop())]
        self._tasks += [asyncio.create_task(p.run()) for p in self.pollers[1:]]
        if self.engineering is not None:
            self._tasks.append(asyncio.create_task(self._status_loop()))

    def spawn(self, coroutine: Coroutine[Any, Any, None]) -> None:
        """Run a short job in the background (the loop keeps only weak references to tasks)."""
        task = asyncio.create_task(coroutine)
        self._spawned.add(task)
        task.add_done_callback(self._spawned.discard)

    async def stop(self) -> None:
        for poller in self.pollers:
            poller.stop()
        tasks = [*self._tasks, *self._spawned]
        for task in tasks:
            task.cancel()
        if tasks:
            _done, pending = await asyncio.wait(tasks, timeout=STOP_TIMEOUT_S)
            for task in pending:
                log.warning("stopping: %s did not end in %.0f s", task.get_coro(), STOP_TIMEOUT_S)
        try:
            await self.historian.flush(now_ms())
        except Exception as exc:
            log.warning("historian: the last samples could not be written (%s)", exc)
        self.historian.close()
        if self.engineering is not None:
            await self.engineering.close()

    async def _start_plc(self) -> None:
        """The PLC's map (file, or the API until it answers), then poll it."""
        backoff, bad_map = Backoff(), LinkLog(log, "the PLC's tag map is loaded")
        while True:
            try:
                defs = await self.load_map()
                break
            except UpstreamError as exc:  # the same link as the status loop's: one line for both
                self.api_link.failed(str(exc))
            except TagListError as exc:
                bad_map.failed(str(exc))
            await asyncio.sleep(backoff.delay())
        bad_map.succeeded()
        self.set_plc_map(defs)
        await self.plc_poller.run()

    async def load_map(self) -> list[DeviceTag]:
        if self.settings.tags_file is not None:
            return load_tag_list(self.settings.tags_file)
        if self.engineering is None:
            raise TagListError("no tag list: give --tags FILE or --api URL")
        return await self.engineering.tag_map()

    def set_plc_map(self, defs: list[DeviceTag]) -> None:
        self.db.set_device("plc", defs, self.settings.config.display, PLC_GAP)

    async def reload_map(self) -> None:
        """After a deploy: the runtime's map may have changed (a file-given list stays as it is)."""
        if self.settings.tags_file is None and self.engineering is not None:
            with contextlib.suppress(UpstreamError, TagListError):
                self.set_plc_map(await self.engineering.tag_map())

    async def _flush_loop(self) -> None:
        """A full disk or a database restarting must not stop the HMI: the samples stay pending and
        the log says once that writing failed, and once that it works again."""
        failing = False
        while True:
            await asyncio.sleep(FLUSH_PERIOD_S)
            try:
                await self.historian.flush(now_ms())
            except Exception as exc:
                if not failing:
                    log.warning("historian: writing samples failed (%s); trying again every second", exc)
                failing = True
            else:
                if failing:
                    log.warning("historian: samples are written again")
                failing = False

    async def _status_loop(self) -> None:
        """The runtime's status every second while the API answers; with backoff while it does not."""
        assert self.engineering is not None
        backoff = Backoff()
        while True:
            try:
                reply = await self.engineering.call("GET", "/api/status")
                self.api_status = reply.body if reply.status == 200 else None
                self.api_link.succeeded()
                backoff.reset()
                delay = STATUS_PERIOD_S
            except UpstreamError as exc:
                self.api_status = None
                self.api_link.failed(str(exc))
                delay = backoff.delay()
            self._publish_plc()
            await asyncio.sleep(delay)

    # ---- poll results --------------------------------------------------------------------------------

    def on_poll(self, device: str, changed: list[Tag]) -> None:
        now = now_ms()
        if self.poller(device).connected:
            samples = [
                (t.name, float(t.value) if t.quality is Quality.GOOD and t.value is not None else None)
                for t in self.db.tags.values()
                if t.device == device and t.display.trend
            ]
            self.historian.record(now, samples)
        links = {p.name: p.connected for p in self.pollers if p.known}
        if self.alarms.evaluate(self.db, links, now):
            self.publish_alarms()
        if changed:
            batch = Batch({t.name: t.state() for t in changed}, max(t.time_ms for t in changed))
            for sub in self.subscribers:
                sub.push(batch)
        if device == "plc":
            self._publish_plc()

    def publish_alarms(self) -> None:
        active = self.alarms.active()
        for sub in self.subscribers:
            sub.alarms = active
            sub.event.set()

    def _plc_state(self) -> dict[str, Any]:
        state = "UNKNOWN"
        tag = self.db.get("_PLC.STATE")
        if self.api_status is not None:
            state = str(self.api_status.get("state", "UNKNOWN"))
        elif tag is not None and tag.quality is Quality.GOOD:
            state = PLC_STATES.get(int(tag.value or 0), "UNKNOWN")
        if not self.plc_poller.connected:
            comm = Quality.COMM_LOST
        elif tag is not None:
            comm = tag.quality
        else:
            comm = Quality.GOOD
        return {
            "state": state,
            "comm": str(comm),
            "api": self.api_status is not None,
            "status": self.api_status,
        }

    def _publish_plc(self) -> None:
        plc = self._plc_state()
        if _without_clock(plc) == _without_clock(self.plc):
            return
        self.plc = plc
        for sub in self.subscribers:
            sub.plc = plc
            sub.event.set()

    def snapshot(self) -> dict[str, Any]:
        return {
            "type": "snapshot",
            "tags": {t.name: t.state() for t in self.db.tags.values()},
            "alarms": self.alarms.active(),
            "plc": self.plc,
        }

    def poller(self, device: str) -> DevicePoller:
        return next(p for p in self.pollers if p.name == device)


def _without_clock(plc: dict[str, Any]) -> dict[str, Any]:
    status = plc.get("status")
    if isinstance(status, dict):
        status = {k: v for k, v in status.items() if k != "uptime_s"}
    return {**plc, "status": status}
