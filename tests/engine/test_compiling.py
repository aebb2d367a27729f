"""Compiling in worker processes: the same answers as in-process, one at a time, bounded in time."""

from __future__ import annotations

import os
import threading

import pytest

from plc_runtime.engine.compiling import CHUNK, CompileBusy, CompileWorker, dumps_chunked, loads_chunked
from plc_runtime.lang.diagnostics import CompileError
from plc_runtime.loader import UnknownVariable, load_sources

from .conftest import BENCH


def big_program(statements: int) -> str:
    """A PROGRAM of `statements` assignments and as many IFs (about 75 bytes each)."""
    decls = "\n".join(f"x{i} : DINT;" for i in range(statements))
    body = "\n".join(
        f"x{i} := x{max(i - 1, 0)} + {i} * y;\nIF x{i} > 10 THEN y := y + 1; END_IF;"
        for i in range(statements)
    )
    return f"PROGRAM BIG\nVAR\ny : DINT;\n{decls}\nEND_VAR\n{body}\nEND_PROGRAM\n"


@pytest.fixture
def worker():
    made = CompileWorker()
    yield made
    made.close()


def test_a_program_compiled_in_the_worker_runs_like_one_compiled_here(worker):
    there = worker.build({"main.st": BENCH}, "MAIN").instantiate("MAIN")
    here = load_sources({"main.st": BENCH}).instantiate("MAIN")
    for plc in (there, here):
        for k in range(3):
            plc.scan(k * 10_000)
    assert (
        [there.read(v) for v in ("n", "motor", "q")]
        == [here.read(v) for v in ("n", "motor", "q")]
        == [3, 1000, 100]
    )
    assert there.app.project.pous["MAIN"].body == []  # only the generated code runs the statements


def test_errors_and_a_bad_run_come_back_as_from_an_in_process_compile(worker):
    with pytest.raises(CompileError) as err:
        worker.check({"main.st": BENCH.replace("n := n + 1;", "n := m + 1;")}, None)
    assert [(d.path, d.line, d.col, d.message) for d in err.value.diagnostics] == [
        ("main.st", 16, 6, "'m' is not declared")
    ]
    with pytest.raises(UnknownVariable, match="no PROGRAM or CONFIGURATION named 'NOPE'"):
        worker.check({"main.st": BENCH}, "NOPE")


def test_warnings_come_back_with_the_program_and_strict_makes_them_errors(worker):
    lenient = {"main.st": BENCH.replace("q := 100 / divisor;", "q := done;")}  # BOOL into INT: W002
    [warning] = worker.check(lenient, None)
    assert (warning.severity, warning.code) == ("warning", "W002")
    assert worker.build(lenient, None).warnings == [warning]
    with pytest.raises(CompileError) as err:
        worker.build(lenient, None, strict=True)
    assert [(d.severity, d.code) for d in err.value.diagnostics] == [("error", "W002")]


def test_each_compile_has_a_fresh_process_that_ends_after_it(worker):
    worker.check({"main.st": BENCH}, None)
    first = worker._proc.pid  # the one started for the next compile
    worker.check({"main.st": BENCH}, None)
    assert worker._proc.pid != first
    with pytest.raises(ProcessLookupError):
        os.kill(first, 0)  # ended and reaped


def test_a_compile_over_the_time_limit_is_stopped_and_the_next_one_works(worker):
    worker.timeout_s = 0.2
    with pytest.raises(CompileError) as err:
        worker.check({"big.st": big_program(3000)}, None)
    assert [str(d.message) for d in err.value.diagnostics] == [
        "compile stopped: it did not finish in 0.2 s; nothing was changed"
    ]
    worker.timeout_s = 30
    worker.check({"main.st": BENCH}, None)


def test_a_compile_over_its_processor_time_is_stopped(worker):
    worker.cpu_s = 1  # the limit counts from the next whole second the worker has used: 1 to 2 s here
    with pytest.raises(CompileError) as err:
        worker.check({"big.st": big_program(12000)}, None)  # about 6 s of processor time unlimited
    assert [str(d.message) for d in err.value.diagnostics] == [
        "compile stopped: it needed more than 1 s of processor time; nothing was changed"
    ]


def test_a_second_compile_that_does_not_wait_is_refused_while_one_runs(worker):
    started = threading.Event()

    def long() -> None:
        started.set()
        worker.check({"big.st": big_program(300)}, None)

    thread = threading.Thread(target=long)
    thread.start()
    started.wait()
    while not worker._lock.locked():
        pass
    with pytest.raises(CompileBusy, match="a compile is running"):
        worker.check({"main.st": BENCH}, None, wait=False)
    thread.join()


def test_a_chunked_pickle_keeps_shared_objects_shared():
    shared = ["shared"]
    parts = [{"k": k, "shared": shared} for k in range(CHUNK * 2 + 5)]
    again = loads_chunked(dumps_chunked({"parts": parts, "shared": shared}, parts))
    assert again["parts"] == parts and all(p["shared"] is again["shared"] for p in again["parts"])
