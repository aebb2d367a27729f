"""The real bench for the browser tests: `plclab plant`, `plclab runtime` and `plclab hmi` as
subprocesses on free ports, users made with `plclab hmi --add-user`, and Debian's chromium driven by
Playwright (never a downloaded browser). Screenshots go to test-output/ at the repository root."""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import tomllib
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from playwright import sync_api as playwright_sync  # the `browser` extra, installed by make test

from plc_runtime.project import load_project
from plc_runtime.statedir import API_TOKEN

REPO = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
OUTPUT = REPO / "test-output"
PROJECT = REPO / "ladder_programs" / "silva2013.toml"
PASSWORD = "bench-pass-1"
USERS = {"operator": "operator", "viewer": "viewer", "engineer": "engineer"}
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_port(port: int, proc: subprocess.Popen, log: Path, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"plclab {proc.args[3]} exited with {proc.returncode}: {log.read_text()}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    raise RuntimeError(f"plclab {proc.args[3]} did not listen on port {port} within {timeout} s")


@dataclass
class Bench:
    url: str
    tag_port: int
    plant_port: int
    runtime_pid: int
    tag_map: dict[str, dict]  # upper-case name -> the runtime's tag (table, address, type)


def plclab(*args: str) -> list[str]:
    return [sys.executable, "-m", "plc_runtime.cli", *args]


# Module scope: the stack and the sync Playwright loop (which makes asyncio.run fail in the same
# thread) end with the browser tests instead of running on under every later test. A test module
# may name another bench project of ladder_programs/ in BENCH_PROJECT (the ladder controller), its
# rig in BENCH_RIG (the rig plclab plant simulates and plclab hmi draws), BENCH_HMI_PLANT = False
# for an HMI without --plant (the PLC's own tags only), and BENCH_HMI_CONFIG its --config file.
@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory, request: pytest.FixtureRequest) -> Iterator[Bench]:
    work = tmp_path_factory.mktemp("bench")
    ports = {name: free_port() for name in ("plant", "tags", "api", "hmi")}
    source = getattr(request.module, "BENCH_PROJECT", PROJECT)
    rig = getattr(request.module, "BENCH_RIG", None)
    rig_args = ["--rig", rig] if rig else []
    with_plant = getattr(request.module, "BENCH_HMI_PLANT", True)
    plant_args = ["--plant", f"127.0.0.1:{ports['plant']}"] if with_plant else []
    config = getattr(request.module, "BENCH_HMI_CONFIG", None)
    config_args = ["--config", str(config)] if config else []
    text = source.read_text(encoding="utf-8")
    for name in tomllib.loads(text)["programs"]:
        shutil.copy(source.with_name(name), work / name)
    text = re.sub(r"(\[tags\][^\[]*?port = )\d+", rf"\g<1>{ports['tags']}", text)
    text = re.sub(r"(\[api\][^\[]*?port = )\d+", rf"\g<1>{ports['api']}", text)
    project = work / source.name
    project.write_text(text, encoding="utf-8")
    data = work / "hmi-data"
    env = {**os.environ, "PLCLAB_HMI_ADMIN_PASSWORD": PASSWORD, "PLCLAB_HMI_PASSWORD": PASSWORD}
    procs: list[subprocess.Popen] = []

    def spawn(command: list[str]) -> tuple[subprocess.Popen, Path]:
        log = work / f"{command[3]}.log"
        with open(log, "w") as out:
            procs.append(subprocess.Popen(command, cwd=REPO, env=env, stdout=out, stderr=subprocess.STDOUT))
        return procs[-1], log

    def run(command: list[str]) -> str:
        return subprocess.run(command, env=env, check=True, capture_output=True, text=True, timeout=60).stdout

    try:
        wait_port(ports["plant"], *spawn(plclab("plant", "--port", str(ports["plant"]), *rig_args)))
        device = f"{load_project(project).devices[0].name}=127.0.0.1:{ports['plant']}"
        runtime = spawn(plclab("runtime", "--project", str(project), "--device", device))
        # while the runtime compiles and connects: the users and the tag map
        for user, role in USERS.items():
            run(plclab("hmi", "--add-user", user, "--role", role, "--data", str(data)))
        tag_map = json.loads(run(plclab("tags", str(project), "--format", "json")))
        wait_port(ports["api"], *runtime)
        hmi = plclab(
            "hmi",
            "--plc",
            f"127.0.0.1:{ports['tags']}",
            "--api",
            f"http://127.0.0.1:{ports['api']}",
            "--api-token-file",
            str(load_project(project).state / API_TOKEN),  # made by the runtime before its port answered
            *plant_args,
            *config_args,
            "--port",
            str(ports["hmi"]),
            "--data",
            str(data),
            *rig_args,
        )
        wait_port(ports["hmi"], *spawn(hmi), timeout=60.0)  # slow to start on a loaded machine
        url = f"http://127.0.0.1:{ports['hmi']}"
        urllib.request.urlopen(url, timeout=5).close()
        yield Bench(
            url=url,
            tag_port=ports["tags"],
            plant_port=ports["plant"],
            runtime_pid=runtime[0].pid,
            tag_map={t["name"].upper(): t for t in tag_map["tags"]},
        )
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


@pytest.fixture(scope="module")
def browser() -> Iterator:
    if not CHROMIUM.exists():
        pytest.fail(f"{CHROMIUM} is missing: install Debian's chromium (apt-get install chromium)")
    with playwright_sync.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


@pytest.fixture
def login(browser, bench: Bench):
    """login(role, width, height, touch) -> a logged-in page (a phone or tablet with touch=True);
    every page's console errors fail the test, and so does any
    request to another origin than the HMI's (the page must work offline: no CDN)."""
    contexts = []
    errors: list[str] = []
    foreign: list[str] = []
    origin = urlsplit(bench.url).netloc

    def check_origin(url: str) -> None:
        parts = urlsplit(url)
        if parts.scheme not in ("data", "blob") and parts.netloc != origin:
            foreign.append(url)

    def open_as(role: str, width: int = 1440, height: int = 900, touch: bool = False):
        viewport = {"width": width, "height": height}
        context = browser.new_context(viewport=viewport, has_touch=touch, accept_downloads=True)
        context.on("request", lambda request: check_origin(request.url))
        contexts.append(context)
        page = context.new_page()
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        page.goto(bench.url)
        page.fill("#login-user", role)
        page.fill("#login-pass", PASSWORD)
        page.click("#login-form button[type=submit]")
        page.wait_for_selector("#app:not([hidden])")
        page.wait_for_function("document.querySelector('#st-link b').textContent === 'connected'")
        return page

    yield open_as
    for context in contexts:
        context.close()
    assert not errors, f"errors in the page: {errors}"
    assert not foreign, f"the page asked another origin for: {foreign}"


def shot(page, name: str) -> Path:
    OUTPUT.mkdir(exist_ok=True)
    path = OUTPUT / f"hmi-{name}.png"
    page.evaluate("window.scrollTo(0, 0)")  # the header is sticky: a full-page shot starts at the top
    page.screenshot(path=str(path), full_page=True)
    return path
