"""The runtime's MQTT publisher: paho-mqtt in a process of its own (server/mqtt_process.py).

It is the Modbus tag server's publisher (server/modbus_tags.py) starting another process, as the
OPC UA server is: the scan packs the same tables into its own shared memory and takes the writes
back through the same `drain_writes`, so a Sparkplug DCMD or a JSON `/set` write is applied at the
next scan exactly as a Modbus write is, and the scan's process holds no MQTT socket or thread.
The process connects out to a broker; it listens on no port. Optional: paho-mqtt and protobuf
come with the `mqtt` extra.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import re
from collections.abc import Mapping
from dataclasses import dataclass

from plc_runtime.io.shared import start_helper
from plc_runtime.server.modbus_tags import STOP_TIMEOUT_S, TagServer, TagServerError
from plc_runtime.server.tag_process import area_sizes
from plc_runtime.server.tagmap import TagSettings

DEVICE = "PLC"  # the Sparkplug device id of the PLC's tags, under its edge node


@dataclass(frozen=True)
class MqttProcessConfig:
    host: str
    port: int
    mode: str  # "sparkplug" or "json"
    group_id: str
    edge_node: str  # the Sparkplug edge node id; the JSON topics' <bench>
    client_id: str
    username: str | None
    tls: bool
    ca_file: str | None  # None with tls: the system's trusted CAs
    verify: bool
    publish_s: float  # at most one data message per this period
    deadband: Mapping[str, float]  # tag name -> the change that is published (else any change)
    settings: TagSettings
    segment: int  # file descriptor of the shared memory, inherited (given by MqttPublisher.start)
    device: str = DEVICE


def deadbands(catalogue: Mapping[str, float | None], project: Mapping[str, float]) -> dict[str, float]:
    """Per tag, the change that is published: the HMI catalogue's `deadband` (the one place a tag's
    engineering is described), overridden by the project file's `[mqtt.deadband]`."""
    return {name: band for name, band in catalogue.items() if band is not None} | dict(project)


def topic_name(text: str) -> str:
    """`text` as one MQTT topic level: no wildcard, separator or space (each becomes _)."""
    return re.sub(r"[/+#\s]", "_", text) or "plclab"


class MqttPublisher(TagServer):
    """`start()` connects the publisher process to the broker (in the background: a broker that is
    down is retried with backoff) until `stop()`."""

    def __init__(self, settings: TagSettings, config: MqttProcessConfig, password: str | None) -> None:
        super().__init__(settings, frozen_s=None, publish_s=config.publish_s)
        self.config, self.password = config, password

    def start(self, host: str = "", port: int = 0) -> tuple[str, int]:
        """The broker's (host, port); RuntimeError when the process does not start."""
        if self._helper is not None:
            raise RuntimeError("the MQTT publisher is already running")
        helper, segment, answer = start_helper(
            "plc_runtime.server.mqtt_process",
            "MQTT publisher",
            area_sizes(),
            lambda fd: dataclasses.replace(self.config, segment=fd),
        )
        if answer != "ready":
            helper.close(STOP_TIMEOUT_S)
            segment.close()
            raise TagServerError(f"MQTT publisher: {answer.removeprefix('error ')}")
        helper.send(("password", self.password))  # on stdin: never on a command line others can read
        self._helper, self._segment, self._sent, self._taken = helper, segment, None, 0
        self._sent_seq = 0
        self._hand_over()
        self.address = (self.config.host, self.config.port)
        return self.address


def available() -> bool:
    """Whether the `mqtt` extra (paho-mqtt, protobuf) is installed."""
    try:
        return all(importlib.util.find_spec(m) is not None for m in ("paho.mqtt", "google.protobuf"))
    except ImportError:
        return False
