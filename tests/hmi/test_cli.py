"""`plclab hmi`: users from the command line; a first start asks for the admin password on a
terminal, and prints a one-time one without a terminal."""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys
import time

import httpx

from tests.conftest import REPO
from tests.hmi.conftest import free_port


def hmi_env(tmp_path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PLCLAB_")}
    return env | {"PLCLAB_HMI_DATA": str(tmp_path / "data")} | extra


def test_add_user_from_the_environment_without_a_terminal(tmp_path, run_plclab):
    env = hmi_env(tmp_path, PLCLAB_HMI_PASSWORD="operator-pass")
    result = run_plclab("hmi", "--add-user", "olga", "--role", "operator", env=env, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "plclab hmi: user olga (operator) saved"
    short = run_plclab(
        "hmi",
        "--add-user",
        "olga",
        env=hmi_env(tmp_path, PLCLAB_HMI_PASSWORD="short"),
        stdin=subprocess.DEVNULL,
    )
    assert short.returncode == 2 and "at least 8 characters" in short.stderr
    none = run_plclab("hmi", "--add-user", "olga", env=hmi_env(tmp_path), stdin=subprocess.DEVNULL)
    assert none.returncode == 2 and "PLCLAB_HMI_PASSWORD" in none.stderr


def hmi_argv(port: int) -> list[str]:
    """`plclab hmi` on `port`, polling a PLC that is not there (the test is about the first user)."""
    return [
        sys.executable,
        "-m",
        "plc_runtime.cli",
        "hmi",
        "--plc",
        "127.0.0.1:1",
        "--api",
        "",
        "--port",
        str(port),
    ]


def login(port: int, password: str, proc: subprocess.Popen, timeout: float = 20.0) -> httpx.Response:
    """POST /auth/login as admin, once the HMI listens."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return httpx.post(
                f"http://127.0.0.1:{port}/auth/login", json={"username": "admin", "password": password}
            )
        except httpx.ConnectError:
            assert time.monotonic() < deadline and proc.poll() is None
            time.sleep(0.1)


def test_first_start_without_a_terminal_prints_a_one_time_admin_password(tmp_path):
    port = free_port()
    proc = subprocess.Popen(
        hmi_argv(port),
        cwd=REPO,
        env=hmi_env(tmp_path),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        match = re.fullmatch(r"plclab hmi: first start: log in as admin with password (\S+) .*\n", line)
        assert match, line
        response = login(port, match.group(1), proc)
        assert response.status_code == 200 and response.json()["role"] == "admin"
        assert httpx.get(f"http://127.0.0.1:{port}/").status_code == 200
    finally:
        proc.terminate()
        proc.wait(10)


class Terminal:
    """The master side of a pseudo-terminal: what the program wrote, and typing into it."""

    def __init__(self, fd: int) -> None:
        self.fd, self.seen = fd, ""

    def wait_for(self, text: str, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while text not in self.seen:
            assert time.monotonic() < deadline, f"no {text!r} on the terminal; it shows {self.seen!r}"
            if select.select([self.fd], [], [], 0.1)[0]:
                self.seen += os.read(self.fd, 4096).decode(errors="replace")
        self.seen = self.seen.split(text, 1)[1]

    def type(self, line: str) -> None:
        os.write(self.fd, line.encode() + b"\n")


def test_first_start_on_a_terminal_asks_for_the_admin_password(tmp_path):
    port = free_port()
    master, slave = os.openpty()
    proc = subprocess.Popen(
        hmi_argv(port),
        cwd=REPO,
        env=hmi_env(tmp_path),
        stdin=slave,
        stdout=slave,
        stderr=slave,
        start_new_session=True,  # no controlling terminal: getpass reads the pty on stdin
    )
    os.close(slave)
    term = Terminal(master)
    try:
        term.wait_for("choose the password of user admin")
        for password, answer in (
            ("short", "at least 8 characters; try again"),
            ("a-good-password", "1 user(s) in"),
        ):
            term.wait_for("password for admin: ")
            term.type(password)
            term.wait_for("again: ")
            term.type(password)
            term.wait_for(answer)
        assert login(port, "a-good-password", proc).status_code == 200
        assert login(port, "short", proc).status_code == 401
    finally:
        proc.terminate()
        proc.wait(10)
        os.close(master)
