"""Sessions, CSRF and roles: every refusal the contract promises, over the real app."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from hmi_web.app import create_app
from hmi_web.config import parse_config
from tests.hmi.conftest import PASSWORDS, login, make_hmi


def test_no_session_is_refused_everywhere(hmi_client):
    c = hmi_client
    assert c.get("/auth/me").status_code == 401
    assert c.get("/api/tags").status_code == 401
    response = c.put("/api/tags/SETPOINTBASE", json={"value": 1.0})
    assert response.status_code == 401
    assert response.json() == {"detail": "not logged in (no valid session): log in first"}
    assert c.post("/api/alarms/1/ack").status_code == 401
    assert c.post("/api/plc/stop").status_code == 401


def test_bad_password_and_unknown_user_get_the_same_answer(hmi_client):
    c = hmi_client
    wrong = c.post("/auth/login", json={"username": "olga", "password": "nope-nope"})
    elsewhere = TestClient(c.app, client=("192.0.2.7", 50000))  # not in this address's wait
    unknown = elsewhere.post("/auth/login", json={"username": "nobody", "password": PASSWORDS["olga"]})
    assert wrong.status_code == unknown.status_code == 401
    assert wrong.json() == unknown.json() == {"detail": "wrong user name or password"}
    assert "set-cookie" not in wrong.headers
    actions = [(e["user"], e["action"]) for e in c.hmi.audit.query(0, 2**62)]
    assert ("olga", "login_failed") in actions and ("nobody", "login_failed") in actions


def test_session_cookie_is_httponly_and_samesite_strict(hmi_client):
    response = hmi_client.post("/auth/login", json={"username": "ada", "password": PASSWORDS["ada"]})
    cookie = response.headers["set-cookie"].lower()
    assert "httponly" in cookie and "samesite=strict" in cookie and "path=/" in cookie
    assert "secure" not in cookie.split("; ")  # a plain http:// bench: the browser would drop it
    assert response.json()["user"] == "ada" and response.json()["role"] == "viewer"
    me = hmi_client.get("/auth/me").json()
    assert me["csrf"] == response.json()["csrf"]


def test_the_cookie_is_secure_when_the_configuration_says_so(tmp_path, plc):
    (tmp_path / "tls").mkdir()
    config = parse_config({"session": {"secure_cookie": True}}, "hmi.toml")
    client = TestClient(create_app(make_hmi(tmp_path / "tls", plc, config=config)))
    response = client.post("/auth/login", json={"username": "ada", "password": PASSWORDS["ada"]})
    assert response.status_code == 200
    assert "secure" in response.headers["set-cookie"].lower().split("; ")


def test_missing_or_wrong_csrf_token_is_refused(hmi_client):
    c = hmi_client
    login(c, "olga")
    for headers in ({}, {"X-CSRF-Token": "forged"}):
        response = c.put("/api/tags/SETPOINTBASE", json={"value": 1.0}, headers=headers)
        assert response.status_code == 403
        assert "X-CSRF-Token" in response.json()["detail"]
    assert c.post("/auth/logout").status_code == 403


def test_viewer_cannot_write_nor_acknowledge(hmi_client):
    c = hmi_client
    headers = login(c, "ada")
    tags = {t["name"]: t for t in c.get("/api/tags").json()}
    assert tags["SETPOINTBASE"]["writable"] is False
    response = c.put("/api/tags/SETPOINTBASE", json={"value": 1.0}, headers=headers)
    assert response.status_code == 403
    assert "operator" in response.json()["detail"]
    assert c.post("/api/rig/reset", headers=headers).status_code == 403
    assert c.post("/api/plc/stop", headers=headers).status_code == 403


def test_operator_cannot_do_engineering_and_engineer_cannot_manage_users(hmi_client):
    c = hmi_client
    headers = login(c, "olga")
    assert c.post("/api/plc/stop", headers=headers).status_code == 403
    assert c.post("/api/plc/deploy", json={"sources": {}}, headers=headers).status_code == 403
    assert c.put("/api/tags/LEVEL", json={"value": 1.0}, headers=headers).status_code == 403  # engineer tag
    assert c.get("/api/audit").status_code == 403
    headers = login(c, "erik")
    assert c.get("/api/users").status_code == 403
    assert c.get("/api/audit").status_code == 200


def test_logout_ends_the_session(hmi_client):
    c = hmi_client
    headers = login(c, "olga")
    assert c.post("/auth/logout", headers=headers).status_code == 200
    assert c.get("/auth/me").status_code == 401


def test_websocket_needs_a_session(hmi_client):
    with pytest.raises(WebSocketDisconnect) as refused, hmi_client.websocket_connect("/ws") as ws:
        ws.receive_json()
    assert refused.value.code == 4401


def test_admin_manages_users_but_not_the_last_admin(hmi_client):
    c = hmi_client
    headers = login(c, "root")
    created = c.post(
        "/api/users",
        json={"username": "nina", "password": "long-enough", "role": "operator"},
        headers=headers,
    )
    assert created.json() == {"user": "nina", "role": "operator"}
    short = c.post(
        "/api/users", json={"username": "x", "password": "short", "role": "viewer"}, headers=headers
    )
    assert short.status_code == 422 and "password" in short.json()["detail"]
    assert {"user": "nina", "role": "operator"} in c.get("/api/users").json()
    assert c.delete("/api/users/root", headers=headers).status_code == 409
    assert c.delete("/api/users/nina", headers=headers).status_code == 200
    assert c.post("/auth/login", json={"username": "nina", "password": "long-enough"}).status_code == 401
