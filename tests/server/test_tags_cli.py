"""`plclab tags PROJECT`: the map as CSV or JSON, and one clear message for every user mistake."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from plc_runtime.cli import main

PROGRAM = """PROGRAM P
VAR
    level AT %IW0 : INT;
    motor AT %QW0 : INT;
    gain AT %MD0 : REAL := 0.5;
    enable : BOOL := TRUE;
END_VAR
motor := REAL_TO_INT(INT_TO_REAL(level) * gain);
END_PROGRAM
"""


def project(tmp_path: Path, program: str = PROGRAM, extra: str = "") -> Path:
    (tmp_path / "p.st").write_text(program, encoding="utf-8")
    path = tmp_path / "p.toml"
    path.write_text(f'programs = ["p.st"]\n{extra}', encoding="utf-8")
    return path


def test_csv_lists_every_tag_with_type_access_and_address(tmp_path, capsys):
    assert main(["tags", str(project(tmp_path))]) == 0
    out = capsys.readouterr().out
    header, body = out.split("\n", 1)
    assert header == "# plclab tag map; word_order=high_first"
    rows = {r["name"]: r for r in csv.DictReader(io.StringIO(body))}
    assert rows["GAIN"] == {"name": "GAIN", "type": "REAL", "access": "rw", "table": "holding_register",
                            "address": "2048", "modicon": "402049", "registers": "2",
                            "node_id": "ns=2;s=P.GAIN", "metric": "GAIN"}  # fmt: skip
    assert (rows["LEVEL"]["table"], rows["LEVEL"]["access"]) == ("input_register", "ro")
    assert (rows["ENABLE"]["table"], rows["ENABLE"]["address"]) == ("coil", "8192")
    assert rows["_TASK.MAIN.CYCLES"]["table"] == "input_register"
    assert rows["_PLC.STATE"]["address"] == "4096"


def test_json_to_a_file_with_the_project_word_order(tmp_path, capsys):
    out = tmp_path / "tags.json"
    path = project(tmp_path, extra='[tags]\nword_order = "low_first"\n')
    assert main(["tags", str(path), "--format", "json", "--output", str(out)]) == 0
    assert capsys.readouterr().out == ""
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert doc["word_order"] == "low_first"
    assert {"name": "MOTOR", "type": "INT", "access": "rw", "table": "holding_register", "address": 0,
            "modicon": "400001", "registers": 1, "node_id": "ns=2;s=P.MOTOR",
            "metric": "MOTOR"} in doc["tags"]  # fmt: skip


@pytest.mark.parametrize(
    ("program", "extra", "expected"),
    [
        (
            PROGRAM,
            "[tags]\nword_order = 'middle'\n",
            "p.toml: tags.word_order: is one of high_first, low_first",
        ),
        ("PROGRAM P\nVAR x : INT; END_VAR\nx := y;\nEND_PROGRAM\n", "", "p.st:3:6: error:"),
    ],
)
def test_a_bad_project_or_program_is_one_message_and_exit_1(tmp_path, capsys, program, extra, expected):
    assert main(["tags", str(project(tmp_path, program, extra))]) == 1
    err = capsys.readouterr().err
    assert expected in err
    assert "Traceback" not in err


def test_a_missing_project_and_an_unwritable_output(tmp_path, capsys, run_plclab):
    result = run_plclab("tags", str(tmp_path / "nope.toml"))
    assert result.returncode == 1
    assert "nope.toml: cannot read the project file" in result.stderr
    assert "Traceback" not in result.stderr
    assert main(["tags", str(project(tmp_path)), "--output", str(tmp_path / "no" / "dir.csv")]) == 1
    assert "error: cannot write" in capsys.readouterr().err


def test_the_access_column_follows_tags_writable_and_an_unmatched_pattern_is_warned(tmp_path, capsys):
    path = project(tmp_path, extra='[tags]\nwritable = ["enab*", "speed"]\n')
    assert main(["tags", str(path)]) == 0
    out, err = capsys.readouterr()
    rows = {r["name"]: r["access"] for r in csv.DictReader(io.StringIO(out.split("\n", 1)[1]))}
    assert rows == {"LEVEL": "ro", "MOTOR": "rw", "GAIN": "rw", "ENABLE": "rw"} | {
        n: "ro" for n in rows if n.startswith("_")
    }
    assert err == f"warning: {path}: tags.writable: 'speed' matches no variable\n"
    assert main(["tags", str(project(tmp_path))]) == 0
    assert (
        "\nENABLE,BOOL,ro,coil,8192,008193,1,ns=2;s=P.ENABLE,ENABLE\n" in capsys.readouterr().out
    )  # by default: ro, same place
