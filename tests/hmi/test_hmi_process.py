"""The real `plclab hmi` process: a private data directory, and its HTTP server's connection limit
and idle timeout from the configuration file."""

from __future__ import annotations

import socket
import sqlite3
import stat
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

from tests.conftest import REPO
from tests.hmi.conftest import free_port
from tests.hmi.test_cli import hmi_argv, hmi_env


@contextmanager
def running_hmi(tmp_path: Path, *extra: str) -> Iterator[int]:
    """`plclab hmi` with an admin password from the environment, once it answers; its port."""
    port = free_port()
    env = hmi_env(tmp_path, PLCLAB_HMI_ADMIN_PASSWORD="admin-pass")
    proc = subprocess.Popen(
        [*hmi_argv(port), *extra],
        cwd=REPO,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                httpx.get(f"http://127.0.0.1:{port}/auth/me")
                break
            except httpx.TransportError:
                assert proc.poll() is None, proc.stderr.read()
                assert time.monotonic() < deadline, "the HMI does not answer"
                time.sleep(0.1)
        yield port
    finally:
        proc.terminate()
        proc.wait(10)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_the_data_directory_is_0700_and_its_files_0600_also_when_made_before(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    data.chmod(0o755)
    older = sqlite3.connect(data / "hmi.sqlite")  # an older HMI's files, readable by everyone
    older.execute("PRAGMA journal_mode=WAL")
    older.execute("CREATE TABLE left_over (a)")
    older.execute("INSERT INTO left_over VALUES (1)")
    older.commit()
    for path in data.iterdir():
        path.chmod(0o644)
    assert {p.name for p in data.iterdir()} == {"hmi.sqlite", "hmi.sqlite-wal", "hmi.sqlite-shm"}
    try:
        with running_hmi(tmp_path):
            assert mode(data) == 0o700
            files = {p.name: mode(p) for p in data.iterdir()}
    finally:
        older.close()
    assert {"hmi.sqlite", "hmi.sqlite-wal", "hmi.sqlite-shm", "history.sqlite"} <= set(files)
    assert files == dict.fromkeys(files, 0o600)


def http_get(sock: socket.socket) -> bytes:
    """One GET /auth/me on a kept-alive connection; the whole response (its body is short JSON)."""
    sock.sendall(b"GET /auth/me HTTP/1.1\r\nHost: hmi\r\n\r\n")
    response = b""
    while b"\r\n\r\n" not in response or not response.endswith(b"}"):
        chunk = sock.recv(4096)
        assert chunk, response
        response += chunk
    return response


def test_connection_limit_and_idle_timeout_come_from_the_configuration(tmp_path):
    config = tmp_path / "hmi.toml"
    config.write_text("[http]\nmax_connections = 3\nkeep_alive_s = 1\n", encoding="utf-8")
    with running_hmi(tmp_path, "--config", str(config)) as port:
        with socket.create_connection(("127.0.0.1", port)) as idle:
            assert http_get(idle).startswith(b"HTTP/1.1 401")
            idle.settimeout(4)  # the default keep-alive (5 s) would still hold it
            assert idle.recv(4096) == b""  # closed by the HMI after keep_alive_s
        with socket.create_connection(("127.0.0.1", port)) as silent:  # connects and sends nothing
            silent.settimeout(4)
            assert silent.recv(4096) == b""
        with socket.create_connection(("127.0.0.1", port)) as slow:  # its headers never complete
            slow.sendall(b"GET /auth/me HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            slow.settimeout(4)
            assert slow.recv(4096) == b""

        held = [socket.create_connection(("127.0.0.1", port)) for _ in range(2)]
        try:
            time.sleep(0.2)  # the HMI has taken both connections up
            over = httpx.get(f"http://127.0.0.1:{port}/auth/me")
            assert over.status_code == 503  # the third connection at max_connections = 3
        finally:
            for sock in held:
                sock.close()
        deadline = time.monotonic() + 5
        while httpx.get(f"http://127.0.0.1:{port}/auth/me").status_code == 503:
            assert time.monotonic() < deadline, "the limit does not free up"
            time.sleep(0.1)
