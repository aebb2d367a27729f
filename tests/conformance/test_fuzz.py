"""A mutation fuzzer over the conformance programs: tokens deleted, duplicated, swapped, literals
changed. Whatever comes out is compiled and, when it compiles, scanned: it is accepted or refused
with path:line:col, never a Python exception or an internal compiler error (E999)."""

from __future__ import annotations

import random
import re
import time

import pytest

from plc_runtime.engine.watchdog import ScanWatchdog
from plc_runtime.lang.compiler import diagnose
from plc_runtime.lang.diagnostics import CompileError
from plc_runtime.loader import PlcFault, UnknownVariable, load_sources
from plc_runtime.stdlib import LIBRARY

from .suite import cases

SEED = 61131
MUTANTS = 300  # bounded twice: this many, or BUDGET_S, whichever comes first
BUDGET_S = 3.0
SCAN_BUDGET_S = 0.05  # a mutant's runaway loop ends in a watchdog fault
TOKEN = re.compile(r"\(\*.*?\*\)|'(?:\$.|[^'])*'|\w+#[\w.:\-]+|\w+|:=|=>|<>|<=|>=|\*\*|\S", re.DOTALL)
LITERALS = ["0", "-1", "32767", "32768", "1e308", "16#FFFFFFFFFFFFFFFFF", "T#-1s", "'$'", "2#", "1.0", "''"]


def mutate(text: str, rng: random.Random) -> str:
    tokens = TOKEN.findall(text)
    for _ in range(rng.randint(1, 3)):
        k = rng.randrange(len(tokens))
        how = rng.randrange(4)
        if how == 0:
            del tokens[k]
        elif how == 1:
            tokens.insert(k, tokens[k])
        elif how == 2:
            j = rng.randrange(len(tokens))
            tokens[k], tokens[j] = tokens[j], tokens[k]
        else:
            numbers = [i for i, t in enumerate(tokens) if t[0].isdigit() or t[0] == "'"]
            tokens[rng.choice(numbers) if numbers else k] = rng.choice(LITERALS)
        if not tokens:
            break
    return " ".join(tokens).replace(" ; ", ";\n")


def exercise(path: str, text: str, watchdog: ScanWatchdog) -> None:
    """Compile and, if clean, scan a mutant; only the user-facing outcomes may happen."""
    sources = {path: text}
    for d in diagnose(sources, LIBRARY):
        assert d.code != "E999", f"{d.message}\n--- mutant:\n{text}"
        assert d.path == path and d.line >= 1 and d.col >= 1, d
    try:
        plc = load_sources(sources).instantiate()
    except (CompileError, UnknownVariable):
        return
    for k in range(3):
        watchdog.begin(SCAN_BUDGET_S, plc.watchdog)
        try:
            plc.scan(k * 10_000)
        except PlcFault:
            return
        finally:
            watchdog.end()


@pytest.fixture
def watchdog():
    dog = ScanWatchdog(ScanWatchdog.poll_for(SCAN_BUDGET_S))
    yield dog
    dog.close()


def test_mutated_programs_are_accepted_or_refused_with_a_place_never_a_traceback(watchdog):
    rng = random.Random(SEED)
    programs = [(str(c.path), c.path.read_text(encoding="utf-8")) for c in cases()]
    deadline = time.monotonic() + BUDGET_S
    done = 0
    while done < MUTANTS and time.monotonic() < deadline:
        path, text = rng.choice(programs)
        exercise(path, mutate(text, rng), watchdog)
        done += 1
    assert done >= 50  # the budget let the fuzzer try enough mutants to mean something
