"""ladder_programs/ecp220_pid.st: C1..C4 are the manual's controllers, and the Experiment 5
exercises (ladder_programs/exercises/ecp220_*.toml) give what sec. 1.1 predicts, in lockstep."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plc_runtime.loader import load_files

from .ecp import PROGRAMS, TS_220, Bench, ecp220

CONTROLLERS = ("C1", "C2", "C3", "C4")
# The rig's preset (plant_sim/rigs/ecp220.toml): J_d* and c_d* of sec. 1.1, encoders, disturbance motor.
J_STAR, C_STAR, K_HW, G_R = 0.0028814, 7.38e-4 + 0.005 / 4.5**2, 5.76, 4.5
COUNTS_PER_RAD = 16000 / (2 * math.pi)
DIST_NM = 0.2316 * 0.5  # 0.5 V on the disturbance motor, N m on the load disc


@pytest.fixture(scope="module")
def program():
    return load_files([PROGRAMS / "ecp_trajectory.st", PROGRAMS / "ecp220_pid.st"]).instantiate()


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_the_program_polynomials_are_c1_to_c4(program, k):
    program.write("Controller", k)
    program.scan(0)
    t, s, r = ecp220(CONTROLLERS[k - 1])
    order = len(r) - 1
    assert program.read("order") == order
    for name, poly in (("tc", t), ("sc", s), ("rc", r)):
        expected = [0.0] * (order + 1 - len(poly)) + list(poly) + [0.0] * (4 - order)
        assert program.read(name) == pytest.approx(expected, rel=1e-8, abs=1e-12), name
    assert not program.read("ControllerFault")


def test_the_task_runs_at_the_program_ts():
    bench = Bench("ecp220_pid.toml")
    try:
        assert bench.period_us == round(TS_220 * 1e6) == 4420
    finally:
        bench.close()


def load_amplitude(name: str, hz: float) -> float:
    """Encoder #2's amplitude (counts) under the 0.5 V disturbance, from the rigid-belt model
    k_hw / (J_d* s^2 + c_d* s) closed by S/R (sec. 1.1.1 item 4), the disturbance at the load."""
    _, s, r = ecp220(name)
    jw = 2j * math.pi * hz
    loop = J_STAR * jw**2 + C_STAR * jw + K_HW * np.polyval(s, jw) / np.polyval(r, jw)
    return abs(DIST_NM / G_R / loop) / G_R * COUNTS_PER_RAD


def amplitudes(bench: Bench, window: float) -> list[float]:
    """Half the peak-to-peak of Position2 in the last two thirds of each controller's window."""
    out = []
    for k in range(3):
        x = bench.window("Position2", k * window + window / 3, (k + 1) * window)
        out.append((x.max() - x.min()) / 2)
    return out


@pytest.fixture(scope="module")
def disturbance():
    """Both disturbance exercises: C1, C2, C3 for 30 s at 0.1 Hz, for 10 s at 2 Hz."""
    result = {}
    for hz, exercise, window in ((0.1, "ecp220_disturbance_0p1hz.toml", 30.0),
                                 (2.0, "ecp220_disturbance_2hz.toml", 10.0)):  # fmt: skip
        bench = Bench("ecp220_pid.toml")
        try:
            bench.play(exercise, 3 * window, "Position2")
            result[hz] = amplitudes(bench, window)
        finally:
            bench.close()
    return result


@pytest.mark.parametrize("hz", [0.1, 2.0])
def test_disturbance_amplitudes_are_the_model_closed_loop(disturbance, hz):
    for name, measured in zip(CONTROLLERS, disturbance[hz], strict=False):
        assert measured == pytest.approx(load_amplitude(name, hz), rel=0.2, abs=2.0), name


def test_the_integral_rejects_the_slow_disturbance_far_better_than_the_fast_one(disturbance):
    c1_slow, c2_slow, _ = disturbance[0.1]
    _, c2_fast, _ = disturbance[2.0]
    assert c2_slow < c1_slow / 5  # Ki removes most of what C1 leaves at 0.1 Hz
    assert c2_slow < c2_fast / 10  # and C2, near resonance at 2 Hz, lets the fast one through


def test_c2_removes_the_steady_state_error_c1_leaves():
    """A constant 0.5 V on the disturbance motor, regulation at 0: C1 settles off, C2 back on 0."""
    bench = Bench("ecp220_pid.toml")
    try:
        bench.write(Controller=1, DisturbanceVolts=0.0, DisturbanceOffsetVolts=0.5, Disturbance=True)
        bench.run(3.0, "Position1")
        c1 = bench.window("Position1", 2.0, 3.0)
        bench.write(Controller=2)
        bench.run(5.0)
        c2 = bench.window("Position1", 7.0, 8.0)
    finally:
        bench.close()
    expected = DIST_NM / G_R * COUNTS_PER_RAD / (K_HW * 0.08)  # counts: the torque over Kp's stiffness
    assert np.all(np.abs(c1 - expected) < 0.1 * expected) and expected > 100
    assert np.all(np.abs(c2) <= 2)


@pytest.fixture(scope="module")
def servo():
    result = {}
    for kind in ("step", "ramp"):
        bench = Bench("ecp220_pid.toml")
        try:
            bench.play(f"ecp220_{kind}.toml", 18.0, "Position1", "Commanded", "EffortVolts", "SaturatedScans")
            result[kind] = bench
        finally:
            bench.close()
    return result


def test_step_responses_and_no_saturation_at_2000_counts(servo):
    """C1 and C4 settle on 2000 counts within the dwell; C2's integral overshoots far more than C4,
    whose lead restores the damping; C3 is still short of it; the DAC never saturates (item 7)."""
    bench = servo["step"]
    peak, settled = {}, {}
    for k, name in enumerate(CONTROLLERS):
        t0 = 4.5 * k
        assert bench.window("Commanded", t0 + 0.5, t0 + 1.9).max() == 2000.0
        peak[name] = bench.window("Position1", t0, t0 + 2.0).max()
        settled[name] = bench.window("Position1", t0 + 1.7, t0 + 2.0)
        effort = np.abs(bench.window("EffortVolts", t0, t0 + 4.5))
        assert 0.5 < effort.max() < 10.0, name
    for name in ("C1", "C4"):
        assert np.all(np.abs(settled[name] - 2000) <= 10), name
    assert peak["C2"] > 1.5 * 2000 > peak["C4"] > 2000
    assert settled["C3"].max() < 1950
    assert bench.window("SaturatedScans", 0.0, 18.0).max() == 0  # the file saturates after 18 s


def test_ramp_integral_action_follows_closer(servo):
    bench = servo["ramp"]
    lag = {}
    for k, name in enumerate(CONTROLLERS):
        t0 = 4.5 * k
        error = bench.window("Commanded", t0 + 0.2, t0 + 0.4) - bench.window("Position1", t0 + 0.2, t0 + 0.4)
        lag[name] = np.abs(error).mean()
    assert lag["C2"] < lag["C1"] and lag["C4"] < lag["C3"]


def test_a_large_step_shows_the_saturation():
    bench = Bench("ecp220_pid.toml")
    try:
        bench.write(Controller=3, Trajectory=1, StepCounts=20000.0, DwellS=1.0, Run=True)
        bench.run(1.0, "Saturated", "EffortVolts")
    finally:
        bench.close()
    assert any(bench.trace["Saturated"]) and bench.read("SaturatedScans") > 0
    assert max(abs(v) for v in bench.trace["EffortVolts"]) == pytest.approx(10.0, abs=1e-3)
