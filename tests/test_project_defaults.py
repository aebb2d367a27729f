"""Each project-file default is written once, in plc_runtime/project.py's dataclasses: the keys
table of docs/project-file.md states the same values, and other commands take theirs from there."""

from __future__ import annotations

import re

from plc_runtime.cli import main
from plc_runtime.project import FieldDevice, Mqtt, Project, Retain, Sim
from tests.conftest import REPO


def shown(value: object) -> str:
    """A default as the docs write it: true/false, 10 for 10.0."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def documented() -> dict[str, tuple[str, str]]:
    """The keys table: key cell -> (default cell, meaning cell)."""
    text = (REPO / "docs" / "project-file.md").read_text(encoding="utf-8")
    rows = text.split("## Keys", 1)[1].split("\n## ", 1)[0].splitlines()
    cells = [[c.strip() for c in row.strip().strip("|").split("|")] for row in rows if row.startswith("| `")]
    return {key: (default, meaning) for key, default, meaning in cells}


def test_the_keys_table_states_the_dataclass_defaults():
    tags, api = Project.tags, Project.api
    expected = {
        "`watch`": [Project.watch],
        "`[task] interval_ms`": [Project.task_interval_us / 1000],
        "`[task] watchdog_factor`": [Project.watchdog_factor],
        "`[task] realtime_priority`": [Project.realtime_priority],
        "`[retain] file`, `period_s`": ["none", Retain.period_s],
        "`[tags] host`, `port`, `word_order`, `publish_ms`": [
            tags.host,
            tags.port,
            tags.word_order,
            tags.publish_ms,
        ],
        "`[tags] max_connections`, `idle_timeout_s`": [tags.max_connections, tags.idle_timeout_s],
        "`[api] host`, `port`": [api.host, api.port],
        "`[api] max_body_kb`": [api.max_body_kb],
        "`[api] max_connections`, `idle_timeout_s`": [api.max_connections, api.idle_timeout_s],
        "`[sim] rig`, `device`, `setpoint`, `plant`": [Sim.rig, "the first device", "none", "{}"],
        "`[mqtt] host`, `port`": ["off" if Mqtt.host is None else Mqtt.host, Mqtt.port],
        "`[mqtt] mode`": [f'"{Mqtt.mode}"'],
        "`[mqtt] group_id`, `edge_node`, `client_id`": [
            Mqtt.group_id,
            "the project's name",
            "plclab-<edge_node>",
        ],
        "`[mqtt] username`, `password`, `password_file`": ["none"] * 3,
        "`[mqtt] tls`, `ca_file`, `verify`": [Mqtt.tls, "none", Mqtt.verify],
        "`[mqtt] publish_ms`": [Mqtt.publish_ms],
    }
    table = documented()
    for key, values in expected.items():
        assert table[key][0] == ", ".join(shown(v) for v in values), key


def test_the_device_keys_state_the_dataclass_defaults():
    """The [[devices]] row names each key's default in brackets: `port` (502)."""
    defaults = dict(re.findall(r"`(\w+)` \(([^)`]+)\)", documented()["`[[devices]]`"][1]))
    keys = ("host", "port", "unit_id", "timeout_s", "poll_ms", "word_order")
    assert {key: shown(getattr(FieldDevice, key)) for key in keys} == {key: defaults.get(key) for key in keys}


def test_exec_scans_at_the_default_task_interval(tmp_path, monkeypatch, capsys):
    """`plclab exec --cycles` without --cycle-ms steps the clock by the default task interval."""
    program = tmp_path / "p.st"
    program.write_text("PROGRAM P\nVAR t : TON; END_VAR\nt(IN := TRUE, PT := T#1h);\nEND_PROGRAM\n")
    monkeypatch.setattr(Project, "task_interval_us", 20_000)
    assert main(["exec", str(program), "--cycles", "3", "--print", "t.ET", "--json"]) == 0
    assert '"t.ET": "T#40ms"' in capsys.readouterr().out
