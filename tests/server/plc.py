"""A compiled program behind the engine's RuntimeView protocol, scanned like the engine does it."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from plc_runtime.loader import Instance, VarEntry, load_sources


class InstanceView:
    """The runtime as the tag server sees it, over a bare Instance: getters, variables, status tags."""

    def __init__(self, instance: Instance, status: dict[str, tuple[str, Callable[[], Any]]] | None = None):
        self.instance = instance
        self.status = status or {}
        self.generation = 1
        self.state = "RUN"
        self.time_us = 0
        self.program = instance.name if instance.relative else None

    def getter(self, path: str) -> Callable[[], Any]:
        if path in self.status:
            return self.status[path][1]
        return self.instance.getter(path)

    def variables(self) -> list[VarEntry]:
        extra = [VarEntry(p, t, "STATUS", True, False, None) for p, (t, _) in self.status.items()]
        return self.instance.variables() + extra

    def stats(self) -> dict[str, dict[str, float]]:
        return {}

    def devices(self) -> dict[str, dict[str, object]]:
        return {}


class Plc:
    """A compiled program, its view and a scan that applies the tag server's writes like the engine."""

    def __init__(self, source: str, publisher, status=None) -> None:
        self.instance = load_sources({"test.st": source}).instantiate()
        self.view = InstanceView(self.instance, status)
        self.publisher = publisher
        self.scans = 0

    def scan(self) -> None:
        for path, value in self.publisher.drain_writes():
            self.instance.write(path, value)
        self.instance.scan(self.scans * 10_000)
        self.scans += 1
        self.publisher.publish(self.view)
