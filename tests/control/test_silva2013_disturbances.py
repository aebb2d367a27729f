"""The shipped silva2013 programs (ST and ladder) under the operator panel's pushes and a lost I/O.

The pushes are replayed with the real `plclab sim --events` in lockstep, with the sizes the panel
offers (hmi_web/default.toml [push], served to the panel by GET /api/rig/push): the default "Push
rod" must leave the rod up and the cart inside the travel limits, the "Hard push" must trip the
loop. The envelope they were chosen from is measured by benchmarks/envelope_silva2013.py.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from hmi_web.config import load_config

from .rig import LADDER_PROJECT, PROJECT

PROJECTS = pytest.mark.parametrize("project", [PROJECT, LADDER_PROJECT], ids=["st", "ladder"])
TRAVEL = 0.15  # m: Appendix C trips the loop beyond +-15 cm
FELL = math.radians(45.0)  # the rig's rod-fell input
PUSH = load_config().push  # what the operator panel offers


def replay(run_plclab, tmp_path: Path, project: Path, events: list[dict], duration: float) -> list[dict]:
    """`plclab sim --events` of the bench from upright; the trajectory's rows by column name."""
    script, out = tmp_path / "events.json", tmp_path / "run.csv"
    script.write_text(json.dumps({"events": events}))
    result = run_plclab(
        "sim", "--project", str(project), "--duration", str(duration), "--theta0-deg", "0",
        "--events", str(script), "--csv", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    with open(out, encoding="utf-8") as f:
        return [{k: v if k == "event" else float(v) for k, v in row.items()} for row in csv.DictReader(f)]


@PROJECTS
def test_the_panels_default_push_leaves_the_rod_up_and_the_cart_inside_the_limits(
    run_plclab, tmp_path, project
):
    """Pushed one way once balanced, then the other way once recovered."""
    pushes = [{"time_s": 10.0, "push_rod": PUSH.rod}, {"time_s": 20.0, "push_rod": -PUSH.rod}]
    rows = replay(run_plclab, tmp_path, project, pushes, 30.0)
    assert [r["time_s"] for r in rows if r["event"]] == [10.0, 20.0]
    assert max(abs(r["x_m"]) for r in rows) < TRAVEL
    assert max(abs(r["theta_rad"]) for r in rows) < FELL
    assert abs(rows[-1]["theta_rad"]) < math.radians(1.0) and rows[-1]["u_volts"] != 0.0  # still balancing


@PROJECTS
def test_the_panels_hard_push_trips_the_loop(run_plclab, tmp_path, project):
    rows = replay(run_plclab, tmp_path, project, [{"time_s": 10.0, "push_rod": PUSH.hard}], 13.0)
    after = [r for r in rows if r["time_s"] >= 10.0]
    assert any(abs(r["x_m"]) > TRAVEL or abs(r["theta_rad"]) > FELL for r in after)
    assert {r["u_volts"] for r in after[-50:]} == {0.0}  # the loop is open: the drive is off


@PROJECTS
def test_a_lost_io_opens_the_loop_with_its_own_cause(make_rig, project):
    """A lost device's inputs read 0 (docs/project-file.md): both pots at 0, which no cart on the rail
    reads. That is comm loss, not the cart limit that a cart pot reading 0 alone still is."""
    for pots, cause in ((("IN_Carro_Analogical", "IN_Haste_Analogica"), "STOP_COMM_LOSS"),
                        (("IN_Carro_Analogical",), "STOP_CART_LIMIT")):  # fmt: skip
        rig = make_rig(theta0_deg=2.0, path=project)
        rig.run(3.0)
        assert rig.read("Running") and rig.read("StopCause") == "STOP_NONE"
        for pot in pots:
            rig.force(pot, 0)  # the inputs as the scan sees them after comm loss
        rig.scan()
        assert not rig.read("bob1") and rig.read("motor") == 0 and not rig.read("DriveEnable")
        assert rig.read("StopCause") == cause
        rig.run(0.5)  # still lost: the cause stays
        assert rig.read("StopCause") == cause


def test_the_default_push_keeps_a_margin_to_the_envelope_and_the_hard_push_lies_beyond_it():
    assert PUSH.survives_rod is not None and 0.0 < PUSH.rod <= PUSH.survives_rod / 2
    assert PUSH.hard > PUSH.survives_rod
