"""RETAIN variables on disk: one JSON file, replaced atomically so a kill never leaves half of it.

A save writes a temporary file beside the target, fsyncs it, renames it over the target and
fsyncs the directory: after a crash the file is the previous save or the new one, never a mix.
A load that finds a corrupt file, or entries whose type no longer matches, reports them and
restores only what still fits.
"""

from __future__ import annotations

import json
import os
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

FORMAT = 1


@dataclass
class RetainLoad:
    values: dict[str, Any] = field(default_factory=dict)  # path -> value, types already matched
    problems: list[str] = field(default_factory=list)


def save(path: Path, program: str, values: dict[str, tuple[str, Any]]) -> None:
    """Write {path: (type, value)} atomically (temp file, fsync, rename, fsync of the directory)."""
    body = {
        "format": FORMAT,
        "program": program,
        "variables": {k: {"type": t, "value": v} for k, (t, v) in values.items()},
    }
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(body, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def load(path: Path, program: str, types: dict[str, str]) -> RetainLoad:
    """The saved values whose path and type match `types` (path -> IEC type); the rest is reported.
    A file saved by another program is reported and ignored as a whole."""
    result = RetainLoad()
    if not path.exists():
        return result
    try:
        body = json.loads(path.read_text(encoding="utf-8"))
        if body.get("format") != FORMAT or not isinstance(body.get("variables"), dict):
            raise ValueError("unknown format")
        entries = body["variables"]
    except (OSError, ValueError, AttributeError) as exc:
        result.problems.append(
            f"retain file {path} is unreadable or corrupt ({exc}); starting from initial values"
        )
        return result
    if body.get("program") != program:
        result.problems.append(
            f"retain file {path} was saved by program {body.get('program')!r}, not {program!r}; "
            "starting from initial values"
        )
        return result
    for name, entry in entries.items():
        saved = entry.get("type") if isinstance(entry, dict) else None
        if name not in types:
            result.problems.append(
                f"retain: {name} is no longer a RETAIN variable; its saved value is ignored"
            )
        elif saved != types[name]:
            result.problems.append(f"retain: {name} was saved as {saved} but is now {types[name]}; reset")
        else:
            result.values[name] = entry["value"]
    return result


# What a save writes: the program's name and its {path: (type, value)}.
Snapshot = tuple[str, dict[str, tuple[str, Any]]]


class RetainWriter:
    """Saves snapshots on a background thread so the scan thread never waits for the disk."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.error = ""
        self._pending: Snapshot | None = None
        self._cond = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="plc-retain", daemon=True)
        self._thread.start()

    def submit(self, snapshot: Snapshot) -> None:
        with self._cond:
            self._pending = snapshot
            self._cond.notify()

    def close(self, final: Snapshot | None = None) -> None:
        """Write `final` (or what is pending) synchronously and stop the thread."""
        with self._cond:
            self._closed = True
            self._cond.notify()
        self._thread.join()
        if final is not None:
            self._write(final)

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closed:
                    self._cond.wait()
                snapshot, self._pending = self._pending, None
                closed = self._closed
            if snapshot is not None:
                self._write(snapshot)
            if closed:
                return

    def _write(self, snapshot: Snapshot) -> None:
        try:
            save(self.path, *snapshot)
            self.error = ""
        except OSError as exc:
            self.error = f"retain file {self.path} cannot be written: {exc.strerror or exc}"
