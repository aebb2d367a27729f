"""The MQTT publisher of `plclab runtime` (docs/mqtt.md) against a real mosquitto broker, seen by
independent subscribers: mosquitto_sub in its own process and a paho client decoding the protobuf."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from plc_runtime.project import ProjectError, load_project
from tests.conftest import REPO
from tests.server.mqtt_broker import PASSWORD, USER, Broker, needs_mosquitto

mqtt = pytest.importorskip("paho.mqtt.client")
spb = pytest.importorskip("plc_runtime.server.sparkplug_b_pb2")

pytestmark = needs_mosquitto

PROGRAM = """PROGRAM MAIN
VAR
  count : DINT;
  speed : REAL := 1.5;
  echo : REAL;
  limit : REAL := 3.0;
  level : INT := -5;
  start AT %IX0.0 : BOOL;
  t : TON;
END_VAR
count := count + 1;
echo := speed * 2.0;
END_PROGRAM
"""
PROJECT = """name = "bench one"
programs = ["main.st"]
watch = false
[task]
realtime_priority = 0
[tags]
port = 0
writable = ["SPEED", "LEVEL"]
[api]
port = 0
[mqtt]
port = {port}
username = "{user}"
password_file = "mqtt.secret"
publish_ms = 50
group_id = "lab"
{extra}
"""
GROUP, NODE = "lab", "bench_one"  # the project's name as a topic level


class Runtime:
    """`plclab runtime --mqtt 127.0.0.1:PORT` in a process group of its own (killed whole in a test)."""

    def __init__(self, folder: Path, broker: Broker, extra: str = "") -> None:
        (folder / "main.st").write_text(PROGRAM, encoding="utf-8")
        secret = folder / "mqtt.secret"
        secret.write_text(PASSWORD + "\n", encoding="utf-8")
        secret.chmod(0o600)
        self.project = folder / "bench.toml"
        self.project.write_text(PROJECT.format(port=broker.port, user=USER, extra=extra), encoding="utf-8")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "plc_runtime.cli", "runtime", "--project", str(self.project),
             "--mqtt", f"127.0.0.1:{broker.port}"],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, process_group=0,
        )  # fmt: skip
        self.err: list[str] = []
        assert self.proc.stdout is not None and self.proc.stderr is not None
        threading.Thread(target=lambda: self.err.extend(self.proc.stderr), daemon=True).start()  # type: ignore[arg-type]
        self.api = ""
        for line in self.proc.stdout:
            if found := re.search(r"engineering API on (http://\S+)/api", line):
                self.api = found.group(1)
            if "MQTT publisher to" in line:
                break
        else:
            raise AssertionError("".join(self.err))
        threading.Thread(target=lambda: [None for _ in self.proc.stdout], daemon=True).start()  # type: ignore[union-attr]

    def kill(self) -> None:
        """SIGKILL to the runtime and its helper processes at once: no goodbye, only the broker's Will."""
        os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(timeout=10)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                assert self.proc.wait(timeout=20) == 0
            finally:
                if self.proc.poll() is None:
                    self.proc.kill()
                    self.proc.wait()


class Host:
    """A Sparkplug host application of our own: a paho client decoding every payload of the group."""

    def __init__(self, broker: Broker, topic: str = f"spBv1.0/{GROUP}/#", ca: Path | None = None) -> None:
        self.messages: list[tuple[str, object]] = []
        self.lock = threading.Condition()
        self.client = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id=f"host-{os.getpid()}")
        self.client.username_pw_set(USER, PASSWORD)
        if ca is not None:
            self.client.tls_set(ca_certs=str(ca))
        self.client.on_message = self._message
        self.client.on_connect = lambda c, *_: c.subscribe(topic, qos=1)
        self.client.connect("127.0.0.1", broker.port)
        self.client.loop_start()

    def _message(self, client: object, data: object, message: object) -> None:
        topic, payload = message.topic, message.payload  # type: ignore[attr-defined]
        if topic.startswith("spBv1.0/"):
            decoded = spb.Payload()
            decoded.ParseFromString(payload)
            payload = decoded
        with self.lock:
            self.messages.append((topic, payload))
            self.lock.notify_all()

    def wait(self, test: Callable[[str, Any], bool], after: int = 0, timeout: float = 20) -> tuple[int, Any]:
        """The first message from index `after` on that passes `test`: (its index, its payload)."""
        deadline = time.monotonic() + timeout
        with self.lock:
            while True:
                for i, (topic, payload) in enumerate(self.messages[after:], after):
                    if test(topic, payload):
                        return i, payload
                left = deadline - time.monotonic()
                assert left > 0, f"not seen; the last got: {[t for t, _ in self.messages[after:]][-5:]}"
                self.lock.wait(left)

    def kind(self, kind: str, after: int = 0) -> tuple[int, object]:
        return self.wait(lambda topic, _: topic.split("/")[2] == kind, after)

    def command(self, kind: str, metrics: list[dict]) -> None:
        payload = spb.Payload(timestamp=int(time.time() * 1000))
        for metric in metrics:
            payload.metrics.add(**metric)
        topic = f"spBv1.0/{GROUP}/{kind}/{NODE}" + ("/PLC" if kind == "DCMD" else "")
        self.client.publish(topic, payload.SerializeToString(), qos=1).wait_for_publish(5)

    def close(self) -> None:
        self.client.loop_stop()
        self.client.disconnect()


def metrics(payload: object) -> dict[str, object]:
    return {m.name: m for m in payload.metrics}  # type: ignore[attr-defined]


def value(metric: object) -> object:
    return getattr(metric, metric.WhichOneof("value")) if metric.WhichOneof("value") else None  # type: ignore[attr-defined]


@pytest.fixture
def broker(tmp_path: Path) -> Iterator[Broker]:
    broker = Broker(tmp_path).start()
    yield broker
    broker.stop()


@pytest.fixture
def bench(tmp_path: Path, broker: Broker) -> Iterator[tuple[Runtime, Host]]:
    host = Host(broker)
    runtime = Runtime(tmp_path, broker)
    yield runtime, host
    runtime.close()
    host.close()


def tag_names(project: Path) -> list[str]:
    done = subprocess.run(
        [sys.executable, "-m", "plc_runtime.cli", "tags", str(project), "--format", "json"],
        cwd=REPO, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return [t["name"] for t in json.loads(done.stdout)["tags"]]


def test_births_then_data_by_alias_a_dcmd_write_and_a_refused_one(tmp_path, broker):
    # an independent process, subscribed before the runtime starts: the device's birth and first data
    watcher = broker.sub(f"spBv1.0/{GROUP}/+/{NODE}/PLC", 2, "-F", "%t %x", "-d", wait_s=120)  # hex
    assert watcher.stdout is not None
    while not watcher.stdout.readline().startswith("Subscribed"):
        pass
    host = Host(broker)
    runtime = Runtime(tmp_path, broker)
    try:
        births_data_and_writes(runtime, host, watcher)
    finally:
        runtime.close()
        host.close()


def births_data_and_writes(runtime: Runtime, host: Host, watcher: subprocess.Popen) -> None:
    _, nbirth = host.kind("NBIRTH")
    node = metrics(nbirth)
    assert nbirth.seq == 0 and value(node["bdSeq"]) == 0 and node["bdSeq"].datatype == spb.UInt64
    assert value(node["Node Control/Rebirth"]) is False
    if value(node["PLC/State"]) != "RUN":  # born before the first scan: the start is an NDATA then
        assert value(node["PLC/State"]) == "STOP"
        state = node["PLC/State"].alias
        host.wait(
            lambda t, p: "NDATA" in t and [(m.alias, m.string_value) for m in p.metrics] == [(state, "RUN")]
        )
    at, dbirth = host.kind("DBIRTH")
    assert dbirth.seq == 1
    born = metrics(dbirth)
    assert list(born) == [name.replace(".", "/") for name in tag_names(runtime.project)]  # every tag
    assert [born["SPEED"].datatype, born["COUNT"].datatype, born["START"].datatype] == [
        spb.Float, spb.Int32, spb.Boolean
    ]  # fmt: skip
    assert born["T/PT"].datatype == spb.Int32 and born["LEVEL"].datatype == spb.Int16
    assert value(born["SPEED"]) == 1.5 and value(born["LEVEL"]) == 2**16 - 5  # two's complement, Int16
    assert len({m.alias for m in dbirth.metrics}) == len(dbirth.metrics)
    count, speed = born["COUNT"].alias, born["SPEED"].alias
    data_at, ddata = host.wait(  # the status tags may change before the program's first scan does
        lambda t, p: t.split("/")[2] == "DDATA" and any(m.alias == count for m in p.metrics), at
    )
    sent = [m for t, p in host.messages[at : data_at + 1] if t.split("/")[2] == "DDATA" for m in p.metrics]
    assert speed not in {m.alias for m in sent}  # only what changed
    assert born["_TASK/MAIN/CYCLES"].alias in {m.alias for m in sent}
    assert not any(m.name for m in sent) and ddata.seq >= 2
    out = watcher.communicate(timeout=90)[0].splitlines()
    seen = [line.split() for line in out if line.startswith("spBv1.0/")]  # not -d's debug lines
    assert [topic.split("/")[2] for topic, _ in seen] == ["DBIRTH", "DDATA"]
    assert spb.Payload.FromString(bytes.fromhex(seen[0][1])) == dbirth  # the same bytes to every subscriber

    host.command("DCMD", [{"alias": born["SPEED"].alias, "float_value": 2.5}])
    echo = born["ECHO"].alias
    host.wait(lambda t, p: "DDATA" in t and any(m.alias == echo and m.float_value == 5.0 for m in p.metrics))
    host.command("DCMD", [{"name": "LIMIT", "datatype": spb.Float, "float_value": 9.0}])
    host.command("DCMD", [{"name": "LEVEL", "datatype": spb.Int16, "int_value": 2**32 - 7}])  # -7
    level = born["LEVEL"].alias
    at, _ = host.wait(lambda t, p: "DDATA" in t and any(m.alias == level for m in p.metrics))
    assert value(metrics_by_alias(host, level)) == 2**16 - 7
    deadline = time.monotonic() + 10
    while not any("LIMIT refused" in line for line in runtime.err) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert any(line.strip() == "mqtt: write to LIMIT refused: the tag is read-only" for line in runtime.err)
    limit = born["LIMIT"].alias
    assert not any(m.alias == limit for t, p in host.messages if "DDATA" in t for m in p.metrics)  # type: ignore[attr-defined]


def metrics_by_alias(host: Host, alias: int) -> object:
    """The last DDATA metric of that alias."""
    with host.lock:
        return [m for t, p in host.messages if "DDATA" in t for m in p.metrics if m.alias == alias][-1]  # type: ignore[attr-defined]


def test_ncmd_rebirth_and_a_deploy_birth_again_with_the_same_bdseq(bench, tmp_path):
    runtime, host = bench
    host.kind("DBIRTH")
    count = len(host.messages)
    host.command("NCMD", [{"name": "Node Control/Rebirth", "datatype": spb.Boolean, "boolean_value": True}])
    at, nbirth = host.kind("NBIRTH", count)
    assert nbirth.seq == 0 and value(metrics(nbirth)["bdSeq"]) == 0  # the same session: the same Will
    at, dbirth = host.kind("DBIRTH", at)
    assert dbirth.seq == 1 and "COUNT" in metrics(dbirth) and "ADDED" not in metrics(dbirth)
    changed = PROGRAM.replace("  echo : REAL;", "  echo : REAL;\n  added : INT := 42;")
    token = (tmp_path / "bench.state" / "api.token").read_text().strip()
    done = httpx.post(f"{runtime.api}/api/deploy", json={"sources": {"main.st": changed}},
                      headers={"Authorization": f"Bearer {token}"}, timeout=60)  # fmt: skip
    assert done.status_code == 200, done.text
    at, nbirth = host.kind("NBIRTH", at)
    assert value(metrics(nbirth)["bdSeq"]) == 0
    _, dbirth = host.kind("DBIRTH", at)
    assert value(metrics(dbirth)["ADDED"]) == 42 and metrics(dbirth)["ADDED"].datatype == spb.Int16


def test_stop_is_ndata_and_a_ddeath_and_run_a_dbirth_again_in_the_same_session(bench, tmp_path):
    runtime, host = bench
    at, _ = host.kind("DBIRTH")
    token = (tmp_path / "bench.state" / "api.token").read_text().strip()

    def plc(action: str) -> None:
        done = httpx.post(f"{runtime.api}/api/plc/{action}", headers={"Authorization": f"Bearer {token}"},
                          timeout=30)  # fmt: skip
        assert done.status_code == 200, done.text

    def state_is(name: str) -> Callable[[str, Any], bool]:
        return lambda topic, p: (
            topic.split("/")[2] == "NDATA" and [m.string_value for m in p.metrics] == [name]
        )

    plc("stop")
    at, ndata = host.wait(state_is("STOP"), at)
    dead, ddeath = host.kind("DDEATH", at)
    assert host.messages[dead][0] == f"spBv1.0/{GROUP}/DDEATH/{NODE}/PLC"
    assert ddeath.seq == (ndata.seq + 1) % 256 and not ddeath.metrics
    time.sleep(0.3)  # six publish periods in STOP: no DDATA from a dead device
    plc("run")
    at, ndata = host.wait(state_is("RUN"), dead)
    born, dbirth = host.kind("DBIRTH", at)
    kinds = [topic.split("/")[2] for topic, _ in host.messages[dead:born]]
    assert "DDATA" not in kinds and "NBIRTH" not in kinds  # the node stays born: one session
    assert dbirth.seq == (ndata.seq + 1) % 256 and "COUNT" in metrics(dbirth)
    host.kind("DDATA", born)


def test_a_killed_runtime_leaves_its_will_ndeath_and_a_broker_restart_a_new_bdseq(tmp_path, broker):
    host = Host(broker)
    runtime = Runtime(tmp_path, broker)
    try:
        host.kind("DBIRTH")
        broker.stop()  # the broker goes away and comes back: a new session, a new bdSeq, births again
        host.close()
        broker.start()
        host = Host(broker)
        host.wait(lambda topic, _: topic.split("/")[2] in ("NBIRTH", "DDATA"))  # connected again
        with host.lock:
            missed = not any("NBIRTH" in topic for topic, _ in host.messages)
        if missed:  # born before this host subscribed: ask for the births again, as a host does
            host.command("NCMD", [{"name": "Node Control/Rebirth", "boolean_value": True}])
        _, nbirth = host.kind("NBIRTH")
        assert value(metrics(nbirth)["bdSeq"]) == 1 and nbirth.seq == 0
        host.kind("DBIRTH")
        runtime.kill()
        _, ndeath = host.kind("NDEATH")
        assert [(m.name, value(m)) for m in ndeath.metrics] == [("bdSeq", 1)]  # the Will of that session
        assert not ndeath.HasField("seq")
    finally:
        runtime.close()
        host.close()


def test_json_mode_publishes_retained_values_and_takes_writes(tmp_path, broker):
    runtime = Runtime(tmp_path, broker, 'mode = "json"\n[mqtt.deadband]\nCOUNT = 1000000')
    try:
        bench = f"plclab/{NODE}"
        retained = broker.sub(f"{bench}/SPEED", 1)  # after the publish: what a newcomer gets, retained
        assert retained.communicate(timeout=90)[0].split() == [f"{bench}/SPEED", "1.5"]
        echo = broker.sub(f"{bench}/ECHO", 2)
        assert echo.stdout is not None and echo.stdout.readline() == f"{bench}/ECHO 3.0\n"  # retained
        broker.pub(f"{bench}/SPEED/set", "2.5")
        assert echo.communicate(timeout=90)[0] == f"{bench}/ECHO 5.0\n"
        broker.pub(f"{bench}/LIMIT/set", "9")
        broker.pub(f"{bench}/SPEED/set", '"fast"')
        deadline = time.monotonic() + 10
        while len([line for line in runtime.err if "refused" in line]) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        refused = [line.strip() for line in runtime.err if "refused" in line]
        assert refused == [
            "mqtt: write to LIMIT refused: the tag is read-only",
            "mqtt: write to SPEED refused: b'\"fast\"' is not a JSON number or true/false",
        ]
        status = broker.sub(bench, 1)
        assert status.communicate(timeout=90)[0].split() == [bench, "online"]
        first = broker.sub(f"{bench}/COUNT", 1).communicate(timeout=90)[0]
        time.sleep(0.3)  # six publish periods: COUNT moved on, its deadband holds the topic
        assert broker.sub(f"{bench}/COUNT", 1).communicate(timeout=90)[0] == first
    finally:
        runtime.close()
    status = broker.sub(bench, 1)
    assert status.communicate(timeout=90)[0].split() == [bench, "offline"]  # a clean stop says so


def test_deadbands_come_from_the_hmi_catalogue_and_the_project_file_overrides_them(tmp_path, broker):
    """COUNT moves every scan: its catalogue deadband (shown units, x 0.001) holds its topic; ECHO's
    catalogue deadband would hold a write's echo too, but the project's [mqtt.deadband] says 0."""
    (tmp_path / "bench.hmi.toml").write_text(
        '[display."COUNT"]\nscale = 0.001\ndeadband = 1000\n[display."ECHO"]\ndeadband = 1000\n',
        encoding="utf-8",
    )
    runtime = Runtime(tmp_path, broker, 'mode = "json"\n[mqtt.deadband]\nECHO = 0')
    try:
        bench = f"plclab/{NODE}"
        echo = broker.sub(f"{bench}/ECHO", 5)
        assert echo.stdout is not None
        while echo.stdout.readline() not in (f"{bench}/ECHO 3.0\n", ""):  # a birth before the first scan: 0.0
            pass
        broker.pub(f"{bench}/SPEED/set", "2.5")
        assert echo.stdout.readline() == f"{bench}/ECHO 5.0\n"
        echo.kill()
        echo.wait()
        first = broker.sub(f"{bench}/COUNT", 1).communicate(timeout=90)[0]
        time.sleep(0.3)  # six publish periods: COUNT moved on, within its deadband of 10^6 counts
        assert broker.sub(f"{bench}/COUNT", 1).communicate(timeout=90)[0] == first
    finally:
        runtime.close()


def test_the_mqtt_table_is_checked_key_by_key(tmp_path):
    (tmp_path / "main.st").write_text(PROGRAM, encoding="utf-8")
    path = tmp_path / "p.toml"
    for table, message in (
        ('host = "b"\nmode = "xml"', r'mqtt\.mode: is "sparkplug" or "json"'),
        ('host = "b"\nport = 0', r"mqtt\.port: a TCP port is 1\.\.65535"),
        ('host = "b"\npassword = "x"', r"mqtt\.username: a password needs the user name"),
        ('host = "b"\nusername = "u"\npassword = "x"\npassword_file = "f"', r"mqtt\.password: give password"),
        ('host = "b"\ngroup_id = "a/b"', r"mqtt\.group_id: is a name without /"),
        ('host = "b"\n[mqtt.deadband]\nX = -1', r"mqtt\.deadband\.X: is a change of 0 or more"),
        ('host = "b"\nqos = 2', r"mqtt\.qos: unknown key"),
    ):
        path.write_text(f'programs = ["main.st"]\n[mqtt]\n{table}\n', encoding="utf-8")
        with pytest.raises(ProjectError, match=rf"^{re.escape(str(path))}: {message}"):
            load_project(path)
    path.write_text('programs = ["main.st"]\n', encoding="utf-8")
    assert not load_project(path).mqtt.on  # off by default


def test_the_demos_broker_has_a_password_of_its_own_and_no_anonymous_clients(tmp_path):
    from plc_runtime.commands.demo import broker as demo_broker
    from tests.server.mqtt_broker import free_port

    port = free_port()
    text = (REPO / "ladder_programs" / "silva2013_mqtt.toml").read_text(encoding="utf-8")
    (tmp_path / "p.toml").write_text(text.replace("port = 1883", f"port = {port}"), encoding="utf-8")
    project = load_project(tmp_path / "p.toml")
    argv = demo_broker(project)
    secret = tmp_path / "silva2013_mqtt.state" / "mqtt" / "password"
    assert argv is not None and (secret.stat().st_mode & 0o777) == 0o600
    password = secret.read_text().strip()
    assert len(password) >= 20 and demo_broker(project) == argv  # kept: made once
    proc = subprocess.Popen(argv, stderr=subprocess.DEVNULL)
    try:

        def sub(*auth: str) -> subprocess.CompletedProcess:
            return subprocess.run(
                ["mosquitto_sub", "-p", str(port), "-t", "x", "-W", "1", "-C", "1", *auth],
                capture_output=True, text=True, timeout=20,
            )  # fmt: skip

        deadline = time.monotonic() + 10
        while "not authorised" not in (anonymous := sub()).stderr and time.monotonic() < deadline:
            time.sleep(0.1)  # not listening yet
        assert "not authorised" in anonymous.stderr
        assert "not authorised" in sub("-u", "plclab", "-P", "wrong").stderr
        accepted = sub("-u", "plclab", "-P", password)
        assert "not authorised" not in accepted.stderr and "Timed out" in accepted.stderr
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_a_bad_broker_address_or_an_unreadable_password_file_is_one_sentence(tmp_path, broker):
    (tmp_path / "main.st").write_text(PROGRAM, encoding="utf-8")
    project = tmp_path / "bench.toml"
    project.write_text(PROJECT.format(port=broker.port, user=USER, extra=""), encoding="utf-8")

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "plc_runtime.cli", "runtime", "--project", str(project), *args],
            cwd=REPO, capture_output=True, text=True, timeout=120,
        )  # fmt: skip

    done = run("--mqtt", "broker")
    assert (done.returncode, done.stderr) == (
        2,
        "--mqtt broker: write HOST:PORT, e.g. --mqtt 127.0.0.1:1883\n",
    )
    done = run("--mqtt", f"127.0.0.1:{broker.port}")  # mqtt.secret is not there
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert (
        f"plclab runtime: {project}: mqtt.password_file: cannot read {tmp_path / 'mqtt.secret'}"
        in done.stderr
    )


def test_tls_to_a_broker_whose_certificate_the_projects_ca_file_signed(tmp_path):
    broker = Broker(tmp_path, tls=True).start()
    host = Host(broker, ca=tmp_path / "ca.pem")
    runtime = Runtime(tmp_path, broker, 'tls = true\nca_file = "ca.pem"')
    try:
        _, dbirth = host.kind("DBIRTH")
        assert "SPEED" in metrics(dbirth)
    finally:
        runtime.close()
        host.close()
        broker.stop()
