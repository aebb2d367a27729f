"""The OPC UA server of `plclab runtime` (docs/opcua.md), seen by independent clients in their own
processes: asyncua's `uaread`/`uawrite` and tests/server/opcua_client.py, over real sockets."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import stat
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from plc_runtime.project import ProjectError, load_project
from tests.conftest import REPO

pytest.importorskip("asyncua")

BIN = Path(sys.executable).parent
CLIENT = REPO / "tests" / "server" / "opcua_client.py"
PROGRAM = """PROGRAM MAIN
VAR
  count : DINT;
  speed : REAL := 1.5;
  echo : REAL;
  start AT %IX0.0 : BOOL;
  arr : ARRAY[0..2] OF DINT;
  t : TON;
END_VAR
count := count + 1;
arr[1] := 7;
echo := speed * 2.0;
END_PROGRAM
"""
PROJECT = """name = "ua"
programs = ["main.st"]
watch = false
[task]
realtime_priority = 0
watchdog_factor = 1000
[tags]
port = 0
writable = ["SPEED", "ARR*"]
[api]
port = 0
{opcua}
"""
CATALOGUE = '[display."SPEED"]\nunit = "m/s"\nmin = 0.0\nmax = 5.0\n'
CLASSROOM = (
    '[opcua]\nport = 4840\nanonymous = "read"\nsecurity = ["Basic256Sha256", "None"]\npublish_ms = 20\n'
)


class Bench:
    """A running `plclab runtime --opcua 0`: its OPC UA endpoint, its API and its token."""

    def __init__(self, folder: Path, opcua: str) -> None:
        (folder / "main.st").write_text(PROGRAM, encoding="utf-8")
        (folder / "ua.hmi.toml").write_text(CATALOGUE, encoding="utf-8")  # the HMI's: units, ranges
        self.project = folder / "ua.toml"
        self.project.write_text(PROJECT.format(opcua=opcua), encoding="utf-8")
        env = {k: v for k, v in os.environ.items() if k != "PLCLAB_API_TOKEN"}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "plc_runtime.cli", "runtime", "--project", str(self.project),
             "--opcua", "0"],
            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        self.url = self.api = ""
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            if found := re.search(r"engineering API on (http://\S+)/api", line):
                self.api = found.group(1)
            if found := re.search(r"OPC UA server on (opc\.tcp://\S+)", line):
                self.url = found.group(1)
                break
        assert self.url, self.proc.stderr.read() if self.proc.stderr else ""
        self.state = folder / "ua.state"
        self.token = (self.state / "api.token").read_text().strip()

    def client(self, *args: str, user: str = "engineer", password: str | None = None,
               security: str = "None") -> object:  # fmt: skip
        done = subprocess.run(
            [sys.executable, str(CLIENT), self.url, user, password or self.token, security, *args],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert done.stdout, done.stderr
        return json.loads(done.stdout)

    def variable(self, path: str) -> object:
        return httpx.get(f"{self.api}/api/variables/{path}", timeout=5).json()["value"]

    def close(self) -> None:
        self.proc.send_signal(signal.SIGTERM)
        try:
            assert self.proc.wait(timeout=20) == 0
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture(scope="module")
def classroom(tmp_path_factory) -> Iterator[Bench]:
    """Anonymous read-only browsing and the None policy asked for."""
    bench = Bench(tmp_path_factory.mktemp("classroom"), CLASSROOM)
    yield bench
    bench.close()


def uatool(tool: str, bench: Bench, *args: str, password: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / tool), "-u", bench.url, "--user", "engineer", "--password", password or bench.token,
         *args],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip


def test_every_tag_is_a_node_under_plc_with_its_iec_type_mapped(classroom):
    assert classroom.client("browse", "ns=2;i=1") == [
        "2:Run", "2:Stop", "2:Restart", "2:MAIN", "2:_PLC", "2:_TASK", "2:_TAGS"
    ]  # fmt: skip
    assert classroom.client("browse", "ns=2;s=MAIN") == [
        "2:COUNT",
        "2:SPEED",
        "2:ECHO",
        "2:START",
        "2:ARR",
        "2:T",
    ]
    assert classroom.client("browse", "ns=2;s=MAIN.T") == ["2:IN", "2:PT", "2:Q", "2:ET"]
    read = classroom.client(
        "read", "ns=2;s=MAIN.SPEED", "ns=2;s=MAIN.START", "ns=2;s=MAIN.ARR", "ns=2;s=MAIN.T.PT",
        "ns=2;s=_PLC.STATE",
    )  # fmt: skip
    assert read == [
        [1.5, "Float"],
        [False, "Boolean"],
        [[0, 7, 0], "Int32"],
        [0, "Int32"],
        [read[4][0], "Int16"],
    ]
    assert classroom.client("units", "ns=2;s=MAIN.SPEED") == ["m/s", 0.0, 5.0]  # from ua.hmi.toml
    cycles = uatool("uaread", classroom, "-n", "ns=2;s=_TASK.MAIN.CYCLES")
    assert cycles.returncode == 0 and int(cycles.stdout.split()[-1]) > 0, cycles.stderr


def test_a_write_is_applied_by_the_scan_as_a_modbus_write_is(classroom):
    done = uatool("uawrite", classroom, "-n", "ns=2;s=MAIN.SPEED", "-t", "float", "2.25")
    assert done.returncode == 0, done.stderr
    assert classroom.variable("SPEED") == 2.25  # the program's variable, not only the node
    assert classroom.variable("ECHO") == 4.5  # and the program ran with it
    assert classroom.client("read", "ns=2;s=MAIN.ECHO") == [[4.5, "Float"]]


def test_read_only_tags_wrong_passwords_and_anonymous_writes_are_refused(classroom):
    assert (
        "BadNotWritable" in uatool("uawrite", classroom, "-n", "ns=2;s=MAIN.COUNT", "-t", "int32", "5").stdout
    )
    assert (
        "BadNotWritable"
        in uatool("uawrite", classroom, "-n", "ns=2;s=MAIN.START", "-t", "bool", "true").stdout
    )
    refused = uatool("uawrite", classroom, "-n", "ns=2;s=MAIN.SPEED", "-t", "float", "9", password="wrong")
    assert refused.returncode != 0
    assert classroom.client("read", "ns=2;s=MAIN.SPEED", user="-")[0][1] == "Float"  # anonymous may read
    anonymous = subprocess.run(
        [str(BIN / "uawrite"), "-u", classroom.url, "-n", "ns=2;s=MAIN.SPEED", "-t", "float", "9"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert "BadUserAccessDenied" in anonymous.stdout
    assert classroom.variable("SPEED") != 9


def test_a_subscription_is_notified_of_each_change(classroom):
    counts = classroom.client("subscribe", "ns=2;s=MAIN.COUNT", "3")
    assert counts == sorted(counts) and len(set(counts)) == 3


def test_a_deploy_that_changes_the_map_rebuilds_the_nodes(classroom):
    changed = PROGRAM.replace("  echo : REAL;", "  echo : REAL;\n  added : INT := 42;")
    auth = {"Authorization": f"Bearer {classroom.token}"}
    done = httpx.post(f"{classroom.api}/api/deploy", json={"sources": {"main.st": changed}}, headers=auth)
    assert done.status_code == 200, done.text
    deadline = time.monotonic() + 15.0  # the server rebuilds its nodes after the deploy's answer
    while (read := classroom.client("read", "ns=2;s=MAIN.ADDED", "ns=2;s=MAIN.SPEED"))[0][1] != "Int16":
        assert time.monotonic() < deadline, read
        time.sleep(0.2)
    assert read == [[42, "Int16"], [2.25, "Float"]]  # the new variable; the kept one keeps its value


def test_by_default_only_authenticated_basic256sha256_sessions_are_served(tmp_path):
    bench = Bench(tmp_path, "[opcua]\nport = 4840\n")
    try:
        assert bench.client("endpoints") == ["Basic256Sha256"]
        assert "error" in bench.client("read", "ns=2;s=MAIN.SPEED", security="None")
        folder = str(tmp_path)
        assert bench.client("read", folder, "ns=2;s=MAIN.SPEED", security="Basic256Sha256") == [
            [1.5, "Float"]
        ]
        assert "error" in bench.client(
            "read", folder, "ns=2;s=MAIN.SPEED", user="-", security="Basic256Sha256"
        )
        for name in ("server.der", "server.pem"):
            assert stat.S_IMODE((bench.state / "opcua" / name).stat().st_mode) == 0o600
    finally:
        bench.close()


def test_the_opcua_table_is_checked_key_by_key(tmp_path):
    (tmp_path / "main.st").write_text(PROGRAM, encoding="utf-8")
    path = tmp_path / "p.toml"
    for table, message in (
        ('anonymous = "yes"', r'opcua\.anonymous: is "off" or "read"'),
        ('security = ["None"]', r"opcua\.security: lists \"Basic256Sha256\""),
        ("port = 70000", r"opcua\.port: a TCP port is 1\.\.65535"),
        ("users = []", r"opcua\.users: unknown key"),
    ):
        path.write_text(PROJECT.format(opcua=f"[opcua]\n{table}\n"), encoding="utf-8")
        with pytest.raises(ProjectError, match=rf"^{re.escape(str(path))}: {message}"):
            load_project(path)
    path.write_text(PROJECT.format(opcua=""), encoding="utf-8")
    assert load_project(path).opcua.port is None  # off by default


def test_run_stop_and_restart_are_methods_only_an_authenticated_session_may_call(tmp_path):
    bench = Bench(tmp_path, CLASSROOM)
    try:
        status = f"{bench.api}/api/status"
        stopped = uatool("uacall", bench, "-n", "ns=2;i=1", "-m", "2:Stop")  # Objects/PLC/Stop
        assert stopped.returncode == 0, stopped.stdout + stopped.stderr
        assert httpx.get(status, timeout=5).json()["state"] == "STOP"
        anonymous = subprocess.run(
            [str(BIN / "uacall"), "-u", bench.url, "-n", "ns=2;i=1", "-m", "2:Run"],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert anonymous.returncode != 0 and "BadUserAccessDenied" in anonymous.stdout
        assert httpx.get(status, timeout=5).json()["state"] == "STOP"  # the anonymous Run did nothing
        ran = uatool("uacall", bench, "-n", "ns=2;i=1", "-m", "2:Run")
        assert ran.returncode == 0, ran.stdout + ran.stderr
        assert httpx.get(status, timeout=5).json()["state"] == "RUN"
    finally:
        bench.proc.send_signal(signal.SIGTERM)
        stdout, _ = bench.proc.communicate(timeout=30)
    assert "runtime: OPC UA: 'engineer' called Stop; the PLC is STOP\n" in stdout  # the runtime's log
    assert "runtime: OPC UA: 'engineer' called Run; the PLC is RUN\n" in stdout
    assert stdout.count("called") == 2  # the anonymous call never reached the runtime


def test_a_uasubscribe_process_is_told_each_new_count(classroom):
    watcher = subprocess.Popen(
        [str(BIN / "uasubscribe"), "-u", classroom.url, "--user", "engineer", "--password", classroom.token,
         "-n", "ns=2;s=MAIN.COUNT"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    try:
        assert watcher.stdout is not None
        counts = []
        for line in watcher.stdout:
            if found := re.search(r"Variant\(Value=(\d+), VariantType=<VariantType\.Int32", line):
                counts.append(int(found.group(1)))
                if len(counts) == 3:
                    break
        assert counts == sorted(counts) and len(set(counts)) == 3
    finally:
        watcher.kill()
        watcher.wait()


def test_the_servers_limits_sessions_message_size_and_refused_log_ins(tmp_path):
    """16 sessions at a time, the 17th refused; 32 connections, the 33rd closed; a request past
    4 MB refused and the connection closed, the server serving on; a run of refused log-ins logged
    once."""
    bench = Bench(tmp_path, CLASSROOM)
    try:
        answers, served = bench.client("sessions", "17", "ns=2;s=MAIN.SPEED")
        assert answers == ["ok"] * 16 + ["BadMaxConnectionsReached"] and served == "Float"
        host, port = bench.url.removeprefix("opc.tcp://").split("/")[0].rsplit(":", 1)
        idle = [socket.create_connection((host, int(port)), timeout=10) for _ in range(33)]
        try:  # 32 connections without a session are kept (10 s, for a Hello and a session)
            idle[32].settimeout(3)
            assert idle[32].recv(1) == b""  # the 33rd is closed at once, not after those 10 s
            idle[0].settimeout(0.5)
            with pytest.raises(TimeoutError):
                idle[0].recv(1)  # the first is still open
        finally:
            for connection in idle:
                connection.close()
        assert bench.client("write-bytes", "ns=2;s=MAIN.SPEED", str(5 << 20)) == [
            "BadRequestTooLarge",
            "Float",
        ]
        assert bench.client("write-bytes", "ns=2;s=MAIN.SPEED", str(3 << 20)) == ["BadTypeMismatch", "Float"]
        guesses = [
            subprocess.Popen(
                [
                    str(BIN / "uaread"),
                    "-u",
                    bench.url,
                    "--user",
                    "engineer",
                    "--password",
                    f"guess{i}",
                    "-n",
                    "ns=2;s=MAIN.SPEED",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )  # fmt: skip
            for i in range(6)
        ]
        assert all(guess.wait(60) != 0 for guess in guesses)
    finally:
        bench.proc.send_signal(signal.SIGTERM)
        _, stderr = bench.proc.communicate(timeout=30)
    logged = stderr.count("opcua: log-in refused for user 'engineer'")
    assert 1 <= logged < 6, stderr  # at most one line per 10 s, each counting those it stands for


def test_refused_log_ins_are_logged_once_per_ten_seconds_with_a_count(monkeypatch, caplog):
    from plc_runtime.server import opcua_process

    now = [100.0]
    monkeypatch.setattr(opcua_process.time, "monotonic", lambda: now[0])
    users = opcua_process.TokenUsers(anonymous=False, token="secret")
    for step in (0.0, 1.0, 1.0, 9.0, 0.5):  # at 100, 101, 102, 111, 111.5
        now[0] += step
        assert users.get_user(None, "eve", "guess") is None
    assert users.get_user(None, "ann", "secret") is not None
    assert [r.getMessage() for r in caplog.records] == [
        "opcua: log-in refused for user 'eve'",
        "opcua: log-in refused for user 'eve' (2 more since the last line)",
    ]
