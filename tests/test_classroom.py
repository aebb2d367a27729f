"""`plclab classroom`: N benches come up on their own ports, one dying leaves the rest, Ctrl-C stops all."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymodbus.client import ModbusTcpClient

from plc_runtime.commands.classroom import BENCHES_FILE, Bench, ClassroomError, bench_names, bench_project
from plc_runtime.commands.demo import HOST, port_answers
from plc_runtime.project import load_project
from tests.conftest import REPO, wait_for_line


def copy_project(tmp_path: Path) -> Path:
    """The shipped silva2013 bench in tmp_path, so nothing lands beside the shipped file."""
    for path in (REPO / "ladder_programs").glob("silva2013.*"):
        if path.is_file():
            shutil.copy2(path, tmp_path / path.name)
    return tmp_path / "silva2013.toml"


def tag_server_answers(port: int) -> bool:
    client = ModbusTcpClient(HOST, port=port, timeout=2)
    try:
        return client.connect() and not client.read_input_registers(0, count=1).isError()
    finally:
        client.close()


def test_three_benches_answer_one_crash_leaves_the_others_and_ctrl_c_stops_all(tmp_path):
    project = copy_project(tmp_path)
    room = tmp_path / "room"
    proc = subprocess.Popen(
        [sys.executable, "-m", "plc_runtime.cli", "classroom", "--benches", "3", "--project", str(project),
         "--names", "alice,bob,carol", "--dir", str(room)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path,
    )  # fmt: skip
    try:
        table = wait_for_line(proc, "Press Ctrl-C to stop.", timeout=120)
        listing = json.loads((room / BENCHES_FILE).read_text())
        benches = {b["name"]: b for b in listing["benches"]}
        assert list(benches) == ["alice", "bob", "carol"] and listing["host"] == listing["plant_host"] == HOST
        ports = [b[k] for b in benches.values() for k in ("plant_port", "tag_server_port", "api_port")]
        assert len(set(ports)) == 9
        for bench in benches.values():
            assert bench["status"] == "running"
            assert f"{bench['name']:12s} {bench['plant_port']:6d} {bench['tag_server_port']:6d}" in table
            assert bench["token_file"] in table and Path(bench["token_file"]).stat().st_mode & 0o077 == 0
            assert load_project(bench["project_file"]).state == Path(bench["state_dir"])
            assert tag_server_answers(bench["tag_server_port"]), bench["name"]
        assert not (tmp_path / "silva2013.state").exists()  # each bench keeps its own state
        assert len({Path(b["token_file"]).read_text() for b in benches.values()}) == 3

        os.kill(benches["bob"]["pids"]["runtime"], signal.SIGKILL)
        wait_for_line(proc, "bench bob: runtime was killed by SIGKILL", timeout=30)
        deadline = time.monotonic() + 15  # bob's plant is stopped with its runtime
        while port_answers(benches["bob"]["plant_port"]) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not port_answers(benches["bob"]["plant_port"])
        for name in ("alice", "carol"):
            assert tag_server_answers(benches[name]["tag_server_port"]), name
        after = {b["name"]: b["status"] for b in json.loads((room / BENCHES_FILE).read_text())["benches"]}
        assert after == {"alice": "running", "bob": "runtime was killed by SIGKILL", "carol": "running"}

        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, rest
    assert "the benches stopped" in rest and "Traceback" not in table + rest
    assert not any(port_answers(p) for p in ports)


@pytest.mark.parametrize(
    ("count", "names", "message"),
    [
        (0, None, "--benches: a classroom has 1 to 100 benches, got 0"),
        (2, "alice", "--names: 2 benches need 2 names, got 1"),
        (2, "alice,alice", "--names: two benches have the same name"),
        (1, "../eve", "--names: '../eve' is not a name"),
    ],
)
def test_a_wrong_bench_count_or_name_list_is_one_sentence(count, names, message):
    with pytest.raises(ClassroomError, match=message.replace(".", r"\.")):
        bench_names(count, names)


def test_bench_names_default_and_given():
    assert bench_names(2, None) == ["bench01", "bench02"]
    assert bench_names(2, "alice, bob") == ["alice", "bob"]


def test_a_project_without_a_plant_device_is_one_sentence_and_makes_no_folder(tmp_path, run_plclab):
    (tmp_path / "p.st").write_text("PROGRAM p VAR a : INT; END_VAR a := a + 1; END_PROGRAM\n")
    (tmp_path / "p.toml").write_text('name = "p"\nprograms = ["p.st"]\n')
    result = run_plclab("classroom", "--benches", "2", "--project", str(tmp_path / "p.toml"),
                        "--dir", str(tmp_path / "room"))  # fmt: skip
    assert result.returncode == 2 and not (tmp_path / "room").exists()
    said = (
        f"plclab classroom: {tmp_path / 'p.toml'}: devices: a bench's runtime needs the plant as a device\n"
    )
    assert result.stdout == said
    assert result.stderr == ""


def test_a_port_in_use_under_base_port_is_refused_before_anything_starts(tmp_path, run_plclab):
    """--base-port takes consecutive ports; one already listening stops the classroom with one sentence."""
    with socket.socket() as busy:
        busy.bind((HOST, 0))
        busy.listen()
        port = busy.getsockname()[1]
        if port > 65000:
            pytest.skip("the free port is too near the top for a base")
        project, room = copy_project(tmp_path), tmp_path / "room"
        result = run_plclab("classroom", "--benches", "2", "--base-port", str(port - 4),
                            "--project", str(project), "--dir", str(room))  # fmt: skip
    assert result.returncode == 2
    assert "plclab classroom: --base-port: port " in result.stdout and "is already in use" in result.stdout
    assert "Traceback" not in result.stdout + result.stderr


def test_a_benchs_project_is_the_project_on_its_ports_and_keeps_the_trainees_program(tmp_path):
    """Its plant device, tag server, API, state and retain are the bench's; an edited program stays."""
    project = load_project(copy_project(tmp_path))
    folder = tmp_path / "alice"
    folder.mkdir()
    bench = Bench("alice", 20000, 20001, 20002, str(folder / "silva2013.toml"), str(folder / "state"), "")
    bench_project(project, folder, bench, "0.0.0.0")
    own = load_project(bench.project_file)
    assert (own.device("plant").host, own.device("plant").port) == (HOST, 20000)
    assert (own.tags.host, own.tags.port, own.api.host, own.api.port) == ("0.0.0.0", 20001, "0.0.0.0", 20002)
    assert own.state == folder / "state" and own.retain.file == folder / "silva2013.retain.json"
    assert own.programs == (folder / "silva2013.st",) and own.tags.writable == project.tags.writable
    (folder / "silva2013.st").write_text("(* alice's work *)\n")
    bench_project(project, folder, bench, HOST)  # the next lesson
    assert (folder / "silva2013.st").read_text() == "(* alice's work *)\n"
    assert load_project(bench.project_file).tags.host == HOST


def test_host_binds_the_tag_servers_and_apis_there_and_the_plants_stay_on_loopback(tmp_path):
    """--host 127.0.0.2 (an address that is not 127.0.0.1): the bench is waited for and reached there."""
    room = tmp_path / "room"
    proc = subprocess.Popen(
        [sys.executable, "-m", "plc_runtime.cli", "classroom", "--benches", "1", "--host", "127.0.0.2",
         "--project", str(copy_project(tmp_path)), "--dir", str(room)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path,
    )  # fmt: skip
    try:
        wait_for_line(proc, "Press Ctrl-C to stop.", timeout=120)
        [bench] = json.loads((room / BENCHES_FILE).read_text())["benches"]
        assert bench["status"] == "running"
        assert port_answers(bench["tag_server_port"], "127.0.0.2")
        assert not port_answers(bench["tag_server_port"], HOST)
        assert port_answers(bench["plant_port"], HOST) and not port_answers(bench["plant_port"], "127.0.0.2")
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, rest


def test_a_missing_program_is_one_sentence_naming_the_project_and_the_file(tmp_path):
    project = copy_project(tmp_path)
    (tmp_path / "silva2013.st").unlink()
    bench = Bench("alice", 20000, 20001, 20002, str(tmp_path / "alice.toml"), str(tmp_path / "state"), "")
    missing = tmp_path / "silva2013.st"
    with pytest.raises(ClassroomError, match=f"^{project}: programs: {missing}: No such file or directory$"):
        bench_project(load_project(project), tmp_path / "alice", bench, HOST)
