"""The Feetech firmware, byte by byte against the protocol facts (docs/hardware.md, "Feetech bus servos").

Packets are written by hand here (never by an SDK): the framing and checksum, every instruction,
both byte orders (STS little-endian, SCS big-endian), sign-magnitude values, the status byte's
error bits, broadcast rules, Response_Status_Level, the EEPROM Lock across a power cycle.
"""

from __future__ import annotations

import os
import select
import time

import pytest

from animatronic.errors import ConfigError
from firmware_sim import SimServoSpec, start_sim
from firmware_sim.feetech.servo import decode, encode


def chk(body: bytes) -> int:
    return ~sum(body) & 0xFF


def pkt(ident: int, inst: int, params: bytes = b"") -> bytes:
    body = bytes([ident, len(params) + 2, inst]) + params
    return b"\xff\xff" + body + bytes([chk(body)])


class Line:
    """The host end of the simulator's pty, raw bytes in and out."""

    def __init__(self, path: str) -> None:
        import termios
        import tty
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self.fd, termios.TCSANOW)

    def send(self, data: bytes) -> None:
        os.write(self.fd, data)

    def recv(self, wait_s: float = 0.15) -> bytes:
        out = b""
        deadline = time.monotonic() + wait_s
        while (left := deadline - time.monotonic()) > 0:
            r, _, _ = select.select([self.fd], [], [], left)
            if r:
                out += os.read(self.fd, 4096)
        return out

    def ask(self, data: bytes, wait_s: float = 0.15) -> bytes:
        self.send(data)
        return self.recv(wait_s)

    def close(self) -> None:
        os.close(self.fd)


@pytest.fixture
def sts():
    with start_sim("feetech", [SimServoSpec(id=1, model="STS3215", position=2048),
                               SimServoSpec(id=2, model="STS3215", position=1000)]) as sim:
        line = Line(sim.port)
        yield sim, line
        line.close()


@pytest.fixture
def scs():
    with start_sim("feetech", [SimServoSpec(id=1, model="SCS0009", position=512),
                               SimServoSpec(id=2, model="SCS0009", position=300)]) as sim:
        line = Line(sim.port)
        yield sim, line
        line.close()


def test_the_document_s_example_packets_are_what_this_framing_builds():
    assert pkt(1, 0x01) == bytes.fromhex("ffff010201fb")
    assert pkt(1, 0x02, bytes([3, 2])) == bytes.fromhex("ffff0104020302f3")
    assert pkt(1, 0x03, bytes([42, 0x00, 0x08])) == bytes.fromhex("ffff0105032a0008c4")
    assert pkt(0xFE, 0x83, bytes([42, 2, 1, 0xE8, 0x03, 2, 0xB8, 0x0B])) == \
        bytes.fromhex("fffffe0a832a0201e80302b80b97")


def test_ping_answers_with_an_empty_status_and_read_gives_the_model_bytes(sts):
    sim, line = sts
    assert line.ask(pkt(1, 0x01)) == bytes.fromhex("ffff010200fc")
    # Model number at 3-4: STS3215 stores 09 03 (777 little-endian).
    assert line.ask(pkt(1, 0x02, bytes([3, 2]))) == pkt(1, 0x00, bytes([0x09, 0x03]))
    assert line.ask(pkt(7, 0x01)) == b""                       # nobody has id 7


def test_sts_is_little_endian_and_scs_big_endian(sts, scs):
    _, line = sts
    line.ask(pkt(1, 0x03, bytes([42, 0x00, 0x08])))            # Goal_Position = 0x0800 = 2048
    sim_sts = sts[0]
    assert sim_sts.servo(1).get("Goal_Position") == 2048
    sim_scs, line2 = scs
    assert line2.ask(pkt(1, 0x02, bytes([3, 2]))) == pkt(1, 0x00, bytes([0x05, 0x04]))  # 1284 BE
    line2.ask(pkt(1, 0x03, bytes([42, 0x01, 0x2C])))           # 0x012C = 300, high byte first
    assert sim_scs.servo(1).get("Goal_Position") == 300
    reply = line2.ask(pkt(2, 0x02, bytes([56, 2])))
    assert reply == pkt(2, 0x00, (300).to_bytes(2, "big"))


def test_sign_magnitude_never_twos_complement():
    assert encode(-100, 2, False, 15) == (0x8064).to_bytes(2, "little")
    assert decode((0x8064).to_bytes(2, "little"), False, 15) == -100
    assert encode(-5, 2, True, 11) == bytes([0x08, 0x05])      # Homing_Offset: sign in bit 11
    assert decode(bytes([0x08, 0x05]), True, 11) == -5


def test_write_is_acknowledged_and_clamped_into_the_position_limits(sts):
    sim, line = sts
    assert line.ask(pkt(1, 0x03, bytes([40, 1]))) == pkt(1, 0x00)     # torque on: status, no params
    line.ask(pkt(1, 0x03, bytes([9, 0x00, 0x07, 0x00, 0x09])))        # limits 1792..2304
    line.ask(pkt(1, 0x03, bytes([42, 0xFF, 0x0F])))                   # 4095 -> clamped to 2304
    assert sim.servo(1).get("Goal_Position") == 2304
    time.sleep(0.3)
    assert abs(sim.servo(1).present_position - 2304) <= 1
    # A negative goal (sign bit 15) is below any position limit: clamped to the lower one.
    line.ask(pkt(1, 0x03, bytes([42, 0x64, 0x80])))
    assert sim.servo(1).get("Goal_Position") == 1792


def test_reg_write_waits_for_action(sts):
    sim, line = sts
    line.ask(pkt(1, 0x03, bytes([40, 1])))
    assert line.ask(pkt(1, 0x04, bytes([42]) + (1500).to_bytes(2, "little"))) == pkt(1, 0x00)
    assert sim.servo(1).get("Goal_Position") == 2048
    assert line.ask(pkt(0xFE, 0x05)) == b""                           # ACTION to all: no reply
    assert sim.servo(1).get("Goal_Position") == 1500


def test_sync_write_sets_each_servo_and_gets_no_reply(sts):
    sim, line = sts
    for i in (1, 2):
        line.ask(pkt(i, 0x03, bytes([40, 1])))
    frame = bytes.fromhex("fffffe0a832a0201e80302b80b97")             # {1: 1000, 2: 3000}
    assert line.ask(frame) == b""
    assert sim.servo(1).get("Goal_Position") == 1000 and sim.servo(2).get("Goal_Position") == 3000


def test_sync_read_replies_one_status_per_servo_in_the_listed_order_past_a_silent_one(sts):
    sim, line = sts
    sim.trigger("unplug", 1)
    reply = line.ask(pkt(0xFE, 0x82, bytes([56, 2, 2, 1, 2])))        # ids 2, 1 (gone), 2 again
    one = pkt(2, 0x00, (1000).to_bytes(2, "little"))
    assert reply == one + one


def test_scs_firmware_does_not_answer_sync_read(scs):
    _, line = scs
    assert line.ask(pkt(0xFE, 0x82, bytes([56, 2, 1, 2]))) == b""


def test_broadcast_ping_is_answered_on_sts_only_and_nothing_else_broadcast_is(sts, scs):
    _, line = sts
    assert line.ask(pkt(0xFE, 0x01)) == pkt(1, 0x00) + pkt(2, 0x00)
    assert line.ask(pkt(0xFE, 0x03, bytes([40, 0]))) == b""
    assert line.ask(pkt(0xFE, 0x02, bytes([56, 2]))) == b""
    _, line2 = scs
    assert line2.ask(pkt(0xFE, 0x01)) == b""


def test_response_status_level_0_answers_only_read_and_ping(sts):
    _, line = sts
    assert line.ask(pkt(1, 0x03, bytes([8, 0]))) == pkt(1, 0x00)      # the write that sets it answers
    assert line.ask(pkt(1, 0x03, bytes([40, 1]))) == b""
    assert line.ask(pkt(1, 0x01)) == pkt(1, 0x00)
    assert line.ask(pkt(1, 0x02, bytes([40, 1]))) == pkt(1, 0x00, b"\x01")


def test_a_bad_checksum_is_ignored_and_a_partial_packet_does_not_wedge_the_bus(sts):
    sim, line = sts
    bad = bytearray(pkt(1, 0x01))
    bad[-1] ^= 0x55
    assert line.ask(bytes(bad)) == b""
    line.send(b"\xff\xff\x01\x04\x02")                               # never completed
    time.sleep(0.05)
    assert line.ask(pkt(1, 0x01)) == pkt(1, 0x00)


@pytest.mark.parametrize("kind, bit, cuts_torque", [("voltage", 0x01, False), ("angle", 0x02, False),
                                                    ("overheat", 0x04, True), ("current", 0x08, True),
                                                    ("overload", 0x20, True)])
def test_hardware_errors_set_the_status_byte_of_every_reply(sts, kind, bit, cuts_torque):
    sim, line = sts
    line.ask(pkt(1, 0x03, bytes([40, 1])))
    sim.servo(1).raise_hardware_error(kind)
    assert line.ask(pkt(1, 0x01)) == pkt(1, bit)
    assert line.ask(pkt(1, 0x02, bytes([65, 1]))) == pkt(1, bit, bytes([bit]))   # Status register
    assert line.ask(pkt(1, 0x02, bytes([40, 1]))) == pkt(1, bit, bytes([0 if cuts_torque else 1]))
    assert line.ask(pkt(2, 0x01)) == pkt(2, 0x00)                    # the other servo is fine


def test_eeprom_written_while_locked_takes_effect_but_a_power_cycle_restores_it(sts):
    sim, line = sts
    assert sim.servo(1).get("Lock") == 1
    line.ask(pkt(1, 0x03, bytes([7, 0])))                             # Return_Delay_Time 0, locked
    assert sim.servo(1).get("Return_Delay_Time") == 0
    line.ask(pkt(2, 0x03, bytes([55, 0])))                            # servo 2: unlock first
    line.ask(pkt(2, 0x03, bytes([7, 0])))
    line.ask(pkt(2, 0x03, bytes([55, 1])))
    sim.trigger("brownout")
    time.sleep(0.1)
    assert sim.servo(1).get("Return_Delay_Time") == 250               # lost: it was locked
    assert sim.servo(2).get("Return_Delay_Time") == 0                 # kept: written unlocked
    assert not sim.servo(1).torque_enabled


def test_torque_enable_128_calls_the_present_position_2048(sts):
    sim, line = sts
    line.ask(pkt(2, 0x03, bytes([40, 128])))
    assert sim.servo(2).present_position == 2048 and sim.servo(2).get("Homing_Offset") == 1000 - 2048
    assert sim.servo(2).torque_enabled


def test_goal_velocity_limits_the_speed_and_0_is_the_motor_s_own(sts):
    sim, line = sts
    s = sim.servo(1)
    line.ask(pkt(1, 0x03, bytes([46]) + (500).to_bytes(2, "little")))   # 500 steps/s (1 step/s units)
    line.ask(pkt(1, 0x03, bytes([40, 1])))
    line.send(pkt(1, 0x03, bytes([42]) + (3048).to_bytes(2, "little")))
    t0 = sim.now()
    time.sleep(0.2)
    with sim.lock:
        moved, dt = s.present_position - 2048, sim.now() - t0
    assert 0.85 * 500 <= moved / dt <= 500 * 1.01, moved / dt
    line.ask(pkt(1, 0x03, bytes([46, 0, 0])))                         # 0: the motor's own speed
    time.sleep(0.5)
    assert s.present_position == 3048


def test_acceleration_ramps_in_100_steps_per_s2_units(sts):
    sim, line = sts
    s = sim.servo(1)
    line.ask(pkt(1, 0x03, bytes([41, 10])))                           # 1000 steps/s^2
    line.ask(pkt(1, 0x03, bytes([40, 1])))
    line.send(pkt(1, 0x03, bytes([42]) + (4000).to_bytes(2, "little")))
    t0 = sim.now()
    time.sleep(0.3)
    with sim.lock:
        moved, dt = s.present_position - 2048, sim.now() - t0
    # From rest at 1000 steps/s^2: 0.5 a t^2 (the motor's 3072 steps/s is not reached in 0.3 s).
    assert 0.8 * 500 * dt * dt <= moved <= 500 * dt * dt * 1.05, (moved, dt)


def test_the_simulator_refuses_mixed_families_and_unknown_models():
    with pytest.raises(ConfigError, match="mix STS and SCS"):
        start_sim("feetech", [SimServoSpec(id=1, model="STS3215"), SimServoSpec(id=2, model="SCS0009")])
    with pytest.raises(ConfigError, match="unknown Feetech model 'XL330-M288-T'"):
        start_sim("feetech", [SimServoSpec(id=1, model="XL330-M288-T")])
    with pytest.raises(ConfigError, match="--baud 9600: not a Feetech baud"):
        start_sim("feetech", [SimServoSpec(id=1, model="STS3215")], baud=9600)
    with pytest.raises(ConfigError, match="--protocol scs: the models given speak sts"):
        start_sim("feetech", [SimServoSpec(id=1, model="STS3215")], protocol="scs")


def test_a_scenario_file_of_a_feetech_bus(tmp_path):
    from firmware_sim.scenario import load_scenario
    path = tmp_path / "s.yaml"
    path.write_text("kind: feetech\nprotocol: scs\nservos:\n  - {id: 3, position: 400}\n"
                    "events:\n  - {at: 0.1, fault: overload, id: 3}\n")
    sc = load_scenario(path)
    assert (sc.kind, sc.protocol) == ("feetech", "scs")
    assert [(s.id, s.model, s.position) for s in sc.servos] == [(3, "SCS0009", 400)]   # the SCS default
    with start_sim("feetech", sc.servos, protocol=sc.protocol, events=sc.timed_actions()) as sim:
        time.sleep(0.3)
        assert sim.servo(3).error_bits == 0x20 and not sim.servo(3).torque_enabled
