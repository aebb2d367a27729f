"""The HMI's TOML configuration: poll rates, historian, sessions, the rig's mimic, per-tag display
and write rules, alarms.

Read once at start and checked key by key, so a mistake is one sentence naming the file and the key
before anything connects. docs/hmi.md describes every key; hmi_web/default.toml is the shipped file.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

DEFAULT_FILE = Path(__file__).with_name("default.toml")
ROLES = ("viewer", "operator", "engineer", "admin")
SEVERITIES = ("low", "medium", "high")


class HmiConfigError(ValueError):
    """A configuration file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Display:
    """How one tag is shown and who may write it; values are raw * scale + offset."""

    unit: str = ""
    scale: float = 1.0
    offset: float = 0.0
    description: str = ""
    trend: bool = False
    write: str = "engineer"
    min: float | None = None
    max: float | None = None
    enum: tuple[str, ...] = ()
    pulse_ms: int = 0


@dataclass(frozen=True)
class AlarmDef:
    """One configured alarm: analog limits (any of hihi/hi/lo/lolo) or a boolean `when`."""

    name: str
    tag: str
    message: str = ""
    hihi: float | None = None
    hi: float | None = None
    lo: float | None = None
    lolo: float | None = None
    deadband: float = 0.0
    on_delay_ms: int = 0
    when: bool | None = None
    severity: str = ""


@dataclass(frozen=True)
class Mimic:
    """The supervised rig's geometry as the overview draws it (cm, V); limit_cm None: no travel limit."""

    rig: str
    rail_cm: float  # whole rail drawn
    stop_cm: float  # end stops at +-stop_cm
    limit_cm: float | None  # the program's travel limits, marked at +-limit_cm
    rod_cm: float  # pivot to the rod's tip
    volts_max: float  # the motor-voltage bar spans -volts_max..+volts_max
    theta_sign: int  # +1: a positive angle leans the rod toward +x, -1: toward -x
    fell_deg: float  # without a rod-fell tag, the rod is drawn fallen beyond this angle
    # What is drawn: "cart_pendulum" (S1, S3), or an ECP rig's (S2) "discs", "carts", "pendulum505" or
    # "maglev", moved by its first two coordinates (RIG.Q1, RIG.Q2); those use stop_cm as the travel.
    kind: str = "cart_pendulum"


@dataclass(frozen=True)
class Push:
    """The operator panel's rod pushes, and the envelope of the controller they were chosen from."""

    rod: float = 1.0  # rad/s: the "Push rod" field's value when the page opens
    hard: float = 5.0  # rad/s: "Hard push", with the sign of the field: meant to knock the rod over
    survives_rod: float | None = None  # rad/s: the largest push the controller recovers from (shown)
    survives_theta0: float | None = None  # deg: the largest start angle it catches (shown)


# Per-rig defaults, from plant_sim/rigs/*.toml (hmi_web does not import plant_sim; a test compares).
MIMIC_RIGS = {
    # x_stop 0.16 m, the program trips at +-15 cm, v_max 10 V; rod 50.4 cm as measured (S1 sec. 4.1:
    # l = 0.504 m, whose half gives the seed's Br), a uniform rod swinging at the identified rod_wn2.
    "silva2013": Mimic("silva2013", 38.0, 16.0, 15.0, 50.4, 10.0, 1, 45.0),
    # x_stop 0.25 m, no travel trip in quanser_ip02.st, v_max 24 V (the drive's range), positive alpha
    # leans toward -x; rod 2 lp = 35.6 cm (uniform rod, lp = 0.1778 m pivot to centre of mass).
    "quanser_ip02": Mimic("quanser_ip02", 56.0, 25.0, None, 35.6, 24.0, -1, 45.0),
    # The ECP rigs: the control-effort DAC spans +-10 V (drive.v_max). Discs turn without stops; the
    # ecp210's carts stop at +-3 cm (x_stop), the ecp505's rod at +-8 cm (x_stop) on a 33 cm pendulum
    # (l0) with +-30 deg stops (theta_stop_deg), the ecp730's upper magnet at 12 cm (y_top).
    "ecp220": Mimic("ecp220", 20.0, 10.0, None, 10.0, 10.0, 1, 45.0, "discs"),
    "ecp210": Mimic("ecp210", 12.0, 3.0, None, 10.0, 10.0, 1, 45.0, "carts"),
    "ecp205": Mimic("ecp205", 20.0, 10.0, None, 10.0, 10.0, 1, 45.0, "discs"),
    "ecp505": Mimic("ecp505", 20.0, 8.0, None, 33.0, 10.0, 1, 30.0, "pendulum505"),
    "ecp730": Mimic("ecp730", 30.0, 12.0, None, 10.0, 10.0, 1, 45.0, "maglev"),
    # the discrete panel (plant_sim/panel.py): drawn from its own registers (js/panel.js), so the
    # cart-pendulum keys above do not apply to it; these values only satisfy their checks.
    "panel": Mimic("panel", 1.0, 0.5, None, 1.0, 24.0, 1, 45.0, "panel"),
}
DEFAULT_RIG = "silva2013"


@dataclass(frozen=True)
class Config:
    plc_ms: int = 50
    plant_ms: int = 100
    timeout_ms: int = 500
    stale_ms: int | None = None  # None: 2 poll periods of the device
    retention_h: float | None = None  # raw samples; None: SQLite 24 h, PostgreSQL 168 h
    memory_s: float = 300.0
    historian_url: str = ""  # "postgresql://USER@HOST:PORT/DB": PostgreSQL instead of SQLite
    historian_password_file: Path | None = None  # the database password, alone in the file
    aggregate_days: float = 112.0  # PostgreSQL: 1 s aggregates kept this long (0: none made)
    partition_h: float = 24.0  # PostgreSQL: each time partition spans this long
    idle_min: float = 30.0
    secure_cookie: bool = False
    failure_delay_s: float = 1.0
    max_delay_s: float = 60.0
    lockout_after: int = 10
    lockout_min: float = 15.0
    max_connections: int = 256
    keep_alive_s: float = 5.0
    mimic: Mimic = MIMIC_RIGS[DEFAULT_RIG]
    push: Push = Push()
    display: dict[str, Display] = field(default_factory=dict)
    alarms: tuple[AlarmDef, ...] = ()


_SECTIONS: dict[str, dict[str, type | tuple[type, ...]]] = {
    "poll": {"plc_ms": int, "plant_ms": int, "timeout_ms": int, "stale_ms": int},
    "historian": {
        "retention_h": (int, float),
        "memory_s": (int, float),
        "url": str,
        "password_file": str,
        "aggregate_days": (int, float),
        "partition_h": (int, float),
    },
    "session": {"idle_min": (int, float), "secure_cookie": bool},
    "login": {
        "failure_delay_s": (int, float),
        "max_delay_s": (int, float),
        "lockout_after": int,
        "lockout_min": (int, float),
    },
    "http": {"max_connections": int, "keep_alive_s": (int, float)},
}
# Each numeric key's accepted range: (section, key) -> (least, most).
_RANGES = {
    ("session", "idle_min"): (1, 7 * 24 * 60),
    ("login", "failure_delay_s"): (0.1, 60),
    ("login", "max_delay_s"): (0.1, 3600),
    ("login", "lockout_after"): (1, 1000),
    ("login", "lockout_min"): (1, 24 * 60),
    ("http", "max_connections"): (2, 10_000),
    ("http", "keep_alive_s"): (1, 300),
    ("poll", "stale_ms"): (10, 3_600_000),
    ("historian", "retention_h"): (0.01, 10 * 366 * 24),
    ("historian", "aggregate_days"): (0, 10 * 366),
    ("historian", "partition_h"): (0.01, 31 * 24),
}
_PUSH_KEYS = {
    "rod": (int, float),
    "hard": (int, float),
    "survives_rod": (int, float),
    "survives_theta0": (int, float),
}
PUSH_LIMIT = 32.767  # rad/s: the rig's push register is signed 16-bit thousandths
_MIMIC_KEYS = {
    "rig": str,
    "rail_cm": (int, float),
    "stop_cm": (int, float),
    "limit_cm": (int, float),
    "rod_cm": (int, float),
    "volts_max": (int, float),
    "theta_sign": int,
    "fell_deg": (int, float),
}
_DISPLAY_KEYS = {
    "unit": str,
    "scale": (int, float),
    "offset": (int, float),
    "description": str,
    "trend": bool,
    "write": str,
    "min": (int, float),
    "max": (int, float),
    "enum": list,
    "pulse_ms": int,
    "deadband": (int, float),
}
_ALARM_KEYS = {
    "name": str,
    "tag": str,
    "message": str,
    "hihi": (int, float),
    "hi": (int, float),
    "lo": (int, float),
    "lolo": (int, float),
    "deadband": (int, float),
    "on_delay_ms": int,
    "when": bool,
    "severity": str,
}


def load_config(path: Path | None = None, rig: str | None = None) -> Config:
    """The file's configuration (the shipped default.toml when no path is given); `rig` (plclab hmi
    --rig) stands for the file's [mimic] rig. A relative [historian] password_file is taken from the
    file's directory."""
    path = path or DEFAULT_FILE
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise HmiConfigError(f"{path}: cannot read it ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise HmiConfigError(f"{path}: not valid TOML: {exc}") from None
    return parse_config(data, str(path), rig, path.parent)


def parse_config(
    data: dict[str, Any], where: str, rig: str | None = None, base: Path | None = None
) -> Config:
    known = {*_SECTIONS, "mimic", "push", "display", "alarms"}
    for key in data:
        if key not in known:
            raise HmiConfigError(f"{where}: unknown section [{key}] (sections: {', '.join(sorted(known))})")
    flat: dict[str, Any] = {}
    for section, keys in _SECTIONS.items():
        flat |= _checked(data.get(section, {}), keys, f"{where}: [{section}]")
    if flat.get("plc_ms", 50) < 10 or flat.get("plant_ms", 100) < 10:
        raise HmiConfigError(f"{where}: [poll] periods must be at least 10 ms, not to load the PLC")
    for (section, key), (least, most) in _RANGES.items():
        if key in flat and not least <= flat[key] <= most:
            raise HmiConfigError(f"{where}: [{section}] {key} must be within {least:g}..{most:g}")
    _historian_keys(flat, f"{where}: [historian]", base or Path.cwd())
    if flat.get("max_delay_s", 60.0) < flat.get("failure_delay_s", 1.0):
        raise HmiConfigError(f"{where}: [login] max_delay_s must be at least failure_delay_s")
    mimic = parse_mimic(data.get("mimic", {}), f"{where}: [mimic]", rig)
    push = Push(**_checked(data.get("push", {}), _PUSH_KEYS, f"{where}: [push]"))
    if not (abs(push.rod) <= PUSH_LIMIT and abs(push.hard) <= PUSH_LIMIT):
        raise HmiConfigError(f"{where}: [push] rod and hard must be within -{PUSH_LIMIT}..{PUSH_LIMIT} rad/s")
    display = {}
    for name, table in data.get("display", {}).items():
        values = _checked(table, _DISPLAY_KEYS, f'{where}: [display."{name}"]')
        if values.get("write", "engineer") not in ROLES[1:]:
            raise HmiConfigError(f'{where}: [display."{name}"] write must be one of {", ".join(ROLES[1:])}')
        values["enum"] = tuple(str(v) for v in values.get("enum", ()))
        values.pop("deadband", None)  # the runtime's MQTT publisher's (docs/mqtt.md): the historian keeps all
        display[name.upper()] = Display(**values)
    alarms = []
    for i, table in enumerate(data.get("alarms", [])):
        here = f"{where}: [[alarms]] #{i + 1}"
        values = _checked(table, _ALARM_KEYS, here)
        for key in ("name", "tag"):
            if key not in values:
                raise HmiConfigError(f"{here}: `{key}` is missing")
        alarm = AlarmDef(**values)
        limits = (alarm.hihi, alarm.hi, alarm.lo, alarm.lolo)
        if (alarm.when is None) == all(v is None for v in limits):
            raise HmiConfigError(
                f"{here} ({alarm.name}): give either `when` or analog limits (hihi, hi, lo, lolo)"
            )
        if alarm.severity and alarm.severity not in SEVERITIES:
            raise HmiConfigError(f"{here} ({alarm.name}): severity must be one of {', '.join(SEVERITIES)}")
        alarms.append(alarm)
    return Config(mimic=mimic, push=push, display=display, alarms=tuple(alarms), **flat)


def _historian_keys(flat: dict[str, Any], where: str, base: Path) -> None:
    """[historian] url and password_file as Config fields; a password in the URL is refused, so the
    configuration file, which is copied and shown around, never holds one."""
    if "url" in flat:
        url = flat.pop("url")
        scheme, _, rest = url.partition("://")
        if scheme not in ("postgresql", "postgres") or not rest:
            raise HmiConfigError(f"{where}: url must be postgresql://USER@HOST:PORT/DATABASE (unset: SQLite)")
        if ":" in rest.partition("@")[0] and "@" in rest or "password=" in rest:
            raise HmiConfigError(
                f"{where}: url must not hold a password; put it alone in password_file, or use PGPASSWORD "
                "or ~/.pgpass"
            )
        flat["historian_url"] = url
    if "password_file" in flat:
        flat["historian_password_file"] = base / flat.pop("password_file")
        if "historian_url" not in flat:
            raise HmiConfigError(f"{where}: password_file is for PostgreSQL; set url too")


def parse_mimic(table: Any, where: str, rig: str | None = None) -> Mimic:
    """The rig's defaults (MIMIC_RIGS) with the table's keys over them; limit_cm = 0 means none."""
    values = _checked(table, _MIMIC_KEYS, where)
    file_rig = values.pop("rig", DEFAULT_RIG)
    name = rig or file_rig  # plclab hmi --rig stands for the file's rig
    if name not in MIMIC_RIGS:
        raise HmiConfigError(f"{where}: unknown rig {name!r} (rigs: {', '.join(MIMIC_RIGS)})")
    if values.get("limit_cm") == 0:
        values["limit_cm"] = None
    mimic = replace(MIMIC_RIGS[name], **values)
    lengths = (mimic.rail_cm, mimic.stop_cm, mimic.rod_cm, mimic.volts_max, mimic.fell_deg)
    if min(lengths) <= 0 or (mimic.limit_cm is not None and mimic.limit_cm < 0):
        raise HmiConfigError(f"{where}: lengths, volts_max and fell_deg must be positive")
    if mimic.stop_cm > mimic.rail_cm / 2:
        raise HmiConfigError(
            f"{where}: stop_cm ({mimic.stop_cm:g}) must lie on the rail (at most rail_cm / 2)"
        )
    if mimic.limit_cm is not None and mimic.limit_cm > mimic.stop_cm:
        raise HmiConfigError(
            f"{where}: limit_cm ({mimic.limit_cm:g}) must lie inside the end stops (stop_cm)"
        )
    if mimic.theta_sign not in (1, -1):
        raise HmiConfigError(f"{where}: theta_sign must be 1 or -1")
    return mimic


def _checked(table: Any, keys: dict[str, Any], where: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise HmiConfigError(f"{where}: expected a table")
    for key, value in table.items():
        if key not in keys:
            raise HmiConfigError(f"{where}: unknown key `{key}` (keys: {', '.join(keys)})")
        kind = keys[key]
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            raise HmiConfigError(f"{where}: `{key}` has the wrong type ({type(value).__name__})")
    return {k: float(v) if keys[k] == (int, float) else v for k, v in table.items()}
