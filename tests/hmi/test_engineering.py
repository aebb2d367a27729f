"""The engineering proxies (role-checked, audited) and the instructor actions on a real rig."""

from __future__ import annotations

import hashlib
import math

from fastapi.testclient import TestClient

from hmi_web.app import create_app
from hmi_web.config import load_config
from tests.hmi.conftest import PROGRAM, login, make_hmi, wait_for


def test_status_and_programs_for_everyone_deploy_for_engineers(hmi_client, plc):
    c = hmi_client
    login(c, "ada")
    assert c.get("/api/plc/status").json()["state"] == "RUN"
    assert "MAIN" in c.get("/api/plc/stats").json()
    assert c.get("/api/plc/programs/main.st").json()["text"] == PROGRAM

    headers = login(c, "erik")
    broken = PROGRAM.replace("N := N + 1;", "N := N + ;")
    refused = c.post("/api/plc/deploy", json={"sources": {"main.st": broken}}, headers=headers)
    assert refused.status_code == 422
    diagnostic = refused.json()["diagnostics"][0]
    assert diagnostic["text"].startswith(f"main.st:{diagnostic['line']}:{diagnostic['col']}: error:")
    assert plc.runtime.state.value == "RUN"  # the old program keeps running

    changed = PROGRAM.replace("N := N + 1;", "N := N + 2;")
    deployed = c.post("/api/plc/deploy", json={"sources": {"main.st": changed}}, headers=headers)
    assert deployed.status_code == 200 and deployed.json()["ok"] is True
    entries = [e for e in c.hmi.audit.query(0, 2**62) if e["action"].startswith("deploy")]
    assert [e["action"] for e in entries] == ["deploy", "deploy_refused"]
    before, after = (hashlib.sha256(t.encode()).hexdigest() for t in (PROGRAM, changed))
    assert entries[0]["old"] == {"main.st": before}
    assert entries[0]["new"] == {
        "main.st": {"sha256": after, "added": 1, "removed": 1, "diff": ["-N := N + 1;", "+N := N + 2;"]}
    }
    assert c.get(f"/api/audit/texts/{before}").json() == {"sha256": before, "text": PROGRAM}
    missing = c.get(f"/api/audit/texts/{'0' * 64}")
    assert missing.status_code == 404 and "no program text" in missing.json()["detail"]
    login(c, "olga")
    assert c.get(f"/api/audit/texts/{before}").status_code == 403


def test_plc_stop_run_and_forcing_are_audited(hmi_client, plc):
    c = hmi_client
    headers = login(c, "erik")
    assert c.post("/api/plc/stop", headers=headers).json()["state"] == "STOP"
    wait_for(lambda: c.hmi.plc["state"] == "STOP")
    assert c.post("/api/plc/run", headers=headers).json()["state"] == "RUN"
    forced = c.put("/api/plc/forced/LEVEL", json={"value": 4.0}, headers=headers)
    assert forced.status_code == 200, forced.text
    assert c.get("/api/plc/forced").json() == [{"path": "LEVEL", "value": 4.0}]
    assert c.delete("/api/plc/forced/LEVEL", headers=headers).status_code == 200
    unknown = c.put("/api/plc/forced/NOSUCH", json={"value": 1}, headers=headers)
    assert unknown.status_code == 404 and "NOSUCH" in unknown.json()["detail"]
    actions = [(e["action"], e["old"], e["new"]) for e in c.hmi.audit.query(0, 2**62)][::-1]
    assert [a for a in actions if a[0] != "login"] == [
        ("plc_stop", "RUN", "STOP"),
        ("plc_run", "STOP", "RUN"),
        ("force", None, 4.0),
        ("unforce", 4.0, None),
    ]


def test_a_dead_api_is_one_sentence(tmp_path, plc):
    (tmp_path / "tags.csv").write_text("name,type,access,table,address\nN,DINT,rw,holding_register,8192\n")
    hmi = make_hmi(tmp_path, plc, api="http://127.0.0.1:9", tags_file=tmp_path / "tags.csv")
    with TestClient(create_app(hmi)) as c:
        login(c, "ada")
        response = c.get("/api/plc/status")
        assert response.status_code == 502
        detail = "the engineering API at http://127.0.0.1:9 does not answer (ConnectError)"
        assert response.json() == {"detail": detail}
        wait_for(lambda: hmi.db.get("N").value is not None)  # the tag list came from the file


def test_instructor_push_and_reset_reach_the_rig(tmp_path, plc, rig):
    hmi = make_hmi(tmp_path, plc, rig)
    with TestClient(create_app(hmi)) as c:
        headers = login(c, "olga")
        wait_for(lambda: hmi.db.get("RIG.THETA").value is not None)
        before = rig.device.plant.theta_dot
        pushed = c.post("/api/rig/push", json={"what": "rod", "size": 1.5}, headers=headers)
        assert pushed.json() == {"what": "rod", "size": 1.5}
        assert rig.device.io.read_holding_registers(1, 1) == [1500]
        wait_for(lambda: abs(rig.device.plant.theta_dot - before) > 1.0)
        wait_for(lambda: any(a["name"] == "ROD_FELL" for a in c.get("/api/alarms").json()))
        assert c.post("/api/rig/reset", headers=headers).status_code == 200
        wait_for(lambda: abs(rig.device.plant.theta) < math.radians(5))
        cart = c.post("/api/rig/push", json={"what": "cart", "size": 2.0, "duration": 0.2}, headers=headers)
        assert cart.status_code == 200
        assert rig.device.io.read_holding_registers(2, 2) == [2000, 200]
        bad = c.post("/api/rig/push", json={"what": "cart", "size": 99}, headers=headers)
        assert bad.status_code == 422 and "size" in bad.json()["detail"]
        assert c.post("/api/rig/push", json={"what": "tower"}, headers=headers).status_code == 422
        assert [e["action"] for e in hmi.audit.query(0, 2**62)].count("rig_push") == 2


def test_the_program_proxy_forwards_only_files_of_the_project(hmi_client):
    c = hmi_client
    login(c, "ada")
    for path in ("..%2Fvariables", "..%2F..%2Fopenapi.json", "%2E%2E%2Fvariables", "a%2F..%2F..%2Fstatus"):
        views = (f"/api/plc/programs/{path}/ladder", f"/api/plc/programs/{path}/sfc")
        for route in (f"/api/plc/programs/{path}", *views):
            response = c.get(route)
            assert response.status_code == 400, (route, response.text)
            assert response.json()["detail"].endswith("leaves the project's program files")
    for path in ("nope.st", "main.st%3Fx", "main.st%23", "variables"):
        response = c.get(f"/api/plc/programs/{path}")
        assert response.status_code == 404, (path, response.text)
        assert response.json()["detail"].endswith("in the project (files: main.st)")
    assert c.get("/api/plc/programs/x%2F..%2F.%2Fmain.st").json()["text"] == PROGRAM
    headers = login(c, "erik")
    dots = c.put("/api/plc/forced/%2E%2E", json={"value": 1}, headers=headers)
    assert dots.status_code == 400 and dots.json() == {"detail": "'..' is not a variable path"}


def test_the_token_comes_from_the_token_file_read_at_each_request(tmp_path, plc, monkeypatch):
    """`plclab hmi --api-token-file`: no PLCLAB_API_TOKEN, the runtime's token in a file."""
    monkeypatch.delenv("PLCLAB_API_TOKEN")
    token_file = tmp_path / "api.token"
    hmi = make_hmi(tmp_path, plc, api_token_file=token_file)
    with TestClient(create_app(hmi)) as c:
        headers = login(c, "erik")
        missing = c.post("/api/plc/stop", headers=headers)
        assert missing.status_code == 502
        assert missing.json()["detail"] == (
            f"the API token file {token_file} cannot be read (No such file or directory)"
        )
        token_file.write_text("wrong-token\n")
        assert c.post("/api/plc/stop", headers=headers).status_code == 401  # the runtime's refusal, passed on
        token_file.write_text("bench-token\n")  # the runtime made it after the HMI started
        assert c.post("/api/plc/stop", headers=headers).json()["state"] == "STOP"
        assert plc.runtime.state.value == "STOP"


def test_an_ecp_rig_is_polled_by_its_own_tags_and_has_no_pushes(tmp_path, plc, ecp_rig):
    hmi = make_hmi(tmp_path, plc, ecp_rig, config=load_config(rig="ecp210"))
    with TestClient(create_app(hmi)) as c:
        headers = login(c, "olga")
        ecp_rig.device.io.write_value("disturbance_offset", 10_000)  # 10 N on cart #1
        ecp_rig.device.io.write_value("disturbance_on", True)
        wait_for(lambda: (hmi.db.get("RIG.Q1").value or 0.0) > 0.001)  # cart #1 pushed 1 mm and more
        assert hmi.db.get("RIG.AT_STOP").value is not None and hmi.db.get("RIG.THETA") is None
        assert c.get("/api/mimic").json()["kind"] == "carts"
        refused = c.post("/api/rig/push", json={"what": "rod", "size": 1.0}, headers=headers)
        assert refused.status_code == 422 and "no pushes" in refused.json()["detail"]
        assert ecp_rig.device.io.read_coils(2, 1) == [True]  # coil 2 is the disturbance's, untouched
