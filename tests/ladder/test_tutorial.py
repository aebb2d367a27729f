"""docs/tutorial.md: every command of its ```sh blocks runs, and prints what the tutorial says.

The commands run in a temporary copy of ladder_programs/ (the tutorial edits silva2013.ld; the
repository is not touched), with .venv/bin first on PATH so `plclab` is the project's. A command
ending in LONG_RUNNING (`# runs until Ctrl-C`) is started in the background and stopped at the
end the way `plclab demo` stops its services on Ctrl-C. A ```text block right after a ```sh block is
that block's output; a ```text block anywhere else in sections 1-4 is what the demo's terminal
prints after the edit the section describes.

Substitutions, and why:
- `make demo PROJECT=X` starts the three services `plclab demo --project X` starts
  (plc_runtime.commands.demo.services(X), the same arguments), but on free ports instead of 5020, 5502,
  8000 and 8080: this machine runs other benches and tests at the same time, and a fixed port
  already taken would make the test talk to someone else's HMI. The project file in the copy gets
  the same ports, and the tutorial's `curl http://127.0.0.1:8000/...` commands run as written with
  only the port changed. That the Makefile runs `plclab demo --project X` and that the demo hands X
  to the runtime is checked separately (test_make_demo_runs_the_project_it_is_given), and
  tests/test_demo.py starts the demo itself.
- The trainee's editor edits are done by this file, with the rung and the typo taken from the
  tutorial's own text.
- PLCLAB_HMI_DATA points to an empty temporary folder, so the HMI makes its first start there
  (and prints the one-time password the tutorial tells the trainee to look for).
- PYTHONUNBUFFERED=1: the output goes to a pipe, which Python would buffer where a terminal
  gets each line at once.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import httpx
import pytest

from plc_runtime.cli import build_parser
from plc_runtime.commands.demo import (
    API_PORT,
    DEFAULT_PROJECT,
    HMI_PORT,
    HOST,
    PLANT_PORT,
    TAG_SERVER_PORT,
    services,
    stop_all,
    wait_for_port,
)
from tests.conftest import REPO

DOC = REPO / "docs" / "tutorial.md"
LONG_RUNNING = "# runs until Ctrl-C"
BENCH_SECTIONS = ("1.", "2.", "3.", "4.")  # these need the demo running
EXERCISES = "5."
PANEL = "6."  # the panel bench: tests/browser/test_panel.py runs it live, here its commands are checked


@dataclass
class Block:
    section: str  # the "## " heading's first word, e.g. "3."
    lang: str  # "sh", "text" or "" (a code listing)
    text: str
    after_sh: bool  # the block follows a ```sh block with nothing but blank lines between


def blocks() -> list[Block]:
    found: list[Block] = []
    section, lines, k = "", DOC.read_text(encoding="utf-8").splitlines(), 0
    previous_sh_end = -2
    while k < len(lines):
        line = lines[k]
        if line.startswith("## "):
            section = line[3:].split()[0]
        if line.startswith("```"):
            lang, body, start = line[3:].strip(), [], k
            k += 1
            while not lines[k].startswith("```"):
                body.append(lines[k])
                k += 1
            between = lines[previous_sh_end + 1 : start]
            after_sh = previous_sh_end >= 0 and all(not b.strip() for b in between)
            found.append(Block(section, lang, "\n".join(body) + "\n", after_sh))
            if lang == "sh":
                previous_sh_end = k
        k += 1
    return found


def commands(block: Block) -> list[str]:
    return [c for c in block.text.splitlines() if c.strip() and not c.lstrip().startswith("#")]


def section_text(section: str) -> str:
    text = DOC.read_text(encoding="utf-8")
    start = text.index(f"\n## {section}")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else None]


@pytest.fixture(scope="module")
def copy(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("tutorial")
    ignore = shutil.ignore_patterns("*.retain.json", "*.state")  # a local demo's RETAIN values and deploys
    shutil.copytree(REPO / "ladder_programs", root / "ladder_programs", ignore=ignore)
    return root


def environment(root: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PLCLAB_HMI_ADMIN_PASSWORD"}
    env["PATH"] = (
        f"{REPO / '.venv' / 'bin'}{os.pathsep}{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    )
    env["PLCLAB_HMI_DATA"] = str(root / "hmi")
    env["PYTHONUNBUFFERED"] = "1"  # a pipe, not a terminal: print each line as it comes
    return env


def sh(command: str, root: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", "-c", command], cwd=root, env=environment(root), capture_output=True, text=True, timeout=30
    )


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind((HOST, 0))
        return probe.getsockname()[1]


class Bench:
    """What `make demo PROJECT=X` starts, on free ports; the merged output collected by threads."""

    def __init__(self, command: str, root: Path) -> None:
        argv = shlex.split(command.split(LONG_RUNNING)[0])
        assert argv[:2] == ["make", "demo"] and argv[2].startswith("PROJECT="), command
        project = argv[2].removeprefix("PROJECT=")
        self.ports = {
            PLANT_PORT: free_port(),
            TAG_SERVER_PORT: free_port(),
            API_PORT: free_port(),
            HMI_PORT: free_port(),
        }
        toml = root / project
        text = toml.read_text(encoding="utf-8")
        for fixed, port in self.ports.items():
            if fixed != HMI_PORT:
                assert text.count(f"port = {fixed}\n") == 1, fixed
                text = text.replace(f"port = {fixed}\n", f"port = {port}\n")
        toml.write_text(text, encoding="utf-8")
        self.lines: list[str] = []
        self.procs: dict[str, subprocess.Popen] = {}
        self._readers: list[threading.Thread] = []
        for service in services(project):
            args = [self.move(arg) for arg in service.argv]
            proc = subprocess.Popen(
                [sys.executable, "-m", "plc_runtime.cli", service.command, *args],
                cwd=root,
                env=environment(root),
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
            )
            self.procs[service.name] = proc
            reader = threading.Thread(target=self._read, args=(proc,), daemon=True)
            reader.start()
            self._readers.append(reader)
            assert wait_for_port(self.ports[service.port], 30.0, proc), (service.name, self.lines)

    def move(self, text: str) -> str:
        """`text` with each of the demo's fixed ports replaced by this bench's free one."""
        return re.sub(r"(?<=[:/ ])(\d{4})\b|^(\d{4})$", lambda m: str(self.ports.get(int(m[0]), m[0])), text)

    def _read(self, proc: subprocess.Popen) -> None:
        for line in proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_for(self, text: str, timeout: float, since: int = 0) -> int:
        """Index of the first output line from `since` on containing `text`."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for k in range(since, len(self.lines)):
                if text in self.lines[k]:
                    return k
            for name, proc in self.procs.items():
                assert proc.poll() is None, f"{name} exited:\n" + "\n".join(self.lines)
            time.sleep(0.1)
        raise AssertionError(f"no {text!r} within {timeout} s:\n" + "\n".join(self.lines[since:]))

    def stop(self) -> None:
        stop_all(self.procs)  # what `plclab demo` does on Ctrl-C
        for reader in self._readers:
            reader.join(timeout=5)


def curl_json(command: str, root: Path, bench: Bench) -> tuple[dict, str]:
    """The JSON answer of a tutorial `curl` command (sent to the bench's API port), and its text."""
    assert command.startswith("curl -s http://127.0.0.1:8000/api/"), command
    done = sh(bench.move(command), root)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout), done.stdout.strip()


def test_every_command_is_in_a_section_this_file_runs():
    sh_blocks = [b for b in blocks() if b.lang == "sh" and b.section != PANEL]
    assert sh_blocks and all(b.section in (*BENCH_SECTIONS, EXERCISES) for b in sh_blocks)
    long = [c for b in sh_blocks for c in commands(b) if c.endswith(LONG_RUNNING)]
    assert long == ["make demo PROJECT=ladder_programs/silva2013_ladder.toml   " + LONG_RUNNING]
    bench = [c for b in sh_blocks if b.section in BENCH_SECTIONS for c in commands(b)]
    assert all(c in long or c.startswith("curl -s http://127.0.0.1:8000/api/") for c in bench), bench


def make_demo_dry_run(*variables: str) -> list[str]:
    """The commands `make demo` would run, as a top-level make (not nested in `make test`) prints them."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    done = subprocess.run(
        ["make", "--no-print-directory", "-n", "demo", *variables],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


def test_make_demo_runs_the_project_it_is_given():
    lines = make_demo_dry_run("PROJECT=ladder_programs/silva2013_ladder.toml")
    assert lines[-1] == ".venv/bin/plclab demo --project ladder_programs/silva2013_ladder.toml"
    assert make_demo_dry_run()[-1] == f".venv/bin/plclab demo --project {DEFAULT_PROJECT}"
    # `plclab demo --project X` gives X to the runtime and X's token file to the HMI; nothing else changes
    project = "ladder_programs/silva2013_ladder.toml"
    args = build_parser().parse_args(["demo", "--project", project])
    assert args.project == project and build_parser().parse_args(["demo"]).project == DEFAULT_PROJECT
    chosen, default_services = services(project), services()
    assert [s.argv for s in chosen if s.name == "runtime"] == [("--project", project)]
    token = ("--api-token-file", "ladder_programs/silva2013_ladder.state/api.token")
    assert [s.argv[-2:] for s in chosen if s.name == "hmi"] == [token]
    assert [(s.name, s.argv[:-2] if s.name == "hmi" else s.argv) for s in chosen if s.name != "runtime"] == [
        (s.name, s.argv[:-2] if s.name == "hmi" else s.argv) for s in default_services if s.name != "runtime"
    ]
    assert [s.argv for s in default_services if s.name == "runtime"] == [("--project", DEFAULT_PROJECT)]


@pytest.mark.realtime
def test_bench_online_change_and_typo_as_the_tutorial_says(copy):
    every = blocks()
    bench = [b for b in every if b.section in BENCH_SECTIONS]
    ld = copy / "ladder_programs" / "silva2013.ld"
    original = ld.read_text(encoding="utf-8")
    demo = Bench(commands(bench[0])[0], copy)
    try:
        # 1. the bench is up (Bench waited for each port); 2. the password printed lets admin in
        api = f"http://{HOST}:{demo.ports[API_PORT]}"
        k = demo.wait_for("first start: log in as admin with password", timeout=10)
        password = re.search(r"with password (\S+)", demo.lines[k]).group(1)
        login = httpx.post(
            f"http://{HOST}:{demo.ports[HMI_PORT]}/auth/login",
            json={"username": "admin", "password": password},
            timeout=5,
        )
        assert login.status_code == 200 and login.json()["role"] == "admin"

        def run_section(section: str) -> list[tuple[str, dict]]:
            """Each curl command of the section, its JSON, and its text block compared when it has one."""
            answers = []
            section_blocks = [b for b in bench if b.section == section]
            for n, block in enumerate(section_blocks):
                if block.lang != "sh":
                    continue
                for command in commands(block):
                    if command.endswith(LONG_RUNNING):
                        continue
                    answers.append((command, *curl_json(command, copy, demo)))
                following = section_blocks[n + 1] if n + 1 < len(section_blocks) else None
                if following is not None and following.lang == "text" and following.after_sh:
                    assert answers[-1][2] == following.text.strip()  # exactly what curl prints
            return [(command, answer) for command, answer, _ in answers]

        status, k1 = run_section("2.")
        assert status[1]["state"] == "RUN" and status[1]["files"] == ["silva2013.ld"]
        generation = status[1]["generation"]
        assert f'"generation": {generation}' in section_text("2.")
        assert k1[1]["value"] == -157.0

        # 3. the edit the tutorial describes: its new rung, inserted just above the law's rung
        listings = [b.text for b in bench if b.section == "3." and b.lang == ""]
        law, new_rung = listings[0], listings[1]
        assert law in original
        mark = len(demo.lines)
        ld.write_text(original.replace(law, new_rung + "\n" + law), encoding="utf-8")
        printed = [b for b in bench if b.section == "3." and b.lang == "text" and not b.after_sh]
        for line in printed[0].text.splitlines():
            demo.wait_for(line, timeout=10, since=mark)
        status, k1, undo = run_section("3.")
        assert status[1]["state"] == "RUN" and status[1]["generation"] == generation + 1
        assert k1[1]["value"] == -100.0
        assert "Bearer $(cat ladder_programs/silva2013_ladder.state/api.token)" in undo[0]  # its file
        assert httpx.put(f"{api}/api/variables/pendulum.K1", json={"value": -157.0}).status_code == 401
        time.sleep(2.0)  # the rod stays up on the new gain, the loop closed
        running = httpx.get(f"{api}/api/variables/pendulum.Running", timeout=5).json()["value"]
        theta = httpx.get(f"{api}/api/variables/pendulum.theta", timeout=5).json()["value"]
        assert running is True and abs(theta) < 0.05, theta

        # 4. the typo the tutorial describes, in the rung it added
        good, bad = re.findall(r"`(MOV\([^`]*\);)`", section_text("4."))[:2]
        assert good in new_rung and bad == good.replace(",", "", 1)
        edited = ld.read_text(encoding="utf-8")
        mark = len(demo.lines)
        ld.write_text(edited.replace(good, bad), encoding="utf-8")
        printed = [b for b in bench if b.section == "4." and b.lang == "text" and not b.after_sh]
        expected = printed[0].text.splitlines()
        assert re.match(r"ladder_programs/silva2013\.ld:\d+:\d+: error: ", expected[0]), expected[0]
        for line in expected:
            demo.wait_for(line, timeout=10, since=mark)
        (status,) = run_section("4.")
        assert status[1]["state"] == "RUN" and status[1]["generation"] == generation + 1
        k1 = httpx.get(f"{api}/api/variables/pendulum.K1", timeout=5).json()["value"]
        assert k1 == -100.0  # the last good program still runs
    finally:
        demo.stop()
    assert all(proc.returncode in (0, -signal.SIGTERM) for proc in demo.procs.values()), demo.lines
    assert not any("Traceback" in line for line in demo.lines), "\n".join(demo.lines)


def exercise_blocks() -> list[Block]:
    return [b for b in blocks() if b.section == EXERCISES and b.lang == "sh"]


@pytest.mark.parametrize("block", exercise_blocks(), ids=lambda b: commands(b)[-1].split()[2])
def test_exercise_commands_print_what_the_tutorial_shows(block, copy):
    every = blocks()
    n = every.index(block)
    expected = every[n + 1] if n + 1 < len(every) else None
    assert expected is not None and expected.lang == "text" and expected.after_sh, "no output shown"
    out = ""
    for command in commands(block):
        done = sh(command, copy)
        assert done.returncode == 0, (command, done.stderr)
        out += done.stdout
    assert out == expected.text
    if "ladder render" in block.text:
        svg = ElementTree.parse(copy / "traffic_light.svg").getroot()
        ns = "{http://www.w3.org/2000/svg}"
        rail_x = float(svg.find(f"{ns}line[@class='rail']").get("x1"))
        numbers = [t for t in svg.iter(f"{ns}text") if t.get("class") == "comment"]
        assert [t.text.split()[0] for t in numbers] == [str(k) for k in range(1, 9)]
        # the rung number starts clear of the 3 px left rail, not on it
        assert all(float(t.get("x")) >= rail_x + 5 for t in numbers)


def test_the_panel_section_starts_the_panel_bench():
    """Section 6's three boxes: plclab commands that parse, each long-running, on the panel bench."""
    panel = [c for b in blocks() if b.lang == "sh" and b.section == PANEL for c in commands(b)]
    assert [c.split()[1] for c in panel] == ["plant", "runtime", "hmi"]
    assert all(c.endswith(LONG_RUNNING) for c in panel)
    parser = build_parser()
    args = [parser.parse_args(shlex.split(c.removesuffix(LONG_RUNNING))[1:]) for c in panel]
    assert args[0].rig == "panel" and args[2].rig == "panel"
    project = REPO / args[1].project
    assert project.is_file() and f"{project.stem}.state/api.token" in str(args[2].api_token_file)
