"""IEC 61131-3 conformance: one small program per rule of the standard's tables (and per dialect
form of docs/st-language.md), each run by `plclab exec` and held to the values written in it."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from tests.conftest import REPO

from .suite import Case, cases, expected

CASES = cases()


@pytest.fixture(scope="module")
def results() -> dict[str, dict]:
    """Every program run once, all in one process."""
    proc = subprocess.run(
        [sys.executable, "-m", "tests.conformance.suite", *(str(c.path) for c in CASES)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    return {r["path"]: r for r in map(json.loads, proc.stdout.splitlines())}


def _param(case: Case):
    marks = [pytest.mark.xfail(reason=case.xfail, strict=True)] if case.xfail else []
    return pytest.param(case, id=case.path.stem, marks=marks)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_rule(case: Case, results: dict[str, dict]) -> None:
    result = results[str(case.path)]
    stderr = result["stderr"]
    assert "Traceback" not in stderr
    for line, col, message in case.errors:
        assert f"{case.path}:{line}:{col}: error: " in stderr and message in stderr, stderr
    if case.errors:
        assert result["rc"] == 1
        return
    for code, line, col in case.warnings:
        assert any(
            w.startswith(f"{case.path}:{line}:{col}: warning: ") and w.endswith(f"[{code}]")
            for w in stderr.splitlines()
        ), stderr
    if case.fault is not None:
        assert result["rc"] == 1 and "fault in" in stderr and case.fault in stderr, stderr
        return
    assert result["rc"] == 0, stderr
    got = json.loads(result["stdout"]) if case.values else {}
    for name, text in case.values.items():
        want = expected(text)
        if isinstance(want, float):
            assert got[name] == pytest.approx(want, rel=1e-6, abs=1e-12), name
        else:
            assert got[name] == want, name


def test_every_program_states_what_it_expects():
    for case in CASES:
        assert case.values or case.errors or case.fault is not None, case.path.name


def test_the_dialect_table_names_a_program_for_each_form_and_each_dialect_program_has_a_row():
    text = (REPO / "docs" / "st-language.md").read_text(encoding="utf-8")
    table = text.split("### Dialect forms, side by side", 1)[1].split("\n## ", 1)[0]
    named = {
        n
        for row in table.splitlines()
        if row.startswith("| ")
        for n in re.findall(r"`(\w+)`", row.split("|")[-2])
    }
    programs = {c.path.stem for c in CASES}
    assert named and named <= programs, named - programs
    assert {p for p in programs if p.startswith("dialect_")} <= named
