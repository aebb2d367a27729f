"""The shipped silva2013 controller's recovery envelope, measured with `plclab sim --events` in lockstep.

Run: python benchmarks/envelope_silva2013.py   (about two minutes; a measurement, not a timing)

For the ST and the ladder project of the bench, bisection over lockstep runs of the real `plclab
sim` finds:
- the largest rod push (rad/s, each sign) the balanced loop survives: the rod is pushed once at
  PUSH_AT_S, after the catch and the integrator have settled, and the run goes on for RECOVER_S;
- the largest initial angle (--theta0-deg, each sign) it catches from rest.
A run survives when the cart never goes past the travel limits (|x| < 15 cm, where Appendix C trips
the loop), the rod never falls (|theta| < 45 deg, the rig's rod-fell input) and the rod ends upright
(|theta| < 1 deg). It also checks that the operator panel's "Hard push" knocks the rod over.
The figures are quoted in docs/silva2013-controller.md; the panel's defaults are in hmi_web/default.toml.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROJECTS = {
    "ST": ROOT / "ladder_programs" / "silva2013.toml",
    "ladder": ROOT / "ladder_programs" / "silva2013_ladder.toml",
}
TRAVEL_M = 0.15  # Appendix C: the loop trips beyond +-15 cm
FELL_RAD = math.radians(45.0)  # the rig's rod-fell input
UPRIGHT_RAD = math.radians(1.0)
PUSH_AT_S = 10.0  # the catch from 0 deg and the integrator's correction are over by then
RECOVER_S = 10.0
CATCH_S = 12.0
PUSH_RESOLUTION = 0.005  # rad/s
ANGLE_RESOLUTION = 0.05  # deg
HARD_PUSH = 5.0  # rad/s: the panel's "Hard push" (hmi_web/static/js/operator.js)


def survives(project: Path, work: Path, theta0_deg: float = 0.0, push: float | None = None) -> bool:
    """One lockstep run of `plclab sim`: from theta0_deg, with one rod push at PUSH_AT_S."""
    out = work / "run.csv"
    args = ["--project", str(project), "--csv", str(out), "--theta0-deg", str(theta0_deg)]
    if push is None:
        args += ["--duration", str(CATCH_S)]
    else:
        events = work / "push.json"
        events.write_text(json.dumps({"events": [{"time_s": PUSH_AT_S, "push_rod": push}]}))
        args += ["--duration", str(PUSH_AT_S + RECOVER_S), "--events", str(events)]
    done = subprocess.run(
        [sys.executable, "-m", "plc_runtime.cli", "sim", *args], cwd=ROOT, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SystemExit(f"plclab sim failed: {done.stderr.strip()}")
    with open(out, encoding="utf-8") as f:
        rows = [(float(r["x_m"]), float(r["theta_rad"])) for r in csv.DictReader(f)]
    inside = all(abs(x) < TRAVEL_M and abs(theta) < FELL_RAD for x, theta in rows)
    return inside and abs(rows[-1][1]) < UPRIGHT_RAD


def largest(ok, hi: float, resolution: float) -> float:
    """The largest size in 0..hi that survives, to `resolution` (survival assumed monotonic in size)."""
    lo = 0.0
    if ok(hi):
        return hi
    while hi - lo > resolution:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def envelope(project: Path, work: Path) -> tuple[list[float], list[float], list[bool]]:
    """Largest rod push and start angle survived (each sign), and whether the hard push survives."""
    if not survives(project, work, push=0.0):
        raise SystemExit(f"{project.name}: the loop does not stay balanced without a push")
    pushes, angles = [], []
    for sign in (1, -1):
        pushes.append(largest(lambda p, s=sign: survives(project, work, push=s * p), 2.0, PUSH_RESOLUTION))
        angles.append(
            largest(lambda a, s=sign: survives(project, work, theta0_deg=s * a), 10.0, ANGLE_RESOLUTION)
        )
    return pushes, angles, [survives(project, work, push=sign * HARD_PUSH) for sign in (1, -1)]


def main() -> None:
    print("| program | rod push + | rod push - | theta0 + | theta0 - | hard push +-5 rad/s |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, project in PROJECTS.items():
            push, angle, hard = envelope(project, Path(tmp))
            print(
                f"| {name} | {push[0]:.3f} rad/s | {push[1]:.3f} rad/s | {angle[0]:.2f} deg "
                f"| {angle[1]:.2f} deg | {'survives' if any(hard) else 'knocks it over'} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
