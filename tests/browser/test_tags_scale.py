"""The tag table at plant scale: a generated project of 5,000 variables changing every scan
(benchmarks/plant_scale.py), run by the real runtime and polled by the real HMI at 10 Hz. Only the
rows around the scrolled-to place are in the DOM, and filtering, sorting and writing from a row
work on the whole list."""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Iterator

import pytest
from pymodbus.client import ModbusTcpClient

from benchmarks import plant_scale  # the generator of the scale benchmark
from tests.browser.conftest import PASSWORD, REPO, Bench, free_port, plclab, wait_port

TAGS = 5000
MAX_DOM_ROWS = 200  # the visible rows and the overscan above and below them


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Bench]:
    """This module's bench: the generated project's runtime and an HMI on it (no rig)."""
    work = tmp_path_factory.mktemp("scale")
    ports = {name: free_port() for name in ("tags", "api", "hmi")}
    made = plant_scale.write(work, TAGS, ports["tags"], ports["api"])
    data = work / "hmi-data"
    env = {**os.environ, "PLCLAB_HMI_ADMIN_PASSWORD": PASSWORD, "PLCLAB_HMI_PASSWORD": PASSWORD}
    procs: list[subprocess.Popen] = []

    def spawn(command: list[str]) -> tuple[subprocess.Popen, object]:
        log = work / f"{command[3]}.log"
        with open(log, "w") as out:
            procs.append(subprocess.Popen(command, cwd=REPO, env=env, stdout=out, stderr=subprocess.STDOUT))
        return procs[-1], log

    try:
        runtime = spawn(plclab("runtime", "--project", str(made.project)))
        subprocess.run(
            plclab("hmi", "--add-user", "operator", "--role", "operator", "--data", str(data)),
            env=env,
            check=True,
            capture_output=True,
            timeout=60,
        )
        tag_map = json.loads(
            subprocess.run(
                plclab("tags", str(made.project), "--format", "json"),
                check=True,
                capture_output=True,
                text=True,
                timeout=120,
            ).stdout
        )
        wait_port(ports["api"], *runtime, timeout=120.0)  # type: ignore[arg-type]
        hmi = plclab(
            "hmi",
            *("--plc", f"127.0.0.1:{ports['tags']}", "--api", f"http://127.0.0.1:{ports['api']}"),
            *("--api-token-file", str(made.project.with_suffix(".state") / "api.token")),
            *("--config", str(made.hmi_config), "--port", str(ports["hmi"]), "--data", str(data)),
        )
        wait_port(ports["hmi"], *spawn(hmi), timeout=60.0)  # type: ignore[arg-type]
        yield Bench(
            url=f"http://127.0.0.1:{ports['hmi']}",
            tag_port=ports["tags"],
            plant_port=0,
            runtime_pid=runtime[0].pid,
            tag_map={t["name"].upper(): t for t in tag_map["tags"]},
        )
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


def dom_rows(page) -> list[str]:
    return page.eval_on_selector_all(
        "#screen-tags tbody tr[data-tag]", "rows => rows.map(r => r.dataset.tag)"
    )


def test_a_table_of_5000_tags_keeps_only_the_rows_in_view_and_scrolls_filters_and_sorts(
    bench: Bench, login
) -> None:
    page = login("operator")
    page.click("a[data-screen=tags]")
    page.wait_for_selector('#screen-tags tr[data-tag="A01_FT_0000"] td.q-good', timeout=60_000)
    total = len(bench.tag_map)
    assert page.inner_text("#tag-count") == f"{total} of {total} tags"
    rows = dom_rows(page)
    assert rows[0] == "A01_FT_0000" and len(rows) < MAX_DOM_ROWS
    last = "A10_XV_0499"
    assert last not in rows
    # a value changes every scan: the rows on screen follow it
    first = page.inner_text('#screen-tags tr[data-tag="A01_FT_0000"] td.value')
    page.wait_for_function(
        "v => document.querySelector('#screen-tags tr[data-tag=\"A01_FT_0000\"] td.value').textContent !== v",
        arg=first,
    )

    # scrolled to the end, the last rows are in the DOM and the first are not; they read live too
    page.eval_on_selector("#screen-tags .tags-table-wrap", "w => { w.scrollTop = w.scrollHeight; }")
    page.wait_for_selector(f'#screen-tags tr[data-tag="{last}"] td.q-good')
    rows = dom_rows(page)
    assert "A01_FT_0000" not in rows and len(rows) < MAX_DOM_ROWS

    # filtering searches all 5,000, not the rows in the DOM
    page.fill("#tag-filter", "a07_tt_03")
    page.wait_for_function("document.querySelector('#tag-count').textContent.startsWith('20 of')")
    rows = dom_rows(page)
    assert len(rows) == 20 and all(r.startswith("A07_TT_03") for r in rows)

    # sorting: by name, then the other way
    page.fill("#tag-filter", "_tt_")
    page.wait_for_function("document.querySelector('#tag-count').textContent.startsWith('1000 of')")
    name = page.locator("#screen-tags th.col-name")
    name.click()
    assert name.get_attribute("aria-sort") == "ascending" and dom_rows(page)[0] == "A01_TT_0001"
    name.click()
    assert name.get_attribute("aria-sort") == "descending" and dom_rows(page)[0] == "A10_TT_0496"


def test_a_set_point_is_written_from_its_row_among_5000(bench: Bench, login) -> None:
    page = login("operator")
    page.click("a[data-screen=tags]")
    page.fill("#tag-filter", "sp_03")
    row = page.locator('#screen-tags tr[data-tag="SP_03"]')
    row.wait_for()
    row.locator("input.edit").fill("12.5")
    row.locator("button[type=submit]").click()
    page.wait_for_function(
        "document.querySelector('#screen-tags tr[data-tag=\"SP_03\"] td.value').textContent === '12.5000'"
    )
    tag = bench.tag_map["SP_03"]
    client = ModbusTcpClient("127.0.0.1", port=bench.tag_port)
    assert client.connect()
    try:
        words = client.read_holding_registers(tag["address"], count=2).registers
        assert client.convert_from_registers(words, client.DATATYPE.FLOAT32) == 12.5
    finally:
        client.close()
    row.locator("input.edit").fill("not a number")
    assert row.locator(".err").inner_text().startswith("SP_03")  # checked before anything is sent
    # sorted by value (as they are when the header is clicked): the written set-point is the greatest
    page.fill("#tag-filter", "sp_0")
    page.wait_for_function("document.querySelector('#tag-count').textContent.startsWith('8 of')")
    value = page.locator("#screen-tags th.col-value")
    value.click()
    assert dom_rows(page)[-1] == "SP_03"
    value.click()
    assert value.get_attribute("aria-sort") == "descending" and dom_rows(page)[0] == "SP_03"
