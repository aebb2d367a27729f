"""The engineering API's retry: exponential backoff reset by a success, one log line per transition."""

from __future__ import annotations

import logging
import time

import pytest
from fastapi.testclient import TestClient

from hmi_web.app import create_app
from hmi_web.retry import Backoff, LinkLog
from tests.hmi.conftest import free_port, make_hmi


def test_backoff_doubles_from_half_a_second_to_ten_and_starts_again_after_a_success() -> None:
    backoff = Backoff()
    assert [backoff.delay() for _ in range(8)] == [0.5, 1.0, 2.0, 4.0, 8.0, 10.0, 10.0, 10.0]
    backoff.reset()
    assert [backoff.delay() for _ in range(3)] == [0.5, 1.0, 2.0]


def test_a_lost_and_a_restored_link_are_logged_once_each(caplog: pytest.LogCaptureFixture) -> None:
    api = "the engineering API at http://plc:8000"
    link = LinkLog(logging.getLogger("test.retry"), f"{api} answers again")
    caplog.set_level(logging.INFO, "test.retry")
    link.succeeded()  # answering from the start: nothing was lost, nothing to say
    assert caplog.messages == []
    for _ in range(5):
        link.failed(f"{api} does not answer (ConnectError)")
    for _ in range(3):
        link.succeeded()
    link.failed(f"{api} does not answer (ReadTimeout)")
    link.failed(f"{api} does not answer (ReadTimeout)")
    assert caplog.messages == [
        f"{api} does not answer (ConnectError); retrying with exponential backoff",
        f"{api} answers again",
        f"{api} does not answer (ReadTimeout); retrying with exponential backoff",
    ]


def test_a_link_down_from_the_start_is_logged_once(caplog: pytest.LogCaptureFixture) -> None:
    link = LinkLog(logging.getLogger("test.retry"), "the PLC's tag map is loaded")
    caplog.set_level(logging.INFO, "test.retry")
    for _ in range(4):
        link.failed("no tag list")
    link.succeeded()
    assert caplog.messages == [
        "no tag list; retrying with exponential backoff",
        "the PLC's tag map is loaded",
    ]


def test_a_dead_api_is_one_line_in_the_hmi_log(tmp_path, plc, caplog: pytest.LogCaptureFixture) -> None:
    """Tag-map and status loops both retry the dead API; the log says it once (it said it every 2 s)."""
    hmi = make_hmi(tmp_path, plc, api=f"http://127.0.0.1:{free_port()}")
    caplog.set_level(logging.WARNING, "hmi_web")
    with TestClient(create_app(hmi)):
        time.sleep(2.5)  # long enough for several tries of each loop
    assert len([m for m in caplog.messages if "does not answer" in m]) == 1
