"""Rig configuration: a preset TOML per rig, overridden key by key by a user's TOML file.

Every mistake in a user's file (bad TOML, an unknown section or key, a wrong type, a value out of
range) raises ConfigError with one sentence naming the file and the key, which the CLI prints as is.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from plant_sim.params import param
from plant_sim.rigs import RIGS, RigSpec

REGISTER_LIMIT = 32.767  # a signed 16-bit register in thousandths


class ConfigError(ValueError):
    """A user's configuration mistake, worded for the user."""


@dataclass(frozen=True)
class DriveParams:
    v_max: float = param("V", "command saturation: the drive applies -v_max..+v_max", lo=0.0, lo_open=True)
    counts_per_volt: float = param("counts/V", "motor command register scale", lo=0.0, lo_open=True)
    dead_zone_v: float = param("V", "motor dead zone: |u| below it does not move the motor", lo=0.0)
    watchdog_s: float = param("s", "lost-master timeout on command writes (0 = off)", lo=0.0)
    enabled_on_start: bool = param("", "drive-enable coil at power-up and after a restart")


@dataclass(frozen=True)
class InitialState:
    x0: float = param("m", "cart position at start and after a reset")
    theta0_deg: float = param("deg", "rod angle at start and after a reset (0 upright, 180 hanging)")


@dataclass(frozen=True)
class PushParams:
    rod_rate: float = param(
        "rad/s", "rod push: step of the rod's angular rate", lo=-REGISTER_LIMIT, hi=REGISTER_LIMIT
    )
    cart_force: float = param("N", "cart push: force on the cart", lo=-REGISTER_LIMIT, hi=REGISTER_LIMIT)
    cart_duration: float = param("s", "cart push: how long the force lasts", lo=0.0, hi=65.535, lo_open=True)


@dataclass(frozen=True)
class DisturbanceParams:
    """An ECP rig's disturbance input d(t) = offset + amplitude sin(2 pi frequency_hz t), t from switch-on."""

    amplitude: float = param(
        "", "sine amplitude, in the rig's disturbance unit", lo=-REGISTER_LIMIT, hi=REGISTER_LIMIT
    )
    frequency_hz: float = param("Hz", "sine frequency", lo=0.0, hi=65.535)
    offset: float = param(
        "", "constant part, in the rig's disturbance unit", lo=-REGISTER_LIMIT, hi=REGISTER_LIMIT
    )
    on_at_start: bool = param("", "disturbance coil at power-up and after a restart")


@dataclass(frozen=True)
class SimParams:
    rate_hz: float = param("Hz", "plant rate: fixed RK4 step 1/rate_hz", lo=10.0, hi=100000.0)


@dataclass(frozen=True)
class RigConfig:
    """One rig, fully parameterised: its model and sensors, and the sections of its family."""

    spec: RigSpec
    model: Any  # a RigModel (cart_pendulum) or an EcpModel (ecp)
    sensors: Any  # a SensorCommon (cart_pendulum) or an EcpSensors (ecp)
    drive: DriveParams
    sim: SimParams
    sections: Mapping[str, Any]  # every section by name, the family's own ones included

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def initial(self) -> InitialState:
        """[initial]: cart-pendulum rigs only."""
        return typing.cast(InitialState, self.sections["initial"])

    @property
    def push(self) -> PushParams:
        """[push]: cart-pendulum rigs only."""
        return typing.cast(PushParams, self.sections["push"])

    @property
    def disturbance(self) -> DisturbanceParams:
        """[disturbance]: ECP rigs only."""
        return typing.cast(DisturbanceParams, self.sections["disturbance"])


COMMON_SECTIONS: dict[str, type] = {
    "drive": DriveParams,
    "initial": InitialState,
    "push": PushParams,
    "sim": SimParams,
}
FAMILY_SECTIONS: dict[str, dict[str, type]] = {
    "cart_pendulum": COMMON_SECTIONS,
    "ecp": {"drive": DriveParams, "disturbance": DisturbanceParams, "sim": SimParams},
}


def rig_spec(name: str) -> RigSpec:
    try:
        return RIGS[name]
    except KeyError:
        raise ConfigError(f"unknown rig {name!r}; the rigs are: {', '.join(RIGS)}") from None


def read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the file ({exc.strerror})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None


def load_config(
    rig: str | None = None,
    path: Path | str | None = None,
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
) -> RigConfig:
    """The rig's preset, then the file at `path`, then `overrides` ({section: {key: value}}) on top.

    The rig is `rig`, or the file's top-level `rig = "..."`, or silva2013; naming two different rigs
    is an error."""
    user: dict[str, Any] = {}
    source = "overrides"
    if path is not None:
        path = Path(path)
        source = str(path)
        user = read_toml(path)
        file_rig = user.pop("rig", None)
        if file_rig is not None:
            if not isinstance(file_rig, str):
                raise ConfigError(f'{source}: rig must be a string naming a rig, such as rig = "silva2013"')
            if rig is not None and rig != file_rig:
                raise ConfigError(f"{source}: the file is for rig {file_rig!r} but rig {rig!r} was asked for")
            rig = file_rig
    spec = rig_spec(rig or "silva2013")
    preset = read_toml(spec.preset)
    layers = [(str(spec.preset), preset), (source, user), ("overrides", dict(overrides or {}))]
    types = {"model": spec.model_type, "sensors": spec.sensors_type, **FAMILY_SECTIONS[spec.family]}
    merged: dict[str, dict[str, tuple[str, Any]]] = {name: {} for name in types}
    for origin, layer in layers:
        for section, table in layer.items():
            if section in types and not isinstance(table, Mapping):
                raise ConfigError(f"{origin}: {section} must be a table, written [{section}]")
            if section not in types:
                what = f"section [{section}]" if isinstance(table, Mapping) else f"top-level key {section}"
                raise ConfigError(f"{origin}: unknown {what}; the sections are: {', '.join(types)}")
            for key, value in table.items():
                merged[section][key] = (origin, value)
    sections = {name: build_section(spec, name, cls, merged[name]) for name, cls in types.items()}
    config = RigConfig(
        spec, sections["model"], sections["sensors"], sections["drive"], sections["sim"], sections
    )
    check_consistency(config, source)
    return config


def build_section(spec: RigSpec, section: str, cls: type, values: dict[str, tuple[str, Any]]) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    for key, (origin, _) in values.items():
        if key not in fields:
            raise ConfigError(
                f"{origin}: unknown key {section}.{key} for rig {spec.name}; "
                f"the keys of [{section}] are: {', '.join(fields)}"
            )
    kwargs = {}
    for name, field in fields.items():
        if name not in values:
            raise ConfigError(f"{spec.preset}: the preset lacks {section}.{name}")
        origin, value = values[name]
        kwargs[name] = check_value(f"{origin}: {section}.{name}", value, hints[name], field.metadata)
    return cls(**kwargs)


def check_value(where: str, value: Any, kind: type, meta: Mapping[str, Any]) -> Any:
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, not {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where} must be a number{unit and ' in' + unit}, not {value!r}")
    if kind is int:
        if isinstance(value, float) and not value.is_integer():
            raise ConfigError(f"{where} must be a whole number, not {value!r}")
        value = int(value)
    elif not math.isfinite(value):
        raise ConfigError(f"{where} must be a finite number, not {value!r}")
    else:
        value = float(value)
    lo, hi = meta.get("lo"), meta.get("hi")
    too_low = lo is not None and (value <= lo if meta.get("lo_open") else value < lo)
    if too_low or (hi is not None and value > hi):
        parts = []
        if lo is not None:
            parts.append(f"{'>' if meta.get('lo_open') else '>='} {lo:g}")
        if hi is not None:
            parts.append(f"<= {hi:g}")
        raise ConfigError(f"{where} = {value!r} is out of range (it must be {' and '.join(parts)}{unit})")
    return value


def check_consistency(config: RigConfig, source: str) -> None:
    """Limits that involve two keys."""
    drive = config.drive
    if config.spec.family == "cart_pendulum" and abs(config.initial.x0) > config.model.x_stop:
        x_stop = config.model.x_stop
        raise ConfigError(
            f"{source}: initial.x0 = {config.initial.x0} m is beyond the end stops (+-{x_stop} m)"
        )
    if drive.dead_zone_v >= drive.v_max:
        raise ConfigError(f"{source}: drive.dead_zone_v must be below drive.v_max ({drive.v_max} V)")
    if round(drive.v_max * drive.counts_per_volt) > 32767:
        raise ConfigError(
            f"{source}: drive.v_max * drive.counts_per_volt must fit a signed 16-bit register "
            "(<= 32767 counts)"
        )


def parse_sets(items: list[str]) -> dict[str, dict[str, Any]]:
    """--set SECTION.KEY=VALUE options as overrides {section: {key: value}}, VALUE read as TOML."""
    overrides: dict[str, dict[str, Any]] = {}
    for item in items:
        name, eq, text = item.partition("=")
        section, dot, key = name.strip().partition(".")
        if not (eq and dot and section and key):
            raise ConfigError(f"--set {item}: write SECTION.KEY=VALUE, such as model.l_t=0.07")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            raise ConfigError(
                f"--set {item}: {text.strip()!r} is not a TOML value (a number, true, false)"
            ) from None
        overrides.setdefault(section, {})[key] = value
    return overrides
