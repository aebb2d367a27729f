"""The API application as the tests build it: one token, the Host TestClient sends."""

from __future__ import annotations

from fastapi.testclient import TestClient

from plc_runtime.engine.runtime import Runtime
from plc_runtime.server.api import Hosts, create_app

TOKEN = "test-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def api_client(rt: Runtime, authorized: bool = True, **kwargs) -> TestClient:
    """A TestClient of `rt`'s API (Host `testserver`), sending the token unless `authorized` is False."""
    app = create_app(rt, TOKEN, Hosts.bound("testserver", 80))
    return TestClient(app, headers=AUTH if authorized else None, **kwargs)
