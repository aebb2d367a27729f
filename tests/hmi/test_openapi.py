"""The HMI's /openapi.json documents every HTTP route with its answer's model, and every refusal as
{"detail": ...} (never FastAPI's default validation body)."""

from __future__ import annotations


def test_openapi_documents_the_answers_and_the_refusals(hmi_client) -> None:
    c = hmi_client
    c.cookies.clear()
    spec = c.get("/openapi.json").json()  # no session needed: no plant data in it
    assert set(spec["paths"]) == {
        "/auth/login", "/auth/logout", "/auth/me", "/api/tags", "/api/tags/{name}", "/api/mimic",
        "/api/history", "/api/alarms", "/api/alarms/{alarm_id}/ack", "/api/alarms/history",
        "/api/alarms/history.csv", "/api/rig/push", "/api/rig/reset", "/api/rig/panel", "/api/plc/status",
        "/api/plc/stats",
        "/api/plc/programs", "/api/plc/programs/{path}/ladder", "/api/plc/programs/{path}/sfc",
        "/api/plc/programs/{path}",
        "/api/plc/validate", "/api/plc/deploy", "/api/plc/run", "/api/plc/stop", "/api/plc/restart",
        "/api/plc/forced", "/api/plc/forced/{path}", "/api/audit", "/api/audit/texts/{sha256}",
        "/api/users", "/api/users/{name}",
    }  # fmt: skip

    def answer(path: str, method: str, status: str = "200") -> str:
        schema = spec["paths"][path][method]["responses"][status]["content"]["application/json"]["schema"]
        return schema.get("$ref") or schema["items"]["$ref"]

    assert answer("/api/tags", "get").endswith("/HmiTagOut")
    assert answer("/api/tags/{name}", "put").endswith("/HmiWriteOut")
    assert answer("/api/tags/{name}", "put", "409").endswith("/HmiProblem")
    assert answer("/auth/login", "post", "429").endswith("/HmiProblem")
    assert answer("/api/alarms/{alarm_id}/ack", "post").endswith("/AlarmOut")
    assert answer("/api/users/{name}", "delete", "409").endswith("/HmiProblem")
    assert answer("/api/plc/deploy", "post", "502").endswith("/HmiProblem")
    tag = spec["components"]["schemas"]["HmiTagOut"]["properties"]
    assert {"name", "writable", "scale", "enum", "device"} <= set(tag)
    assert "HTTPValidationError" not in spec["components"]["schemas"]  # every 422 is {"detail": ...}
