"""A large program sent to the served API: the scan of the balancing rig keeps its rhythm, and
bodies over the limit are refused before they are read."""

from __future__ import annotations

import dataclasses
import re
import threading
import time

import httpx
import pytest

from plc_runtime.io.setup import realtime
from plc_runtime.lang.codegen import generate
from plc_runtime.lang.compiler import analyse
from plc_runtime.project import Retain, load_project
from plc_runtime.server.api import ApiToken, serve
from plc_runtime.stdlib import LIBRARY
from tests.conftest import REPO
from tests.engine.test_compiling import big_program
from tests.io.test_modbus_driver import start_plant, stop_plant

SILVA = REPO / "ladder_programs" / "silva2013.toml"
BIG_STATEMENTS = 1500  # about 110 KB, inside the default 1024 KB limit


@pytest.fixture
def served(tmp_path, capsys):
    """(runtime, API client): the pendulum program against a real plant, the API over real HTTP."""
    plant, port = start_plant()
    project = load_project(SILVA).with_device_address("plant", "127.0.0.1", port)
    project = dataclasses.replace(project, retain=Retain(), state_dir=tmp_path / "state")
    rt = realtime(project)
    close = serve(rt, ApiToken("isolation-token", "the test"), dataclasses.replace(rt.project.api, port=0))
    url = re.search(r"on (http://\S+)/api", capsys.readouterr().out).group(1)
    try:
        rt.start()
        auth = {"Authorization": "Bearer isolation-token"}
        with httpx.Client(base_url=url, timeout=60, headers=auth) as client:
            yield rt, client
    finally:
        close()
        rt.close()
        stop_plant(plant)


def worst_lateness_ms(rt, client: httpx.Client, action) -> float:
    """The scan's worst wake-up lateness (from /api/stats) while `action()` runs."""
    for recorder in rt.recorders().values():
        recorder.reset()
    action()
    time.sleep(0.3)  # past the statistics' cache
    return max(task["lateness_us_max"] for task in client.get("/api/stats").json().values()) / 1000


def compile_ms(text: str) -> float:
    """How long Python's compile() of the program's generated code takes here: how long a compile
    in the runtime's process would stop the scan at least (one call holding the GIL)."""
    python, _ = generate(analyse({"big.st": text}, LIBRARY)[1])
    start = time.perf_counter()
    compile(python, "<plc program>", "exec")
    return (time.perf_counter() - start) * 1000


def test_a_large_validate_does_not_stop_the_scan_of_the_balancing_rig(served):
    rt, client = served
    big = big_program(BIG_STATEMENTS)
    text = (SILVA.parent / "silva2013.st").read_text() + big
    took: list[float] = []

    def validate() -> None:
        start = time.monotonic()
        answer = client.post("/api/validate", json={"sources": {"silva2013.st": text}})
        took.append(time.monotonic() - start)
        assert answer.status_code == 200 and answer.json()["ok"], answer.text

    during = worst_lateness_ms(rt, client, validate)
    quiet = worst_lateness_ms(rt, client, lambda: time.sleep(took[0]))
    assert rt.state.value == "RUN" and not rt.read("%IX0.2"), rt.status()["fault"]  # DI2: rod fell
    stall = compile_ms(big)  # last: it stops this process's scan
    assert during < quiet + stall / 2, (during, quiet, stall, took)


def test_a_body_over_the_limit_is_refused_whether_its_length_is_announced_or_not(served):
    rt, client = served
    limit = rt.project.api.max_body_kb * 1024
    body = b'{"sources": {"silva2013.st": "' + b" " * limit + b'"}}'
    detail = {"detail": "request body larger than the API's limit of 1024 KB ([api] max_body_kb)"}
    announced = client.post("/api/validate", content=body, headers={"content-type": "application/json"})
    assert (announced.status_code, announced.json()) == (413, detail)

    def chunks():
        for at in range(0, len(body), 65536):
            yield body[at : at + 65536]

    streamed = client.post("/api/validate", content=chunks(), headers={"content-type": "application/json"})
    assert "content-length" not in streamed.request.headers
    assert (streamed.status_code, streamed.json()) == (413, detail)
    assert client.post("/api/validate", json={"sources": {}}).json()["ok"]  # under the limit: answered


def test_a_validate_while_another_compiles_is_told_to_come_back(served):
    rt, client = served
    text = (SILVA.parent / "silva2013.st").read_text() + big_program(BIG_STATEMENTS)
    first: list[httpx.Response] = []
    thread = threading.Thread(
        target=lambda: first.append(client.post("/api/validate", json={"sources": {"silva2013.st": text}}))
    )
    thread.start()
    while not rt._compiler._lock.locked():
        time.sleep(0.001)
    second = client.post("/api/validate", json={"sources": {}})
    thread.join()
    assert (second.status_code, second.json()) == (
        503,
        {"detail": "a compile is running; try again when it has finished"},
    )
    assert second.headers["retry-after"] == "1" and first[0].json()["ok"]


def test_a_deploy_while_another_deploys_is_told_to_come_back(served):
    rt, client = served
    text = (SILVA.parent / "silva2013.st").read_text() + big_program(BIG_STATEMENTS)
    first: list[httpx.Response] = []
    thread = threading.Thread(
        target=lambda: first.append(client.post("/api/deploy", json={"sources": {"silva2013.st": text}}))
    )
    thread.start()
    while not rt._compiler._lock.locked():
        time.sleep(0.001)
    second = client.post("/api/deploy", json={"sources": {}})
    thread.join()
    assert (second.status_code, second.json()) == (
        503,
        {"detail": "a deploy is running; try again when it has finished"},
    )
    assert second.headers["retry-after"] == "1"
    assert first[0].json()["generation"] == rt.generation  # the generation of the deploy it made
