"""A project compiled and planned, before any runtime exists: what `Runtime(plan)` is built from.

`plan(project, deploys)` reads the program files, picks what to boot (the last kept deploy while
the files on disk are those it started from and it still compiles, else the files, with the
reason noted), compiles it and instantiates it with its task plan and the bindings of its located
variables to a fresh process image. Compile errors raise CompileError; nothing runs yet.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from plc_runtime.engine import program as programs
from plc_runtime.engine.deploys import Deployed, DeployStore, DeployStoreError, file_name
from plc_runtime.engine.image import ProcessImage
from plc_runtime.engine.retain import Snapshot
from plc_runtime.lang.diagnostics import CompileError, Diagnostic, format_diagnostic
from plc_runtime.lang.library import ScanClock
from plc_runtime.loader import Application, UnknownVariable, load_sources, read_sources
from plc_runtime.project import Project


@dataclass
class Plan:
    """The program a runtime starts with, compiled and instantiated against `clock` and `image`."""

    project: Project
    sources: dict[str, str]  # the program text by file, as it runs
    loaded: programs.Loaded  # compiled program, instance, task plans, bindings, its warnings
    clock: ScanClock
    image: ProcessImage
    booted: Deployed | None = None  # the kept deploy booted; None: the program files
    notes: list[str] = field(default_factory=list)  # why the files were booted instead of a deploy
    kept_retain: Snapshot | None = None  # the last kept deploy's RETAIN values (booted or not)
    deploys: DeployStore | None = None  # where the runtime keeps each accepted deploy; None: nowhere

    @property
    def generation(self) -> int:
        return 0 if self.booted is None else self.booted.generation


def plan(project: Project, deploys: DeployStore | None = None) -> Plan:
    """Compile and plan the project's program (the last deploy kept in `deploys`, when it still applies)."""
    clock, image = ScanClock(), ProcessImage()
    files = read_sources(project.programs)
    notes: list[str] = []

    def files_plan(note: str | None = None, kept: Snapshot | None = None) -> Plan:
        if note:
            notes.append(note)
        loaded = compile_here(project, files, clock, image)
        return Plan(project, files, loaded, clock, image, None, notes, kept, deploys)

    if deploys is None:
        return files_plan()
    try:
        last = deploys.load()
    except DeployStoreError as exc:
        return files_plan(f"booted the program files: {exc}")
    if last is None:
        return files_plan()
    if set(last.sources) != set(files) or last.disk != deploys.disk(files):
        note = f"booted the program files: they changed since {last}, which is kept until the next deploy"
        return files_plan(note, last.retain)
    try:
        loaded = compile_here(project, last.sources, clock, image)
    except CompileError as err:
        first = next(d for d in err.diagnostics if d.severity == "error")
        where = format_diagnostic(replace(first, path=file_name(first.path, project.path.parent)))
        more = f" and {len(err.diagnostics) - 1} more errors" if len(err.diagnostics) > 1 else ""
        return files_plan(f"booted the program files: {last} no longer compiles ({where}{more})", last.retain)
    return Plan(project, dict(last.sources), loaded, clock, image, last, notes, last.retain, deploys)


def compile_here(
    project: Project, sources: Mapping[str, str], clock: ScanClock, image: ProcessImage
) -> programs.Loaded:
    """Compile in this process and instantiate; a `run` naming nothing is reported like a compile error."""
    try:
        return instantiate(project, load_sources(sources, strict=project.strict), clock, image)
    except UnknownVariable as exc:
        raise unknown_run(project, exc, sources) from None


def instantiate(project: Project, app: Application, clock: ScanClock, image: ProcessImage) -> programs.Loaded:
    """Fresh variables of a compiled program with the project's `run`, tasks and watchdogs."""
    return programs.instantiate(
        app, project.run, clock, image, project.task_interval_us, project.watchdog_factor, project.tasks
    )


def unknown_run(project: Project, exc: UnknownVariable, sources: Mapping[str, str]) -> CompileError:
    first = next(iter(sources), str(project.path))
    return CompileError([Diagnostic(first, 1, 1, f"{exc} (see run = ... in {project.path})")])
