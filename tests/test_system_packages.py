"""tools/system-packages.sh, run first by `make test`: the system programs tests need, or how to get them."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from tests.conftest import REPO

SCRIPT = REPO / "tools" / "system-packages.sh"


def script_needing(program: str) -> str:
    """The script with its needs replaced by one program (brought by the Debian package `chromium`)."""
    text = SCRIPT.read_text(encoding="utf-8")
    start, end = text.index("needs=(\n"), text.index("\n)\n")
    return text[:start] + f'needs=(\n    "{program} chromium"' + text[end:]


def test_every_program_there_is_silent_success():
    done = subprocess.run(["bash", "-s"], input=script_needing("/bin/sh"), capture_output=True, text=True)
    assert (done.returncode, done.stdout, done.stderr) == (0, "", "")


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("su") is None, reason="runs the script as another user")
def test_a_user_who_cannot_install_is_stopped_with_the_one_command_to_run(tmp_path):
    done = subprocess.run(
        ["su", "nobody", "-s", "/bin/bash", "-c", "bash -s"],
        input=script_needing(str(tmp_path / "no-such-program")),
        capture_output=True,
        text=True,
    )
    assert done.returncode == 1
    assert "sudo apt-get install -y chromium" in done.stderr and done.stdout == ""
