"""The engineering API against a real lockstep Runtime: every route, its refusals, deploy, forcing, events."""

from __future__ import annotations

import asyncio
import json

import pytest
from starlette.websockets import WebSocketDisconnect

from plc_runtime.engine.events import Forced
from plc_runtime.engine.runtime import Runtime
from plc_runtime.project import load_project
from plc_runtime.server import api
from plc_runtime.server.api import EventStream
from tests.api.client import TOKEN, api_client

PROGRAM = """FUNCTION_BLOCK ACC
VAR_INPUT step : DINT; END_VAR
VAR total : DINT; END_VAR
total := total + step;
END_FUNCTION_BLOCK

PROGRAM MAIN
VAR
    n : DINT;
    acc : ACC;
    t : TON;
    arr : ARRAY[1..3] OF INT;
    motor AT %QW0 : INT;
    setpoint : REAL := 0.5;
    divisor : INT := 1;
    q : INT;
    gone : INT := 7;
END_VAR
VAR CONSTANT limit : INT := 10; END_VAR
n := n + 1;
acc(step := 2);
t(IN := TRUE, PT := T#500ms);
arr[2] := arr[2] + 1;
motor := REAL_TO_INT(setpoint * 1000.0);
q := 100 / divisor;
END_PROGRAM
"""
# The counter now counts by 10, GONE went away and Z is new.
CHANGED = PROGRAM.replace("n := n + 1;", "n := n + 10;\nz := z + 1;").replace("gone : INT := 7;", "z : INT;")
BROKEN = PROGRAM.replace("n := n + 1;", "n := n + ;")  # line 20, the error at column 10


@pytest.fixture
def rt(tmp_path):
    (tmp_path / "main.st").write_text(PROGRAM, encoding="utf-8")
    (tmp_path / "project.toml").write_text('name = "apitest"\nprograms = ["main.st"]\n', encoding="utf-8")
    runtime = Runtime.from_project(load_project(tmp_path / "project.toml"), lockstep=True)
    yield runtime
    runtime.close()


@pytest.fixture
def client(rt):
    with api_client(rt) as client:
        yield client


@pytest.fixture
def running(rt, client):
    """The PLC in RUN after 10 scans (n == 10)."""
    assert client.post("/api/plc/run").status_code == 200
    rt.run_for(0.1)
    return client


def test_status_names_state_program_files_tasks_and_uptime(rt, client):
    s = client.get("/api/status").json()
    assert s["state"] == "STOP" and s["fault"] is None and s["project"] == "apitest"
    assert s["program"] == "MAIN" and s["files"] == ["main.st"] and s["mode"] == "lockstep"
    assert s["tasks"] == {"MAIN": {"interval_us": 10000, "watchdog_us": 100000, "priority": 0}}
    assert s["devices"] == {} and s["forced"] == 0 and s["generation"] == 0
    client.post("/api/plc/run")
    rt.run_for(0.25)
    s = client.get("/api/status").json()
    assert s["state"] == "RUN" and s["uptime_s"] == pytest.approx(0.25)


def test_stats_count_the_run_scans_of_each_task(running):
    stats = running.get("/api/stats").json()
    main = stats["MAIN"]
    assert main["cycles"] == 10 and main["overruns"] == 0 and main["interval_us"] == 10000
    assert 0 < main["exec_us_min"] <= main["exec_us_mean"] <= main["exec_us_max"]
    assert main["lateness_us_p99"] == 0.0  # lockstep: no lateness


def test_programs_are_listed_and_read_by_their_name_in_the_project(client):
    listed = client.get("/api/programs").json()
    assert [p["path"] for p in listed] == ["main.st"]
    program = client.get("/api/programs/main.st").json()
    assert program == {"path": "main.st", "text": PROGRAM, "diagnostics": []}
    missing = client.get("/api/programs/other.st")
    assert missing.status_code == 404
    assert missing.json() == {"detail": "no program file 'other.st' in the project (files: main.st)"}


def test_validate_reports_located_errors_and_changes_nothing(rt, client):
    assert client.post("/api/validate", json={"sources": {"main.st": CHANGED}}).json() == {
        "ok": True,
        "diagnostics": [],
    }
    result = client.post("/api/validate", json={"sources": {"main.st": BROKEN}}).json()
    assert result["ok"] is False
    d = result["diagnostics"][0]
    assert (d["path"], d["line"], d["col"]) == ("main.st", 20, 10)
    assert d["text"] == f"main.st:20:10: error: {d['message']}"
    assert rt.generation == 0 and client.get("/api/programs/main.st").json()["diagnostics"] == []
    unknown = client.post("/api/validate", json={"sources": {"nope.st": PROGRAM}})
    assert unknown.status_code == 422 and "no program file 'nope.st'" in unknown.json()["detail"]


def test_a_deploy_with_a_syntax_error_is_refused_and_the_old_program_keeps_running(rt, running):
    response = running.post("/api/deploy", json={"sources": {"main.st": BROKEN}})
    assert response.status_code == 422
    body = response.json()
    assert body["detail"].startswith("deploy refused: main.st:20:10: error: ")
    assert body["detail"].endswith("; the running program is unchanged")
    assert [(d["path"], d["line"], d["col"]) for d in body["diagnostics"]] == [("main.st", 20, 10)]
    rt.run_for(0.05)
    assert rt.read("n") == 15 and rt.generation == 0 and rt.state.value == "RUN"
    program = running.get("/api/programs/main.st").json()
    assert program["text"] == PROGRAM and program["diagnostics"] == body["diagnostics"]
    assert running.post("/api/deploy", json={"sources": {"main.st": PROGRAM}}).status_code == 200
    assert running.get("/api/programs/main.st").json()["diagnostics"] == []  # cleared by the good deploy


def test_a_deploy_keeps_matching_state_and_reports_what_was_reset(rt, running):
    report = running.post("/api/deploy", json={"sources": {"main.st": CHANGED}})
    assert report.status_code == 200
    body = report.json()
    assert body["ok"] is True and body["generation"] == 1
    assert {"N", "ACC", "T", "ARR"} <= set(body["kept"]) and body["reset"] == ["Z"]
    assert "GONE" not in body["kept"]
    rt.run_for(0.03)
    assert rt.read("n") == 10 + 3 * 10 and rt.read("z") == 3  # the counter survived the swap
    assert rt.read("acc.total") == 2 * 13  # function-block state too
    assert running.get("/api/programs/main.st").json()["text"] == CHANGED
    assert running.get("/api/variables/gone").status_code == 404


def test_run_stop_restart_and_the_refusals_in_fault(rt, client):
    assert client.post("/api/plc/run").json()["state"] == "RUN"
    assert client.post("/api/plc/run").json()["state"] == "RUN"  # nothing to do
    assert client.post("/api/plc/stop").json()["state"] == "STOP"
    assert client.post("/api/plc/stop").json()["state"] == "STOP"
    client.post("/api/plc/run")
    client.put("/api/variables/divisor", json={"value": 0})
    rt.step()
    status = client.get("/api/status").json()
    assert status["state"] == "FAULT"
    fault = status["fault"]
    assert (fault["pou"], fault["line"], fault["task"]) == ("MAIN", 25, "MAIN") and fault["cause"]
    for action in ("run", "stop"):
        refused = client.post(f"/api/plc/{action}")
        assert refused.status_code == 409
        detail = refused.json()["detail"]
        assert detail.startswith(f"cannot {action}: the PLC is in FAULT (FAULT in MAIN line 25")
        assert detail.endswith("POST /api/plc/restart to leave it")
    restarted = client.post("/api/plc/restart").json()
    assert restarted["state"] == "RUN" and restarted["fault"] is None
    scans = rt.run_for(0.05)
    assert rt.read("n") == scans and rt.read("divisor") == 1  # fresh variables


def test_variables_list_function_block_members_array_elements_and_status_tags(running):
    variables = {v["path"]: v for v in running.get("/api/variables").json()}
    assert variables["N"] == {"path": "N", "type": "DINT", "access": "memory", "retain": False,
                              "location": None, "forced": False, "value": 10}  # fmt: skip
    assert variables["ACC.TOTAL"]["value"] == 20 and variables["ACC.STEP"]["type"] == "DINT"
    assert [variables[f"ARR[{i}]"]["value"] for i in (1, 2, 3)] == [0, 10, 0]
    assert (variables["T.ET"]["type"], variables["T.ET"]["value"]) == ("TIME", 90_000)
    assert variables["MOTOR"]["location"] == "%QW0" and variables["MOTOR"]["value"] == 500
    assert variables["LIMIT"]["access"] == "constant"
    assert variables["_TASK.MAIN.CYCLES"]["access"] == "status"
    assert variables["_TASK.MAIN.CYCLES"]["value"] == 10
    only_t = running.get("/api/variables", params={"prefix": "t."}).json()
    assert [v["path"] for v in only_t] == ["T.IN", "T.PT", "T.Q", "T.ET"]


def test_read_one_variable_a_composite_a_status_tag_or_an_address(running):
    assert running.get("/api/variables/acc.total").json() == {
        "path": "acc.total",
        "type": "DINT",
        "value": 20,
    }
    timer = running.get("/api/variables/t").json()
    assert timer["type"] is None and timer["value"] == {"IN": True, "PT": 500000, "Q": False, "ET": 90000}
    assert running.get("/api/variables/arr").json()["value"] == [0, 10, 0]
    assert running.get("/api/variables/_PLC.RUN").json()["value"] is True
    assert running.get("/api/variables/%25QW0").json() == {"path": "%QW0", "type": "INT", "value": 500}
    missing = running.get("/api/variables/speed")
    assert missing.status_code == 404 and missing.json() == {"detail": "no variable 'speed' in MAIN"}
    assert running.get("/api/variables/arr[7]").json() == {"detail": "index 7 of 'arr' is out of range 1..3"}


def test_writes_are_type_checked_and_applied_at_the_next_scan(rt, running):
    written = running.put("/api/variables/setpoint", json={"value": 1.25})
    assert written.status_code == 202
    assert written.json() == {
        "path": "setpoint",
        "value": 1.25,
        "detail": "setpoint is written at the start of the next scan",
    }
    rt.step()
    assert rt.read("setpoint") == 1.25 and rt.read("motor") == 1250
    cases = {
        ("n", "fast"): (422, "n is a DINT: expected an integer, got 'fast'"),
        ("divisor", 70000): (422, "divisor is a INT: 70000 is out of range -32768..32767"),
        ("limit", 3): (422, "limit is a CONSTANT"),
        ("_PLC.RUN", False): (422, "_PLC.RUN is a read-only status tag"),
        ("speed", 1): (404, "no variable 'speed' in MAIN"),
    }
    for (path, value), (code, detail) in cases.items():
        response = running.put(f"/api/variables/{path}", json={"value": value})
        assert (response.status_code, response.json()) == (code, {"detail": detail})
    missing = running.put("/api/variables/n", json={})
    assert missing.status_code == 422 and missing.json() == {"detail": "value: Field required"}
    not_json = running.put("/api/variables/n", content=b"{", headers={"content-type": "application/json"})
    assert not_json.status_code == 422 and isinstance(not_json.json()["detail"], str)


def test_a_non_finite_real_travels_as_text(rt, running):
    running.put(
        "/api/variables/setpoint",
        content=b'{"value": Infinity}',
        headers={"content-type": "application/json"},
    )
    running.put("/api/variables/divisor", json={"value": 2})
    rt.step()
    assert running.get("/api/variables/setpoint").json()["value"] == "inf"
    assert {v["path"]: v["value"] for v in running.get("/api/variables").json()}["SETPOINT"] == "inf"


def test_force_and_release(rt, running):
    forced = running.put("/api/forced/n", json={"value": 5})
    assert forced.status_code == 200 and forced.json() == [{"path": "n", "value": 5}]
    rt.run_for(0.03)
    assert rt.read("n") == 5
    assert running.get("/api/forced").json() == [{"path": "n", "value": 5}]
    variables = {v["path"]: v for v in running.get("/api/variables").json()}
    assert variables["N"]["forced"] is True and variables["ACC.TOTAL"]["forced"] is False
    assert running.get("/api/status").json()["forced"] == 1
    assert running.delete("/api/forced/n").json() == []
    rt.run_for(0.02)
    assert rt.read("n") == 7
    again = running.delete("/api/forced/n")
    assert again.status_code == 404 and again.json() == {"detail": "n is not forced (forced: none)"}
    bad = running.put("/api/forced/n", json={"value": "x"})
    assert bad.status_code == 422 and bad.json() == {"detail": "n is a DINT: expected an integer, got 'x'"}
    assert running.put("/api/forced/nope", json={"value": 1}).status_code == 404


def test_the_tag_map_is_the_plclab_tags_document(rt, client, run_plclab):
    tags = client.get("/api/tags").json()
    assert tags["word_order"] == "high_first"
    motor = next(t for t in tags["tags"] if t["name"] == "MOTOR")
    assert motor == {"name": "MOTOR", "type": "INT", "access": "rw", "table": "holding_register",
                     "address": 0, "modicon": "400001", "registers": 1, "node_id": "ns=2;s=MAIN.MOTOR",
                     "metric": "MOTOR"}  # fmt: skip
    cli = run_plclab("tags", str(rt.project.path), "--format", "json")
    assert cli.returncode == 0, cli.stderr
    assert json.loads(cli.stdout) == tags


def test_the_event_stream_starts_with_a_snapshot_then_sends_state_changes_and_deploys(rt, client):
    with client.websocket_connect("/api/events") as ws:
        first = ws.receive_json()
        assert first["event"] == "status" and first["status"]["state"] == "STOP"
        client.post("/api/plc/run")
        assert ws.receive_json() == {"event": "state", "state": "RUN"}
        client.post("/api/deploy", json={"sources": {"main.st": BROKEN}})
        deploy = ws.receive_json()
        assert deploy["event"] == "deploy" and deploy["ok"] is False
        assert deploy["diagnostics"][0]["text"].startswith("main.st:20:10: error: ")
        client.put("/api/forced/n", json={"value": 3})
        assert ws.receive_json() == {"event": "force", "path": "n", "value": 3}
    assert len(rt._subscribers) == 1  # the client's subscription ended with it (the app's own remains)


def test_a_slow_client_gets_one_snapshot_in_place_of_its_backlog():
    sent: list[dict] = []

    class Socket:
        async def send_text(self, text: str) -> None:
            sent.append(json.loads(text))
            if len(sent) == 2:
                raise OSError("gone")

    async def scenario() -> None:
        stream = EventStream(asyncio.get_running_loop())
        for k in range(api.EVENT_QUEUE + 10):
            stream.offer(Forced("n", k))
        await asyncio.sleep(0)  # the loop runs the scheduled puts
        assert stream.queue.qsize() == 11
        with pytest.raises(OSError):
            await stream.pump(Socket(), lambda: {"event": "status", "status": {}}, None)

    asyncio.run(scenario())
    assert sent[0] == {"event": "status", "status": {}, "dropped": api.EVENT_QUEUE}
    assert sent[1] == {"event": "force", "path": "n", "value": api.EVENT_QUEUE}


def test_changes_validate_and_the_stream_need_the_token_reads_do_not(rt):
    with api_client(rt, authorized=False) as client:
        assert client.get("/api/status").status_code == 200
        refused = client.post("/api/plc/run")
        assert refused.status_code == 401 and refused.headers["www-authenticate"] == "Bearer"
        assert "Authorization: Bearer <token>" in refused.json()["detail"]
        body = {"sources": {"main.st": PROGRAM}}
        assert client.post("/api/validate", json=body).status_code == 401
        wrong = {"Authorization": "Bearer nope"}
        assert client.put("/api/variables/n", json={"value": 1}, headers=wrong).status_code == 401
        good = {"Authorization": f"Bearer {TOKEN}"}
        assert client.post("/api/validate", json=body, headers=good).json()["ok"] is True
        assert client.post("/api/plc/run", headers=good).json()["state"] == "RUN"
        with pytest.raises(WebSocketDisconnect) as closed, client.websocket_connect("/api/events"):
            pass
        assert closed.value.code == 1008
        with client.websocket_connect(f"/api/events?token={TOKEN}") as ws:
            assert ws.receive_json()["status"]["state"] == "RUN"
        with client.websocket_connect("/api/events", headers=good) as ws:
            assert ws.receive_json()["event"] == "status"


def test_openapi_documents_every_route_with_json_errors(client):
    spec = client.get("/openapi.json").json()
    assert set(spec["paths"]) == {
        "/api/status", "/api/stats", "/api/programs", "/api/programs/{path}", "/api/validate",
        "/api/programs/{path}/ladder", "/api/programs/{path}/sfc",
        "/api/deploy", "/api/plc/run", "/api/plc/stop", "/api/plc/restart", "/api/variables",
        "/api/variables/{path}", "/api/forced", "/api/forced/{path}", "/api/tags",
    }  # fmt: skip
    deploy = spec["paths"]["/api/deploy"]["post"]
    assert deploy["responses"]["422"]["content"]["application/json"]["schema"]["$ref"].endswith(
        "/DeployRefused"
    )
    assert spec["paths"]["/api/variables/{path}"]["put"]["security"] == [{"HTTPBearer": []}]
    assert "HTTPValidationError" not in spec["components"]["schemas"]  # every 422 is {"detail": ...}
    assert client.get("/api/nothing").json() == {"detail": "Not Found"}


def test_an_internal_error_is_one_json_sentence_not_a_traceback(rt, monkeypatch):
    def broken() -> dict:
        raise KeyError("interval_us")

    monkeypatch.setattr(rt, "stats", broken)
    with api_client(rt, raise_server_exceptions=False) as client:
        response = client.get("/api/stats")
    assert response.status_code == 500
    assert response.json() == {
        "detail": "internal error (KeyError: 'interval_us'); the runtime keeps running, see its log"
    }


def test_a_model_the_api_builds_wrong_is_its_own_error_not_a_bad_value(rt, monkeypatch):
    """A ValueError of the user's is 422; pydantic's ValidationError is one too, but the API's bug."""
    status = rt.status
    monkeypatch.setattr(rt, "status", lambda: {**status(), "generation": "first"})
    with api_client(rt, raise_server_exceptions=False) as client:
        response = client.get("/api/status")
    assert response.status_code == 500
    assert response.json()["detail"].startswith("internal error (ValidationError: 1 validation error")


def test_the_api_writes_and_forces_variables_the_tag_server_exports_read_only(rt, running):
    """[tags] writable limits Modbus clients; the engineer's API, behind its token, reaches every variable."""
    tags = {t["name"]: t["access"] for t in running.get("/api/tags").json()["tags"]}
    assert tags["DIVISOR"] == "ro" and tags["MOTOR"] == "rw"
    assert running.put("/api/variables/divisor", json={"value": 4}).status_code == 202
    rt.run_for(0.01)
    assert running.get("/api/variables/q").json()["value"] == 25
    assert running.put("/api/forced/divisor", json={"value": 5}).status_code == 200
    rt.run_for(0.01)
    assert running.get("/api/variables/q").json()["value"] == 20


def test_validate_gives_each_diagnostic_its_code_and_where_it_ends(client):
    undeclared = PROGRAM.replace("n := n + 1;", "n := n + nothere;")
    d = client.post("/api/validate", json={"sources": {"main.st": undeclared}}).json()["diagnostics"][0]
    assert (d["code"], d["line"], d["col"], d["end_line"], d["end_col"]) == ("E001", 20, 10, 20, 17)
    assert d["text"] == "main.st:20:10: error: 'nothere' is not declared"


# `q := flag;` stores a BOOL in an INT (W002): accepted with a warning, refused when strict.
LENIENT = PROGRAM.replace("q := 100 / divisor;", "q := flag;").replace("gone : INT := 7;", "flag : BOOL;")


def test_validate_and_deploy_answer_the_warnings_and_the_program_shows_them(rt, running):
    checked = running.post("/api/validate", json={"sources": {"main.st": LENIENT}}).json()
    assert checked["ok"] is True
    [d] = checked["diagnostics"]
    assert (d["severity"], d["code"], d["line"], d["col"]) == ("warning", "W002", 25, 6)
    assert d["text"].startswith("main.st:25:6: warning: assign BOOL to INT") and d["text"].endswith("[W002]")
    deployed = running.post("/api/deploy", json={"sources": {"main.st": LENIENT}}).json()
    assert deployed["ok"] is True and deployed["diagnostics"] == [d]
    assert running.get("/api/programs/main.st").json()["diagnostics"] == [d]


def test_a_strict_project_refuses_the_warnings_at_validate_and_deploy(tmp_path):
    (tmp_path / "main.st").write_text(PROGRAM, encoding="utf-8")
    (tmp_path / "project.toml").write_text(
        'name = "strict"\nprograms = ["main.st"]\n[program]\nstrict = true\n', encoding="utf-8"
    )
    rt = Runtime.from_project(load_project(tmp_path / "project.toml"), lockstep=True)
    try:
        with api_client(rt) as client:
            checked = client.post("/api/validate", json={"sources": {"main.st": LENIENT}}).json()
            assert checked["ok"] is False
            assert [(d["severity"], d["code"]) for d in checked["diagnostics"]] == [("error", "W002")]
            refused = client.post("/api/deploy", json={"sources": {"main.st": LENIENT}})
            assert refused.status_code == 422 and refused.json()["detail"].startswith(
                "deploy refused: main.st:25:6: error: assign BOOL to INT"
            )
            assert rt.generation == 0
    finally:
        rt.close()
