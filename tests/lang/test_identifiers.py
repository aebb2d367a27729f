"""Names: a declared name is an IEC identifier or refused at its place; names that Python or the
generated code would read otherwise (keywords, builtins, the code's own helpers) work everywhere."""

from __future__ import annotations

import pytest

from plc_runtime.engine import Runtime
from plc_runtime.lang.model import STATUS_ROOTS
from plc_runtime.project import load_project

from .conftest import errors, instance

# Upper-cased, these spell Python keywords and builtins, and the generated code's own names
# (`self._g`, `self._f`, `self._clock`, `cell`, the temporaries `_t1`, the helper `_to_real`).
PYTHONIC = ("class", "None", "self", "lambda", "print", "_f", "_g", "_clock", "cell", "_t1", "_to_real")
SOURCE = (
    "PROGRAM P\nVAR RETAIN\n"
    + "".join(f"    {name} : INT := {k};\n" for k, name in enumerate(PYTHONIC))
    + "END_VAR\n"
    + "".join(f"{name} := {name} + 1;\n" for name in PYTHONIC)
    + "END_PROGRAM\n"
)


@pytest.mark.parametrize(
    ("decl", "col"),
    [("__assert_1 : BOOL;", 5), ("x, a__b : INT;", 8), ("s : STRUCT ok : INT; __x : INT; END_STRUCT;", 26)],
)
def test_a_name_with_two_underscores_in_a_row_is_refused_where_it_is_declared(decl, col):
    found = errors(f"PROGRAM P\nVAR {decl} END_VAR\nEND_PROGRAM\n")
    assert len(found) == 1 and found[0].startswith(f"2:{col}: ") and "two underscores in a row" in found[0]


def test_pou_type_and_enumeration_names_are_identifiers_too():
    src = "TYPE __T : (A, __B); END_TYPE\nFUNCTION_BLOCK __FB\nEND_FUNCTION_BLOCK\n"
    found = errors(src)
    assert len(found) == 3 and all("two underscores in a row" in m for m in found)


def test_names_python_reads_otherwise_are_read_written_and_scanned():
    plc = instance(SOURCE)
    plc.scan(0)
    assert [plc.read(name) for name in PYTHONIC] == list(range(1, len(PYTHONIC) + 1))
    plc.write("class", 40)
    plc.scan(10_000)
    assert plc.read("CLASS") == 41 and plc.read("none") == 3


def test_names_python_reads_otherwise_are_printed_by_exec(run_plclab, tmp_path):
    path = tmp_path / "p.st"
    path.write_text(SOURCE)
    result = run_plclab("exec", str(path), "--cycles", "2", "--print", ",".join(PYTHONIC))
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == [f"{name} = {k + 2}" for k, name in enumerate(PYTHONIC)]


def test_names_python_reads_otherwise_are_forced_and_retained(tmp_path):
    (tmp_path / "p.st").write_text(SOURCE)
    (tmp_path / "p.toml").write_text(
        'name = "t"\nprograms = ["p.st"]\nwatch = false\n[retain]\nfile = "retain.json"\n'
        "[tags]\nport = 0\n[api]\nport = 0\n"
    )
    project = load_project(tmp_path / "p.toml")
    rt = Runtime.from_project(project, lockstep=True)
    rt.start()
    rt.force("lambda", 100)
    rt.run_for(0.05)
    assert rt.read("lambda") == 100 and rt.forced() == {"lambda": 100}
    rt.release("lambda")
    rt.write("self", 50)
    rt.step()
    rt.close()
    rt = Runtime.from_project(project, lockstep=True)
    rt.start()
    assert rt.read("self") == 51 and rt.read("lambda") == 101
    assert {e.path for e in rt.variables()} >= {name.upper() for name in PYTHONIC}
    rt.close()


@pytest.mark.parametrize(
    "source",
    [
        "PROGRAM P\nVAR _plc : INT; END_VAR\nEND_PROGRAM\n",
        "PROGRAM P\nEND_PROGRAM\nCONFIGURATION C\nVAR_GLOBAL _Task : INT; END_VAR\n"
        "PROGRAM _dev : P;\nEND_CONFIGURATION\n",
    ],
)
def test_the_status_tags_first_names_are_no_top_level_variable(source):
    found = errors(source)
    assert found and all("the runtime's name for its status tags" in m for m in found), found


def test_every_status_tag_starts_with_a_reserved_name(tmp_path):
    (tmp_path / "p.st").write_text("PROGRAM P\nVAR x : INT; END_VAR\nEND_PROGRAM\n")
    (tmp_path / "p.toml").write_text('name = "t"\nprograms = ["p.st"]\n')
    rt = Runtime.from_project(load_project(tmp_path / "p.toml"), lockstep=True)
    status = [e.path for e in rt.variables() if e.section == "STATUS"]
    rt.close()
    assert status and all(path.split(".")[0] in STATUS_ROOTS for path in status)
