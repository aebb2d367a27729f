"""Clients of the other boxes beyond tag polling: the runtime's engineering API and the rig's instructor I/O.

The API's bodies and status codes are passed through as they are (its errors are already one
sentence in `detail`, a refused deploy keeps its path:line:col diagnostics); a runtime that does
not answer becomes one sentence naming its address. Every request carries the runtime's API token:
PLCLAB_API_TOKEN, else the first word of the token file (`plclab hmi --api-token-file`), read at
each request so that a runtime that makes its token after the HMI started is still reached.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote

import httpx

from hmi_web.errors import BadPath, Unreachable
from hmi_web.poller import DevicePoller
from hmi_web.tagdb import DeviceTag, parse_json

TOKEN_ENV = "PLCLAB_API_TOKEN"
# The rig's instructor registers and coils (docs/plant-io.md): push sizes and self-clearing commands.
RIG_RESET_COIL = 1
RIG_PUSH = {"rod": (2, 1), "cart": (3, 2)}  # what -> (command coil, size register)
MILLI = 1000  # sizes travel in thousandths: mrad/s (rod), mN (cart), ms (cart duration)
RIG_CART_DURATION_HR = 3
RIG_TAGS = (
    DeviceTag("RIG.END_STOP_NEG", "BOOL", "ro", "discrete_input", 0, 1),
    DeviceTag("RIG.END_STOP_POS", "BOOL", "ro", "discrete_input", 1, 1),
    DeviceTag("RIG.ROD_FELL", "BOOL", "ro", "discrete_input", 2, 1),
    DeviceTag("RIG.LOST_MASTER", "BOOL", "ro", "discrete_input", 3, 1),
    DeviceTag("RIG.X", "REAL", "ro", "input_register", 100, 2),
    DeviceTag("RIG.THETA", "REAL", "ro", "input_register", 104, 2),
    DeviceTag("RIG.VOLTS", "REAL", "ro", "input_register", 108, 2),
)
# The panel rig (plclab plant --rig panel, docs/plant-io.md): its output coils, the operator's coils
# from C100, its contacts and its counters; a test compares these with plant_sim's map.
PANEL_OUTPUTS: tuple[str, ...] = (
    "MOTOR",
    "LAMP_RUN",
    "LAMP_FAULT",
    "PRESS",
    "LIGHT_RED",
    "LIGHT_YELLOW",
    "LIGHT_GREEN",
    "WALK",
    "CONVEYOR",
    "LAMP_FULL",
)
PANEL_HANDS_BASE = 100
PANEL_INPUTS = (  # what the operator (or the instructor) does to the panel: coil PANEL_HANDS_BASE + index
    "start_pressed",
    "stop_pressed",
    "left_pressed",
    "right_pressed",
    "walk_pressed",
    "reset_pressed",
    "selector_on",
    "estop_pressed",
    "overload_reset",
    "overcurrent",
    "jam",
)
PANEL_CONTACTS: tuple[str, ...] = (
    "START",
    "STOP_NO",
    "STOP_NC",
    "OVERLOAD",
    "LEFT_HAND",
    "RIGHT_HAND",
    "SELECTOR",
    "ESTOP_OK",
    "WALK_BUTTON",
    "PHOTO_EYE",
    "RESET",
    "MOTOR_RUNNING",
    "CONVEYOR_RUNNING",
    "LOST_MASTER",
)
PANEL_COUNTERS: tuple[str, ...] = (
    "PARTS_DELIVERED",
    "PARTS_ON_BELT",
    "OVERLOAD_HEAT_MS",
    "BELT_LENGTH_MM",
    "PHOTO_EYE_MM",
    "PART_LENGTH_MM",
)
PANEL_PART_SLOTS = 8  # IR10.. the parts' positions in mm, 65535: none
PANEL_TAGS = (
    *(DeviceTag(f"RIG.{n}", "BOOL", "ro", "coil", i, 1) for i, n in enumerate(PANEL_OUTPUTS)),
    *(
        DeviceTag(f"RIG.{n.upper()}", "BOOL", "ro", "coil", PANEL_HANDS_BASE + i, 1)
        for i, n in enumerate(PANEL_INPUTS)
    ),
    *(DeviceTag(f"RIG.{n}", "BOOL", "ro", "discrete_input", i, 1) for i, n in enumerate(PANEL_CONTACTS)),
    *(DeviceTag(f"RIG.{n}", "UINT", "ro", "input_register", i, 1) for i, n in enumerate(PANEL_COUNTERS)),
    *(
        DeviceTag(f"RIG.PART_{i}_MM", "UINT", "ro", "input_register", 10 + i, 1)
        for i in range(PANEL_PART_SLOTS)
    ),
)
# An ECP rig's I/O module (docs/plant-io.md): no pushes, its first two coordinates in the truth block
# (rad or m), the effort in volts after its four states.
ECP_RIG_TAGS = (
    DeviceTag("RIG.LOST_MASTER", "BOOL", "ro", "discrete_input", 0, 1),
    DeviceTag("RIG.AT_STOP", "BOOL", "ro", "discrete_input", 1, 1),
    DeviceTag("RIG.Q1", "REAL", "ro", "input_register", 100, 2),
    DeviceTag("RIG.Q2", "REAL", "ro", "input_register", 102, 2),
    DeviceTag("RIG.VOLTS", "REAL", "ro", "input_register", 108, 2),
)


def rig_tags(kind: str) -> tuple[DeviceTag, ...]:
    """The rig's tags for a mimic of `kind` (hmi_web.config.Mimic.kind)."""
    return {"cart_pendulum": RIG_TAGS, "panel": PANEL_TAGS}.get(kind, ECP_RIG_TAGS)


def program_path(path: str) -> str:
    """A program file's path with its dot segments resolved (the HTTP server has decoded it already), so
    that what the HMI forwards stays under the runtime's /api/programs/; BadPath if it leaves it."""
    parts: list[str] = []
    for segment in path.split("/"):
        if segment == "..":
            if not parts:
                raise BadPath(f"the program path {path!r} leaves the project's program files")
            parts.pop()
        elif segment not in ("", "."):
            parts.append(segment)
    if not parts:
        raise BadPath(f"the program path {path!r} names no file")
    root = "/" if path.startswith("/") else ""  # a file outside the project is named by its absolute path
    return root + "/".join(parts)


def program_route(name: str) -> str:
    """The runtime's route of a program file named by `program_path`, its '/' kept, the rest quoted."""
    return f"/api/programs/{quote(name)}"


def ladder_route(name: str, instance: str | None = None) -> str:
    """The runtime's live ladder view of a program file (its '/' kept, other characters quoted)."""
    query = f"?instance={quote(instance, safe='')}" if instance else ""
    return f"{program_route(name)}/ladder{query}"


def sfc_route(name: str, pou: str | None = None, instance: str | None = None) -> str:
    """The runtime's live SFC view of a program file: one chart (`pou`) of one instance."""
    pairs = [(k, v) for k, v in (("pou", pou), ("instance", instance)) if v]
    query = "&".join(f"{k}={quote(v, safe='')}" for k, v in pairs)
    return f"{program_route(name)}/sfc" + (f"?{query}" if query else "")


def forced_route(path: str) -> str:
    """The runtime's route of one forced variable: the path quoted whole, never a dot segment."""
    if path in (".", ".."):
        raise BadPath(f"{path!r} is not a variable path")
    return f"/api/forced/{quote(path, safe='')}"


class UpstreamError(Unreachable):
    """The engineering API or the rig did not answer; the message names which and where."""


@dataclass
class ApiReply:
    status: int
    body: Any


class EngineeringClient:
    """The runtime's engineering API over HTTP, with its token (PLCLAB_API_TOKEN, else `token_file`)."""

    def __init__(self, base_url: str, token_file: Path | None = None, timeout_s: float = 10.0) -> None:
        self.base_url = base_url.rstrip("/")
        self.token_file = token_file
        self.http = httpx.AsyncClient(base_url=self.base_url, timeout=timeout_s)

    def token(self) -> str | None:
        """The token to send; None when there is none (the API then refuses changes with 401)."""
        if os.environ.get(TOKEN_ENV):
            return os.environ[TOKEN_ENV]
        if self.token_file is None:
            return None
        try:
            lines = self.token_file.read_text(encoding="utf-8").split()
        except (OSError, UnicodeDecodeError) as exc:
            reason = getattr(exc, "strerror", None) or exc
            raise UpstreamError(f"the API token file {self.token_file} cannot be read ({reason})") from None
        return lines[0] if lines else None

    async def call(self, method: str, path: str, body: Any = None) -> ApiReply:
        token = self.token()
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        try:
            response = await self.http.request(method, path, json=body, headers=headers)
        except httpx.HTTPError as exc:
            raise UpstreamError(
                f"the engineering API at {self.base_url} does not answer ({type(exc).__name__})"
            ) from None
        try:
            payload = response.json()
        except ValueError:
            payload = {"detail": f"the engineering API answered {response.status_code} without JSON"}
        return ApiReply(response.status_code, payload)

    async def tag_map(self) -> list[DeviceTag]:
        reply = await self.call("GET", "/api/tags")
        if reply.status != 200:
            raise UpstreamError(
                f"the engineering API refused the tag map: {reply.body.get('detail', reply.status)}"
            )
        return parse_json(reply.body, f"{self.base_url}/api/tags")

    async def close(self) -> None:
        await self.http.aclose()


class Rig:
    """Instructor actions on the rig's I/O module, over the rig poller's one connection."""

    def __init__(self, poller: DevicePoller) -> None:
        self.poller = poller

    async def push(self, what: str, size: float | None, duration_s: float | None) -> None:
        coil, register = RIG_PUSH[what]
        if size is not None:
            await self.poller.write("holding_register", register, [round(size * MILLI) & 0xFFFF])
        if duration_s is not None:
            await self.poller.write("holding_register", RIG_CART_DURATION_HR, [round(duration_s * MILLI)])
        await self.poller.write("coil", coil, True)

    async def reset(self) -> None:
        await self.poller.write("coil", RIG_RESET_COIL, True)

    async def panel(self, name: str, value: bool) -> None:
        """Hold or let go a panel button, turn its selector, push or twist out its emergency stop."""
        await self.poller.write("coil", PANEL_HANDS_BASE + PANEL_INPUTS.index(name), value)
