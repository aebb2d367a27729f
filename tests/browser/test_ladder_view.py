"""The engineering screen's live ladder view in chromium, on the bench running the ladder controller
(ladder_programs/silva2013_ladder.toml): the rungs drawn with their power flow, following an input
written over Modbus TCP to the runtime's tag server, and no refresh while the screen is hidden."""

from __future__ import annotations

from pymodbus.client import ModbusTcpClient

from tests.browser.conftest import REPO, Bench, shot

BENCH_PROJECT = REPO / "ladder_programs" / "silva2013_ladder.toml"
LIVE_MS = 8000
STOP_CONTACT = '#ladder-view g[data-key="10.0.0.0"]'  # rung 10: [XIC(Stop) ,XIC(Paused) ] OTU(bob1);
STOP_COIL = '#ladder-view g[data-key="10.1"]'


def is_ladder(url: str) -> bool:
    return "/api/plc/programs/silva2013.ld/ladder" in url


def write_coil(bench: Bench, tag: str, value: bool) -> None:
    client = ModbusTcpClient("127.0.0.1", port=bench.tag_port)
    assert client.connect(), "the runtime's tag server does not answer"
    try:
        client.write_coil(bench.tag_map[tag]["address"], value)
    finally:
        client.close()


def energised(page, selector: str) -> bool:
    return "energised" in (page.get_attribute(selector, "class") or "").split()


def wait_energised(page, selector: str, on: bool) -> None:
    page.wait_for_function(
        "([sel, on]) => { const el = document.querySelector(sel);"
        " return !!el && el.classList.contains('energised') === on; }",
        arg=[selector, on],
        timeout=LIVE_MS,
    )


def test_the_ladder_view_shows_the_power_flow_and_follows_an_input(bench: Bench, login) -> None:
    write_coil(bench, "PENDULUM.STOP", False)
    page = login("engineer")
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url) if is_ladder(r.url) else None)
    page.click("a[data-screen=engineering]")
    page.wait_for_selector(STOP_CONTACT)
    assert page.inner_text("#ladder-files") == "silva2013.ld"
    assert page.text_content(f"{STOP_CONTACT} .operand") == "Stop" and "XIC" in page.get_attribute(
        STOP_CONTACT, "class"
    )
    assert page.text_content(f"{STOP_COIL} .operand") == "bob1"
    assert "instance PENDULUM" in page.inner_text("#ladder-info")
    assert page.locator("#ladder-view .energised").count() > 10  # the left rail, AutoStart, ...
    wait_energised(page, STOP_CONTACT, False)
    assert not energised(page, STOP_COIL)

    write_coil(bench, "PENDULUM.STOP", True)
    wait_energised(page, STOP_CONTACT, True)
    wait_energised(page, STOP_COIL, True)
    colour = page.eval_on_selector(f"{STOP_CONTACT} line.energised", "el => getComputedStyle(el).stroke")
    plain = page.eval_on_selector(
        "#ladder-view line.wire:not(.energised)", "el => getComputedStyle(el).stroke"
    )
    assert colour != plain, "energised wires are drawn like the others"
    page.eval_on_selector(STOP_CONTACT, "el => el.scrollIntoView({block: 'center'})")
    shot(page, "engineering-ladder")

    write_coil(bench, "PENDULUM.STOP", False)
    wait_energised(page, STOP_CONTACT, False)
    wait_energised(page, STOP_COIL, False)

    assert requests, "the view was not refreshed through the HMI's ladder route"
    page.click("a[data-screen=overview]")
    page.wait_for_timeout(700)  # a refresh under way when the screen was left may still finish
    requests.clear()
    page.wait_for_timeout(1000)
    assert requests == [], "the hidden ladder view kept asking for the power flow"
    with page.expect_request(lambda r: is_ladder(r.url), timeout=LIVE_MS):
        page.click("a[data-screen=engineering]")


def test_a_viewer_sees_the_ladder_too(bench: Bench, login) -> None:
    page = login("viewer")
    page.click("a[data-screen=engineering]")
    page.wait_for_selector(STOP_CONTACT)
    assert page.locator("#ladder-view .energised").count() > 0
