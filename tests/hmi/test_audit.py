"""The audit log keeps a deploy as hashes and a bounded diff, each program text once per version,
and converts entries of the old form (whole texts inline) when it is opened."""

from __future__ import annotations

import hashlib
import json
import sqlite3

from hmi_web.audit import DIFF_LINES, Audit
from hmi_web.store import open_db


def sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def test_a_big_deploy_is_stored_once_per_version_with_a_bounded_entry(tmp_path):
    db = open_db(tmp_path / "hmi.sqlite", "")
    audit = Audit(db)
    big = "".join(f"    X{i} := X{i} + {i};\n" for i in range(100_000))  # 2.6 MB
    changed = big.replace("X7 + 7;", "X7 + 8;").replace("X9 + 9;", "X9 - 9;")
    for old, new in ((big, changed), (changed, big), (big, changed)):
        audit.record_deploy("erik", "deploy", {"main.st": old}, {"main.st": new})
    assert db.execute("SELECT COUNT(*) FROM audit_texts").fetchone()[0] == 2
    stored = db.execute("SELECT SUM(LENGTH(old) + LENGTH(new)) FROM audit").fetchone()[0]
    assert stored < 3 * 2048  # three entries of hashes and a few changed lines
    entry = audit.query(0, 2**62)[0]
    assert entry["target"] == "main.st" and entry["old"] == {"main.st": sha(big)}
    assert entry["new"]["main.st"] == {
        "sha256": sha(changed),
        "added": 2,
        "removed": 2,
        "diff": ["-    X7 := X7 + 7;", "+    X7 := X7 + 8;", "-    X9 := X9 + 9;", "+    X9 := X9 - 9;"],
    }
    assert audit.text(sha(big)) == big

    rewritten = "".join(f"Y{i} := {i};\n" for i in range(1000))
    audit.record_deploy("erik", "deploy_refused", {"main.st": None}, {"main.st": rewritten})
    summary = audit.query(0, 2**62)[0]["new"]["main.st"]
    assert summary["added"] == 1000 and summary["removed"] == 0 and len(summary["diff"]) == DIFF_LINES


def test_entries_of_the_old_form_are_converted_when_the_log_is_opened(tmp_path):
    path = tmp_path / "hmi.sqlite"
    with sqlite3.connect(path) as db:  # the log as an HMI before the hashed form wrote it
        db.execute(
            "CREATE TABLE audit (id INTEGER PRIMARY KEY, t INTEGER NOT NULL, user TEXT NOT NULL, "
            "action TEXT NOT NULL, target TEXT NOT NULL, old TEXT, new TEXT)"
        )
        rows = [
            (1, "erik", "deploy", "a.st,b.st", {"a.st": "A\n", "b.st": None}, {"a.st": "B\n", "b.st": "C\n"}),
            (2, "olga", "write", "LEVEL", 1.0, 2.0),
            (3, "erik", "deploy_refused", "a.st", {"a.st": "B\n"}, {"a.st": "B\nbroken\n"}),
        ]
        db.executemany(
            "INSERT INTO audit (t, user, action, target, old, new) VALUES (?, ?, ?, ?, ?, ?)",
            [(t, u, a, tg, json.dumps(o), json.dumps(n)) for t, u, a, tg, o, n in rows],
        )
    audit = Audit(open_db(path, ""))
    entries = {e["action"]: e for e in audit.query(0, 2**62)}
    assert entries["deploy"]["old"] == {"a.st": sha("A\n"), "b.st": None}
    assert entries["deploy"]["new"] == {
        "a.st": {"sha256": sha("B\n"), "added": 1, "removed": 1, "diff": ["-A", "+B"]},
        "b.st": {"sha256": sha("C\n"), "added": 1, "removed": 0, "diff": ["+C"]},
    }
    assert entries["deploy_refused"]["new"]["a.st"]["diff"] == ["+broken"]
    assert (entries["write"]["old"], entries["write"]["new"]) == (1.0, 2.0)
    assert [audit.text(sha(t)) for t in ("A\n", "B\n", "C\n")] == ["A\n", "B\n", "C\n"]
    assert Audit(audit.db).query(0, 2**62) == audit.query(0, 2**62)  # opened again: nothing to convert
