"""The state directory is private (0700) and its files are replaced whole (0600)."""

from __future__ import annotations

import stat

import pytest

from plc_runtime.statedir import StateDirError, open_state, write_private


def mode(path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_a_new_or_loose_state_directory_becomes_0700(tmp_path):
    made = open_state(tmp_path / "a" / "b.state")
    assert mode(made) == 0o700
    loose = tmp_path / "loose"
    loose.mkdir(mode=0o755)
    assert mode(open_state(loose)) == 0o700


def test_private_files_are_0600_and_replaced_whole(tmp_path):
    path = open_state(tmp_path / "s") / "token"
    path.write_text("old")
    path.chmod(0o644)
    write_private(path, b"new")
    assert path.read_bytes() == b"new" and mode(path) == 0o600
    assert [p.name for p in path.parent.iterdir()] == ["token"]  # no temporary file left behind


def test_an_unwritable_place_is_one_sentence_naming_it(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(StateDirError, match=str(blocker)):
        open_state(blocker / "state")
