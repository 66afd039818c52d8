"""Servo motion: profile velocity/acceleration, no-load speed, time-based profiles, deadband,
hard stops and hands. Rates are read from the trace's `present` rows, which are stamped with the
simulator's own clock, so machine load cannot bend them."""

from __future__ import annotations

import time

import dynamixel_sdk as sdk
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_sim import SimServoSpec, start_sim
from firmware_sim.physics import Motion

# The SDK waits `bytes x byte_time + 2 x LATENCY_TIMER + 2` ms for a reply. Its default, 16 ms
# (34 ms in all), is shorter than the scheduling stalls of a machine running several suites at
# once (measured up to ~90 ms with the simulator thread starved); 40 ms gives every reply 82 ms.
CLIENT_LATENCY_MS = 40

TICKS_PER_RPM_UNIT = 0.229 * 4096 / 60          # ticks/s per Profile Velocity unit
TICKS_PER_ACC_UNIT = 214.577 * 4096 / 3600      # ticks/s^2 per Profile Acceleration unit


def run_motion(m: Motion, goal: float, duration: float, dt: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
    m.drive(goal)
    times = np.arange(dt, duration, dt)
    positions = []
    for t in times:
        m.advance(t)
        positions.append(m.position)
    return times, np.array(positions)


def test_trapezoid_reaches_the_speed_limit_and_arrives_on_time():
    m = Motion(0, v_max=1000, a_max=5000, deadband=1)
    t, p = run_motion(m, 2000, 3.0)
    v = np.gradient(p, t)
    assert v.max() == pytest.approx(1000, rel=0.01)
    arrival = t[np.argmax(p >= 2000 - 1e-9)]
    assert arrival == pytest.approx(1000 / 5000 + 2000 / 1000, abs=0.01)   # accel+cruise+decel
    assert p[-1] == 2000 and np.all(np.diff(p) >= -1e-9)                   # no overshoot


def test_short_move_is_a_triangle():
    m = Motion(0, v_max=10_000, a_max=5000, deadband=0.5)
    t, p = run_motion(m, 100, 1.0)
    arrival = t[np.argmax(p >= 100 - 1e-9)]
    assert arrival == pytest.approx(2 * np.sqrt(100 / 5000), abs=0.01)


def test_goal_inside_the_deadband_does_not_move():
    m = Motion(1000, v_max=1000, a_max=5000, deadband=2)
    run_motion(m, 1001.5, 0.2)
    assert m.position == 1000


def test_hand_moves_the_horn_only_while_limp():
    m = Motion(500, v_max=1000, a_max=5000, deadband=1)
    m.drive(500)
    m.push(900, speed=100)
    m.advance(1.0)
    assert m.position == 500
    m.drive(None)
    m.push(900, speed=100)
    m.advance(2.0)
    assert m.position == pytest.approx(600, abs=0.5)     # 100 units/s for 1 s
    m.advance(10.0)
    assert m.position == 900


@settings(max_examples=60, deadline=None)
@given(start=st.floats(0, 4095), goals=st.lists(st.floats(-500, 4600), min_size=1, max_size=5),
       lo=st.floats(0, 2000), width=st.floats(0, 2000), limp=st.booleans())
def test_nothing_passes_a_hard_stop(start, goals, lo, width, limp):
    hi = lo + width
    m = Motion(start, v_max=7000, a_max=100_000, deadband=1, hard_stops=(lo, hi))
    assert lo <= m.position <= hi
    t = 0.0
    for goal in goals:
        if limp:
            m.drive(None)
            m.push(goal, speed=3000)
        else:
            m.drive(goal)
        for _ in range(20):
            t += 0.01
            m.advance(t)
            assert lo <= m.position <= hi


def present_series(sim, servo: int, after: float) -> tuple[np.ndarray, np.ndarray]:
    rows = [(t, v) for t, s, c, v in sim.trace_rows() if s == servo and c == "present" and t >= after]
    return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


def settle(sim, servo: int, timeout: float = 5.0) -> None:
    """Wait until the servo is at rest and the trace holds a `present` sample taken after that."""
    end = time.monotonic() + timeout
    while sim.servo(servo).moving and time.monotonic() < end:
        time.sleep(0.02)
    rest = sim.now()
    while time.monotonic() < end and not any(s == servo and c == "present" and t > rest
                                             for t, s, c, _ in sim.trace_rows()):
        time.sleep(0.01)


def goal_time(sim, servo: int) -> float:
    return max(t for t, s, c, _ in sim.trace_rows() if s == servo and c == "goal")


@pytest.fixture
def sdk_bus(monkeypatch):
    monkeypatch.setattr(sdk.port_handler, "LATENCY_TIMER", CLIENT_LATENCY_MS)
    specs = [SimServoSpec(id=1, model="XL330-M288-T", position=0),
             SimServoSpec(id=2, model="XL430-W250-T", position=0, hard_stops=(0, 1500))]
    with start_sim("dynamixel", specs, stream_rate_hz=200.0) as sim:
        port = sdk.PortHandler(sim.port)
        assert port.openPort()
        ph = sdk.PacketHandler(2.0)
        for ident in (1, 2):
            assert ph.write1ByteTxRx(port, ident, 64, 1) == (0, 0)
        yield sim, port, ph
        port.closePort()


def test_profile_velocity_sets_the_cruise_speed(sdk_bus):
    sim, port, ph = sdk_bus
    assert ph.write4ByteTxRx(port, 1, 112, 200) == (0, 0)          # 45.8 rpm
    assert ph.write4ByteTxRx(port, 1, 116, 4000) == (0, 0)
    time.sleep(0.5)
    t, p = present_series(sim, 1, goal_time(sim, 1) + 0.05)
    assert len(t) > 20
    moving = (p > 50) & (p < 3950)
    slope = np.polyfit(t[moving], p[moving], 1)[0]
    assert slope == pytest.approx(200 * TICKS_PER_RPM_UNIT, rel=0.02)


def test_unlimited_profile_runs_at_the_models_no_load_speed(sdk_bus):
    sim, port, ph = sdk_bus
    assert ph.write4ByteTxRx(port, 1, 116, 4000) == (0, 0)
    settle(sim, 1)
    t, p = present_series(sim, 1, goal_time(sim, 1))
    moving = (p > 500) & (p < 3500)
    slope = np.polyfit(t[moving], p[moving], 1)[0]
    assert slope == pytest.approx(103 * 4096 / 60, rel=0.03)        # XL330-M288 no-load 103 rpm
    assert p[-1] == 4000


def test_profile_acceleration_ramps_the_speed(sdk_bus):
    sim, port, ph = sdk_bus
    assert ph.write4ByteTxRx(port, 1, 108, 20) == (0, 0)           # 4883 ticks/s^2
    assert ph.write4ByteTxRx(port, 1, 112, 300) == (0, 0)
    assert ph.write4ByteTxRx(port, 1, 116, 3000) == (0, 0)
    settle(sim, 1)
    t0 = goal_time(sim, 1)
    t, p = present_series(sim, 1, t0)
    early = (t - t0) < 0.9 * (300 * TICKS_PER_RPM_UNIT) / (20 * TICKS_PER_ACC_UNIT)
    accel = 2 * np.polyfit(t[early] - t0, p[early], 2)[0]
    assert accel == pytest.approx(20 * TICKS_PER_ACC_UNIT, rel=0.1)


def test_time_based_profile_arrives_after_the_profile_time(sdk_bus):
    sim, port, ph = sdk_bus
    assert ph.write1ByteTxRx(port, 1, 64, 0) == (0, 0)
    assert ph.write1ByteTxRx(port, 1, 10, 0x04) == (0, 0)          # Drive Mode: time-based profile
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (0, 0)
    assert ph.write4ByteTxRx(port, 1, 108, 100) == (0, 0)          # 100 ms acceleration
    assert ph.write4ByteTxRx(port, 1, 112, 600) == (0, 0)          # 600 ms in all
    assert ph.write4ByteTxRx(port, 1, 116, 1500) == (0, 0)
    settle(sim, 1)
    t, p = present_series(sim, 1, goal_time(sim, 1))
    arrival = t[np.argmax(p >= 1499)] - goal_time(sim, 1)
    assert arrival == pytest.approx(0.6, abs=0.03)


def test_hard_stop_holds_a_driven_servo_and_it_reports_not_moving(sdk_bus):
    sim, port, ph = sdk_bus
    assert ph.write4ByteTxRx(port, 2, 116, 3000) == (0, 0)
    time.sleep(0.6)
    assert sim.servo(2).present_position == 1500
    assert ph.read4ByteTxRx(port, 2, 132)[0] == 1500
    assert ph.read1ByteTxRx(port, 2, 122)[0] == 0
    assert ph.read2ByteTxRx(port, 2, 126)[0] == 1000      # XL430 Present Load: 100 %, stalled
    assert ph.read2ByteTxRx(port, 1, 126)[0] == 0         # XL330 Present Current: holding, at rest


def test_push_by_hand_is_seen_by_the_driver_only_with_torque_off(sdk_bus):
    sim, port, ph = sdk_bus
    sim.servo(1).push_by_hand(1000, speed=5000)
    time.sleep(0.3)
    assert ph.read4ByteTxRx(port, 1, 132)[0] == 0                   # torque on: the servo holds
    assert ph.write1ByteTxRx(port, 1, 64, 0) == (0, 0)
    sim.servo(1).push_by_hand(1000, speed=5000)
    time.sleep(0.4)
    assert ph.read4ByteTxRx(port, 1, 132)[0] == 1000
    sim.servo(2).push_by_hand(-800, speed=5000)                     # torque still on: nothing
    ph.write1ByteTxRx(port, 2, 64, 0)
    sim.servo(2).push_by_hand(2500, speed=8000)                     # limp, but the stop is at 1500
    time.sleep(0.4)
    assert ph.read4ByteTxRx(port, 2, 132)[0] == 1500


@pytest.mark.parametrize("kind, units_per_us", [("maestro", 4), ("ssc32", 1)])
def test_hobby_models_move_as_fast_as_calib_says(kind, units_per_us):
    # The simulator and calib each keep a table of hobby models (firmware_sim depends on nothing
    # in calib): the speeds must agree, or calibrate and stream would plan for a servo the
    # simulator does not simulate.
    from calib import models
    from firmware_sim.hobby import HOBBY_MODELS
    assert set(HOBBY_MODELS) == set(models.models_for(kind))
    specs = [SimServoSpec(id=ch, model=name) for ch, name in enumerate(HOBBY_MODELS)]
    with start_sim(kind, specs) as sim:
        for ch, name in enumerate(HOBBY_MODELS):
            assert sim.servo(ch).motion.v_max == pytest.approx(models.lookup(kind, name).no_load_speed), name
            assert sim.servo(ch).motion.deadband <= 10 * units_per_us        # docs/hardware.md: 5-10 us


def test_dynamixel_models_agree_with_calib_on_speed_and_range():
    from calib import models
    for name in models.models_for("dynamixel"):
        spec = models.lookup("dynamixel", name)
        protocol = spec.protocols[0]
        with start_sim("dynamixel", [SimServoSpec(id=1, model=name)], protocol=protocol) as sim:
            servo = sim.servo(1)
            assert servo.no_load_speed == pytest.approx(spec.no_load_speed), name
            assert (0, servo.info.position_max) == (spec.units_min, spec.units_max), name
            assert servo.get("Model Number") == spec.model_number, name
