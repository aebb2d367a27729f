"""A real Node-RED (npm node-red 4.1.18) with node-red-contrib-modbus (5.23.3) runs the flow
`plclab tags --format node-red` writes: its read nodes poll the bench's K1, X and ALPHA, decoded
here from the raw registers they output with the map's word order, and a modbus-write node the
test adds sets a set-point that lands in the program.

tools/node-red.sh installs both into a cache folder outside the repository (`make test` runs it
first); the test skips only where node or npm is missing. Real processes throughout: `plclab
plant`, `plclab runtime`, Node-RED, each on a free port of 127.0.0.1.
"""

from __future__ import annotations

import json
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from pymodbus.client import ModbusTcpClient

from tests.conftest import REPO
from tests.server.test_fuxa import float32, free_port, http, processes, wait_for  # noqa: F401 - a fixture

pytestmark = pytest.mark.skipif(
    shutil.which("node") is None or shutil.which("npm") is None,
    reason="node and npm are not installed: Node-RED (npm node-red) cannot run here",
)
SETPOINT = 0.05


def bench_project(tmp_path: Path, plant_port: int, tags_port: int, api_port: int) -> Path:
    shutil.copy(REPO / "ladder_programs" / "quanser_ip02.st", tmp_path)
    project = tmp_path / "bench.toml"
    text = (REPO / "ladder_programs" / "quanser_ip02.toml").read_text(encoding="utf-8")
    text = text.replace("port = 5020", f"port = {plant_port}").replace("port = 8000", f"port = {api_port}")
    text = text.replace("port = 5502 ", f'port = {tags_port}\nwritable = ["Setpoint"] ')
    project.write_text(text, encoding="utf-8")
    return project


def test_node_red_runs_the_exported_flow_reads_the_bench_and_writes_a_setpoint(tmp_path, processes):  # noqa: F811
    installed = subprocess.run(["bash", str(REPO / "tools" / "node-red.sh")], capture_output=True, text=True)
    assert installed.returncode == 0, installed.stderr
    red = Path(installed.stdout.strip()) / "red.js"
    plant_port, tags_port, api_port, red_port = (free_port() for _ in range(4))
    project = bench_project(tmp_path, plant_port, tags_port, api_port)
    plclab = (sys.executable, "-m", "plc_runtime.cli")
    processes(
        *plclab, "plant", "--rig", "quanser_ip02", "--port", str(plant_port), log=tmp_path / "plant.log"
    )
    processes(*plclab, "runtime", "--project", str(project), log=tmp_path / "runtime.log", cwd=tmp_path)

    def export(fmt: str) -> str:
        done = subprocess.run([*plclab, "tags", str(project), "--format", fmt],
                              capture_output=True, text=True, cwd=REPO)  # fmt: skip
        assert done.returncode == 0, done.stderr
        return done.stdout

    flow = json.loads(export("node-red"))
    tags = {t["name"]: t for t in json.loads(export("json"))["tags"]}
    reads = {n["id"]: n for n in flow if n["type"] == "modbus-read"}
    client = next(n["id"] for n in flow if n["type"] == "modbus-client")
    tab = flow[0]["id"]
    values = tmp_path / "values.jsonl"
    setpoint = tags["SETPOINT"]
    assert setpoint["access"] == "rw" and setpoint["type"] == "REAL"
    high, low = struct.unpack(">2H", struct.pack(">f", SETPOINT))  # the map's high_first word order
    flow += [  # what a user adds to the imported flow: somewhere for the values to go, and a write
        {"id": "t_log", "type": "function", "z": tab, "name": "log",
         "func": "msg.payload = JSON.stringify({read: msg.sendingNodeId, values: msg.payload});\nreturn msg;",
         "outputs": 1, "wires": [["t_file"]]},
        {"id": "t_file", "type": "file", "z": tab, "name": "values", "filename": str(values),
         "filenameType": "str", "appendNewline": True, "createDir": False, "overwriteFile": "false",
         "encoding": "none", "wires": [[]]},
        {"id": "t_inject", "type": "inject", "z": tab, "name": "set-point", "props": [{"p": "payload"}],
         "repeat": "", "once": True, "onceDelay": "2", "payload": json.dumps([high, low]),
         "payloadType": "json", "wires": [["t_write"]]},
        {"id": "t_write", "type": "modbus-write", "z": tab, "name": "SETPOINT", "showStatusActivities": False,
         "showErrors": True, "unitid": "", "dataType": "MHoldingRegisters", "adr": str(setpoint["address"]),
         "quantity": "2", "server": client, "emptyMsgOnFail": False, "keepMsgProperties": False,
         "wires": [[], []]},
    ]  # fmt: skip
    for node in reads.values():
        node["wires"] = [["t_log"], []]
    user_dir = tmp_path / "node-red"
    user_dir.mkdir()
    (user_dir / "flows.json").write_text(json.dumps(flow), encoding="utf-8")
    (user_dir / "settings.js").write_text(
        f'module.exports = {{ uiHost: "127.0.0.1", uiPort: {red_port}, flowFile: "flows.json", '
        'credentialSecret: false, logging: { console: { level: "warn" } } };\n',
        encoding="utf-8",
    )
    processes("node", str(red), "--userDir", str(user_dir), "--settings", str(user_dir / "settings.js"),
              log=tmp_path / "node-red.log", cwd=user_dir)  # fmt: skip

    def decoded(name: str) -> float | None:
        """The tag's value from the newest output of the read node whose block holds it."""
        tag = tags[name]
        if not values.exists():
            return None
        for line in reversed(values.read_text(encoding="utf-8").splitlines()):
            answer = json.loads(line)
            node = reads[answer["read"]]
            start = int(node["adr"])
            table = {"HoldingRegister": "holding_register", "InputRegister": "input_register"}.get(
                node["dataType"]
            )
            if table == tag["table"] and start <= tag["address"] < start + int(node["quantity"]):
                words = answer["values"][tag["address"] - start : tag["address"] - start + 2]
                return struct.unpack(">f", struct.pack(">2H", *words))[0]
        return None

    def first() -> list[float] | None:  # each read node polls on its own: wait for both blocks
        values = [decoded(name) for name in ("K1", "X", "ALPHA")]
        return None if None in values else [v for v in values if v is not None]

    k1, x, alpha = wait_for("Node-RED's first values", first, timeout=60)
    assert k1 == pytest.approx(-44.72136, rel=1e-6)  # Float32, high word first, zero-based `adr`
    assert abs(x) < 0.5 and abs(alpha) < 0.5  # m and rad of a cart balancing its rod
    with ModbusTcpClient("127.0.0.1", port=tags_port, timeout=5) as modbus:
        wait_for(
            "Node-RED's set-point in the program",
            lambda: float32(modbus, setpoint["address"]) == pytest.approx(SETPOINT),
            timeout=60,
        )
    assert http(api_port, "/api/variables/SETPOINT")["value"] == pytest.approx(SETPOINT)
    wait_for("Node-RED reading it back", lambda: decoded("SETPOINT") == pytest.approx(SETPOINT))
