"""A real mosquitto broker for the MQTT tests: a free loopback port, a config file in the test's folder,
no anonymous clients and a password file made with mosquitto_passwd, as a plant's broker would be."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

import pytest

MOSQUITTO = shutil.which("mosquitto") or "/usr/sbin/mosquitto"
USER, PASSWORD = "plc", "bench-secret-1"

needs_mosquitto = pytest.mark.skipif(
    not (
        os.access(MOSQUITTO, os.X_OK) and all(shutil.which(p) for p in ("mosquitto_passwd", "mosquitto_sub"))
    ),
    reason="needs Debian's mosquitto and mosquitto-clients (tools/system-packages.sh installs them)",
)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Broker:
    """`start()` runs mosquitto on `port` (the same port again after `stop()`, as a broker restarts)."""

    def __init__(self, folder: Path, tls: bool = False) -> None:
        self.folder, self.port = folder, free_port()
        self.passwords = folder / "passwd"
        subprocess.run(["mosquitto_passwd", "-b", "-c", str(self.passwords), USER, PASSWORD], check=True)
        self.passwords.chmod(0o600)
        self.config = folder / "mosquitto.conf"
        self.config.write_text(
            f"listener {self.port} 127.0.0.1\nallow_anonymous false\npassword_file {self.passwords}\n"
            f"persistence false\nlog_dest stderr\nlog_type error\nlog_type warning\n"
            # as root it would drop to the user mosquitto, who cannot read the test's files
            + ("user root\n" if os.geteuid() == 0 else "")
            + (self.certificates() if tls else ""),
            encoding="utf-8",
        )
        self.proc: subprocess.Popen | None = None

    def certificates(self) -> str:
        """A CA of the test's own (ca.pem) and the broker's certificate for 127.0.0.1 signed by it."""
        ssl = ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2"]
        f = self.folder
        subprocess.run([*ssl, "-keyout", f / "ca.key", "-out", f / "ca.pem", "-subj", "/CN=test CA"],
                       check=True, capture_output=True)  # fmt: skip
        subprocess.run(["openssl", "req", "-newkey", "rsa:2048", "-nodes", "-keyout", f / "broker.key",
                        "-out", f / "broker.csr", "-subj", "/CN=127.0.0.1"],
                       check=True, capture_output=True)  # fmt: skip
        (f / "san.ext").write_text("subjectAltName = IP:127.0.0.1\n")
        subprocess.run(["openssl", "x509", "-req", "-in", f / "broker.csr", "-CA", f / "ca.pem", "-CAkey",
                        f / "ca.key", "-CAcreateserial", "-out", f / "broker.pem", "-days", "2", "-extfile",
                        f / "san.ext"], check=True, capture_output=True)  # fmt: skip
        return f"cafile {f / 'ca.pem'}\ncertfile {f / 'broker.pem'}\nkeyfile {f / 'broker.key'}\n"

    def start(self) -> Broker:
        self.proc = subprocess.Popen([MOSQUITTO, "-c", str(self.config)], stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.2).close()
                return self
            except OSError:
                assert self.proc.poll() is None, self.proc.stderr.read() if self.proc.stderr else ""
                time.sleep(0.05)
        raise AssertionError("mosquitto did not listen")

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(timeout=10)
        self.proc = None

    def sub(self, topic: str, count: int, *extra: str, wait_s: int = 60) -> subprocess.Popen:
        """mosquitto_sub as a process of its own: `count` messages of `topic`, one `topic payload` a
        line (line-buffered: a test can read a line while it runs); it gives up `wait_s` after its start."""
        return subprocess.Popen(
            ["stdbuf", "-oL", "mosquitto_sub", "-h", "127.0.0.1", "-p", str(self.port), "-u", USER,
             "-P", PASSWORD, "-t", topic, "-C", str(count), "-v", "-W", str(wait_s), *extra],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip

    def pub(self, topic: str, message: str) -> None:
        subprocess.run(
            ["mosquitto_pub", "-h", "127.0.0.1", "-p", str(self.port), "-u", USER, "-P", PASSWORD,
             "-t", topic, "-m", message, "-q", "1"],
            check=True, timeout=10,
        )  # fmt: skip
