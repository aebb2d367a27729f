"""The runtime's OPC UA server: asyncua in its own process (server/opcua_process.py), fed like the tag server.

It is the Modbus tag server's publisher (server/modbus_tags.py) starting another process: the scan
packs the same tables into its own shared memory and takes the writes back through the same
`drain_writes`, so an OPC UA write is applied at the next scan exactly as a Modbus write is, and
the scan's process holds no asyncua thread. Optional: asyncua comes with the `opcua` extra.

A call of Objects/PLC's Run, Stop or Restart comes back the same way, as a line naming the method
and the session's user: `control` (the runtime's start/stop/restart, as the engineering API's
routes do them) runs it on a thread of its own, never the scan's, and its answer goes back to the
server process at the next scan.
"""

from __future__ import annotations

import importlib.util
import threading
from collections import deque
from collections.abc import Callable, Mapping
from pathlib import Path

from plc_runtime.engine.hooks import RuntimeView
from plc_runtime.io.shared import start_helper
from plc_runtime.modbus_tables import Table
from plc_runtime.server.modbus_tags import STOP_TIMEOUT_S, TagServer, TagServerError
from plc_runtime.server.opcua_nodeset import METHODS, Engineering, engineering
from plc_runtime.server.tag_process import area_sizes
from plc_runtime.server.tagmap import TagSettings

# A method's name -> what it does: None when done, else the sentence why it was refused.
Control = Callable[[str, str], str | None]


class OpcUaServer(TagServer):
    """`start(host, port)` serves the tags over OPC UA until `stop()`; port 0 picks a free port."""

    def __init__(
        self,
        settings: TagSettings,
        state: Path,
        token: str,
        name: str,
        anonymous: bool = False,
        allow_none: bool = False,
        publish_s: float = 0.1,
        catalogue: Mapping[str, Engineering] | None = None,
        control: Control | None = None,
    ) -> None:
        super().__init__(settings, frozen_s=None, publish_s=publish_s)
        self.state, self.token, self.name = state, token, name
        self.anonymous, self.allow_none = anonymous, allow_none
        self.catalogue = dict(catalogue or {})  # the HMI catalogue's units and ranges, by tag
        self.control = control
        self._units: dict[str, Engineering] = {}  # of the program published last
        self._answers: deque[tuple[int, str | None]] = deque()  # method calls done, to send back

    def publish(self, view: RuntimeView) -> None:
        if view.generation != self.image.generation:  # a new program: its subranges, before its map
            self._units = engineering(view.variables(), self.catalogue)
        super().publish(view)

    def _hand_over(self, tables: tuple[Table, ...] = tuple(Table)) -> None:
        if self._helper is not None and self.image.generation not in (None, self._sent):
            self._helper.send(("units", self._units))
        super()._hand_over(tables)

    def drain_writes(self) -> list[tuple[str, object]]:
        while self._answers and self._helper is not None:
            self._helper.send(("called", *self._answers.popleft()))
        return super().drain_writes()

    def _writes_of(self, message: object) -> list[tuple[str, object]]:
        if not isinstance(message, dict):
            return super()._writes_of(message)
        method, user, call = message.get("call"), str(message.get("user")), message.get("id")
        if method in METHODS and isinstance(call, int):
            threading.Thread(target=self._call, args=(call, method, user), name="opcua-call").start()
        return []

    def _call(self, call: int, method: str, user: str) -> None:
        answer = "this runtime takes no method calls" if self.control is None else self.control(method, user)
        self._answers.append((call, answer))

    def start(self, host: str = "127.0.0.1", port: int = 4840) -> tuple[str, int]:
        from plc_runtime.server.opcua_process import OpcUaProcessConfig  # needs asyncua

        if self._helper is not None:
            raise RuntimeError("the OPC UA server is already running")
        helper, segment, answer = start_helper(
            "plc_runtime.server.opcua_process",
            "OPC UA server",
            area_sizes(),
            lambda fd: OpcUaProcessConfig(
                host, port, self.image.settings, fd, self.state, self.name,
                self.anonymous, self.allow_none, max(self.publish_s, 0.01),
            ),
        )  # fmt: skip
        if not answer.startswith("bound "):
            helper.close(STOP_TIMEOUT_S)
            segment.close()
            raise TagServerError(
                f"OPC UA server: cannot listen on {host}:{port} (the port is in use, or {host} is not an "
                "address of this host); choose another port in the project's [opcua] table"
            )
        helper.send(("token", self.token))  # on stdin: never on a command line others can read
        _, bound_host, bound_port = answer.split()
        self._helper, self._segment, self._sent, self._taken = helper, segment, None, 0
        self._hand_over()
        self.address = (bound_host, int(bound_port))
        return self.address


def available() -> bool:
    """Whether the `opcua` extra (asyncua) is installed."""
    try:
        return importlib.util.find_spec("asyncua") is not None
    except ImportError:
        return False
