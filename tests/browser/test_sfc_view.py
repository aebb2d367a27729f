"""The engineering screen's live SFC view in chromium, on a bench running a chart program
(tests/browser/sfc_bench/: the MIXER chart as `mix` on the panel rig): the chart drawn from the
runtime's layout, a step lit when its X is TRUE and its T shown, and no refresh while the screen is
hidden. The chart moves by its transitions, its inputs forced through the screen's own forcing
form: `start` TRUE takes IDLE to FILL, `level` above 90 takes FILL to HEAT and STIR.
"""

from __future__ import annotations

from tests.browser.conftest import REPO, Bench, shot

BENCH_PROJECT = REPO / "tests" / "browser" / "sfc_bench" / "sfc_bench.toml"
CHART_FILE = "mixer_chart.xml"
BENCH_RIG = "panel"
LIVE_MS = 8000
FILL = '#sfc-view g.step[data-step="FILL"]'
IDLE = '#sfc-view g.step[data-step="IDLE"]'
HEAT = '#sfc-view g.step[data-step="HEAT"]'


def is_sfc(url: str) -> bool:
    return f"/api/plc/programs/{CHART_FILE}/sfc" in url


def force(page, path: str, value: str) -> None:
    page.fill("#force-path", path)
    page.fill("#force-value", value)
    page.click("#force-path ~ button[type=submit]")
    page.wait_for_function(
        "p => [...document.querySelectorAll('#forced td.mono')].some(td => td.textContent === p)",
        arg=path,
        timeout=LIVE_MS,
    )


def wait_active(page, selector: str, on: bool) -> None:
    page.wait_for_function(
        "([sel, on]) => { const el = document.querySelector(sel);"
        " return !!el && el.classList.contains('active') === on; }",
        arg=[selector, on],
        timeout=LIVE_MS,
    )


def test_the_sfc_view_draws_the_chart_and_lights_the_active_steps(bench: Bench, login) -> None:
    page = login("engineer")
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url) if is_sfc(r.url) else None)
    page.click("a[data-screen=engineering]")
    page.wait_for_selector(FILL)
    assert page.inner_text("#sfc-files") == CHART_FILE
    assert "instance MIX" in page.inner_text("#sfc-info")
    names = page.eval_on_selector_all("#sfc-view g.step .name", "els => els.map(e => e.textContent)")
    assert names == ["IDLE", "FILL", "HEAT", "STIR", "DRAIN"]
    assert page.locator(f"{IDLE} rect.inner").count() == 1  # the initial step's double border
    assert page.locator(f"{FILL} rect.inner").count() == 0
    conditions = page.eval_on_selector_all(
        "#sfc-view g.transition .condition", "els => els.map(e => e.textContent)"
    )
    assert conditions[:3] == ["(start AND NOT (stop))", "stop  (priority 1)", "FILLED: (level > 90.0)"]
    rows = page.eval_on_selector_all(
        '#sfc-view g.actions[data-step="FILL"] text', "els => els.map(e => e.textContent)"
    )
    assert rows == ["N", "OPEN", "L", "ALARM (T#2s, HORN)", "N", "FILL_INLINE1"]
    jumps = page.eval_on_selector_all("#sfc-view g.jump", "els => els.map(e => e.dataset.target)")
    assert jumps == ["IDLE", "IDLE"]
    assert page.locator("#sfc-view g.simultaneousDivergence line").count() == 2  # a double line
    wait_active(page, IDLE, True)
    assert page.locator("#sfc-view g.step.active").count() == 1

    force(page, "mix.start", "TRUE")
    wait_active(page, FILL, True)
    assert page.locator('#sfc-view g.actions[data-step="FILL"].active').count() == 1
    page.wait_for_function(  # FILL's T, counting while it is active
        "sel => /^T#[1-9]/.test(document.querySelector(sel + ' .elapsed').textContent)",
        arg=FILL,
        timeout=LIVE_MS,
    )
    lit = page.eval_on_selector(f"{FILL} rect.box", "el => getComputedStyle(el).stroke")
    plain = page.eval_on_selector(f"{IDLE} rect.box", "el => getComputedStyle(el).stroke")
    assert lit != plain, "the active step is drawn like the others"
    page.eval_on_selector(FILL, "el => el.scrollIntoView({block: 'center'})")
    shot(page, "engineering-sfc")

    force(page, "mix.level", "95.0")  # FILL -> HEAT and STIR
    wait_active(page, HEAT, True)
    wait_active(page, FILL, False)

    assert requests, "the view was not refreshed through the HMI's SFC route"
    page.click("a[data-screen=overview]")
    page.wait_for_timeout(700)  # a refresh under way when the screen was left may still finish
    requests.clear()
    page.wait_for_timeout(1000)
    assert requests == [], "the hidden SFC view kept asking for the steps"
