"""The simulated SSC-32 over the pty with pyserial: group moves with T and S, Q, QP, pulse off,
VER, and what happens to lines it cannot read (SSC-32U user guide, docs/hardware.md)."""

from __future__ import annotations

import time

import pytest
import serial
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from firmware_sim import SimServoSpec, start_sim


@pytest.fixture
def ssc():
    specs = [SimServoSpec(id=0, model="hobby", position=1500), SimServoSpec(id=1, model="hobby", position=1500),
             SimServoSpec(id=5, model="hobby-fast", position=1500)]
    with start_sim("ssc32", specs, baud=115200) as sim, serial.Serial(sim.port, 115200, timeout=0.5) as ser:
        yield sim, ser


def qp(ser, *channels: int) -> list[int]:
    ser.write(("".join(f"QP{c} " for c in channels)).encode() + b"\r")
    reply = ser.read(len(channels))
    assert len(reply) == len(channels)
    return [10 * b for b in reply]


def query(ser) -> bytes:
    ser.write(b"Q\r")
    return ser.read(1)


def wait_done(ser, timeout=3.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if query(ser) == b".":
            return
        time.sleep(0.02)
    raise AssertionError("move never finished")


def test_move_without_time_is_immediate_and_qp_reports_pw_over_10(ssc):
    sim, ser = ssc
    ser.write(b"#0P1800\r")
    assert qp(ser, 0) == [1800]
    assert query(ser) == b"."
    time.sleep(0.3)
    assert abs(sim.servo(0).present_position - 1800) <= 5      # the horn followed, within the deadband


def test_group_move_with_t_starts_and_ends_together(ssc):
    sim, ser = ssc
    ser.write(b"#0P1000 #1P2500 T800\r")
    assert query(ser) == b"+"
    time.sleep(0.3)
    p0, p1 = qp(ser, 0, 1)
    progress0, progress1 = (1500 - p0) / 500, (p1 - 1500) / 1000
    assert 0 < progress0 < 1 and progress0 == pytest.approx(progress1, abs=0.03)
    wait_done(ser)
    assert qp(ser, 0, 1) == [1000, 2500]
    rows = [r[1:] for r in sim.trace_rows() if r[2] in ("goal", "time_ms")]
    assert rows == [(0, "goal", 1000), (1, "goal", 2500), (0, "time_ms", 800), (1, "time_ms", 800)]


def test_speed_sets_the_duration_and_the_slowest_channel_sets_the_group(ssc):
    sim, ser = ssc
    before = time.monotonic()
    ser.write(b"#0P2000S1000 #1P1600\r")          # 500 us at 1000 us/s: 0.5 s for both
    time.sleep(0.2)
    p0, p1 = qp(ser, 0, 1)
    elapsed = time.monotonic() - before
    assert 1500 < p0 <= 1500 + 1000 * elapsed + 10
    assert (p0 - 1500) / 500 == pytest.approx((p1 - 1500) / 100, abs=0.15)
    wait_done(ser)
    assert qp(ser, 0, 1) == [2000, 1600]


def test_pulse_width_is_clamped_and_p0_stops_the_pulses(ssc):
    sim, ser = ssc
    ser.write(b"#5P3000\r")
    assert qp(ser, 5) == [2500]
    ser.write(b"#5P0\r")
    assert qp(ser, 5) == [0]
    assert not sim.servo(5).torque_enabled
    sim.servo(5).push_by_hand(1200, speed=5000)
    time.sleep(0.2)
    assert sim.servo(5).present_position == 1200
    ser.write(b"#5P1700\r")                        # pulses back on: straight to the target
    assert qp(ser, 5) == [1700]


def test_version_line(ssc):
    sim, ser = ssc
    ser.write(b"VER\r")
    assert ser.read_until(b"\r") == b"SSC32-V2.50USB\r"


@pytest.mark.parametrize("line", [b"#0X1900\r", b"#40P1900\r", b"P1900\r", b"#0P1900 T\r", b"#0P1900\x1b\r"])
def test_lines_it_cannot_read_move_nothing(ssc, line):
    sim, ser = ssc
    ser.write(line)
    assert qp(ser, 0) == [1500]
    assert not [r for r in sim.trace_rows() if r[2] == "goal"]


def test_junk_bytes_are_dropped_and_the_next_line_works(ssc):
    sim, ser = ssc
    ser.write(bytes(range(0, 32)) + bytes(range(128, 256)) + b"\r")
    ser.write(b"#1P1234\r")
    assert qp(ser, 1) == [1230]


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(junk=st.binary(min_size=1, max_size=200))
def test_random_junk_never_wedges_the_ssc32(ssc, junk):
    sim, ser = ssc
    ser.write(junk + b"\x1b\r")                       # ESC cancels whatever line the junk left open
    time.sleep(0.02)
    ser.reset_input_buffer()
    ser.write(b"QP5\r")
    assert len(ser.read(1)) == 1
