"""The HMI's request bodies: the HTTP edge only, the services never see them."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel


class LoginIn(BaseModel):
    username: str
    password: str


class ValueIn(BaseModel):
    value: Any


class SourcesIn(BaseModel):
    sources: dict[str, str]


class PushIn(BaseModel):
    what: Literal["rod", "cart"]
    size: float | None = None
    duration: float | None = None


class UserIn(BaseModel):
    username: str
    password: str
    role: str
