"""Both Modbus TCP servers, started for real (the plant as `plclab plant`, the tag server's process),
with the same four tables at the low addresses, and raw Modbus TCP frames built by hand."""

from __future__ import annotations

import re
import signal
import socket
import struct
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import pytest

from modbus_server.server import Limits
from plc_runtime.server.modbus_tags import TagServer
from tests.conftest import REPO
from tests.server.plc import Plc

# The tag server's map holds what the silva2013 I/O module holds at the low addresses:
# coils 0-3, discrete inputs 0-3, input registers 0-1, holding registers 0-3 (0, 1000, 2000, 100).
SOURCE = """
PROGRAM P
VAR
    c0 AT %QX0.0 : BOOL := TRUE; c1 AT %QX0.1 : BOOL; c2 AT %QX0.2 : BOOL; c3 AT %QX0.3 : BOOL;
    d0 AT %IX0.0 : BOOL; d1 AT %IX0.1 : BOOL; d2 AT %IX0.2 : BOOL; d3 AT %IX0.3 : BOOL;
    i0 AT %IW0 : INT; i1 AT %IW1 : INT;
    h0 AT %QW0 : INT; h1 AT %QW1 : INT := 1000; h2 AT %QW2 : INT := 2000; h3 AT %QW3 : UINT := 100;
END_VAR
END_PROGRAM
"""
LISTENING = re.compile(r"listening on (\S+):(\d+)")
KINDS = ("plant", "tags")


@dataclass
class Served:
    """A running server: its address, and `stop()`, which ends it and returns what it logged."""

    kind: str
    address: tuple[str, int]
    end: Callable[[], str]
    log: str | None = None

    def stop(self) -> str:
        if self.log is None:
            self.log = self.end()
        return self.log


def start_plant(limits: Limits) -> Served:
    proc = subprocess.Popen(
        [sys.executable, "-m", "plc_runtime.cli", "plant", "--port", "0",
         "--max-connections", str(limits.max_connections), "--idle-timeout", str(limits.idle_timeout_s)],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    line = proc.stdout.readline()
    match = LISTENING.search(line)
    if match is None:
        proc.kill()
        raise AssertionError(f"no listening line: {line!r} {proc.communicate()}")

    def stop() -> str:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
        assert proc.returncode == 0, err
        return err

    return Served("plant", (match.group(1), int(match.group(2))), stop)


def start_tags(limits: Limits, capfd: pytest.CaptureFixture) -> Served:
    server = TagServer(limits=limits)
    server.start("127.0.0.1", 0)
    Plc(SOURCE, server).scan()
    address = server.address
    assert address is not None

    def stop() -> str:
        server.stop()
        return capfd.readouterr().err  # the server process writes to the stderr it inherited

    return Served("tags", address, stop)


@pytest.fixture
def start(capfd) -> Iterator[Callable[..., Served]]:
    """start(kind, max_connections=16, idle_timeout_s=60) -> a running server, stopped after the test."""
    running: list[Served] = []

    def run(kind: str, max_connections: int = 16, idle_timeout_s: float = 60.0) -> Served:
        limits = Limits(max_connections, idle_timeout_s)
        served = start_plant(limits) if kind == "plant" else start_tags(limits, capfd)
        running.append(served)
        return served

    yield run
    for served in running:
        served.stop()


def frame(
    pdu: bytes, transaction: int = 1, unit: int = 1, protocol: int = 0, length: int | None = None
) -> bytes:
    """An MBAP header (transaction id, protocol id, length, unit id) in front of `pdu`."""
    return struct.pack(">HHHB", transaction, protocol, len(pdu) + 1 if length is None else length, unit) + pdu


def receive(sock: socket.socket) -> tuple[int, int, bytes]:
    """(transaction id, unit id, PDU) of the next answer."""
    head = recv_exactly(sock, 7)
    transaction, protocol, length, unit = struct.unpack(">HHHB", head)
    assert protocol == 0
    return transaction, unit, recv_exactly(sock, length - 1)


def recv_exactly(sock: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise ConnectionError(f"closed after {len(data)} of {n} bytes")
        data += chunk
    return data


def ask(address: tuple[str, int], pdu: bytes) -> bytes:
    """The answer PDU to one request PDU, on a connection of its own."""
    with socket.create_connection(address, timeout=10) as sock:
        sock.sendall(frame(pdu, transaction=0x1234, unit=7))
        transaction, unit, answer = receive(sock)
    assert (transaction, unit) == (0x1234, 7)  # echoed, as Modbus TCP requires
    return answer


def closed_by_server(sock: socket.socket) -> bool:
    """True when the server closes the connection (within the socket's timeout)."""
    try:
        return sock.recv(1) == b""
    except ConnectionResetError:
        return True
