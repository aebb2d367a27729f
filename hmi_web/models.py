"""The HMI's request and response bodies: the HTTP edge only, the services never see them.

Field descriptions feed the HMI's /openapi.json; the route reference is docs/hmi.md. Numbers that
come from a configuration or a device are `int | float`, so an answer keeps 38 as 38, not 38.0.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

Number = int | float
# A tag's value in engineering units: BOOL true/false, numbers, null while never read.
Value = bool | int | float | str | None


def problems(*codes: int) -> dict[int | str, dict[str, Any]]:
    """A route's `responses`: the statuses it may refuse with, each an HmiProblem."""
    return {code: {"model": HmiProblem} for code in codes}


class HmiProblem(BaseModel):
    """Every refusal: one sentence naming the tag or field, and what to do."""

    detail: str = Field(examples=["no tag 'PENDULUM.SETPOINT'"])


# ---- requests ----------------------------------------------------------------------------------------


class LoginIn(BaseModel):
    username: str
    password: str


class HmiValueIn(BaseModel):
    value: Any = Field(description="in engineering units; an enum tag also takes the value's name")


class HmiSourcesIn(BaseModel):
    sources: dict[str, str] = Field(description="program file (as GET /api/plc/programs lists it) -> text")


class PushIn(BaseModel):
    what: Literal["rod", "cart"]
    size: float | None = Field(None, description="rad/s (rod) or N (cart), within -32.767..32.767")
    duration: float | None = Field(None, description="s, the cart's push (0.001..65.535)")


class PanelIn(BaseModel):
    input: str = Field(examples=["start_pressed"], description="a panel input (docs/hmi.md, The panel rig)")
    value: bool = Field(description="true: held down, turned to 1, pushed in; false: let go, twisted out")


class UserIn(BaseModel):
    username: str
    password: str
    role: str = Field(examples=["operator"])


# ---- answers -----------------------------------------------------------------------------------------


class Done(BaseModel):
    """An action that has nothing to report: {}."""


class SessionOut(BaseModel):
    user: str
    role: str = Field(examples=["operator"])
    csrf: str = Field(description="the X-CSRF-Token header every change of this session must carry")


class HmiTagOut(BaseModel):
    name: str = Field(examples=["PENDULUM.SETPOINTBASE"])
    type: str = Field(examples=["REAL"])
    access: Literal["ro", "rw"]
    unit: str = Field(description='"" when not configured')
    description: str
    writable: bool = Field(description="for this session's role")
    trend: bool
    scale: Number = Field(description="shown = raw * scale + offset")
    offset: Number
    min: Number | None
    max: Number | None
    enum: list[str] | None = Field(description="an integer tag's value names")
    device: Literal["plc", "rig"]
    modbus: str = Field(description="the one-based Modicon address", examples=["408193"])
    node_id: str = Field(
        description='its OPC UA node id ("" for the rig\'s tags)', examples=["ns=2;s=MAIN.X"]
    )
    metric: str = Field(
        description='its Sparkplug B metric name ("" for the rig\'s tags)', examples=["PENDULUM/X"]
    )


class HmiWriteOut(BaseModel):
    name: str
    old: Value = Field(description="the last polled value")
    new: Value = Field(description="the value written (an enum name as its integer)")


class HistoryOut(BaseModel):
    t: list[int] = Field(description="epoch ms of the samples")
    series: dict[str, list[float | None]] = Field(description="per tag, a value or null (not good) at each t")


class MimicOut(BaseModel):
    """The [mimic] configuration: the rig the overview draws (cm, V)."""

    rig: str = Field(examples=["silva2013"])
    rail_cm: Number
    stop_cm: Number
    limit_cm: Number | None = Field(description="null: no travel limit")
    rod_cm: Number
    volts_max: Number
    theta_sign: int
    fell_deg: Number
    kind: str = Field(
        examples=["cart_pendulum"],
        description="cart_pendulum, or an ECP rig's discs, carts, pendulum505, maglev",
    )


class PushPresetsOut(BaseModel):
    """The [push] configuration: the operator panel's rod pushes (rad/s) and the controller's envelope."""

    rod: Number
    hard: Number
    survives_rod: Number | None
    survives_theta0: Number | None = Field(description="deg")


class PushOut(BaseModel):
    what: Literal["rod", "cart"]
    size: float | None


class AlarmOut(BaseModel):
    id: int
    name: str = Field(examples=["CART_POSITION.HI"])
    severity: Literal["low", "medium", "high"]
    state: str = Field(examples=["active_unack"])
    message: str
    value: Value
    raised_at: int = Field(description="epoch ms")
    cleared_at: int | None
    acked_by: str | None
    acked_at: int | None
    tag: str | None = Field(description="null for a device link alarm")


class AlarmEventOut(BaseModel):
    id: int
    alarm: int = Field(description="the occurrence's id")
    name: str
    event: str = Field(examples=["raised", "acked", "cleared"])
    t: int = Field(description="epoch ms")
    value: Value
    user: str | None
    message: str
    severity: str


class AuditOut(BaseModel):
    id: int
    t: int = Field(description="epoch ms")
    user: str
    action: str = Field(examples=["write"])
    target: str
    old: Any
    new: Any


class AuditTextOut(BaseModel):
    sha256: str
    text: str


class UserOut(BaseModel):
    user: str
    role: str
