"""Tag writes reach the PLC (read back over Modbus), changes reach the WebSocket, a lost link recovers."""

from __future__ import annotations

import asyncio
import time

from pymodbus.client import AsyncModbusTcpClient

from tests.hmi.conftest import login, wait_for


def read_plc_real(plc, name: str) -> float:
    tag = next(t for t in plc.tags.tags if t.name == name)

    async def read() -> float:
        client = AsyncModbusTcpClient(*plc.tags.address[:1], port=plc.tags.address[1], timeout=2, retries=0)
        assert await client.connect()
        try:
            words = (await client.read_holding_registers(tag.address, count=2)).registers
            return client.convert_from_registers(words, client.DATATYPE.FLOAT32)
        finally:
            client.close()

    return asyncio.run(read())


def test_operator_set_point_write_reaches_the_plc(hmi_client, plc):
    c = hmi_client
    headers = login(c, "olga")
    response = c.put("/api/tags/setpointbase", json={"value": 3.5}, headers=headers)
    assert response.status_code == 200, response.text
    assert response.json() == {"name": "SETPOINTBASE", "old": 0.0, "new": 3.5}
    assert abs(read_plc_real(plc, "SETPOINTBASE") - 0.035) < 1e-7  # cm on the HMI, m in the PLC
    wait_for(lambda: abs(plc.runtime.read("SETPOINTBASE") - 0.035) < 1e-7)
    wait_for(lambda: c.hmi.db.get("SETPOINTBASE").value == 3.5)
    entry = c.hmi.audit.query(0, 2**62)[0]
    assert (entry["user"], entry["action"], entry["target"], entry["old"], entry["new"]) == (
        "olga",
        "write",
        "SETPOINTBASE",
        0.0,
        3.5,
    )


def test_a_command_tag_is_a_pulse(hmi_client, plc):
    c = hmi_client
    assert c.put("/api/tags/START", json={"value": True}, headers=login(c, "olga")).status_code == 200
    wait_for(lambda: plc.runtime.read("START") is True)
    wait_for(lambda: plc.runtime.read("START") is False)  # pulse_ms later


def test_a_number_with_pulse_ms_is_a_pulse_back_to_zero(hmi_client, plc):
    """A disturbance pulse (the IP02 benches' AngleDisturbance, VoltageDisturbance): the value for
    pulse_ms, then 0."""
    c = hmi_client
    assert c.put("/api/tags/KICK", json={"value": 2.5}, headers=login(c, "olga")).status_code == 200
    wait_for(lambda: plc.runtime.read("KICK") == 2.5)
    wait_for(lambda: plc.runtime.read("KICK") == 0.0)


def test_writes_are_type_and_range_checked(hmi_client):
    c = hmi_client
    headers = login(c, "erik")
    cases = {
        ("SETPOINTBASE", "fast"): (422, "SETPOINTBASE is a REAL in cm: expected a number in -10..10"),
        ("SETPOINTBASE", 11.0): (422, "SETPOINTBASE is a REAL in cm: expected a number in -10..10"),
        ("START", 2): (422, "START is a BOOL: expected true or false"),
        ("N", 1.5): (422, "N is a DINT: expected a whole number"),
        ("MODE", "SPIN"): (422, "MODE takes one of HOLD, STEP, SINE"),
        ("MAXIMUM", 1.0): (409, "MAXIMUM is read-only"),
        ("LIMIT", 1.0): (409, "LIMIT is read-only"),  # the PLC exports it read-only
        ("NOSUCH", 1): (404, "no tag 'NOSUCH'"),
    }
    for (name, value), (status, detail) in cases.items():
        response = c.put(f"/api/tags/{name}", json={"value": value}, headers=headers)
        assert (response.status_code, response.json()["detail"]) == (status, detail), name
    missing = c.put("/api/tags/N", json={}, headers=headers)
    assert missing.status_code == 422 and missing.json()["detail"] == "value: Field required"
    assert c.put("/api/tags/MODE", json={"value": "step"}, headers=headers).json()["new"] == 1
    wait_for(lambda: c.hmi.db.get("MODE").value == 1)


def test_tag_list_says_what_this_role_may_write(hmi_client):
    c = hmi_client
    login(c, "olga")
    tags = {t["name"]: t for t in c.get("/api/tags").json()}
    assert tags["SETPOINTBASE"] | {"writable": True} == tags["SETPOINTBASE"]
    assert (tags["SETPOINTBASE"]["unit"], tags["SETPOINTBASE"]["scale"], tags["SETPOINTBASE"]["trend"]) == (
        "cm",
        100.0,
        True,
    )
    assert tags["LEVEL"]["writable"] is False  # engineer's
    assert tags["MAXIMUM"]["access"] == "ro" and tags["MAXIMUM"]["writable"] is False
    assert tags["MODE"]["enum"] == ["HOLD", "STEP", "SINE"]
    assert "_PLC.STATE" in tags
    setpoint = {k: tags["SETPOINTBASE"][k] for k in ("modbus", "node_id", "metric")}
    assert setpoint == {"modbus": "408193", "node_id": "ns=2;s=MAIN.SETPOINTBASE", "metric": "SETPOINTBASE"}


def test_websocket_sends_a_snapshot_then_only_changes(hmi_client):
    c = hmi_client
    headers = login(c, "olga")
    with c.websocket_connect("/ws") as ws:
        snapshot = ws.receive_json()
        assert snapshot["type"] == "snapshot"
        assert snapshot["tags"]["SETPOINTBASE"]["q"] == "good"
        assert snapshot["plc"]["state"] == "RUN"
        assert isinstance(snapshot["alarms"], list)
        c.put("/api/tags/SETPOINTBASE", json={"value": -2.0}, headers=headers)
        seen: dict = {}
        deadline = time.monotonic() + 5
        while "SETPOINTBASE" not in seen and time.monotonic() < deadline:
            message = ws.receive_json()
            if message["type"] == "tags":
                assert "MAXIMUM" not in message["tags"]  # a constant never changes
                seen |= states(message)
        assert seen["SETPOINTBASE"]["v"] == -2.0 and seen["SETPOINTBASE"]["q"] == "good"
        assert seen["SETPOINTBASE"]["t"] > snapshot["tags"]["SETPOINTBASE"]["t"]


def test_comm_loss_shows_as_comm_lost_then_recovers(hmi_client, plc):
    c = hmi_client
    login(c, "ada")
    host, port = plc.tags.address
    with c.websocket_connect("/ws") as ws:
        assert ws.receive_json()["tags"]["N"]["q"] == "good"
        plc.tags.stop()
        quality = until_quality(ws, "N", "comm_lost")
        assert quality["v"] is not None  # the last value is kept, flagged
        assert any(a["name"] == "PLC_COMM_LOST" for a in c.get("/api/alarms").json())
        plc.tags.start(host, port)
        until_quality(ws, "N", "good")
    alarm = next(a for a in c.get("/api/alarms").json() if a["name"] == "PLC_COMM_LOST")
    assert alarm["state"] == "cleared_unack"


def until_quality(ws, name: str, quality: str, timeout: float = 10.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        message = ws.receive_json()
        state = states(message).get(name) if message["type"] == "tags" else None
        if state is not None and state["q"] == quality:
            return state
    raise AssertionError(f"{name} never became {quality}")


def states(message: dict) -> dict[str, dict]:
    """A tags message's {name: {v, q, t}}: a tag sent as {v} alone has the message's q and t."""
    return {name: {"q": message["q"], "t": message["t"], **s} for name, s in message["tags"].items()}
