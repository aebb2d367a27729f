"""The SCADA page in chromium against the real bench (plant + runtime + HMI as subprocesses).

Each test logs in through the page's form and drives it as a user would; what reaches the PLC is
read back over Modbus TCP from the runtime's tag server, never from the HMI itself."""

from __future__ import annotations

import csv
import io
import os
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from pymodbus.client import ModbusTcpClient

from tests.browser.conftest import PASSWORD, Bench, shot

LIVE_S = 8.0  # the longest a test waits for the plant to do something
KINDS = {
    "REAL": ModbusTcpClient.DATATYPE.FLOAT32,
    "INT": ModbusTcpClient.DATATYPE.INT16,
    "UDINT": ModbusTcpClient.DATATYPE.UINT32,
}


def modbus(bench: Bench) -> ModbusTcpClient:
    client = ModbusTcpClient("127.0.0.1", port=bench.tag_port)
    assert client.connect(), "the runtime's tag server does not answer"
    return client


def read_tag(bench: Bench, name: str):
    tag = bench.tag_map[name]
    client = modbus(bench)
    try:
        if tag["table"] == "coil":
            return client.read_coils(tag["address"], count=1).bits[0]
        holding = tag["table"] == "holding_register"
        read = client.read_holding_registers if holding else client.read_input_registers
        words = read(tag["address"], count=tag["registers"]).registers
        return client.convert_from_registers(words, KINDS[tag["type"]])
    finally:
        client.close()


def write_real(bench: Bench, name: str, value: float) -> None:
    client = modbus(bench)
    try:
        words = client.convert_to_registers(value, client.DATATYPE.FLOAT32)
        client.write_registers(bench.tag_map[name]["address"], words)
    finally:
        client.close()


def write_int(bench: Bench, name: str, value: int) -> None:
    client = modbus(bench)
    try:
        client.write_register(bench.tag_map[name]["address"], value)
    finally:
        client.close()


def write_coil(port: int, address: int, value: bool) -> None:
    client = ModbusTcpClient("127.0.0.1", port=port)
    assert client.connect(), f"nothing answers Modbus on port {port}"
    try:
        client.write_coil(address, value)
    finally:
        client.close()


def balance(bench: Bench) -> None:
    """Test set-up, straight to the devices: the rig reset upright (coil C1) and the loop started."""
    write_coil(bench.plant_port, 1, True)
    write_coil(bench.tag_port, bench.tag_map["PENDULUM.STOP"]["address"], False)
    start = bench.tag_map["PENDULUM.START"]["address"]
    write_coil(bench.tag_port, start, False)
    time.sleep(0.1)
    write_coil(bench.tag_port, start, True)
    deadline = time.monotonic() + LIVE_S
    while read_tag(bench, "PENDULUM.RUNNING") is not True:
        assert time.monotonic() < deadline, "the loop did not start"
        time.sleep(0.1)
    write_coil(bench.tag_port, start, False)


def cell(page, tag: str, column: str) -> str:
    return page.locator(f'#screen-tags tr[data-tag="{tag}"] td.{column}').inner_text()


def test_login_refuses_a_wrong_password(bench: Bench, browser) -> None:
    context = browser.new_context(viewport={"width": 1440, "height": 900})
    try:
        page = context.new_page()
        page.goto(bench.url)
        page.fill("#login-user", "operator")
        page.fill("#login-pass", "not-the-password")
        page.click("#login-form button[type=submit]")
        page.wait_for_function("document.querySelector('#login-msg').textContent !== ''")
        assert page.inner_text("#login-msg") == "wrong user name or password"
        assert page.is_hidden("#app")
        shot(page, "login")
        # the next try from this address waits (docs/hmi.md, Log-in throttling), the right password too
        page.fill("#login-pass", PASSWORD)
        page.click("#login-form button[type=submit]")
        page.wait_for_function("document.querySelector('#login-msg').textContent.includes('wait')")
        assert "too many failed log-ins" in page.inner_text("#login-msg")
        time.sleep(1.2)  # [login] failure_delay_s = 1 after one failure
        page.click("#login-form button[type=submit]")
        page.wait_for_selector("#app:not([hidden])")  # and a success clears the count for the next tests
    finally:
        context.close()


def test_overview_tags_and_trend_show_live_values(bench: Bench, login) -> None:
    page = login("viewer")
    # a sine set-point makes the cart move (set on the PLC directly: this test is about display)
    balance(bench)
    write_real(bench, "PENDULUM.SETPOINTAMPLITUDE", 0.04)
    write_real(bench, "PENDULUM.SETPOINTPERIOD", 3.0)
    write_int(bench, "PENDULUM.SETPOINTMODE", 2)

    readout = page.locator('[data-readout="x"]')
    page.wait_for_function("document.querySelector('[data-readout=\"x\"]').textContent !== '—'")
    seen = {readout.inner_text()}
    deadline = time.monotonic() + LIVE_S
    while len(seen) < 3 and time.monotonic() < deadline:
        page.wait_for_timeout(250)
        seen.add(readout.inner_text())
    assert len(seen) >= 3, (
        f"the overview's cart position did not move: {seen}; PLC loop running: "
        f"{read_tag(bench, 'PENDULUM.RUNNING')} (False: the loop opened, see the runtime's log)"
    )
    assert "bad" not in (page.get_attribute('[data-readout="x"]', "class") or "")
    # the mimic is drawn from the HMI's [mimic] geometry (default silva2013): +-15 cm limits marked
    assert page.get_attribute("#screen-overview svg[data-rig]", "data-rig") == "silva2013"
    assert "+15 cm limit" in (page.text_content("#screen-overview svg[data-rig]") or "")
    shot(page, "overview")

    page.click("a[data-screen=tags]")
    cycles = "_TASK.CONTROL.CYCLES"
    page.wait_for_selector(f'#screen-tags tr[data-tag="{cycles}"]')
    first = cell(page, cycles, "value")
    page.wait_for_timeout(500)
    assert int(cell(page, cycles, "value")) > int(first), "the tags table's scan counter did not move"
    assert page.locator(f'#screen-tags tr[data-tag="{cycles}"] td.q-good').count() == 1
    page.fill("#tag-filter", "pendulum.setpoint")
    shot(page, "tags")

    page.click("a[data-screen=trends]")
    page.select_option("#trend-window", "10")
    page.wait_for_timeout(1500)
    with page.expect_download() as download:
        page.click("#trend-csv")
    rows = list(csv.reader(io.StringIO(download.value.path().read_text())))
    assert rows[0][:2] == ["time", "epoch_ms"]
    assert "PENDULUM.X [cm]" in rows[0] and "PENDULUM.THETA [deg]" in rows[0] and "PENDULUM.U [V]" in rows[0]
    x = [float(r[rows[0].index("PENDULUM.X [cm]")]) for r in rows[1:] if r[rows[0].index("PENDULUM.X [cm]")]]
    assert len(x) > 20, f"the trend has {len(x)} points of x in its 10 s window"
    assert max(x) - min(x) > 0.5, "x in the trend does not follow the sine set-point"
    shot(page, "trends")
    write_int(bench, "PENDULUM.SETPOINTMODE", 0)


def download_csv(page, button: str) -> list[dict[str, str]]:
    """The rows of the CSV file that clicking `button` downloads."""
    with page.expect_download() as download:
        page.click(button)
    return list(csv.DictReader(io.StringIO(download.value.path().read_text())))


def trend_csv(page) -> list[dict[str, str]]:
    return download_csv(page, "#trend-csv")


def test_trend_windows_pause_zoom_cursor_and_history(bench: Bench, login) -> None:
    balance(bench)  # a sine set-point keeps the pens moving (set on the PLC directly)
    write_real(bench, "PENDULUM.SETPOINTAMPLITUDE", 0.04)
    write_real(bench, "PENDULUM.SETPOINTPERIOD", 3.0)
    write_int(bench, "PENDULUM.SETPOINTMODE", 2)
    page = login("viewer")
    page.click("a[data-screen=trends]")
    windows = page.eval_on_selector_all(
        "#trend-window option", "options => options.map(o => Number(o.value))"
    )
    assert windows[0] == 10 and windows[-1] == 24 * 3600 and windows == sorted(windows)
    page.select_option("#trend-window", "30")
    page.wait_for_timeout(2500)

    page.click("#trend-pause")
    assert page.inner_text("#trend-state") == "PAUSED"
    paused = trend_csv(page)
    page.wait_for_timeout(1000)
    assert trend_csv(page) == paused, "a paused trend kept moving"
    page.click("#trend-pause")
    assert page.inner_text("#trend-state") == "LIVE"
    page.wait_for_timeout(1000)
    live = trend_csv(page)
    assert int(live[-1]["epoch_ms"]) > int(paused[-1]["epoch_ms"]), "the resumed trend did not move on"

    over = page.locator("#trend-chart .u-over")
    box = over.bounding_box()
    assert box is not None
    y = box["y"] + box["height"] / 2
    page.mouse.move(box["x"] + box["width"] * 0.5, y)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.8, y, steps=5)
    page.mouse.up()
    page.wait_for_function("document.querySelector('#trend-state').textContent === 'ZOOMED'")
    zoomed = trend_csv(page)
    span = int(zoomed[-1]["epoch_ms"]) - int(zoomed[0]["epoch_ms"])
    assert zoomed and span < 0.4 * 30_000, f"the zoom shows {span} ms of a 30 s window"
    page.mouse.move(box["x"] + box["width"] * 0.6, y)
    legend = page.locator("#trend-chart .u-legend .u-series").nth(1).locator(".u-value")
    assert legend.inner_text() not in ("", "--"), "no cursor read-out in the legend"
    shot(page, "trends-zoomed")
    over.dblclick()
    page.wait_for_function("document.querySelector('#trend-state').textContent === 'LIVE'")

    end = time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(time.time() - 5))
    page.fill("#trend-end", end)
    page.dispatch_event("#trend-end", "change")
    page.wait_for_function("document.querySelector('#trend-state').textContent === 'HISTORY'")
    history = trend_csv(page)
    assert history, "the historical window is empty"
    last = int(history[-1]["epoch_ms"]) / 1000
    assert last <= time.mktime(time.strptime(end, "%Y-%m-%dT%H:%M:%S")) + 1
    page.click("#trend-live")
    assert page.inner_text("#trend-state") == "LIVE"
    write_int(bench, "PENDULUM.SETPOINTMODE", 0)


def test_operator_set_point_reaches_the_plc(bench: Bench, login) -> None:
    page = login("operator")
    page.click("a[data-screen=operator]")
    page.fill("#op-base", "1.5")
    page.click("#op-base-apply")
    page.wait_for_function("document.querySelector('[data-now=\"base\"]').textContent.startsWith('1.5')")
    assert abs(read_tag(bench, "PENDULUM.SETPOINTBASE") - 0.015) < 1e-6  # cm on the page, m in the PLC
    page.fill("#op-amplitude", "1")
    page.press("#op-amplitude", "Enter")
    page.wait_for_function("document.querySelector('[data-now=\"amplitude\"]').textContent.startsWith('1.0')")
    assert abs(read_tag(bench, "PENDULUM.SETPOINTAMPLITUDE") - 0.01) < 1e-6

    page.fill("#op-base", "25")  # outside -10..10 cm: refused by the page before sending
    assert "invalid" in page.get_attribute("#op-base", "class")
    page.click("#op-base-apply")
    page.wait_for_selector("#toast:not([hidden])")
    assert "-10" in page.inner_text("#toast")
    assert abs(read_tag(bench, "PENDULUM.SETPOINTBASE") - 0.015) < 1e-6

    page.click('#op-mode button[data-mode="STEP"]')
    page.wait_for_selector('#op-mode button[data-mode="STEP"].on')
    assert read_tag(bench, "PENDULUM.SETPOINTMODE") == 1
    shot(page, "operator")

    # the same through the tag table: a value of the wrong type is refused before it is sent
    page.click("a[data-screen=tags]")
    page.fill("#tag-filter", "setpointperiod")
    row = page.locator('#screen-tags tr[data-tag="PENDULUM.SETPOINTPERIOD"]')
    row.locator("input.edit").fill("four")
    assert row.locator(".err").inner_text() == "PENDULUM.SETPOINTPERIOD: REAL takes a number"
    row.locator("button").click()
    assert row.locator(".err").inner_text() == "PENDULUM.SETPOINTPERIOD: REAL takes a number"
    row.locator("input.edit").fill("4.5")
    row.locator("button").click()
    page.wait_for_function(
        "document.querySelector('#screen-tags tr[data-tag=\"PENDULUM.SETPOINTPERIOD\"] td.value')"
        ".textContent === '4.5000'"
    )
    assert read_tag(bench, "PENDULUM.SETPOINTPERIOD") == 4.5
    shot(page, "tags-operator")
    page.click("a[data-screen=operator]")
    page.click('#op-mode button[data-mode="SINE"]')
    page.wait_for_selector('#op-mode button[data-mode="SINE"].on')
    assert read_tag(bench, "PENDULUM.SETPOINTMODE") == 2
    page.click('#op-mode button[data-mode="HOLD"]')
    page.fill("#op-base", "0")
    page.click("#op-base-apply")
    page.wait_for_function("document.querySelector('[data-now=\"base\"]').textContent.startsWith('0.0')")

    balance(bench)
    page.wait_for_selector("#op-running.on", timeout=LIVE_S * 1000)
    page.click("#op-stop")
    page.wait_for_selector("#op-running:not(.on)", timeout=LIVE_S * 1000)
    assert read_tag(bench, "PENDULUM.RUNNING") is False
    balance(bench)  # the next tests start from a balanced rod


def test_viewer_cannot_write(bench: Bench, login) -> None:
    before = read_tag(bench, "PENDULUM.SETPOINTBASE")
    page = login("viewer")
    page.click("a[data-screen=operator]")
    for control in ("#op-base-apply", "#op-start", "#op-mode button", "#rig-push-rod", "#rig-reset"):
        assert page.locator(control).first.is_disabled(), f"{control} is enabled for a viewer"
    page.click("a[data-screen=tags]")
    row = page.locator('#screen-tags tr[data-tag="PENDULUM.SETPOINTBASE"]')
    row.wait_for()
    assert row.locator("form").count() == 0, "a viewer is offered an editor"
    # the server is the authority: the same write sent from the viewer's session is refused
    status = page.evaluate(
        """async () => {
            const api = await import('/static/js/api.js');
            try { await api.put('/api/tags/PENDULUM.SETPOINTBASE', {value: 5}); return 200; }
            catch (err) { return err.status; }
        }"""
    )
    assert status == 403
    assert read_tag(bench, "PENDULUM.SETPOINTBASE") == before


def test_hard_push_drops_the_rod_and_the_operator_acknowledges(bench: Bench, login) -> None:
    balance(bench)
    page = login("operator")
    page.click("a[data-screen=operator]")
    page.click("#rig-push-hard")
    page.wait_for_selector("#banner.p1.unacked", timeout=LIVE_S * 1000)
    page.click("a[data-screen=overview]")
    page.wait_for_selector('#screen-overview tr.unacked[data-alarm="ROD_FELL"]', timeout=LIVE_S * 1000)
    page.wait_for_selector('[data-lamp="fell"].on')
    page.wait_for_selector(".cart-group.fallen")
    shot(page, "overview-rod-fallen")

    page.click("a[data-screen=alarms]")
    row = page.locator('#screen-alarms tr[data-alarm="ROD_FELL"]')
    row.wait_for()
    assert "unacked" in row.get_attribute("class")
    row.locator("button.ack").click()
    page.wait_for_selector('#screen-alarms tr.unacked[data-alarm="ROD_FELL"]', state="detached")
    alarms = page.evaluate("async () => (await import('/static/js/api.js')).get('/api/alarms/history')")
    acked = [a for a in alarms if a["name"] == "ROD_FELL" and a["event"] == "acked"]
    assert acked and acked[-1]["user"] == "operator"
    shot(page, "alarms")
    rows = download_csv(page, "#alarm-history-csv")
    assert ("ROD_FELL", "acked", "operator") in [(r["name"], r["event"], r["user"]) for r in rows]

    # the instructor stands the rod up again and the operator restarts the loop
    page.click("a[data-screen=operator]")
    page.click("#rig-reset")
    page.wait_for_function("!document.querySelector('[data-lamp=\"fell\"]').classList.contains('on')")
    page.click("#op-start")
    page.wait_for_selector("#op-running.on", timeout=LIVE_S * 1000)


def test_a_cart_against_an_end_stop_lights_its_lamp_and_raises_its_alarm(bench: Bench, login) -> None:
    page = login("operator")
    # set-up straight to the devices: the loop stopped (0 V), then the rig's cart pushed with 10 N
    # for 1 s (HR2 mN, HR3 ms, coil C3), far past the +16 cm stop
    stop = bench.tag_map["PENDULUM.STOP"]["address"]
    write_coil(bench.tag_port, stop, True)
    write_coil(bench.tag_port, stop, False)
    client = ModbusTcpClient("127.0.0.1", port=bench.plant_port)
    assert client.connect()
    try:
        client.write_registers(2, [10_000, 1_000])
        client.write_coil(3, True)
    finally:
        client.close()
    page.wait_for_selector('[data-lamp="endPos"].on', timeout=LIVE_S * 1000)
    assert "on" not in (page.get_attribute('[data-lamp="endNeg"]', "class") or "")
    page.wait_for_selector('#screen-overview tr.unacked[data-alarm="END_STOP_POS"]', timeout=LIVE_S * 1000)
    shot(page, "overview-end-stop")
    page.click("a[data-screen=alarms]")
    page.locator('#screen-alarms tr[data-alarm="END_STOP_POS"] button.ack').click()
    page.wait_for_selector('#screen-alarms tr.unacked[data-alarm="END_STOP_POS"]', state="detached")
    balance(bench)  # the rig reset (cart back at 0) and the loop started again
    page.click("a[data-screen=overview]")
    page.wait_for_selector('[data-lamp="endPos"]:not(.on)', timeout=LIVE_S * 1000)


def test_deploy_with_a_syntax_error_shows_it_and_keeps_the_old_program(bench: Bench, login) -> None:
    page = login("engineer")
    page.click("a[data-screen=engineering]")
    page.wait_for_selector('#task-stats tr[data-task="CONTROL"]')
    editor = page.locator("#program-editor")
    page.wait_for_function("document.querySelector('#program-editor').value.includes('PROGRAM SILVA2013')")
    text = editor.input_value()
    lines = text.split("\n")
    line = next(i for i, s in enumerate(lines) if s.startswith("Running := bob1;")) + 1
    lines.insert(line, "x := := 1;")
    editor.fill("\n".join(lines))
    cycles = read_tag(bench, "_TASK.CONTROL.CYCLES")
    page.click("#program-deploy")
    first = page.locator("#diagnostics li").first
    first.wait_for()
    assert first.inner_text().startswith(f"silva2013.st:{line + 1}:"), first.inner_text()
    assert "error" in first.inner_text()
    assert page.locator(".editor .gutter .err").inner_text() == str(line + 1)
    assert "unchanged" in page.inner_text("#deploy-msg")
    shot(page, "engineering-deploy-error")

    page.wait_for_timeout(300)
    assert read_tag(bench, "_TASK.CONTROL.CYCLES") > cycles, "the PLC stopped scanning"
    assert read_tag(bench, "_PLC.STATE") == 1 and page.inner_text("#eng-plc-state") == "RUN"
    running = page.evaluate(
        """async () => {
            const api = await import('/static/js/api.js');
            return [await api.get('/api/plc/status'), await api.get('/api/plc/programs/silva2013.st')];
        }"""
    )
    assert running[0]["generation"] == 0, "a program was deployed"
    assert running[1]["text"] == text, "the runtime no longer runs the original text"


def test_an_engineer_forces_a_variable_and_releases_it(bench: Bench, login) -> None:
    page = login("engineer")
    page.click("a[data-screen=engineering]")
    page.fill("#force-path", "pendulum.SetpointBase")
    page.fill("#force-value", "0.02")
    page.press("#force-value", "Enter")
    row = page.locator("#forced tr", has_text="PENDULUM.SETPOINTBASE")
    row.wait_for()
    assert "0.02" in row.inner_text()
    assert abs(read_tag(bench, "PENDULUM.SETPOINTBASE") - 0.02) < 1e-6
    write_real(bench, "PENDULUM.SETPOINTBASE", 0.0)  # a Modbus write does not beat a force
    page.wait_for_timeout(300)
    assert abs(read_tag(bench, "PENDULUM.SETPOINTBASE") - 0.02) < 1e-6
    shot(page, "engineering-forced")
    row.locator("button", has_text="Release").click()
    page.wait_for_function("document.querySelector('#forced').textContent.includes('No variable is forced')")
    write_real(bench, "PENDULUM.SETPOINTBASE", 0.0)
    deadline = time.monotonic() + LIVE_S
    while read_tag(bench, "PENDULUM.SETPOINTBASE") != 0.0:
        assert time.monotonic() < deadline, "the released variable does not take writes again"
        time.sleep(0.05)


def comm_lost_row(page, screen: str, state: str):
    selector = f'#screen-{screen} tr[data-alarm="PLC_COMM_LOST"][data-state="{state}"]'
    page.wait_for_selector(selector, timeout=LIVE_S * 1000)
    return page.locator(selector)


def test_a_frozen_plc_shows_as_communication_lost(bench: Bench, login) -> None:
    """Frozen twice (SIGSTOP): the second freeze finds PLC_COMM_LOST cleared but unacknowledged and
    raises it again (ISA-18.2), so the operator sees the alarm each time the PLC stops answering; the
    PLC comes back in FAULT (no scan for longer than its watchdog) and an engineer restarts it."""
    page = login("viewer")
    page.wait_for_selector("#st-comm:not(.lost)")
    since = page.evaluate("Date.now()")
    for freeze in (1, 2):
        os.kill(bench.runtime_pid, signal.SIGSTOP)  # the PLC stops answering (last test: the loop opens)
        try:
            page.click("a[data-screen=overview]")
            page.wait_for_selector("#st-comm.lost", timeout=LIVE_S * 1000)
            row = comm_lost_row(page, "overview", "active_unack")
            assert "unacked" in row.get_attribute("class") and "p1" in row.get_attribute("class")
            page.wait_for_selector("#banner.lost.p1.unacked")  # a high-priority alarm waits for an ack
            assert "to acknowledge" in page.inner_text("#banner")
            if freeze == 2:
                page.wait_for_selector('[data-readout="setpoint"].bad')  # a PLC tag; RIG.* still answer
                assert page.inner_text("#st-plc b") == "UNKNOWN"
                assert page.inner_text("#ov-plc-state") == "UNKNOWN"
                shot(page, "overview-comm-lost")
                page.click("a[data-screen=tags]")
                row = page.locator('#screen-tags tr[data-tag="PENDULUM.X"]')
                assert "bad" in row.get_attribute("class")
                assert row.locator("td.q-comm_lost").inner_text() == "comm lost"
        finally:
            os.kill(bench.runtime_pid, signal.SIGCONT)
        if freeze == 1:
            page.wait_for_selector("#st-comm:not(.lost)", timeout=LIVE_S * 1000)
            comm_lost_row(page, "overview", "cleared_unack")  # back, but still waiting for an ack
    page.wait_for_selector('#screen-tags tr[data-tag="PENDULUM.X"] td.q-good', timeout=LIVE_S * 1000)
    page.click("a[data-screen=alarms]")
    row = comm_lost_row(page, "alarms", "cleared_unack")
    assert "unacked" in row.get_attribute("class")
    assert "cleared, unacknowledged" in row.inner_text()
    assert row.locator("button.ack").is_disabled()  # a viewer cannot acknowledge it
    events = page.evaluate(
        f"async () => (await import('/static/js/api.js')).get('/api/alarms/history?from={since}')"
    )
    assert [e["event"] for e in events if e["name"] == "PLC_COMM_LOST"] == [
        "raised",
        "cleared",
        "raised",
        "cleared",
    ]
    shot(page, "alarms-comm-lost-cleared")

    # a PLC whose scan was stopped for longer than its watchdog comes back in FAULT (its devices held
    # their safe outputs meanwhile); the engineer reads why and restarts it
    page = login("engineer")
    page.click("a[data-screen=engineering]")
    page.wait_for_function("document.querySelector('#eng-plc-state').textContent.includes('FAULT')")
    assert "the scan thread was stalled" in page.inner_text("#eng-fault")
    page.click("#plc-restart")
    page.wait_for_function(
        "document.querySelector('#eng-plc-state').textContent.includes('RUN')", timeout=LIVE_S * 1000
    )


def hmi_process(bench: Bench) -> tuple[int, list[str], str]:
    """pid, argv and cwd of the bench's `plclab hmi` (a child of this process serving bench.url)."""
    port = bench.url.rsplit(":", 1)[1]
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            argv = Path(f"/proc/{entry}/cmdline").read_text().split("\0")[:-1]
            cwd = os.readlink(f"/proc/{entry}/cwd")
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == os.getpid() and "hmi" in argv and "--port" in argv and port in argv:
            return int(entry), argv, cwd
    raise AssertionError(f"no plclab hmi process serving {bench.url}")


def listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


@pytest.fixture(scope="module")
def replaced_hmi() -> Iterator[list[subprocess.Popen]]:
    """The HMI processes a test started in place of the bench's; they end with the module."""
    procs: list[subprocess.Popen] = []
    yield procs
    for proc in procs:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_the_page_recovers_from_a_restart_of_the_hmi(bench: Bench, login, replaced_hmi, tmp_path) -> None:
    """The HMI restarts on the same port and data directory: the page says the link is lost, then
    reconnects by itself in the same session (sessions are kept in the HMI's SQLite file), and values
    move again without a new log-in."""
    page = login("viewer")
    page.click("a[data-screen=tags]")
    cycles = "_TASK.CONTROL.CYCLES"
    page.wait_for_selector(f'#screen-tags tr[data-tag="{cycles}"] td.q-good')
    pid, argv, cwd = hmi_process(bench)
    port = int(bench.url.rsplit(":", 1)[1])
    os.kill(pid, signal.SIGTERM)
    page.wait_for_selector("#st-link.lost", timeout=LIVE_S * 1000)
    assert page.inner_text("#st-link b") == "lost"
    assert "HMI server link lost" in page.inner_text("#banner")
    page.wait_for_selector(f'#screen-tags tr[data-tag="{cycles}"] td.q-comm_lost')  # no old value as live
    shot(page, "link-lost")

    deadline = time.monotonic() + 15
    while listening(port):
        assert time.monotonic() < deadline, "the HMI did not stop on SIGTERM"
        time.sleep(0.1)
    with open(tmp_path / "hmi-restarted.log", "w") as out:
        replaced_hmi.append(subprocess.Popen(argv, cwd=cwd, stdout=out, stderr=subprocess.STDOUT))
    page.wait_for_function(
        "document.querySelector('#st-link b').textContent === 'connected'", timeout=4 * LIVE_S * 1000
    )
    assert page.is_hidden("#login") and page.is_visible("#app")
    page.wait_for_selector(f'#screen-tags tr[data-tag="{cycles}"] td.q-good', timeout=LIVE_S * 1000)
    first = int(cell(page, cycles, "value"))
    page.wait_for_function(
        f"Number(document.querySelector('#screen-tags tr[data-tag=\"{cycles}\"] td.value').textContent)"
        f" > {first}",
        timeout=LIVE_S * 1000,
    )
    shot(page, "reconnected")
