"""On an ECP bench the overview's lamps and readouts are the program's (ladder_programs/ecp220_pid.st
with its ecp220_pid.hmi.toml): the cart-pendulum's end stops and fallen rod are not shown at all,
the program's Enable and Saturated light their lamps, the encoders read under the configuration's
descriptions."""

from __future__ import annotations

from tests.browser.conftest import REPO, Bench, shot
from tests.browser.test_hmi_page import LIVE_S

BENCH_PROJECT = REPO / "ladder_programs" / "ecp220_pid.toml"
BENCH_RIG = "ecp220"
BENCH_HMI_CONFIG = REPO / "ladder_programs" / "ecp220_pid.hmi.toml"

SHOWN = ("lostMaster", "atStop", "running", "saturated", "controllerFault")  # each named by its tag
NOT_SHOWN = ("endNeg", "endPos", "fell")


def test_the_ecp220_overview_shows_the_programs_lamps_and_readouts(bench: Bench, login) -> None:
    page = login("operator")
    page.wait_for_selector('#screen-overview svg[data-rig="ecp220"]')
    page.wait_for_selector('[data-lamp="running"].on', timeout=LIVE_S * 1000)  # Enable := TRUE
    for key in SHOWN:
        assert page.is_visible(f'[data-lamp="{key}"]'), key
    for key in NOT_SHOWN:
        assert page.is_hidden(f'[data-lamp="{key}"]'), key
    titles = {key: page.get_attribute(f'[data-lamp="{key}"]', "title") for key in SHOWN}
    assert titles == {"lostMaster": "RIG.LOST_MASTER", "atStop": "RIG.AT_STOP", "running": "ENABLE",
                      "saturated": "SATURATED", "controllerFault": "CONTROLLERFAULT"}  # fmt: skip
    assert "no such tag" not in page.inner_html("#screen-overview")
    assert "on" not in (page.get_attribute('[data-lamp="saturated"]', "class") or "")
    page.wait_for_function(
        "document.querySelector('[data-readout=\"encoder1\"]').textContent !== '—'", timeout=LIVE_S * 1000
    )
    readout = page.inner_text("#screen-overview .readout")
    assert "encoder #1, drive disc" in readout and "encoder #2, load disc" in readout
    assert "control effort at the DAC" in readout and "commanded position" in readout
    for key in ("x", "theta", "setpoint"):
        assert page.is_hidden(f'[data-readout="{key}"]'), key
    assert page.is_hidden("text=Set-point mode")
    shot(page, "overview-ecp220-lamps")
