"""The program files as a client names them: one `Programs` per app, kept on app.state."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from plc_runtime.engine.deploys import file_name
from plc_runtime.engine.events import DeployFinished, RuntimeEvent
from plc_runtime.engine.runtime import Runtime
from plc_runtime.lang.diagnostics import Diagnostic, format_diagnostic
from plc_runtime.server import api_models as m
from plc_runtime.server.api.errors import UnknownName


class Programs:
    """The program files as a client names them (relative to the project file) and their latest
    diagnostics.

    The runtime keys sources by the path it read them from; clients see `main.st`, not a temp path.
    `errors` follows every deploy, from this API or from deploy-on-save, through the runtime's events:
    a refused deploy's errors and warnings, else the running program's warnings (from the start).
    """

    def __init__(self, runtime: Runtime) -> None:
        base = runtime.project.path.parent
        self.keys = {file_name(key, base): key for key in runtime.sources()}
        self.names = {key: name for name, key in self.keys.items()}
        self.errors: list[Diagnostic] = list(runtime.loaded.app.warnings)
        runtime.subscribe(self._on_event)

    def _on_event(self, event: RuntimeEvent) -> None:
        if isinstance(event, DeployFinished):
            self.errors = list(event.report.diagnostics)

    def key(self, name: str) -> str:
        key = self.keys.get(name)
        if key is None:
            raise UnknownName(f"no program file '{name}' in the project (files: {', '.join(self.keys)})")
        return key

    def to_runtime(self, sources: Mapping[str, str]) -> dict[str, str]:
        """A request body's files by the runtime's keys; a name of no file is a bad value (422)."""
        try:
            return {self.key(name): text for name, text in sources.items()}
        except UnknownName as exc:
            raise ValueError(str(exc)) from None

    def diagnostics(self, diagnostics: list[Diagnostic]) -> list[m.DiagnosticOut]:
        out = []
        for d in diagnostics:
            named = replace(d, path=self.names.get(d.path, d.path))
            out.append(m.DiagnosticOut(**vars(named), text=format_diagnostic(named)))
        return out
