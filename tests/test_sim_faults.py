"""Faults on demand (docs/cli.md, Fault specs): parsing, seeded reproducibility, and each fault's
effect as the real dynamixel-sdk (or raw bytes) sees it."""

from __future__ import annotations

import time

import dynamixel_sdk as sdk
import pytest
import serial
from hypothesis import given, settings
from hypothesis import strategies as st

from animatronic.errors import ConfigError
from firmware_sim import SimServoSpec, parse_faults, start_sim
from firmware_sim.dynamixel.protocol2 import crc16
from firmware_sim.faults import FaultDice, FaultSpec

# The SDK waits `bytes x byte_time + 2 x LATENCY_TIMER + 2` ms for a reply. Its default, 16 ms
# (34 ms in all), is shorter than the scheduling stalls of a machine running several suites at
# once (measured up to ~90 ms with the simulator thread starved); 40 ms gives every reply 82 ms.
CLIENT_LATENCY_MS = 40

PING_1 = bytes.fromhex("FFFFFD0001030001194E")


@pytest.fixture(autouse=True)
def _client_timeouts(monkeypatch):
    monkeypatch.setattr(sdk.port_handler, "LATENCY_TIMER", CLIENT_LATENCY_MS)


def test_full_spec_parses():
    spec = parse_faults("seed=7, drop=0.1,corrupt=0.05,delay=12.5,unplug=2@3.5,overload=1@1,overheat=3@0.5,brownout=9")
    assert (spec.seed, spec.drop, spec.corrupt, spec.delay_ms) == (7, 0.1, 0.05, 12.5)
    assert [(f.kind, f.servo, f.at_s) for f in spec.timed] == [
        ("overheat", 3, 0.5), ("overload", 1, 1.0), ("unplug", 2, 3.5), ("brownout", None, 9.0)]


@pytest.mark.parametrize("text, words", [
    ("drop=1.5", ["drop=1.5", "between 0 and 1"]),
    ("corrupt=x", ["corrupt=x", "not a number"]),
    ("delay=-3", ["delay=-3", ">= 0"]),
    ("unplug=2", ["unplug=2", "ID@SECONDS"]),
    ("unplug=a@1", ["unplug=a@1", "integer"]),
    ("overload=1@soon", ["overload=1@soon", "seconds"]),
    ("seed=1.5", ["seed=1.5", "integer"]),
    ("late=0.5", ["late=0.5", "late=P@MS"]),
    ("late=2@10", ["late", "between 0 and 1"]),
    ("late=0.5@-1", ["late=0.5@-1", ">= 0"]),
    ("wobble=1", ["wobble", "unknown fault"]),
    ("drop", ["drop", "key=value"]),
])
def test_bad_specs_are_one_line_config_errors(text, words):
    with pytest.raises(ConfigError) as err:
        parse_faults(text)
    message = str(err.value)
    assert "\n" not in message and message.startswith("--faults: ")
    for word in words:
        assert word in message


def test_faults_naming_a_missing_servo_are_refused():
    with pytest.raises(ConfigError, match="no servo 9 on the bus"):
        start_sim("dynamixel", [SimServoSpec(id=1)], faults="unplug=9@1")


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), drop=st.floats(0, 1), corrupt=st.floats(0, 1))
def test_same_seed_same_fate_for_every_packet(seed, drop, corrupt):
    spec = FaultSpec(seed=seed, drop=drop, corrupt=corrupt)
    packets = [bytes([i % 256] * (5 + i % 7)) for i in range(40)]
    dice_a, dice_b = FaultDice(spec), FaultDice(spec)
    first = [dice_a.apply(p) for p in packets]
    assert first == [dice_b.apply(p) for p in packets]
    for (out, _), original in zip(first, packets):
        if out is not None:   # a corrupted packet differs in exactly one byte
            assert len(out) == len(original) and sum(a != b for a, b in zip(out, original)) <= 1


def patient_port(path: str) -> sdk.PortHandler:
    """The SDK's port with a reply timeout of ~200 ms (its default is ~34 ms): a simulator starved
    of CPU answering late must not pass for a dropped reply, nor its late reply for the next one."""
    from animatronic.bus.dynamixel_port import PortHandler
    port = PortHandler(path)
    port.latency_ms = 100.0
    port.openPort()
    return port


def ping_pattern(seed: int, n: int = 30) -> list[int]:
    with start_sim("dynamixel", [SimServoSpec(id=1)], faults=f"seed={seed},drop=0.4") as sim:
        port = patient_port(sim.port)
        ph = sdk.PacketHandler(2.0)
        pattern = [ph.ping(port, 1)[1] for _ in range(n)]
        port.closePort()
        assert sim.wire.dice.dropped == pattern.count(sdk.COMM_RX_TIMEOUT)
        return pattern


def test_dropped_replies_are_reproducible_from_the_seed():
    a, b = ping_pattern(11), ping_pattern(11)
    assert a == b
    assert set(a) == {sdk.COMM_SUCCESS, sdk.COMM_RX_TIMEOUT}
    assert a != ping_pattern(12)


def test_corrupted_replies_fail_the_crc_or_the_framing():
    with start_sim("dynamixel", [SimServoSpec(id=1)], faults="seed=3,corrupt=1") as sim:
        port = sdk.PortHandler(sim.port)
        port.openPort()
        ph = sdk.PacketHandler(2.0)
        results = [ph.read4ByteTxRx(port, 1, 132)[1] for _ in range(10)]
        assert sdk.COMM_SUCCESS not in results
        assert sdk.COMM_RX_CORRUPT in results
        port.closePort()
    with start_sim("dynamixel", [SimServoSpec(id=1)], faults="seed=3,corrupt=1") as sim, \
            serial.Serial(sim.port, timeout=0.2) as ser:
        head = bytes.fromhex("FFFFFD000107005500B00426")        # model 1200 = 0x04B0, firmware 0x26
        crc = crc16(head)
        good = head + bytes([crc & 0xFF, crc >> 8])
        ser.write(PING_1)
        reply = ser.read(14)
        assert len(reply) == 14 and sum(a != b for a, b in zip(reply, good)) == 1


def test_late_parses_and_keeps_the_drop_and_corrupt_pattern():
    spec = parse_faults("seed=4,drop=0.3,corrupt=0.2,late=0.25@40")
    assert (spec.late, spec.late_ms) == (0.25, 40.0) and not spec.empty
    packets = [bytes([i % 256] * 4) for i in range(200)]
    without = FaultDice(FaultSpec(seed=4, drop=0.3, corrupt=0.2))
    with_late = FaultDice(spec)
    plain = [without.apply(p) for p in packets]
    late = [with_late.apply(p) for p in packets]
    assert [out for out, _ in plain] == [out for out, _ in late]
    held = [d for (_, d) in late if d > 0]
    assert 20 < len(held) == with_late.delayed and all(d == 0.040 for d in held)


def test_a_late_reply_holds_back_the_ones_behind_it():
    # A serial line never reorders bytes: Get Position replies (one packet per channel) come in
    # the order they were asked, the late ones delaying the rest, as an adapter's buffer would.
    pulses = [4000, 6000, 8000]
    with start_sim("maestro", [SimServoSpec(id=c, model="hobby", position=p) for c, p in enumerate(pulses)],
                   faults="seed=1,late=0.3@30") as sim, serial.Serial(sim.port, timeout=3.0) as ser:
        rounds = 20
        ser.write(bytes([0x90, 0, 0x90, 1, 0x90, 2]) * rounds)
        reply = ser.read(6 * rounds)
        assert sim.wire.dice.delayed > 0
    assert reply == b"".join(p.to_bytes(2, "little") for p in pulses) * rounds


def test_delayed_replies_come_late():
    with start_sim("dynamixel", [SimServoSpec(id=1)], faults="delay=80") as sim, \
            serial.Serial(sim.port, timeout=0.5) as ser:
        before = time.monotonic()
        ser.write(PING_1)
        assert len(ser.read(14)) == 14
        assert time.monotonic() - before >= 0.080


def test_unplug_at_a_time_silences_and_freezes_the_servo():
    specs = [SimServoSpec(id=1, position=1000), SimServoSpec(id=2)]
    with start_sim("dynamixel", specs, faults="unplug=1@0.3") as sim:
        port = sdk.PortHandler(sim.port)
        port.openPort()
        ph = sdk.PacketHandler(2.0)
        assert ph.write1ByteTxRx(port, 1, 64, 1) == (0, 0)
        assert ph.write4ByteTxRx(port, 1, 112, 10) == (0, 0)        # slow: 156 ticks/s
        assert ph.write4ByteTxRx(port, 1, 116, 3000) == (0, 0)
        while sim.now() < 0.35:
            time.sleep(0.01)
        assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT
        assert ph.ping(port, 2)[1] == sdk.COMM_SUCCESS
        frozen = sim.servo(1).present_position
        assert 1000 < frozen < 1000 + 0.35 * 160
        time.sleep(0.1)
        assert sim.servo(1).present_position == frozen
        assert (1, "unplug", 1) in [r[1:] for r in sim.trace_rows()]
        sim.trigger("replug", 1)
        time.sleep(0.1)                                             # boot time
        assert ph.ping(port, 1)[1] == sdk.COMM_SUCCESS
        assert ph.read1ByteTxRx(port, 1, 64)[0] == 0                # came back up with torque off
        port.closePort()


def test_overload_at_a_time_raises_the_alert():
    with start_sim("dynamixel", [SimServoSpec(id=4, model="XL430-W250-T")], faults="overload=4@0.2") as sim:
        port = sdk.PortHandler(sim.port)
        port.openPort()
        ph = sdk.PacketHandler(2.0)
        assert ph.write1ByteTxRx(port, 4, 64, 1) == (0, 0)
        while sim.now() < 0.25:
            time.sleep(0.01)
        assert ph.read1ByteTxRx(port, 4, 70) == (0x20, sdk.COMM_SUCCESS, 0x80)
        assert ph.read1ByteTxRx(port, 4, 64) == (0, sdk.COMM_SUCCESS, 0x80)
        port.closePort()


def test_brownout_resets_ram_but_keeps_eeprom():
    with start_sim("dynamixel", [SimServoSpec(id=1), SimServoSpec(id=2)], faults="brownout=0.3") as sim:
        port = patient_port(sim.port)
        ph = sdk.PacketHandler(2.0)
        for ident in (1, 2):
            assert ph.write1ByteTxRx(port, ident, 9, 0) == (0, 0)     # EEPROM: Return Delay Time
            assert ph.write1ByteTxRx(port, ident, 65, 1) == (0, 0)    # RAM: LED
            assert ph.write1ByteTxRx(port, ident, 64, 1) == (0, 0)    # RAM: Torque Enable
        while sim.now() < 0.45:
            time.sleep(0.01)
        for ident in (1, 2):
            assert ph.read1ByteTxRx(port, ident, 64) == (0, sdk.COMM_SUCCESS, 0)
            assert ph.read1ByteTxRx(port, ident, 65)[0] == 0
            assert ph.read1ByteTxRx(port, ident, 9)[0] == 0
        assert not sim.servo(1).torque_enabled
        port.closePort()
