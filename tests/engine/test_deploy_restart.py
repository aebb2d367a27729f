"""`plclab runtime` killed with -9 boots the program last deployed, as a PLC boots the program last
downloaded: real runtime processes against a real `plclab plant`, driven over the engineering API."""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import httpx
import pytest

from tests.control.realtime import Process

from .conftest import write_project

PROGRAM = """
PROGRAM MAIN
VAR RETAIN total : DINT; END_VAR
VAR n : DINT; cart AT %IW0 : INT; motor AT %QW0 : INT; END_VAR
n := n + 1;
total := total + 1;
END_PROGRAM
"""
DEPLOYED = PROGRAM.replace("VAR n : DINT;", "VAR n : DINT; deployed : DINT := 42;")  # only the deploy has it
BODY = """watch = false
[task]
realtime_priority = 0
[retain]
file = "retain.json"
period_s = 0.2
[tags]
port = 0
[api]
port = 0
"""
BOOTED = re.compile(r" RUN; tasks: .*; booted (.+)$")


TOKEN = "deploy-restart-token"


@pytest.fixture(autouse=True)
def token(monkeypatch):
    """The runtimes (which inherit the environment) take this token instead of their token file."""
    monkeypatch.setenv("PLCLAB_API_TOKEN", TOKEN)


def api(base: str, method: str, path: str, body: dict | None = None) -> httpx.Response:
    """Every request these tests make to the engineering API, with its token."""
    headers = {"Authorization": f"Bearer {TOKEN}"}
    return httpx.request(method, f"{base}/api{path}", json=body, headers=headers, timeout=10)


@pytest.fixture(scope="module")
def plant(tmp_path_factory) -> int:
    """A `plclab plant` on a free port, shared by this module's runtimes; its port."""
    proc = Process("plant", "--rig", "silva2013", "--port", "0", log=tmp_path_factory.mktemp("plant") / "err")
    port = int(proc.wait_for(r"listening on \S+:(\d+)").group(1))
    yield port
    proc.stop()


class Runtimes:
    """The runtime processes of one test: started one after the other on the same project."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self.started: list[Process] = []

    def start(self, project: Path) -> tuple[Process, str, str]:
        """A new `plclab runtime`: the process, its API's base URL and what it says it booted."""
        log = self.directory / f"runtime{len(self.started)}.err"
        proc = Process("runtime", "--project", str(project), log=log)
        self.started.append(proc)
        base = proc.wait_for(r"engineering API on (\S+)/api").group(1)
        return proc, base, proc.wait_for(BOOTED.pattern).group(1)

    @staticmethod
    def kill(proc: Process) -> None:
        os.kill(proc.proc.pid, signal.SIGKILL)
        proc.proc.wait(10)

    def stop_all(self) -> None:
        for proc in self.started:
            proc.stop()


@pytest.fixture
def runtimes(tmp_path):
    made = Runtimes(tmp_path)
    yield made
    made.stop_all()


def deploy(base: str, text: str) -> dict:
    answer = api(base, "POST", "/deploy", {"sources": {"program.st": text}})
    assert answer.status_code == 200, answer.text
    assert answer.json()["warnings"] == []  # kept for a restart
    return answer.json()


def test_a_deploy_survives_kill_9_until_the_files_on_disk_change(plant, tmp_path, runtimes):
    project = write_project(tmp_path, PROGRAM, BODY, port=plant)
    proc, base, booted = runtimes.start(project)
    assert booted == "the program files" and api(base, "GET", "/variables/deployed").status_code == 404
    deploy(base, DEPLOYED)
    runtimes.kill(proc)

    proc, base, booted = runtimes.start(project)
    assert re.fullmatch(r"the last deploy of \d{4}-\d\d-\d\d \d\d:\d\d:\d\d \(generation 1\)", booted), booted
    assert api(base, "GET", "/variables/deployed").json()["value"] == 42
    status = api(base, "GET", "/status").json()
    assert status["booted"] == {**status["booted"], "source": "deploy", "generation": 1, "message": booted}
    assert api(base, "GET", "/programs/program.st").json()["text"] == DEPLOYED
    assert "Traceback" not in proc.errors() and "warning: booted" not in proc.errors()
    runtimes.kill(proc)

    (tmp_path / "program.st").write_text(PROGRAM.replace("n := n + 1;", "n := n + 2;"))  # edited while down
    proc, base, booted = runtimes.start(project)
    assert booted == "the program files" and api(base, "GET", "/variables/deployed").status_code == 404
    assert api(base, "GET", "/status").json()["booted"]["source"] == "files"
    changed = [line for line in proc.errors().splitlines() if line.startswith("warning: booted")]
    said = (
        r"warning: booted the program files: they changed since the last deploy of \S+ \S+ \(generation 1\)"
    )
    assert len(changed) == 1 and re.fullmatch(f"{said}, which is kept until the next deploy", changed[0])
    assert (tmp_path / "project.state" / "deployed" / "manifest.json").exists()  # kept for now


def test_a_deploy_renaming_the_program_keeps_its_retain_value_across_kill_9(plant, tmp_path, runtimes):
    project = write_project(tmp_path, PROGRAM, BODY, port=plant)
    proc, base, _ = runtimes.start(project)
    assert api(base, "PUT", "/variables/total", {"value": 100000}).status_code == 202
    report = deploy(base, PROGRAM.replace("PROGRAM MAIN", "PROGRAM COUNTER"))
    assert "TOTAL" in report["kept"] and api(base, "GET", "/variables/total").json()["value"] >= 100000
    runtimes.kill(proc)  # at once: the deploy's own RETAIN values, or a periodic save after it, are on disk

    proc, base, booted = runtimes.start(project)
    assert (
        booted.startswith("the last deploy of ")
        and api(base, "GET", "/status").json()["program"] == "COUNTER"
    )
    assert api(base, "GET", "/variables/total").json()["value"] >= 100000
    assert "retain" not in proc.errors()  # nothing reset, nothing discarded


def test_a_damaged_deploy_store_boots_the_files_with_one_warning(plant, tmp_path, runtimes):
    project = write_project(tmp_path, PROGRAM, BODY, port=plant)
    proc, base, _ = runtimes.start(project)
    deploy(base, DEPLOYED)
    runtimes.kill(proc)
    [stored] = (tmp_path / "project.state" / "deployed").glob("*/program.st")
    stored.write_bytes(stored.read_bytes()[:40])  # a half-written file

    proc, base, booted = runtimes.start(project)
    assert booted == "the program files" and api(base, "GET", "/variables/deployed").status_code == 404
    errors = proc.errors()
    assert "Traceback" not in errors
    assert [line for line in errors.splitlines() if "deploy" in line] == [
        f"warning: booted the program files: the last deploy in {stored.parent.parent} is damaged "
        "(program.st does not match its SHA-256)"
    ]


def test_a_deploy_that_cannot_be_kept_runs_and_is_reported_in_its_answer_and_the_log(
    plant, tmp_path, runtimes
):
    project = write_project(tmp_path, PROGRAM, 'state_dir = "blocked/state"\n' + BODY, port=plant)
    (tmp_path / "blocked").write_text("a file where the state directory's parent should be")
    proc, base, _ = runtimes.start(project)
    answer = api(base, "POST", "/deploy", {"sources": {"program.st": DEPLOYED}})
    assert answer.status_code == 200 and api(base, "GET", "/variables/deployed").json()["value"] == 42
    [warning] = answer.json()["warnings"]
    assert warning.startswith("the deploy runs but is not kept for a restart (") and "blocked" in warning
    deadline = time.monotonic() + 10  # the log's line follows the answer
    while f"warning: {warning}" not in proc.errors().splitlines():
        assert time.monotonic() < deadline, proc.errors()
        time.sleep(0.05)
