"""What docs/tag-server.md and docs/plant-io.md promise about Modbus is one text, and the code's."""

from __future__ import annotations

import re

from modbus_server.protocol import READS, SERVED
from modbus_server.server import DEFAULT_LIMITS
from tests.conftest import REPO

START = "<!-- modbus_server:"
END = "<!-- end modbus_server -->"


def section(doc: str) -> str:
    text = (REPO / "docs" / doc).read_text()
    return text[text.index(START) : text.index(END)]


def test_both_servers_docs_carry_the_same_promise():
    assert section("tag-server.md") == section("plant-io.md")


def test_the_promise_names_the_codes_limits_and_defaults_the_code_has():
    text = section("tag-server.md")
    listed = {int(n) for n in re.findall(r"(\d+) (?:read|write|mask)", text)}
    assert listed == set(SERVED)
    for function, (_, limit) in READS.items():
        assert f"1..{limit} " in text, function
    assert f"`max_connections` / `--max-connections` [{DEFAULT_LIMITS.max_connections}]" in text
    assert f"`idle_timeout_s` / `--idle-timeout` [{DEFAULT_LIMITS.idle_timeout_s:g} s]" in text
