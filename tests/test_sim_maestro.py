"""The simulated Pololu Maestro over the pty with pyserial: compact, Pololu and Mini SSC protocols,
speed and acceleration, errors for bad bytes (Maestro user's guide, docs/hardware.md)."""

from __future__ import annotations

import time

import pytest
import serial
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from firmware_sim import SimServoSpec, start_sim


def target(ch: int, value: int) -> bytes:
    return bytes([0x84, ch, value & 0x7F, value >> 7])


@pytest.fixture
def maestro():
    specs = [SimServoSpec(id=0, model="hobby", position=6000), SimServoSpec(id=2, model="hobby-fast", position=6000)]
    with start_sim("maestro", specs, baud=115200) as sim, serial.Serial(sim.port, 115200, timeout=0.5) as ser:
        yield sim, ser


def get_position(ser, ch: int) -> int:
    ser.write(bytes([0x90, ch]))
    reply = ser.read(2)
    assert len(reply) == 2
    return reply[0] | reply[1] << 8


def get_errors(ser) -> int:
    ser.write(b"\xa1")
    reply = ser.read(2)
    assert len(reply) == 2
    return reply[0] | reply[1] << 8


def wait_still(ser, timeout=3.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ser.write(b"\x93")
        if ser.read(1) == b"\x00":
            return
        time.sleep(0.02)
    raise AssertionError("still moving")


def test_set_target_example_and_get_position(maestro):
    sim, ser = maestro
    assert target(2, 6000) == bytes.fromhex("84 02 70 2E")       # the guide's 1500 us example
    ser.write(target(2, 7000))
    assert get_position(ser, 2) == 7000                           # speed 0: the pulse jumps
    time.sleep(0.3)
    # The horn follows the pulse (hobby-fast: 0.06 s/60 deg), within the deadband.
    assert abs(sim.servo(2).present_position - 7000) <= 8
    assert [r[1:] for r in sim.trace_rows() if r[2] == "goal"] == [(2, "goal", 7000)]


def test_speed_limits_the_pulse_ramp(maestro):
    sim, ser = maestro
    ser.write(bytes([0x87, 0, 10, 0]))            # 10 * 0.25 us / 10 ms = 1000 qus/s
    before = time.monotonic()
    ser.write(target(0, 7000))
    time.sleep(0.2)
    position = get_position(ser, 0)
    elapsed = time.monotonic() - before
    assert 6000 < position <= 6000 + 1000 * elapsed + 4
    ser.write(b"\x93")
    assert ser.read(1) == b"\x01"
    wait_still(ser)
    assert get_position(ser, 0) == 7000


def test_acceleration_ramps_the_speed(maestro):
    sim, ser = maestro
    ser.write(bytes([0x89, 0, 4, 0]))             # 4 * 1250 qus/s^2
    before = time.monotonic()
    ser.write(target(0, 8000))
    time.sleep(0.15)
    position = get_position(ser, 0)
    elapsed = time.monotonic() - before
    assert 6000 < position <= 6000 + 0.5 * 5000 * elapsed ** 2 + 4
    wait_still(ser)
    assert get_position(ser, 0) == 8000


def test_set_multiple_targets_and_go_home(maestro):
    sim, ser = maestro
    ser.write(bytes([0x9F, 3, 0]) + bytes([0x40, 0x2F, 0x00, 0x30, 0x10, 0x3A]))   # 6080, 6144, 7440
    assert [get_position(ser, ch) for ch in (0, 1, 2)] == [6080, 6144, 7440]
    ser.write(b"\xa2")
    # Home: where each servo started; channel 1 has no servo and started off.
    assert [get_position(ser, ch) for ch in (0, 1, 2)] == [6000, 0, 6000]


def test_targets_are_clamped_to_the_channel_range_and_zero_stops_pulses(maestro):
    sim, ser = maestro
    ser.write(target(0, 9000))
    assert get_position(ser, 0) == 8000
    ser.write(target(0, 1000))
    assert get_position(ser, 0) == 3968
    ser.write(target(0, 0))
    assert get_position(ser, 0) == 0
    assert not sim.servo(0).torque_enabled
    sim.servo(0).push_by_hand(5000, speed=20000)    # limp: a hand can move it
    time.sleep(0.2)
    assert sim.servo(0).present_position == 5000
    assert get_position(ser, 0) == 0                  # and the Maestro knows nothing about it


def test_pololu_protocol_addresses_device_12_only(maestro):
    sim, ser = maestro
    ser.write(bytes([0xAA, 12, 0x04, 0, 0x70, 0x2E + 1]))   # 6000 + 128 = 6128
    assert get_position(ser, 0) == 6128
    ser.write(bytes([0xAA, 13, 0x04, 0, 0x00, 0x30]))       # another device's command
    ser.write(bytes([0xAA, 12, 0x10, 0]))                   # Get Position, Pololu style
    reply = ser.read(2)
    assert reply[0] | reply[1] << 8 == 6128


def test_mini_ssc_maps_0_254_around_neutral(maestro):
    sim, ser = maestro
    ser.write(bytes([0xFF, 0, 127]))
    assert get_position(ser, 0) == 6000
    ser.write(bytes([0xFF, 0, 254]))
    assert get_position(ser, 0) == 6000 + 1905


def test_bad_bytes_set_the_protocol_error_and_the_parser_resynchronises(maestro):
    sim, ser = maestro
    assert get_errors(ser) == 0
    ser.write(b"\x05")                                      # a data byte with no command
    assert get_errors(ser) == 0x0010
    assert get_errors(ser) == 0                              # reading clears them
    ser.write(bytes([0x84, 0, 0x10]) + target(0, 6400))    # interrupted command, then a good one
    assert get_position(ser, 0) == 6400
    assert get_errors(ser) == 0x0010
    ser.write(target(30, 6000))                              # no channel 30 on a Mini Maestro 24
    assert get_errors(ser) == 0x0010
    ser.write(b"\xc3")                                       # unknown command
    assert get_errors(ser) == 0x0010
    assert get_position(ser, 0) == 6400


def test_brownout_resets_every_channel():
    with start_sim("maestro", [SimServoSpec(id=0, model="hobby", position=6000)], faults="brownout=0.2") as sim, \
            serial.Serial(sim.port, timeout=0.5) as ser:
        ser.write(target(0, 7000))
        assert get_position(ser, 0) == 7000
        time.sleep(0.3)
        assert get_position(ser, 0) == 6000                 # its start-up target again


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(junk=st.binary(min_size=1, max_size=200))
def test_random_junk_never_wedges_the_maestro(maestro, junk):
    sim, ser = maestro
    ser.write(junk)
    # A Mini SSC command swallows at most two following bytes, whatever they are, so of three
    # Get Moving State commands at least the last one is answered.
    ser.write(b"\x93\x93\x93")
    time.sleep(0.02)
    assert len(ser.read(ser.in_waiting or 1)) >= 1
    ser.reset_input_buffer()
    ser.write(bytes([0x90, 2]))
    assert len(ser.read(2)) == 2
