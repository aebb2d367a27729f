"""ladder_programs/silva2013.st closing the loop on the simulated silva2013 rig, in lockstep.

The project's lockstep bench, as `plclab sim` builds it (tests/control/rig.py): the engine scans
the program every 10 ms of simulated time against the rig's I/O module in memory, so each run is
deterministic and takes a fraction of a second of wall time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant_sim.config import load_config
from plant_sim.device import Device

from .rig import Rig, degrees

CART_LIMITS = (2700, 9000)  # counts, Appendix C: -15 and +15 cm
ROD_LIMITS = (2000, 7500)  # counts, Appendix C: about -93 and +93 degrees
TRAVEL = 0.15  # m


def press_start(rig: Rig) -> None:
    rig.write("Start", True)
    rig.scan()
    rig.write("Start", False)


@pytest.fixture(scope="module")
def balanced():
    """From 2 degrees, the way the bench starts: AutoStart closes the loop on the first scan."""
    rig = Rig(theta0_deg=2.0)
    rig.run(12.0)
    yield rig
    rig.close()


def test_the_rod_is_balanced_from_2_degrees(balanced):
    tr = balanced.trace
    assert max(abs(v) for v in degrees(tr.after(3.0, "theta"))) < 1.0
    assert max(abs(v) for v in tr.x) < TRAVEL  # inside the travel limits all the time
    assert balanced.read("bob1") and balanced.read("Running")


def test_the_signs_the_law_relies_on():
    """+volts push the cart toward +x and leave the rod leaning toward -x; +theta falls toward +x."""
    pushed = Device(load_config("silva2013"))
    pushed.io.write_holding_registers(0, [2000])  # +2 V, no program
    pushed.step(0.05)
    assert pushed.plant.x > 0.0 and pushed.plant.theta < 0.0
    leaning = Device(load_config("silva2013", overrides={"initial": {"theta0_deg": 2.0}}))
    leaning.step(0.3)  # no command written: the drive applies 0 V
    assert leaning.plant.theta > 0.0349 * 2 and leaning.io.read_input_registers(1)[0] > 4750


def test_the_catch_drives_the_cart_under_the_leaning_rod(balanced):
    """theta > 0 leans toward +x, so the law first pushes the cart toward +x (u = -K4 theta > 0)."""
    tr = balanced.trace
    assert tr.motor[0] == 10000 and tr.x[20] > 0.0


def test_the_catch_uses_the_whole_voltage_range_and_only_briefly(balanced):
    """2 degrees asks for 24 V at first (K4 theta): the clamp holds it at 10 V for a few scans."""
    tr = balanced.trace
    assert max(abs(v) for v in tr.volts) == pytest.approx(10.0)
    assert max(abs(v) for v in tr.after(0.5, "volts")) < 10.0


def test_the_integrator_brings_the_cart_back_to_the_centre(balanced, make_rig):
    """Without KI the integration constant of beta leaves the cart 1-1.5 cm off; xi removes it."""
    without = make_rig(theta0_deg=2.0)
    without.write("KI", 0.0)
    without.run(12.0)
    off = without.trace.after(10.0, "x")
    assert sum(off) / len(off) > 0.008
    late = balanced.trace.after(10.0, "x")
    assert abs(sum(late) / len(late)) < 0.005


@pytest.fixture(scope="module")
def step():
    rig = Rig(theta0_deg=0.0)
    rig.run(4.0)
    rig.write("SetpointAmplitude", 0.05)
    rig.write("SetpointMode", "SP_STEP")
    rig.run(10.0)
    yield rig
    rig.close()


def test_a_5_cm_step_is_followed(step):
    tr = step.trace
    assert step.read("Setpoint") == pytest.approx(0.05)
    late = tr.after(12.0, "x")
    assert abs(sum(late) / len(late) - 0.05) < 0.005
    assert all(abs(v - 0.05) < 0.006 for v in tr.after(6.0, "x"))  # settled within 2 s to +-6 mm
    assert max(tr.x) < 0.05 * 1.2  # overshoot below 20 %
    assert max(abs(v) for v in degrees(tr.theta)) < 1.0


def test_the_step_starts_the_wrong_way(step):
    """Non-minimum phase: the cart first backs off so that the rod leans toward the new set-point."""
    response = step.trace.after(4.0, "x")
    first = min(range(len(response)), key=lambda i: response[i])
    assert response[first] < -0.003 and first < 50


def test_a_sine_set_point_is_followed(make_rig):
    """3 cm at 10 s: fitted at the set-point's frequency, the cart's gain is ~1 and its lag small."""
    rig = make_rig(theta0_deg=0.0)
    rig.run(3.0)
    rig.write("SetpointAmplitude", 0.03)
    rig.write("SetpointPeriod", 10.0)
    rig.write("SetpointMode", "SP_SINE")
    rig.run(25.0)
    tr = rig.trace
    sp = tr.after(13.0, "setpoint")
    assert max(sp) == pytest.approx(0.03, abs=1e-4) and min(sp) == pytest.approx(-0.03, abs=1e-4)
    t = np.array(tr.after(13.0, "t"))
    basis = np.column_stack([np.sin(2 * np.pi * t / 10.0), np.cos(2 * np.pi * t / 10.0), np.ones_like(t)])
    (sp_s, sp_c, _), *_ = np.linalg.lstsq(basis, np.array(sp), rcond=None)
    (x_s, x_c, _), *_ = np.linalg.lstsq(basis, np.array(tr.after(13.0, "x")), rcond=None)
    gain = math.hypot(x_s, x_c) / math.hypot(sp_s, sp_c)
    lag = math.degrees(math.atan2(sp_c, sp_s) - math.atan2(x_c, x_s)) % 360.0
    assert 0.85 < gain < 1.35  # the linear loop gives 1.07 at this frequency; the dead zone adds
    assert 5.0 < lag < 45.0
    assert max(abs(v) for v in degrees(tr.theta)) < 1.0


@pytest.mark.parametrize(
    ("which", "counts"),
    [
        ("cart", CART_LIMITS[0] - 1),
        ("cart", CART_LIMITS[1] + 1),
        ("rod", ROD_LIMITS[0] - 1),
        ("rod", ROD_LIMITS[1] + 1),
    ],
)
def test_out_of_range_counts_stop_the_motor_until_start(which, counts, make_rig):
    """One scan of a reading beyond Appendix C's limits trips bob1: 0 V until the operator restarts."""
    rig = make_rig(theta0_deg=2.0)
    rig.run(3.0)
    assert rig.read("Running") and rig.read("bob2") and any(rig.trace.motor[-20:])
    pot = "IN_Carro_Analogical" if which == "cart" else "IN_Haste_Analogica"
    rig.force(pot, counts)  # the input as the scan sees it, as a commissioning engineer would force it
    rig.scan()
    rig.release(pot)
    assert rig.read("motor") == 0 and not rig.read("DriveEnable") and not rig.read("bob1")
    assert rig.read("StopCause") == ("STOP_CART_LIMIT" if which == "cart" else "STOP_ROD_LIMIT")
    rig.run(0.5)  # the readings are back in range (the rod is falling): the motor stays off
    assert set(rig.trace.after(3.0, "motor")) == {0}
    assert set(rig.trace.after(3.01, "volts")) == {0.0} and not rig.device.io.read_coils(0)[0]
    assert not rig.read("bob2") and rig.read("efe1") == 0
    rig.device.reset()  # the operator stands the rod up again ...
    rig.scan()
    press_start(rig)  # ... and presses Start
    assert rig.read("bob1") and rig.read("Running") and rig.read("DriveEnable")
    assert rig.read("StopCause") == "STOP_NONE"
    rig.run(4.0)
    assert max(abs(v) for v in degrees(rig.trace.after(rig.trace.t[-1] - 1.0, "theta"))) < 1.0


def test_a_cart_pushed_past_the_limit_trips_and_stays_off(make_rig):
    rig = make_rig(theta0_deg=2.0)
    rig.run(3.0)
    rig.device.push_cart(10.0, 0.3)  # N, s: far more than the motor can hold
    rig.run(3.0)
    assert not rig.read("bob1") and not rig.read("DriveEnable")
    assert rig.read("StopCause") == "STOP_CART_LIMIT"
    beyond = next(i for i, x in enumerate(rig.trace.x) if abs(x) > TRAVEL + 0.001)
    assert set(rig.trace.motor[beyond:]) == {0}  # from the first scan that reads it
    assert rig.trace.volts[-1] == 0.0


def test_start_is_refused_while_a_reading_is_out_of_range(make_rig):
    """A hanging rod reads 10000 counts: Start cannot close the loop."""
    rig = make_rig(theta0_deg=180.0)
    rig.run(0.5)
    press_start(rig)
    rig.run(0.5)
    assert set(rig.trace.motor) == {0} and not rig.read("Running") and not rig.read("DriveEnable")
    assert not rig.read("Saturated")  # the law's value is far beyond 10 V, but an open loop clamps nothing


def test_stop_opens_the_loop_and_switches_the_drive_off(make_rig):
    rig = make_rig(theta0_deg=2.0)
    rig.run(3.0)
    rig.write("Stop", True)
    rig.run(0.2)
    assert set(rig.trace.after(3.0, "motor")) == {0} and not rig.read("bob1")
    assert rig.read("StopCause") == "STOP_OPERATOR"
    assert not rig.read("DriveEnable") and not rig.device.io.read_coils(0)[0]
    press_start(rig)  # Stop still held: Stop wins
    assert not rig.read("Running")
    rig.write("Stop", False)
    rig.device.reset()
    rig.scan()
    press_start(rig)
    rig.run(3.0)
    assert rig.read("Running") and abs(math.degrees(rig.device.plant.theta)) < 1.0


def test_without_autostart_the_program_waits_for_start(make_rig):
    rig = make_rig(theta0_deg=2.0)
    rig.write("AutoStart", False)
    rig.run(0.05)
    assert set(rig.trace.motor) == {0} and not rig.read("DriveEnable")
    press_start(rig)
    assert rig.read("Running")
    rig.run(3.0)
    assert abs(math.degrees(rig.device.plant.theta)) < 1.0


def test_start_pressed_while_balancing_changes_nothing(make_rig):
    """Only the first scan of a run restarts the filter and beta: a second Start is no bump."""
    pressed, untouched = make_rig(theta0_deg=2.0), make_rig(theta0_deg=2.0)
    pressed.run(6.0)
    untouched.run(6.0)
    press_start(pressed)
    untouched.scan()
    pressed.run(0.5)
    untouched.run(0.5)
    assert pressed.trace.motor == untouched.trace.motor


def test_start_needs_the_rod_within_3_degrees(make_rig):
    """From rest at 3.5 degrees the catch would run the cart past the travel limits."""
    rig = make_rig(theta0_deg=3.5)
    rig.run(0.05)
    press_start(rig)
    assert not rig.read("Running") and not rig.read("AutoDone")
    assert set(rig.trace.motor) == {0}


def test_autostart_waits_for_the_first_readings(make_rig):
    """Real-time I/O may deliver zeros for the first scans: AutoStart acts on the first good ones."""
    rig = make_rig(theta0_deg=2.0)
    rig.force("IN_Carro_Analogical", 0)
    rig.force("IN_Haste_Analogica", 0)
    rig.run(0.05)
    assert not rig.read("Running") and set(rig.trace.motor) == {0}
    rig.release("IN_Carro_Analogical")
    rig.release("IN_Haste_Analogica")
    rig.run(3.0)
    assert rig.read("Running") and abs(math.degrees(rig.device.plant.theta)) < 1.0


def test_autostart_does_not_start_a_rod_stood_up_after_its_window(make_rig):
    """A rod put upright long after power-up (here: a pot reading the rod fallen for 6 s)."""
    rig = make_rig(theta0_deg=2.0)
    rig.force("IN_Haste_Analogica", 10000)
    rig.run(6.0)
    rig.device.reset()
    rig.release("IN_Haste_Analogica")
    rig.run(0.3)
    assert not rig.read("Running") and set(rig.trace.motor) == {0}


@pytest.mark.parametrize(
    "overrides",
    [{"sensors": {"noise_counts": 3.0, "noise_seed": 1}}, {"drive": {"dead_zone_v": 1.0}}],
    ids=["noise-3-counts", "dead-zone-1V"],
)
def test_still_balanced_with_sensor_noise_or_a_larger_dead_zone(overrides, make_rig):
    """The seed's rig had both; the gains must not depend on a clean, ideal plant."""
    rig = make_rig(theta0_deg=2.0, overrides=overrides)
    rig.run(10.0)
    assert max(abs(v) for v in degrees(rig.trace.after(3.0, "theta"))) < 1.0
    assert max(abs(v) for v in rig.trace.x) < TRAVEL and rig.read("Running")


def test_a_plc_back_from_stop_keeps_the_motor_off_until_start(make_rig):
    """STOP freezes the filter and the integrators; RUN again must not resume the law on its own."""
    rig = make_rig(theta0_deg=2.0)
    rig.run(3.0)
    assert any(rig.trace.motor[-20:])
    rig.runtime.stop()  # the engine's safe outputs: 0 mV, drive off
    rig.run(1.0)  # the engine keeps scanning I/O in STOP; the programs do not run
    rig.device.reset()  # the rod stood up again during the stop
    rig.runtime.start()
    rig.scan()
    assert rig.read("Paused") and not rig.read("Running") and rig.read("motor") == 0
    assert rig.read("StopCause") == "STOP_SCAN_GAP"
    rig.run(0.3)
    assert set(rig.trace.after(3.01, "volts")) == {0.0}  # from the first step after the stop
    rig.device.reset()
    rig.scan()
    press_start(rig)
    rig.run(3.0)
    assert rig.read("Running") and abs(math.degrees(rig.device.plant.theta)) < 1.0


def test_the_project_scans_at_the_designed_period(make_rig):
    assert make_rig().period == 0.01  # the TASK of the program; the project file does not override it
