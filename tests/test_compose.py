"""docker-compose.yml: no engine runs here, so check the file and each service's command line."""

from __future__ import annotations

import tomllib
from pathlib import PurePosixPath
from urllib.parse import urlsplit

import yaml

from plc_runtime.cli import build_parser
from plc_runtime.commands.demo import SERVICES, services
from plc_runtime.commands.runtime_sim import _broker_spec
from plc_runtime.project import load_project
from plc_runtime.statedir import API_TOKEN
from tests.conftest import REPO

WORKDIR = PurePosixPath("/app")  # the Dockerfile's


def load_compose() -> dict:
    return yaml.safe_load((REPO / "docker-compose.yml").read_text())


def bench_services() -> dict:
    """The services `docker compose up` starts: those under no profile."""
    return {name: svc for name, svc in load_compose()["services"].items() if "profiles" not in svc}


def test_three_services_from_one_dockerfile():
    services = bench_services()
    assert set(services) == {"plant", "runtime", "hmi"}
    assert {svc["build"] for svc in services.values()} == {"."}
    assert (REPO / "Dockerfile").read_text().count("FROM ") == 1


def test_ports_published_on_loopback_only():
    """A service on the host's network publishes nothing: its command binds loopback (tested below)."""
    for name, svc in load_compose()["services"].items():
        assert svc.get("ports") or "profiles" in svc or svc.get("network_mode") == "host", name
        for port in svc.get("ports", []):
            assert port.startswith("127.0.0.1:"), (name, port)


def test_services_wired_by_service_name():
    services = load_compose()["services"]
    runtime, hmi = services["runtime"]["command"], services["hmi"]["command"]
    assert "plant=plant:5020" in runtime
    assert "runtime:5502" in hmi and "http://runtime:8000" in hmi and "plant:5020" in hmi


def test_each_service_command_parses():
    """Each service's compose command line is accepted by `plclab` as written."""
    parser = build_parser()
    for name, svc in bench_services().items():
        command = [str(arg) for arg in svc["command"]]
        assert command[0] == name
        assert parser.parse_args(command).handler is not None


def test_demo_and_compose_start_the_same_services():
    assert [s.name for s in SERVICES] == list(bench_services())


def test_the_mqtt_profiles_broker_takes_no_anonymous_clients_and_has_no_default_password():
    """`--profile mqtt` adds mosquitto; its entrypoint makes the one user's password at the first start."""
    broker = load_compose()["services"]["mosquitto"]
    assert broker["profiles"] == ["mqtt"] and broker["ports"] == ["127.0.0.1:1883:1883"]
    mounted = {v.split(":")[1]: v.split(":")[0] for v in broker["volumes"]}
    script = REPO / mounted["/plclab"].removeprefix("./") / PurePosixPath(broker["entrypoint"][-1]).name
    text = script.read_text(encoding="utf-8")
    assert "allow_anonymous false" in text and "password_file" in text and "/dev/urandom" in text
    assert mounted["/run/plclab/mqtt"] in load_compose()["volumes"]


def after(command: list, flag: str) -> str:
    return str(command[command.index(flag) + 1])


def test_the_hmi_reads_the_token_the_runtime_keeps_in_its_state_volume():
    """As `plclab demo` does (the HMI gets the runtime's token file), through a shared volume."""
    compose = load_compose()
    runtime, hmi = compose["services"]["runtime"], compose["services"]["hmi"]
    project = load_project(REPO / after(runtime["command"], "--project"))
    state = WORKDIR / project.state.relative_to(REPO).as_posix()
    [volume] = [v.split(":")[0] for v in runtime["volumes"] if v.split(":")[1] == str(state)]
    assert volume in compose["volumes"]
    token_file = PurePosixPath(after(hmi["command"], "--api-token-file"))
    assert token_file.name == API_TOKEN
    assert f"{volume}:{token_file.parent}:ro" in hmi["volumes"]
    demo_hmi = next(s for s in services() if s.name == "hmi")  # the demo's default project
    assert after(list(demo_hmi.argv), "--api-token-file") == f"ladder_programs/silva2013.state/{API_TOKEN}"


def test_the_runtime_is_called_by_its_host_name():
    """The runtime binds 0.0.0.0, where its API answers to its own host name: the one the HMI uses."""
    services_ = load_compose()["services"]
    assert urlsplit(after(services_["hmi"]["command"], "--api")).hostname == services_["runtime"]["hostname"]


def test_the_mqtt_profiles_runtime_publishes_to_the_compose_broker_with_its_secret():
    """`--profile mqtt`: a runtime of a project with [mqtt], sent to the mosquitto service, reading the
    password the broker's entrypoint made in mqtt-secret, once it is there, driving a plant of its own."""
    compose = load_compose()
    services_ = compose["services"]
    runtime, broker = services_["runtime-mqtt"], services_["mosquitto"]
    assert runtime["profiles"] == ["mqtt"] and "ports" not in runtime  # nothing of it on the host
    command = [str(arg) for arg in runtime["command"]]
    assert build_parser().parse_args(command).handler is not None
    assert _broker_spec(after(command, "--mqtt")) == ("mosquitto", 1883)
    assert "listener 1883 0.0.0.0" in (REPO / "tools/mosquitto/compose-entrypoint.sh").read_text()
    project = load_project(REPO / after(command, "--project"))
    assert project.mqtt.on and project.mqtt.username == "plclab" and project.mqtt.password_file
    secret = WORKDIR / project.mqtt.password_file.relative_to(REPO).as_posix()
    [mounted] = [v for v in broker["volumes"] if v.split(":")[0] == "mqtt-secret"]
    made = PurePosixPath(mounted.split(":")[1]) / "password"  # what the entrypoint writes
    assert made.as_posix() in broker["healthcheck"]["test"]
    assert runtime["volumes"] == [f"mqtt-secret:{secret.parent}:ro"] and secret.name == made.name
    assert runtime["depends_on"]["mosquitto"]["condition"] == "service_healthy"
    device = after(command, "--device").split("=")[1].split(":")[0]
    assert device in runtime["depends_on"] and device in services_ and device not in bench_services()
    assert services_[device]["profiles"] == ["mqtt"]
    assert "'.[mqtt]'" in (REPO / "Dockerfile").read_text()  # the image has paho-mqtt and protobuf


def test_the_classroom_profiles_bench_scales_on_the_hosts_loopback():
    """`--scale bench=N` needs no fixed port nor container name: each bench takes free loopback ports."""
    bench = load_compose()["services"]["bench"]
    assert bench["profiles"] == ["classroom"] and bench["build"] == "." and "container_name" not in bench
    assert bench["network_mode"] == "host" and "ports" not in bench
    command = [str(arg) for arg in bench["command"]]
    args = build_parser().parse_args(command)
    assert command[0] == "classroom" and args.benches == 1
    assert args.host == "127.0.0.1" and args.base_port is None  # free ports, on loopback only


def test_the_image_holds_every_package_the_plclab_command_imports():
    """`pip install .` in the image installs only the packages the Dockerfile copied in before it."""
    include = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    packages = {pattern.rstrip("*") for pattern in include["include"]}
    dockerfile = (REPO / "Dockerfile").read_text().splitlines()
    install = next(k for k, line in enumerate(dockerfile) if line.startswith("RUN pip install"))
    copied = {line.split()[1] for line in dockerfile[:install] if line.startswith("COPY ")}
    assert packages <= copied, packages - copied
