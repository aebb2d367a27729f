"""The project file: which programs run, on which tasks, wired to which field devices.

`load_project(path)` reads one TOML file (format: docs/project-file.md) into frozen dataclasses.
Every mistake raises ProjectError naming the file and the key, worded for the user; paths in the
file are relative to the file itself.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, overload

from plc_runtime.lang.model import Location
from plc_runtime.modbus_tables import Table

WORD_ORDERS = ("high_first", "low_first")
# The engineering API's defaults: the HMI, a few event streams and scripts; a browser's idle keep-alive.
API_CONNECTIONS = 64
API_IDLE_S = 5.0
# A [tags] writable pattern: a variable path with * and ? (docs/tag-server.md); an [api] hosts entry:
# a host name or address, optionally with a port.
_WRITABLE = re.compile(r"[A-Za-z_*?][A-Za-z0-9_.*?\[\], ]*")
_WRITABLE_IS = 'a variable path with * and ?, e.g. "main.K?"'
_HOST = re.compile(r"(?:[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\])(?::\d{1,5})?")
_HOST_IS = 'a host name or address, e.g. "plc.example.org:8000"'


class ProjectError(ValueError):
    """A mistake in a project file: one sentence naming the file and the key."""


@dataclass(frozen=True)
class IoMap:
    """`count` consecutive PLC addresses from `plc` ↔ device `table` from `address`."""

    plc: Location
    table: Table
    address: int
    count: int

    @property
    def registers(self) -> int:
        """Device addresses covered (bits, or 16-bit registers)."""
        return self.count if self.table.bits else self.count * self.plc.words


@dataclass(frozen=True)
class FieldDevice:
    """One `[[devices]]` entry: a Modbus TCP device the I/O task exchanges the mapped addresses with."""

    name: str
    kind: str = "modbus_tcp"
    host: str = "127.0.0.1"
    port: int = 502
    unit_id: int = 1
    timeout_s: float = 0.5
    poll_ms: float = 0.0  # 0: every scan of the I/O task
    word_order: str = "high_first"
    mappings: tuple[IoMap, ...] = ()


@dataclass(frozen=True)
class TaskSettings:
    """A task's interval override (file key `interval_ms`) and watchdog (`watchdog_ms`), in µs."""

    interval_us: int | None = None
    watchdog_us: int | None = None


@dataclass(frozen=True)
class Retain:
    file: Path | None = None  # None: RETAIN variables are not persisted
    period_s: float = 5.0


@dataclass(frozen=True)
class Endpoint:
    host: str = "127.0.0.1"
    port: int = 0
    word_order: str = "high_first"  # the tag server's only, as publish_ms and writable
    publish_ms: float = 10.0  # the tag server's values are refreshed at most this often (0: every scan)
    writable: tuple[str, ...] = ()  # patterns of the non-located variables a Modbus client may write
    align32: bool = False  # the tag server's only: automatic 32- and 64-bit tags on even addresses
    max_body_kb: int = 1024  # the engineering API's only, as hosts: the largest request body it reads
    hosts: tuple[str, ...] = ()  # Host names the API answers to beyond its own address
    max_connections: int = 16  # clients served at a time (the API: a request on one more is answered 503)
    idle_timeout_s: float = 60.0  # a client that sends no (complete) request for this long is closed


@dataclass(frozen=True)
class OpcUa:
    """[opcua]: the OPC UA server (docs/opcua.md); off while `port` is None."""

    port: int | None = None
    host: str = "127.0.0.1"
    anonymous: bool = False  # anonymous = "read": anonymous sessions may read, browse, subscribe
    security: tuple[str, ...] = ("Basic256Sha256",)  # "None" too only when listed
    publish_ms: float = 100.0  # the nodes are refreshed from the scan's tables this often


OPCUA_SECURITY = ("Basic256Sha256", "None")
OPCUA_ANONYMOUS = ("off", "read")


@dataclass(frozen=True)
class Mqtt:
    """[mqtt]: the MQTT publisher (docs/mqtt.md); off while `host` is None."""

    host: str | None = None
    port: int = 1883  # 8883 is the usual port with tls
    mode: str = "sparkplug"  # "sparkplug" (Sparkplug B 3.0) or "json" (a topic per tag)
    group_id: str = "plclab"
    edge_node: str | None = None  # None: the project's name
    client_id: str | None = None  # None: "plclab-<edge_node>"
    username: str | None = None
    password: str | None = None  # better password_file: the file stays out of the project
    password_file: Path | None = None
    tls: bool = False
    ca_file: Path | None = None  # None with tls: the system's trusted CAs
    verify: bool = True  # check the broker's certificate and host name
    publish_ms: float = 100.0  # at most one data message per this period
    deadband: Mapping[str, float] = field(default_factory=dict)  # tag -> change that is published

    @property
    def on(self) -> bool:
        return self.host is not None


MQTT_MODES = ("sparkplug", "json")
# A Sparkplug id (group, edge node) or client id: no MQTT wildcard, no level separator, not empty.
_MQTT_ID = re.compile(r"[^/+#\s]+")


@dataclass(frozen=True)
class Sim:
    """The lockstep rig of `plclab sim`: which device it replaces and what the trajectory shows."""

    rig: str = "silva2013"
    device: str | None = None  # the project device it stands for (default: the first)
    setpoint: str | None = None  # program variable written as the CSV's set-point column
    plant: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)  # plant_sim overrides


@dataclass(frozen=True)
class Project:
    path: Path
    name: str
    programs: tuple[Path, ...]
    run: str | None = None
    task_interval_us: int = 10_000  # [task] interval_ms: the task of a program run without a CONFIGURATION
    watchdog_factor: float = 10.0
    realtime_priority: int = 50  # SCHED_FIFO priority of the scan thread (0: normal scheduling)
    io_task: str | None = None  # default: the task with the shortest interval
    tasks: Mapping[str, TaskSettings] = field(default_factory=dict)
    retain: Retain = Retain()
    safe_outputs: Mapping[str, bool | int | float] = field(default_factory=dict)  # "%QW0" -> value
    devices: tuple[FieldDevice, ...] = ()
    tags: Endpoint = Endpoint(port=5502)
    api: Endpoint = Endpoint(port=8000, max_connections=API_CONNECTIONS, idle_timeout_s=API_IDLE_S)
    watch: bool = True
    sim: Sim = Sim()
    opcua: OpcUa = OpcUa()
    mqtt: Mqtt = Mqtt()
    state_dir: Path | None = None  # None: `<project stem>.state` beside the project file
    strict: bool = False  # [program] strict: the compiler's warnings (W001...) are errors

    @property
    def state(self) -> Path:
        """The runtime's own files (API token, last deploy): `state_dir`, else `<stem>.state/`."""
        return self.state_dir or self.path.parent / f"{self.path.stem}.state"

    def device(self, name: str) -> FieldDevice:
        for d in self.devices:
            if d.name == name:
                return d
        known = ", ".join(d.name for d in self.devices) or "none"
        raise ProjectError(f"{self.path}: no device named {name!r} (devices: {known})")

    def with_device_address(self, name: str, host: str, port: int) -> Project:
        """The same project with one device moved (the `--device NAME=HOST:PORT` override)."""
        moved = dataclasses.replace(self.device(name), host=host, port=port)
        return dataclasses.replace(self, devices=tuple(moved if d.name == name else d for d in self.devices))

    def with_host(self, host: str) -> Project:
        """The same project with the tag server, the API and the OPC UA server bound to `host` (`--host`)."""
        return dataclasses.replace(
            self,
            tags=dataclasses.replace(self.tags, host=host),
            api=dataclasses.replace(self.api, host=host),
            opcua=dataclasses.replace(self.opcua, host=host),
        )


def load_project(path: str | Path) -> Project:
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ProjectError(f"{path}: cannot read the project file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ProjectError(f"{path}: the project file is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ProjectError(f"{path}: not valid TOML: {exc}") from None
    return _ProjectReader(path).project(data)


class _ProjectReader:
    """Checks one file's tables key by key; `where` is the dotted key being read.

    A key left out takes the dataclass's own default (`Project.task_interval_us`, `Retain.period_s`,
    ...), so each default is written once, in the dataclass.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.base = path.parent

    def fail(self, where: str, message: str) -> ProjectError:
        return ProjectError(f"{self.path}: {where}: {message}")

    def table(self, data: Any, where: str, keys: tuple[str, ...]) -> dict[str, Any]:
        if not isinstance(data, dict):
            raise self.fail(where, f"must be a table, written [{where}]")
        unknown = sorted(set(data) - set(keys))
        if unknown:
            raise self.fail(f"{where}.{unknown[0]}" if where else unknown[0],
                            f"unknown key (known keys: {', '.join(keys)})")  # fmt: skip
        return data

    def get(self, data: dict, key: str, where: str, kind: type | tuple, default: Any = None) -> Any:
        full = f"{where}.{key}" if where else key
        if key not in data:
            return default
        value = data[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if isinstance(value, bool) and bool not in kinds:
            raise self.fail(full, f"expected {_kind_name(kinds)}, got {value!r}")
        if not isinstance(value, kinds):
            raise self.fail(full, f"expected {_kind_name(kinds)}, got {value!r}")
        return (
            float(value)
            if float in kinds and isinstance(value, int) and not isinstance(value, bool)
            else value
        )

    @overload
    def positive(self, data: dict, key: str, where: str, default: float) -> float: ...
    @overload
    def positive(self, data: dict, key: str, where: str, default: None) -> float | None: ...
    def positive(self, data: dict, key: str, where: str, default: float | None) -> float | None:
        """A number > 0; a key left out gives `default` (None: the key is optional)."""
        value = self.get(data, key, where, (int, float), default)
        if value is not None and not value > 0:
            raise self.fail(f"{where}.{key}" if where else key, f"must be greater than 0, got {value}")
        return value

    @overload
    def micros(self, data: dict, key: str, where: str, default: int) -> int: ...
    @overload
    def micros(self, data: dict, key: str, where: str, default: None) -> int | None: ...
    def micros(self, data: dict, key: str, where: str, default: int | None) -> int | None:
        """A duration the file gives in ms (`interval_ms`, `watchdog_ms`) as integer µs, the one form
        the engine keeps it in from here on."""
        ms = self.positive(data, key, where, None)
        if ms is None:
            return default
        if round(ms * 1000) < 1:
            raise self.fail(f"{where}.{key}", f"must be at least 0.001 (1 µs), got {ms}")
        return round(ms * 1000)

    def port(self, data: dict, key: str, where: str, default: int) -> int:
        value = self.get(data, key, where, int, default)
        if not 0 <= value <= 65535:
            raise self.fail(f"{where}.{key}", f"a TCP port is 0..65535, got {value}")
        return value

    def project(self, data: dict) -> Project:
        top = self.table(
            data,
            "",
            ("name", "programs", "run", "task", "tasks", "io_task", "retain", "safe_outputs", "devices",
             "tags", "api", "watch", "sim", "state_dir", "opcua", "mqtt", "program"),
        )  # fmt: skip
        program = self.table(top.get("program", {}), "program", ("strict",))
        programs = self.get(top, "programs", "", list)
        if not programs or not all(isinstance(p, str) for p in programs):
            raise self.fail("programs", 'list the program files, e.g. programs = ["silva2013.st"]')
        task = self.table(
            top.get("task", {}), "task", ("interval_ms", "watchdog_factor", "realtime_priority")
        )
        priority = self.get(task, "realtime_priority", "task", int, Project.realtime_priority)
        if not 0 <= priority <= 99:
            raise self.fail("task.realtime_priority", f"is 0 (normal scheduling) or 1..99, got {priority}")
        tasks = {}
        for name, settings in self.table(top.get("tasks", {}), "tasks", tuple(top.get("tasks", {}))).items():
            where = f"tasks.{name}"
            settings = self.table(settings, where, ("interval_ms", "watchdog_ms"))
            tasks[name.upper()] = TaskSettings(
                self.micros(settings, "interval_ms", where, None),
                self.micros(settings, "watchdog_ms", where, None),
            )
        devices = tuple(self.device(d, k) for k, d in enumerate(self.get(top, "devices", "", list, [])))
        names = [d.name for d in devices]
        for name in names:
            if names.count(name) > 1:
                raise self.fail("devices", f"two devices are named {name!r}")
        self.check_overlaps(devices)
        project = Project(
            path=self.path,
            name=self.get(top, "name", "", str, self.path.stem),
            programs=tuple(self.base / p for p in programs),
            run=self.get(top, "run", "", str),
            task_interval_us=self.micros(task, "interval_ms", "task", Project.task_interval_us),
            watchdog_factor=self.positive(task, "watchdog_factor", "task", Project.watchdog_factor),
            realtime_priority=priority,
            io_task=(self.get(top, "io_task", "", str) or "").upper() or None,
            tasks=tasks,
            retain=self.retain(top.get("retain", {})),
            safe_outputs=self.safe_outputs(top.get("safe_outputs", {})),
            devices=devices,
            tags=self.endpoint(top.get("tags", {}), "tags", Project.tags, word_order=True),
            api=self.api(top.get("api", {})),
            watch=self.get(top, "watch", "", bool, Project.watch),
            sim=self.sim(top.get("sim", {}), names),
            opcua=self.opcua(top.get("opcua", {})),
            mqtt=self.mqtt(top.get("mqtt", {})),
            state_dir=self.base / state if (state := self.get(top, "state_dir", "", str)) else None,
            strict=self.get(program, "strict", "program", bool, Project.strict),
        )
        return project

    def retain(self, data: Any) -> Retain:
        data = self.table(data, "retain", ("file", "period_s"))
        file = self.get(data, "file", "retain", str)
        period = self.positive(data, "period_s", "retain", Retain.period_s)
        return Retain(self.base / file if file else None, period)

    def safe_outputs(self, data: Any) -> dict[str, bool | int | float]:
        data = self.table(data, "safe_outputs", tuple(data) if isinstance(data, dict) else ())
        out = {}
        for address, value in data.items():
            where = f"safe_outputs.{address}"
            loc = self.location(address, where)
            if loc.area != "Q":
                raise self.fail(where, "only %Q outputs have safe values")
            if isinstance(value, bool) != (loc.size == "X") or not isinstance(value, bool | int | float):
                raise self.fail(where, "a %QX bit takes true/false, a %QB/%QW/%QD/%QL a number")
            out[str(loc)] = value
        return out

    def endpoint(self, data: Any, where: str, default: Endpoint, word_order: bool = False) -> Endpoint:
        """[tags] (word_order=True: also word_order, publish_ms, writable, max_connections,
        idle_timeout_s), or [api]'s host and port; a key left out keeps `default`'s value."""
        keys: tuple[str, ...] = ("host", "port")
        if word_order:
            keys += ("word_order", "publish_ms", "writable", "max_connections", "idle_timeout_s", "align32")
        data = self.table(data, where, keys)
        order = self.get(data, "word_order", where, str, default.word_order)
        if order not in WORD_ORDERS:
            raise self.fail(f"{where}.word_order", f"is one of {', '.join(WORD_ORDERS)}, got {order!r}")
        publish = self.get(data, "publish_ms", where, (int, float), default.publish_ms)
        if not 0 <= publish <= 1000:
            raise self.fail(
                f"{where}.publish_ms", f"is 0 (every scan) or a period up to 1000 ms, got {publish}"
            )
        connections = self.get(data, "max_connections", where, int, default.max_connections)
        if not 1 <= connections <= 1024:
            raise self.fail(f"{where}.max_connections", f"is 1..1024 clients at a time, got {connections}")
        idle = self.get(data, "idle_timeout_s", where, (int, float), default.idle_timeout_s)
        if not 0 <= idle <= 86400:
            raise self.fail(
                f"{where}.idle_timeout_s", f"is 0 (never) or a time up to 86400 s (a day), got {idle}"
            )
        return dataclasses.replace(
            default,
            host=self.get(data, "host", where, str, default.host),
            port=self.port(data, "port", where, default.port),
            word_order=order,
            publish_ms=publish,
            max_connections=connections,
            idle_timeout_s=idle,
            writable=self.names(data, "writable", where, _WRITABLE, _WRITABLE_IS),
            align32=self.get(data, "align32", where, bool, default.align32),
        )

    def opcua(self, data: Any) -> OpcUa:
        """[opcua]: port (turns it on), host, anonymous ("off" or "read"), security, publish_ms."""
        data = self.table(data, "opcua", ("port", "host", "anonymous", "security", "publish_ms"))
        if "port" in data and not 1 <= self.get(data, "port", "opcua", int) <= 65535:
            raise self.fail("opcua.port", f"a TCP port is 1..65535, got {data['port']}")
        anonymous = self.get(data, "anonymous", "opcua", str, "off")
        if anonymous not in OPCUA_ANONYMOUS:
            raise self.fail("opcua.anonymous", f'is "off" or "read" (read-only browsing), got {anonymous!r}')
        security = self.get(data, "security", "opcua", list, list(OpcUa.security))
        if not security or any(p not in OPCUA_SECURITY for p in security) or "Basic256Sha256" not in security:
            raise self.fail(
                "opcua.security", f'lists "Basic256Sha256" and, only if wanted, "None"; got {security!r}'
            )
        publish = self.get(data, "publish_ms", "opcua", (int, float), OpcUa.publish_ms)
        if not 10 <= publish <= 10000:
            raise self.fail("opcua.publish_ms", f"is a period from 10 to 10000 ms, got {publish}")
        return OpcUa(
            port=data.get("port"),
            host=self.get(data, "host", "opcua", str, OpcUa.host),
            anonymous=anonymous == "read",
            security=tuple(security),
            publish_ms=publish,
        )

    def mqtt(self, data: Any) -> Mqtt:
        """[mqtt]: host (turns it on), port, mode, Sparkplug ids, credentials, tls, publish_ms, deadband."""
        keys = ("host", "port", "mode", "group_id", "edge_node", "client_id", "username", "password",
                "password_file", "tls", "ca_file", "verify", "publish_ms", "deadband")  # fmt: skip
        data = self.table(data, "mqtt", keys)
        host = self.get(data, "host", "mqtt", str)
        if host is not None and not _HOST.fullmatch(host):
            raise self.fail("mqtt.host", f'expected a host name or address, e.g. "127.0.0.1", got {host!r}')
        port = self.get(data, "port", "mqtt", int, Mqtt.port)
        if not 1 <= port <= 65535:
            raise self.fail("mqtt.port", f"a TCP port is 1..65535, got {port}")
        mode = self.get(data, "mode", "mqtt", str, Mqtt.mode)
        if mode not in MQTT_MODES:
            raise self.fail("mqtt.mode", f'is "sparkplug" or "json", got {mode!r}')
        ids = {}
        for key in ("group_id", "edge_node", "client_id"):
            value = self.get(data, key, "mqtt", str)
            if value is not None and not _MQTT_ID.fullmatch(value):
                raise self.fail(f"mqtt.{key}", f"is a name without /, +, # or spaces, got {value!r}")
            ids[key] = value
        username = self.get(data, "username", "mqtt", str)
        password = self.get(data, "password", "mqtt", str)
        password_file = self.get(data, "password_file", "mqtt", str)
        if password is not None and password_file is not None:
            raise self.fail("mqtt.password", "give password or password_file, not both")
        if (password is not None or password_file is not None) and not username:
            raise self.fail("mqtt.username", "a password needs the user name it belongs to")
        if password == "":
            raise self.fail("mqtt.password", "is empty; leave it out or give the broker's password")
        ca_file = self.get(data, "ca_file", "mqtt", str)
        tls = self.get(data, "tls", "mqtt", bool, ca_file is not None)
        if ca_file is not None and not tls:
            raise self.fail("mqtt.ca_file", "is used only with tls = true")
        publish = self.get(data, "publish_ms", "mqtt", (int, float), Mqtt.publish_ms)
        if not 10 <= publish <= 60000:
            raise self.fail("mqtt.publish_ms", f"is a period from 10 to 60000 ms, got {publish}")
        deadband = self.get(data, "deadband", "mqtt", dict, {})
        for tag, band in deadband.items():
            if isinstance(band, bool) or not isinstance(band, int | float) or band < 0:
                raise self.fail(
                    f"mqtt.deadband.{tag}", f"is a change of 0 or more in the tag's units, got {band!r}"
                )
        return Mqtt(
            host=host,
            port=port,
            mode=mode,
            group_id=ids["group_id"] or Mqtt.group_id,
            edge_node=ids["edge_node"],
            client_id=ids["client_id"],
            username=username,
            password=password,
            password_file=self.base / password_file if password_file else None,
            tls=tls,
            ca_file=self.base / ca_file if ca_file else None,
            verify=self.get(data, "verify", "mqtt", bool, Mqtt.verify),
            publish_ms=publish,
            deadband={tag.upper(): float(band) for tag, band in deadband.items()},
        )

    def api(self, data: Any) -> Endpoint:
        """[api]: host, port, max_body_kb (1..1048576), hosts, and its own connection limits."""
        keys = ("host", "port", "max_body_kb", "hosts", "max_connections", "idle_timeout_s")
        data = self.table(data, "api", keys)
        limit = self.get(data, "max_body_kb", "api", int, Project.api.max_body_kb)
        if not 1 <= limit <= 1 << 20:
            raise self.fail("api.max_body_kb", f"is a size in KB from 1 to 1048576, got {limit}")
        connections = self.get(data, "max_connections", "api", int, Project.api.max_connections)
        if not 1 <= connections <= 10000:
            raise self.fail("api.max_connections", f"is 1..10000, got {connections}")
        return dataclasses.replace(
            self.endpoint({k: v for k, v in data.items() if k in ("host", "port")}, "api", Project.api),
            max_body_kb=limit,
            hosts=self.names(data, "hosts", "api", _HOST, _HOST_IS),
            max_connections=connections,
            idle_timeout_s=self.positive(data, "idle_timeout_s", "api", Project.api.idle_timeout_s),
        )

    def names(self, data: dict, key: str, where: str, shape: re.Pattern, what: str) -> tuple[str, ...]:
        """A list of strings each of `shape` ([tags] writable patterns, [api] hosts)."""
        values = self.get(data, key, where, list, [])
        for k, value in enumerate(values):
            if not isinstance(value, str) or not shape.fullmatch(value):
                raise self.fail(f"{where}.{key}[{k}]", f"expected {what}, got {value!r}")
        return tuple(values)

    def location(self, text: str, where: str) -> Location:
        try:
            loc = Location.parse(text)
        except ValueError:
            raise self.fail(where, f"{text!r} is not a PLC address such as %IW0, %QX0.1 or %ID2") from None
        if not loc.complete:
            raise self.fail(where, f"{text!r} is not a complete address (%IX byte.bit, %IW word, ...)")
        if not loc.bit_in_range:
            raise self.fail(where, f"{text!r}: a bit number is 0..7")
        return loc

    def device(self, data: Any, k: int) -> FieldDevice:
        where = f"devices[{k}]"
        data = self.table(
            data,
            where,
            ("name", "kind", "host", "port", "unit_id", "timeout_s", "poll_ms", "word_order", "map"),
        )
        name = self.get(data, "name", where, str)
        if not name or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            raise self.fail(f"{where}.name", 'name the device with a plain identifier, e.g. name = "plant"')
        where = f"devices.{name}"
        kind = self.get(data, "kind", where, str, FieldDevice.kind)
        if kind != "modbus_tcp":
            raise self.fail(f"{where}.kind", f'the only kind is "modbus_tcp", got {kind!r}')
        unit = self.get(data, "unit_id", where, int, FieldDevice.unit_id)
        if not 0 <= unit <= 255:
            raise self.fail(f"{where}.unit_id", f"a Modbus unit id is 0..255, got {unit}")
        order = self.get(data, "word_order", where, str, FieldDevice.word_order)
        if order not in WORD_ORDERS:
            raise self.fail(f"{where}.word_order", f"is one of {', '.join(WORD_ORDERS)}, got {order!r}")
        poll = self.get(data, "poll_ms", where, (int, float), FieldDevice.poll_ms)
        if poll < 0:
            raise self.fail(f"{where}.poll_ms", f"is 0 (every scan) or a period in ms, got {poll}")
        maps = tuple(
            self.mapping(m, f"{where}.map[{i}]") for i, m in enumerate(self.get(data, "map", where, list, []))
        )
        return FieldDevice(
            name=name,
            kind=kind,
            host=self.get(data, "host", where, str, FieldDevice.host),
            port=self.port(data, "port", where, FieldDevice.port),
            unit_id=unit,
            timeout_s=self.positive(data, "timeout_s", where, FieldDevice.timeout_s),
            poll_ms=poll,
            word_order=order,
            mappings=maps,
        )

    def mapping(self, data: Any, where: str) -> IoMap:
        data = self.table(data, where, ("plc", "table", "address", "count"))
        for key in ("plc", "table", "address"):
            if key not in data:
                raise self.fail(where, f"needs {key} (plc, table, address and optionally count)")
        loc = self.location(self.get(data, "plc", where, str), f"{where}.plc")
        name = self.get(data, "table", where, str)
        try:
            table = Table.named(name)
        except ValueError:
            raise self.fail(
                f"{where}.table", f"is one of {', '.join(t.plural for t in Table)}, got {name!r}"
            ) from None
        address = self.get(data, "address", where, int)
        count = self.get(data, "count", where, int, 1)
        if not 0 <= address <= 65535 or count < 1:
            raise self.fail(where, "address is 0..65535 and count at least 1")
        if loc.area == "M":
            raise self.fail(f"{where}.plc", "%M memory is not wired to devices; map %I inputs or %Q outputs")
        if (loc.size == "X") != table.bits:
            raise self.fail(where, "%IX/%QX bits map to coils or discrete_inputs, %IW/%ID/%IL to registers")
        if loc.size == "B":
            raise self.fail(f"{where}.plc", "byte addresses (%IB/%QB) are not mapped to devices; use words")
        if loc.area == "Q" and not table.writable:
            raise self.fail(
                f"{where}.table", f"outputs are written to coils or holding_registers, not {name}"
            )
        mapping = IoMap(loc, table, address, count)
        if address + mapping.registers > 65536:
            raise self.fail(where, "the mapping runs past device address 65535")
        return mapping

    def check_overlaps(self, devices: tuple[FieldDevice, ...]) -> None:
        """Two mappings writing the same PLC input would make it depend on poll order."""
        owner: dict[tuple[str, str, int], str] = {}
        for device in devices:
            for m in device.mappings:
                for k in range(m.count):
                    key = (m.plc.area, m.plc.size, m.plc.flat + k)
                    if key in owner:
                        raise self.fail(
                            f"devices.{device.name}.map",
                            f"%{m.plc.area}{m.plc.size} element {m.plc.flat + k} is mapped twice "
                            f"(also by device {owner[key]})",
                        )
                    owner[key] = device.name

    def sim(self, data: Any, devices: list[str]) -> Sim:
        data = self.table(data, "sim", ("rig", "device", "setpoint", "plant"))
        device = self.get(data, "device", "sim", str)
        if device is not None and device not in devices:
            raise self.fail(
                "sim.device", f"no device named {device!r} (devices: {', '.join(devices) or 'none'})"
            )
        plant = self.get(data, "plant", "sim", dict, {})
        setpoint = self.get(data, "setpoint", "sim", str)
        return Sim(self.get(data, "rig", "sim", str, Sim.rig), device, setpoint, plant)


def _kind_name(kinds: tuple) -> str:
    names = {str: "a string", int: "an integer", float: "a number", bool: "true or false", list: "a list",
             dict: "a table"}  # fmt: skip
    return " or ".join(dict.fromkeys(names[k] for k in kinds if not (k is int and float in kinds)))
