"""Compiling beside a running scan: each compile in a fresh worker process, never in the scan's.

Parsing, checking, generating and above all Python's `compile()` of the generated module are long
stretches that hold the GIL (a single `compile()` of a 1 MB program holds it for about a second),
so in the runtime's process they would stop the scan thread. A real-time runtime therefore
compiles in a worker, `python -m plc_runtime.engine.compiling` (started like io/shared.py's
helpers: a fresh interpreter, never a fork of the runtime with its SCHED_FIFO scan thread), at
normal scheduling and nice COMPILE_NICE. The worker sends back the diagnostics, and for a deploy
what loading needs: the checked model without statement bodies (pickled in CHUNK-sized pieces,
so each `pickle.load` in the runtime's process is short and the scan gets the GIL in between)
and the marshalled code object, so the runtime only unmarshals it and runs the module body.

One compile at a time (`CompileBusy` for a caller that does not wait), each bounded twice: by the
processor time it may use (`cpu_s`, a limit the kernel enforces, the same on a busy machine as
on an idle one) and by how long a caller waits for it (`timeout_s`); a worker over either is
killed and the compile reported as an error. Each worker serves
one compile and ends, which gives its memory back; the next one is started at once, so it has
imported the compiler before the next request comes.
"""

from __future__ import annotations

import contextlib
import io
import marshal
import math
import os
import pickle
import resource
import select
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from plc_runtime.lang.compiler import Compiled, load
from plc_runtime.lang.diagnostics import CompileError, Diagnostic
from plc_runtime.lang.model import CheckedProject
from plc_runtime.loader import Application, UnknownVariable, default_library, load_sources

COMPILE_CPU_S = 30  # processor time; a 1 MB program (the API's default body limit) needs about 3 s
COMPILE_TIMEOUT_S = 120.0  # waiting time: the worker runs at nice COMPILE_NICE, slow on a busy machine
COMPILE_NICE = 10  # below the runtime's threads and the rest of the machine
CHUNK = 200  # objects per pickle piece: a few hundred µs of `pickle.load` each
FRAME = struct.Struct("<Q")


class CompileBusy(RuntimeError):
    """Another compile is running and the caller asked not to wait for it."""


@dataclass(frozen=True)
class Request:
    sources: dict[str, str]
    run: str | None  # the project's `run`, checked like a deploy checks it
    program: bool  # True: send the program back (a deploy); False: only the diagnostics
    cpu_s: int  # processor time the compile may use
    strict: bool = False  # the warnings are errors (the project's [program] strict)


@dataclass(frozen=True)
class Reply:
    diagnostics: bytes  # chunked pickle of the list of diagnostics (only warnings: it compiled)
    unknown_run: str  # the `run` names nothing: why (UnknownVariable's text), else ""
    model: bytes = b""  # chunked pickle of the CheckedProject without statement bodies
    code: bytes = b""  # the marshalled module code
    python: bytes = b""  # the generated Python, UTF-8


def dumps_chunked(obj: object, parts: list[Any]) -> bytes:
    """`obj` pickled after the objects of `parts` in CHUNK-sized pieces sharing one memo, so that
    `loads_chunked` rebuilds it in short steps (the last piece only refers to the pieces before)."""
    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pieces = (len(parts) + CHUNK - 1) // CHUNK
    buf.write(FRAME.pack(pieces))
    for at in range(0, len(parts), CHUNK):
        pickler.dump(parts[at : at + CHUNK])
    pickler.dump(obj)
    return buf.getvalue()


def loads_chunked(data: bytes) -> Any:
    """The object of `dumps_chunked`, one piece per `pickle.load` (the GIL may pass in between)."""
    (pieces,) = FRAME.unpack_from(data)
    unpickler = pickle.Unpickler(io.BytesIO(memoryview(data)[FRAME.size :]))
    for _ in range(pieces):
        unpickler.load()
    return unpickler.load()


def _portable(project: CheckedProject) -> tuple[CheckedProject, list[Any]]:
    """The model the runtime needs (no statement bodies: only the generated code runs them) and
    its many small objects, the variables, to pickle piece by piece first."""
    pous = {name: replace(pou, body=[]) for name, pou in project.pous.items()}
    model = replace(project, pous=pous)
    parts: list[Any] = [var for pou in pous.values() for var in pou.vars.values()]
    parts += [var for conf in project.configurations.values() for var in conf.globals.values()]
    return model, parts


# ---- the worker's side ---------------------------------------------------------------------------


def serve(request: Request) -> Reply:
    """Compile as `Runtime` does in its own process: build, then the `run` it would instantiate."""
    try:
        app = load_sources(request.sources, strict=request.strict)
        app.instantiate(request.run)
    except CompileError as err:
        return Reply(dumps_chunked(err.diagnostics, err.diagnostics), "")
    except UnknownVariable as exc:
        return Reply(dumps_chunked([], []), str(exc))
    warnings = dumps_chunked(app.warnings, app.warnings)
    if not request.program:
        return Reply(warnings, "")
    compiled = app.compiled
    model, parts = _portable(compiled.project)
    return Reply(
        warnings,
        "",
        dumps_chunked(model, parts),
        marshal.dumps(compiled.code),
        compiled.python.encode(),
    )


def main() -> None:
    """One request on stdin, one reply on stdout (each a length and a pickle), then exit."""
    with contextlib.suppress(OSError, AttributeError):  # started from a SCHED_FIFO thread: leave it
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    with contextlib.suppress(OSError, AttributeError):
        os.setpriority(os.PRIO_PROCESS, 0, COMPILE_NICE)
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    stdout.write(b"R")  # ready: the compiler is imported
    stdout.flush()
    header = stdin.read(FRAME.size)
    if len(header) < FRAME.size:
        return  # the runtime ended, or closed a spare worker
    request = pickle.loads(stdin.read(FRAME.unpack(header)[0]))
    with contextlib.suppress(OSError, ValueError):  # SIGXCPU past the limit, SIGKILL a second later
        used = resource.getrusage(resource.RUSAGE_SELF)
        limit = math.ceil(used.ru_utime + used.ru_stime) + request.cpu_s
        resource.setrlimit(resource.RLIMIT_CPU, (limit, limit + 1))
    data = pickle.dumps(serve(request), protocol=pickle.HIGHEST_PROTOCOL)
    stdout.write(FRAME.pack(len(data)) + data)
    stdout.flush()


# ---- the runtime's side --------------------------------------------------------------------------


class CompileWorker:
    """Compiles in worker processes, one compile at a time, `timeout_s` at most each."""

    def __init__(self, timeout_s: float = COMPILE_TIMEOUT_S, cpu_s: int = COMPILE_CPU_S) -> None:
        self.timeout_s = timeout_s
        self.cpu_s = cpu_s
        self._lock = threading.Lock()
        self._proc: subprocess.Popen | None = None  # the next worker, started ahead
        self._running: subprocess.Popen | None = None  # the worker of the compile under way
        self._closed = False
        self.library = default_library()

    def check(
        self, sources: Mapping[str, str], run: str | None, strict: bool = False, wait: bool = True
    ) -> list[Diagnostic]:
        """The warnings; raise CompileError (every diagnostic) or UnknownVariable (`run`), as
        loading would."""
        return self._compile(Request(dict(sources), run, False, self.cpu_s, strict), wait)[1]

    def build(
        self, sources: Mapping[str, str], run: str | None, strict: bool = False, wait: bool = True
    ) -> Application:
        """The compiled application, loaded here with its warnings; raises like `check`."""
        reply, warnings = self._compile(Request(dict(sources), run, True, self.cpu_s, strict), wait)
        model = loads_chunked(reply.model)
        code = marshal.loads(reply.code)
        compiled: Compiled = load(model, reply.python.decode(), code, dict(sources), self.library, warnings)
        return Application(compiled)

    def close(self) -> None:
        """End the workers at once, a compile under way included (its caller gets an error)."""
        self._closed = True
        running = self._running
        if running is not None:
            running.kill()
        with self._lock:
            if self._proc is not None:
                self._stop(self._proc)
                self._proc = None

    def _compile(self, request: Request, wait: bool) -> tuple[Reply, list[Diagnostic]]:
        if not self._lock.acquire(blocking=wait):
            raise CompileBusy("a compile is running; try again when it has finished")
        try:
            reply = self._ask(request)
        finally:
            self._lock.release()
        diagnostics = loads_chunked(reply.diagnostics)
        if any(d.severity == "error" for d in diagnostics):
            raise CompileError(diagnostics)
        if reply.unknown_run:
            raise UnknownVariable(reply.unknown_run)
        return reply, diagnostics

    def _ask(self, request: Request) -> Reply:
        """Hand the request to the worker started ahead, read its reply, start the next worker."""
        deadline = time.monotonic() + self.timeout_s
        if self._closed:
            raise CompileError([self._failure(request, "the runtime is closing")])
        proc = self._proc if self._proc is not None and self._proc.poll() is None else self._start()
        self._proc, self._running = None, proc
        try:
            data = pickle.dumps(request, protocol=pickle.HIGHEST_PROTOCOL)
            if self._read(proc, 1, deadline) != b"R":
                raise OSError("the worker did not start")
            assert proc.stdin is not None
            proc.stdin.write(FRAME.pack(len(data)) + data)
            proc.stdin.flush()
            (size,) = FRAME.unpack(self._read(proc, FRAME.size, deadline))
            reply = pickle.loads(self._read(proc, size, deadline))
        except TimeoutError:
            proc.kill()
            raise CompileError(
                [self._failure(request, f"it did not finish in {self.timeout_s:g} s")]
            ) from None
        except (OSError, EOFError, struct.error, pickle.UnpicklingError) as exc:
            proc.kill()
            if proc.wait() == -signal.SIGXCPU:
                why = f"it needed more than {self.cpu_s} s of processor time"
            else:
                why = f"the compiler process ended ({exc})"
            raise CompileError([self._failure(request, why)]) from None
        finally:
            self._running = None
            self._stop(proc)
            if not self._closed:
                with contextlib.suppress(OSError):
                    self._proc = self._start()
        return reply

    @staticmethod
    def _failure(request: Request, why: str) -> Diagnostic:
        path = next(iter(request.sources), "<input>")
        return Diagnostic(path, 1, 1, f"compile stopped: {why}; nothing was changed")

    @staticmethod
    def _start() -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "plc_runtime.engine.compiling"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )

    @staticmethod
    def _read(proc: subprocess.Popen, size: int, deadline: float) -> bytes:
        """Exactly `size` bytes of the worker's stdout; TimeoutError at the deadline, EOFError at its end."""
        assert proc.stdout is not None
        fd, chunks, got = proc.stdout.fileno(), [], 0
        while got < size:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not select.select([fd], [], [], remaining)[0]:
                raise TimeoutError
            chunk = os.read(fd, min(size - got, 1 << 20))
            if not chunk:
                raise EOFError("end of its output")
            chunks.append(chunk)
            got += len(chunk)
        return b"".join(chunks)

    @staticmethod
    def _stop(proc: subprocess.Popen) -> None:
        """End a worker: it exits after its reply; one that has not is killed."""
        with contextlib.suppress(OSError):
            assert proc.stdin is not None
            proc.stdin.close()
        try:
            proc.wait(0.5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        assert proc.stdout is not None
        proc.stdout.close()


if __name__ == "__main__":  # run the package's copy, whose classes the pickled request names
    from plc_runtime.engine.compiling import main as package_main

    package_main()
