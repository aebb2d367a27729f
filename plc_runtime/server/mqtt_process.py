"""The MQTT publisher's own process (`python -m plc_runtime.server.mqtt_process`): the tags to a broker.

Started by server/mqtt_tags.py, fed exactly as the Modbus tag server's process is (tag_process.py):
the tag map on stdin after each deploy, the tables through shared memory, every accepted write
passed back as a JSON line on stdout and applied by the scan like a Modbus write. paho-mqtt runs
its network loop in a thread of its own and reconnects with backoff; this process's main thread
reads the tables every publish period, publishes what changed and handles the commands received,
so the scan never waits for the network.

Sparkplug B (Eclipse Sparkplug 3.0.0): the edge node `<group_id>/<edge_node>` with one device,
PLC, whose metrics are the tags. On each connection: NDEATH registered as the Will with the
connection's bdSeq (0..255, one more per connection), then NBIRTH (seq 0, bdSeq, Node
Control/Rebirth, PLC/State) and DBIRTH (every tag: name, alias, datatype, value); after that DDATA
with aliases only, for the tags that changed (beyond their deadband), at most once per period,
and NDATA when PLC/State changes. The device dies (DDEATH) when the PLC leaves RUN and is born
again (DBIRTH) when it is back; the node stays born. An NCMD Node Control/Rebirth = true
publishes the births again; a DCMD writes tags through the tag image's check (writable tags
only). JSON: one retained topic `plclab/<bench>/<tag>` per tag, its value as JSON; writes on
`plclab/<bench>/<tag>/set`.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import queue
import ssl
import struct
import threading
import time
from dataclasses import dataclass, field
from typing import Any, cast

import paho.mqtt.client as mqtt
from google.protobuf.message import DecodeError

from modbus_server.server import RateLimitedLog
from plc_runtime.io.shared import Segment, helper_config, messages, say
from plc_runtime.modbus_tables import Table
from plc_runtime.server import sparkplug_b_pb2 as spb
from plc_runtime.server.mqtt_tags import MqttProcessConfig
from plc_runtime.server.tag_process import SharedTags, area_sizes
from plc_runtime.server.tagimage import TagImage, encode
from plc_runtime.server.tagmap import TagDef

LOG = logging.getLogger("plclab.mqtt")
NAMESPACE = "spBv1.0"
KEEPALIVE_S = 30
BACKOFF_MIN_S, BACKOFF_MAX_S = 1, 30  # reconnect delays: doubling from the first to the last
REBIRTH = "Node Control/Rebirth"
PLC_STATE = "PLC/State"
STATE_TAG = "_PLC.STATE"
STATE_NAMES = {0: "STOP", 1: "RUN", 2: "FAULT"}
NODE_ALIASES = {REBIRTH: 1, PLC_STATE: 2}  # the device's tags follow, from FIRST_ALIAS in map order
FIRST_ALIAS = 3

T = spb  # the DataType enum's values, as the generated module names them (T.Boolean, ...)
# IEC 61131-3 type -> Sparkplug B datatype (TIME: its DINT milliseconds, as over Modbus and OPC UA).
DATATYPES: dict[str, int] = {
    "BOOL": T.Boolean,
    "SINT": T.Int8,
    "INT": T.Int16,
    "DINT": T.Int32,
    "LINT": T.Int64,
    "USINT": T.UInt8,
    "UINT": T.UInt16,
    "UDINT": T.UInt32,
    "ULINT": T.UInt64,
    "BYTE": T.UInt8,
    "WORD": T.UInt16,
    "DWORD": T.UInt32,
    "LWORD": T.UInt64,
    "REAL": T.Float,
    "LREAL": T.Double,
    "TIME": T.Int32,
    "LTIME": T.Int64,
}
# The signed datatypes' widths: their values are sent in two's complement.
BITS: dict[int, int] = {T.Int8: 8, T.Int16: 16, T.Int32: 32, T.Int64: 64}


def set_value(metric: Any, datatype: int, value: bool | int | float | str) -> None:
    """The value into the metric's field for its datatype (a signed integer as two's complement)."""
    if datatype == T.Boolean:
        metric.boolean_value = bool(value)
    elif datatype == T.Float:
        metric.float_value = float(value)
    elif datatype == T.Double:
        metric.double_value = float(value)
    elif datatype == T.String:
        metric.string_value = str(value)
    else:
        number = int(value)
        if datatype in BITS and number < 0:
            number += 1 << BITS[datatype]
        if datatype in (T.Int64, T.UInt64):
            metric.long_value = number
        else:
            metric.int_value = number


def metric_value(metric: Any, datatype: int) -> bool | int | float:
    """A command's value for a tag of `datatype`; ValueError when the metric holds another kind."""
    kind = metric.WhichOneof("value")
    if datatype == T.Boolean:
        if kind != "boolean_value":
            raise ValueError("a BOOL tag takes boolean_value")
        return bool(metric.boolean_value)
    if datatype in (T.Float, T.Double):
        if kind not in ("float_value", "double_value", "int_value", "long_value"):
            raise ValueError("a REAL or LREAL tag takes float_value or double_value")
        return float(getattr(metric, kind))
    if kind not in ("int_value", "long_value"):
        raise ValueError("an integer tag takes int_value or long_value")
    number = int(getattr(metric, kind))
    bits = BITS.get(datatype)
    if bits is not None:  # two's complement of the type's width, or of the whole field's
        width = 64 if kind == "long_value" else 32 if number >= 1 << bits else bits
        if number >= 1 << (width - 1):
            number -= 1 << width
    return number


def words(tag: TagDef, value: bool | int | float) -> list[int] | list[bool]:
    """A value for one tag as the words the tag image's write takes (which checks SINT, USINT and
    BYTE's narrower range); struct.error when not even the words can hold it."""
    return [bool(value)] if tag.table.bits else encode(tag, value)


def timestamp_ms() -> int:
    return int(time.time() * 1000)


@dataclass
class Edge:
    """One MQTT session after another: births, data on change, commands."""

    config: MqttProcessConfig
    tags: SharedTags
    client: mqtt.Client
    events: queue.SimpleQueue = field(default_factory=queue.SimpleQueue)
    refused: RateLimitedLog = field(default_factory=lambda: RateLimitedLog(LOG))
    bdseq: int = 0  # the Will's, of the connection under way (paho's thread keeps it)
    session: int = 0  # the bdSeq of the connection the births were made for (the main thread's)
    seq: int = 0
    online: bool = False
    birth_due: bool = False
    generation: int | None = None  # of the map born last
    aliases: dict[int, TagDef] = field(default_factory=dict)
    names: dict[str, TagDef] = field(default_factory=dict)
    last: dict[str, bool | int | float | None] = field(default_factory=dict)  # tag -> published last
    state: str | None = None  # PLC/State published last
    device_alive: bool = False  # the PLC device's DBIRTH published, and no DDEATH since

    @property
    def sparkplug(self) -> bool:
        return self.config.mode == "sparkplug"

    def topic(self, kind: str, device: bool = False) -> str:
        node = f"{NAMESPACE}/{self.config.group_id}/{kind}/{self.config.edge_node}"
        return f"{node}/{self.config.device}" if device else node

    @property
    def bench(self) -> str:
        return f"plclab/{self.config.edge_node}"

    # ---- paho's thread -------------------------------------------------------------------------

    def will(self) -> None:
        if self.sparkplug:
            death = spb.Payload()
            metric = death.metrics.add(name="bdSeq", datatype=T.UInt64, timestamp=timestamp_ms())
            metric.long_value = self.bdseq
            self.client.will_set(self.topic("NDEATH"), death.SerializeToString(), qos=1, retain=False)
        else:
            self.client.will_set(self.bench, "offline", qos=1, retain=True)

    def on_connect(self, client: mqtt.Client, userdata: object, flags: Any, reason: Any, props: Any) -> None:
        if reason.is_failure:
            self.refused(logging.WARNING, ("connect", str(reason)),
                         f"mqtt: {self.where} refused the connection: {reason}")  # fmt: skip
            return
        if self.sparkplug:
            client.subscribe([(self.topic("NCMD"), 1), (self.topic("DCMD", device=True), 1)])
        else:
            client.subscribe(f"{self.bench}/+/set", qos=1)
        self.events.put(("connected", self.bdseq))

    def on_disconnect(
        self, client: mqtt.Client, userdata: object, flags: Any, reason: Any, props: Any
    ) -> None:
        """The next connection is a new session: a new bdSeq in its Will (Sparkplug 3.0)."""
        self.bdseq = (self.bdseq + 1) % 256
        self.will()
        self.events.put(("disconnected", str(reason)))

    def on_connect_fail(self, client: mqtt.Client, userdata: object) -> None:
        """No TCP connection (the broker down, a wrong host): one line per try, tries 1 to 30 s apart."""
        self.refused(logging.WARNING, ("reach", ""), f"mqtt: cannot reach {self.where}; trying again")

    def on_message(self, client: mqtt.Client, userdata: object, message: mqtt.MQTTMessage) -> None:
        self.events.put(("message", message.topic, message.payload))

    @property
    def where(self) -> str:
        return f"the broker at {self.config.host}:{self.config.port}"

    # ---- the main thread -----------------------------------------------------------------------

    def step(self) -> None:
        """One period: new maps and tables, the events since the last, then births or changes."""
        for table in Table:
            self.tags.refresh(table)
        while True:
            try:
                event = self.events.get_nowait()
            except queue.Empty:
                break
            self.handle(event)
        if self.tags.image.generation is None or not self.online:
            return
        if self.tags.image.generation != self.generation:
            self.birth_due = True
        if self.birth_due:
            self.births()
        else:
            self.changes()

    def handle(self, event: tuple) -> None:
        kind = event[0]
        if kind == "connected":
            self.online, self.birth_due, self.session = True, True, event[1]
            LOG.warning("mqtt: connected to %s (%s)", self.where,
                        f"bdSeq {event[1]}" if self.sparkplug else self.bench)  # fmt: skip
        elif kind == "disconnected":
            if self.online:
                LOG.warning("mqtt: lost %s (%s); reconnecting", self.where, event[1])
            self.online = False
        elif kind == "message":
            self.command(event[1], event[2])

    def next_seq(self) -> int:
        seq, self.seq = self.seq, (self.seq + 1) % 256
        return seq

    def births(self) -> None:
        """NBIRTH and DBIRTH (Sparkplug), or every tag's retained value (JSON), from the map served now."""
        self.birth_due = False
        previous = set(self.names)
        self.generation = self.tags.image.generation
        served = [t for t in self.tags.image.tags if t.type in DATATYPES]
        self.names = {t.name: t for t in served}
        self.aliases = {FIRST_ALIAS + i: t for i, t in enumerate(served)}
        values = {t.name: self.tags.value(t) for t in served}
        self.last = dict(values)
        self.state = self.plc_state()
        if not self.sparkplug:
            for gone in previous - set(self.names):  # a deploy removed it: no stale retained value
                self.client.publish(f"{self.bench}/{gone}", b"", qos=1, retain=True)
            self.client.publish(self.bench, "online", qos=1, retain=True)
            for name, value in values.items():
                self.client.publish(f"{self.bench}/{name}", json.dumps(value), qos=1, retain=True)
            return
        now = timestamp_ms()
        self.seq = 0
        self.device_alive = False
        node = spb.Payload(timestamp=now, seq=self.next_seq())
        metric = node.metrics.add(name="bdSeq", datatype=T.UInt64, timestamp=now)
        metric.long_value = self.session
        metric = node.metrics.add(
            name=REBIRTH, alias=NODE_ALIASES[REBIRTH], datatype=T.Boolean, timestamp=now
        )
        metric.boolean_value = False
        self.add_state(node, now, birth=True)
        self.client.publish(self.topic("NBIRTH"), node.SerializeToString(), qos=0)
        if running(self.state):
            self.device_birth(values, now)

    def device_birth(self, values: dict[str, bool | int | float | None], now: int) -> None:
        """DBIRTH: every tag with its name, alias, datatype and value; DDATA may follow."""
        device = spb.Payload(timestamp=now, seq=self.next_seq())
        for alias, tag in self.aliases.items():
            metric = device.metrics.add(
                name=tag.metric, alias=alias, datatype=DATATYPES[tag.type], timestamp=now
            )
            value = values[tag.name]
            if value is None:
                metric.is_null = True
            else:
                set_value(metric, DATATYPES[tag.type], value)
        self.client.publish(self.topic("DBIRTH", device=True), device.SerializeToString(), qos=0)
        self.last, self.device_alive = dict(values), True

    def status(self) -> None:
        """NDATA when PLC/State changes; DDEATH when the PLC leaves RUN (its values are not the
        program's then), DBIRTH again, with the values of that moment, when it is back in RUN."""
        state = self.plc_state()
        if state == self.state:
            return
        self.state = state
        now = timestamp_ms()
        node = spb.Payload(timestamp=now, seq=self.next_seq())
        self.add_state(node, now, birth=False)
        self.client.publish(self.topic("NDATA"), node.SerializeToString(), qos=0)
        if running(state) == self.device_alive:
            return
        if self.device_alive:
            self.device_alive = False
            death = spb.Payload(timestamp=now, seq=self.next_seq())
            self.client.publish(self.topic("DDEATH", device=True), death.SerializeToString(), qos=0)
        else:
            self.device_birth({t.name: self.tags.value(t) for t in self.aliases.values()}, now)

    def plc_state(self) -> str | None:
        tag = self.tags.image.find(STATE_TAG)
        value = self.tags.value(tag) if tag is not None else None
        return None if value is None else STATE_NAMES.get(int(value), str(value))

    def add_state(self, payload: Any, now: int, birth: bool) -> None:
        metric = payload.metrics.add(alias=NODE_ALIASES[PLC_STATE], timestamp=now)
        if birth:
            metric.name, metric.datatype = PLC_STATE, T.String
        if self.state is None:
            metric.is_null = True
        else:
            metric.string_value = self.state

    def changes(self) -> None:
        """The tags whose value moved beyond their deadband since published last, in one message."""
        if self.sparkplug:
            self.status()
            if not self.device_alive:
                return
        changed: list[tuple[int, TagDef, bool | int | float]] = []
        for alias, tag in self.aliases.items():
            value = self.tags.value(tag)
            last = self.last.get(tag.name)
            if value == last or value is None:
                continue
            band = 0.0 if isinstance(value, bool) else self.config.deadband.get(tag.name, 0.0)
            if band and isinstance(last, int | float) and abs(value - last) <= band:
                continue
            self.last[tag.name] = value
            changed.append((alias, tag, value))
        if not self.sparkplug:
            for _, tag, new in changed:
                self.client.publish(f"{self.bench}/{tag.name}", json.dumps(new), qos=1, retain=True)
            return
        now = timestamp_ms()
        if changed:
            data = spb.Payload(timestamp=now, seq=self.next_seq())
            for alias, tag, new in changed:
                metric = data.metrics.add(alias=alias, timestamp=now)
                set_value(metric, DATATYPES[tag.type], new)
            self.client.publish(self.topic("DDATA", device=True), data.SerializeToString(), qos=0)

    # ---- commands ------------------------------------------------------------------------------

    def command(self, topic: str, payload: bytes) -> None:
        if not self.sparkplug:
            name = topic.removeprefix(f"{self.bench}/").removesuffix("/set")
            try:
                value = json.loads(payload)
            except ValueError:
                self.refuse(name, "its payload is not a JSON value")
                return
            if isinstance(value, str) or not isinstance(value, bool | int | float):
                self.refuse(name, f"{payload[:40]!r} is not a JSON number or true/false")
                return
            self.write(name, value)
            return
        message = spb.Payload()
        try:
            message.ParseFromString(payload)
        except DecodeError:
            self.refuse(topic, "the payload is not a Sparkplug B payload")
            return
        if topic == self.topic("NCMD"):
            for metric in message.metrics:
                if (metric.name == REBIRTH or metric.alias == NODE_ALIASES[REBIRTH]) and metric.boolean_value:
                    LOG.warning("mqtt: rebirth asked for (NCMD %s)", REBIRTH)
                    self.birth_due = True
            return
        for metric in message.metrics:
            tag = self.aliases.get(metric.alias) if metric.HasField("alias") else None
            if tag is None and metric.name:
                tag = self.names.get(metric.name.replace("/", "."))
            if tag is None:
                self.refuse(metric.name or f"alias {metric.alias}", "no such metric in the DBIRTH")
                continue
            try:
                value = metric_value(metric, DATATYPES[tag.type])
            except ValueError as exc:
                self.refuse(tag.name, str(exc))
                continue
            self.write(tag.name, value)

    def write(self, name: str, value: bool | int | float) -> None:
        """Through the tag image's check, as a Modbus write is, to the runtime at the next scan."""
        tag = self.names.get(name)
        if tag is None:
            self.refuse(name, "no such tag")
            return
        if not tag.writable:
            self.refuse(name, "the tag is read-only")
            return
        if tag.type == "BOOL" and not isinstance(value, bool):
            self.refuse(name, "a BOOL tag takes true or false")
            return
        if tag.type not in ("REAL", "LREAL") and (isinstance(value, float) and not value.is_integer()):
            self.refuse(name, f"a {tag.type} tag takes an integer, got {value}")
            return
        try:
            encoded = words(tag, value if tag.type in ("REAL", "LREAL", "BOOL") else int(value))
        except (struct.error, OverflowError):
            self.refuse(name, f"{value} does not fit its type {tag.type}")
            return
        if self.tags.write(tag.table, tag.address, cast(list, encoded)) is not None:
            self.refuse(name, f"{value} does not fit its type {tag.type}")

    def refuse(self, name: str, why: str) -> None:
        """One line per tag and interval (RateLimitedLog): a flood of bad commands is not a flood of lines."""
        self.refused(logging.WARNING, ("write", name), f"mqtt: write to {name} refused: {why}")


def running(state: str | None) -> bool:
    """Whether the PLC device is alive: in RUN, or before the first scan has told its state."""
    return state not in ("STOP", "FAULT")


def make_client(config: MqttProcessConfig, password: str | None) -> mqtt.Client:
    client = mqtt.Client(
        mqtt.CallbackAPIVersion.VERSION2, client_id=config.client_id, clean_session=True,
        protocol=mqtt.MQTTv311,
    )  # fmt: skip
    if config.username:
        client.username_pw_set(config.username, password)
    if config.tls:
        client.tls_set(
            ca_certs=config.ca_file, cert_reqs=ssl.CERT_REQUIRED if config.verify else ssl.CERT_NONE
        )
        client.tls_insecure_set(not config.verify)
    client.reconnect_delay_set(BACKOFF_MIN_S, BACKOFF_MAX_S)
    return client


def serve(config: MqttProcessConfig, tags: SharedTags) -> None:
    incoming: queue.SimpleQueue = queue.SimpleQueue()
    closed = threading.Event()

    def read_messages() -> None:
        for message in messages():
            incoming.put(message)
        closed.set()
        incoming.put(("closed", None))  # the runtime went before it sent the password

    threading.Thread(target=read_messages, name="mqtt-map", daemon=True).start()
    say("ready")
    kind, password = cast(tuple, incoming.get())  # the first message: the password (or None)
    if kind != "password":
        return
    try:
        client = make_client(config, password)
    except (OSError, ValueError) as exc:  # an unreadable CA file, a TLS setting the library refuses
        LOG.error("mqtt: cannot set up the connection to %s:%s: %s", config.host, config.port, exc)
        closed.wait()
        return
    edge = Edge(config, tags, client)
    client.on_connect, client.on_connect_fail = edge.on_connect, edge.on_connect_fail
    client.on_disconnect, client.on_message = edge.on_disconnect, edge.on_message
    edge.will()
    client.connect_async(config.host, config.port, KEEPALIVE_S)
    client.loop_start()
    try:
        while not closed.is_set():
            while not incoming.empty():
                kind, *rest = cast(tuple, incoming.get())
                if kind == "map":
                    generation, map_, error = rest
                    tags.offer(map_, generation, error)
            edge.step()
            edge.refused.flush()
            closed.wait(config.publish_s)
    finally:
        goodbye(edge)


def goodbye(edge: Edge) -> None:
    """An intentional disconnect publishes the death itself (the broker sends no Will then)."""
    client = edge.client
    if edge.online:
        if edge.sparkplug:
            death = spb.Payload()
            metric = death.metrics.add(name="bdSeq", datatype=T.UInt64, timestamp=timestamp_ms())
            metric.long_value = edge.session
            info = client.publish(edge.topic("NDEATH"), death.SerializeToString(), qos=1)
        else:
            info = client.publish(edge.bench, "offline", qos=1, retain=True)
        with contextlib.suppress(RuntimeError, ValueError):  # not sent: the Will is the death then
            info.wait_for_publish(2.0)
    client.disconnect()
    client.loop_stop()
    edge.refused.flush(everything=True)


def main() -> None:
    logging.basicConfig(level=logging.WARNING, format="%(message)s")  # the runtime's stderr
    if hasattr(os, "setpriority"):
        os.setpriority(os.PRIO_PROCESS, 0, 0)  # normal priority, whatever the runtime's (tag_process)
    config = helper_config()
    assert isinstance(config, MqttProcessConfig)
    segment = Segment(area_sizes(), config.segment)
    try:
        serve(config, SharedTags(TagImage(config.settings), segment.areas, None))
    finally:
        segment.close()


if __name__ == "__main__":  # run the package's copy, whose classes the pickled config names
    from plc_runtime.server.mqtt_process import main as package_main

    package_main()
