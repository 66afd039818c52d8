"""The Feetech driver (animatronic.bus.feetech) against the simulated servos, STS and SCS.

One sync write per frame, telemetry by SYNC_READ (STS) or in turn within the budget (SCS), the
status byte's error bits and silence as faults naming the servo, a reset found by its torque,
speed and acceleration units, the byte order never taken from the SDK's process-wide switch.
"""

from __future__ import annotations

import re
import time

import pytest

from animatronic.bus.base import BusFault
from animatronic.bus.feetech import FeetechBus
from animatronic.errors import BusError
from firmware_sim import SimServoSpec, start_sim

NAMES = {1: "jaw", 2: "upper_lip", 3: "lower_lip"}
FAMILIES = {"sts": ("STS3215", 2048, 777), "scs": ("SCS0009", 512, 1284)}


@pytest.fixture(params=sorted(FAMILIES))
def fbus(request):
    model, centre, _ = FAMILIES[request.param]
    with start_sim("feetech", [SimServoSpec(id=i, model=model, position=centre) for i in NAMES]) as sim:
        bus = FeetechBus(sim.port, 1_000_000, request.param, NAMES)
        try:
            yield request.param, sim, bus
        finally:
            bus.close()


def test_ping_reads_the_model_number_in_the_bus_s_byte_order(fbus):
    family, sim, bus = fbus
    number = FAMILIES[family][2]
    assert bus.ping([1, 2, 3, 9]) == {1: number, 2: number, 3: number, 9: None}


def test_two_families_in_one_process_whatever_the_sdk_s_global_byte_order():
    from scservo_sdk import scservo_def
    saved = scservo_def.SCS_END
    specs = {"sts": [SimServoSpec(id=1, model="STS3215", position=2048)],
             "scs": [SimServoSpec(id=1, model="SCS0009", position=512)]}
    try:
        with start_sim("feetech", specs["sts"]) as a, start_sim("feetech", specs["scs"]) as b:
            sts, scs = FeetechBus(a.port, 1_000_000, "sts"), FeetechBus(b.port, 1_000_000, "scs")
            try:
                for end in (0, 1):
                    scservo_def.SCS_END = end          # what another PacketHandler(end) would do
                    assert sts.ping([1]) == {1: 777} and scs.ping([1]) == {1: 1284}
                    sts.set_torque([1], True)
                    scs.set_torque([1], True)
                    sts.write_goals({1: 2100 + end})
                    scs.write_goals({1: 600 + end})
                    time.sleep(0.3)               # both arrive (a few steps from the last goal)
                    assert a.servo(1).goal_position == 2100 + end and b.servo(1).goal_position == 600 + end
                    assert sts.read_positions([1]) == {1: a.servo(1).present_position}
                    assert scs.read_positions([1]) == {1: b.servo(1).present_position}
            finally:
                sts.close()
                scs.close()
    finally:
        scservo_def.SCS_END = saved


def test_one_sync_write_per_frame_sets_every_goal(fbus):
    family, sim, bus = fbus
    bus.set_torque(NAMES, True)
    before = sim.device.packets
    goals = {1: 2100, 2: 1990, 3: 2300} if family == "sts" else {1: 520, 2: 500, 3: 560}
    bus.write_goals(goals)
    time.sleep(0.05)
    assert sim.device.packets - before == 1
    assert {i: sim.servo(i).goal_position for i in NAMES} == goals


def test_torque_and_lock_and_the_streaming_settings(fbus):
    family, sim, bus = fbus
    assert all(sim.servo(i).get("Return_Delay_Time") == 250 for i in NAMES)   # factory 500 us
    bus.prepare_streaming(NAMES, 100.0)
    assert all(sim.servo(i).get("Return_Delay_Time") == 0 for i in NAMES)
    bus.set_torque(NAMES, True)
    assert all(sim.servo(i).torque_enabled and sim.servo(i).get("Lock") == 1 for i in NAMES)
    bus.set_torque([2], False)
    assert not sim.servo(2).torque_enabled and sim.servo(2).get("Lock") == 1


def test_speed_and_acceleration_for_the_gentle_moves_and_none_for_the_stream(fbus):
    family, sim, bus = fbus
    bus.set_speed([1], 400.0)
    s = sim.servo(1)
    if family == "sts":
        assert s.get("Goal_Velocity") == 400                  # 1 step/s per unit
        assert s.get("Acceleration") == 20                    # 400 steps/s within 0.2 s, 100 steps/s^2 units
    else:
        assert s.get("Goal_Velocity") == round(400 / (0.059 * 1024 * 360 / 300 / 60))
        assert not s.has("Acceleration")
    bus.set_speed([1], None)
    assert s.get("Goal_Velocity") == 0 and (family == "scs" or s.get("Acceleration") == 0)


def test_position_limits_are_read_from_the_servo(fbus):
    family, sim, bus = fbus
    top = 4095 if family == "sts" else 1023
    assert bus.read_position_limits([1, 2, 9]) == {1: (0, top), 2: (0, top)}


def test_silent_servo_is_reported_after_consecutive_misses_and_others_still_read(fbus):
    family, sim, bus = fbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    sim.trigger("unplug", 2)
    with pytest.raises(BusFault) as err:
        for frame in range(0, 3000, 10):
            bus.service(frame)
            time.sleep(0.01)
    assert err.value.servo_id == 2 and not err.value.answering and err.value.kind == "silent"
    m = re.fullmatch(r"servo 'upper_lip' \(id 2\): stopped answering \((\d+) telemetry reads without a reply\)",
                     str(err.value))
    assert m and int(m.group(1)) >= 5
    centre = FAMILIES[family][1]
    assert bus.read_positions([1, 3]) == {1: centre, 3: centre}


@pytest.mark.parametrize("kind, words", [("overload", "overload (status 0x20)"),
                                         ("overheat", "overheating (status 0x04)"),
                                         ("voltage", "input voltage error (status 0x01)"),
                                         ("angle", "angle sensor error (status 0x02)"),
                                         ("current", "overcurrent (status 0x08)")])
def test_every_status_error_bit_is_a_hardware_fault_naming_the_servo(fbus, kind, words):
    family, sim, bus = fbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    sim.servo(3).raise_hardware_error(kind)
    with pytest.raises(BusFault) as err:
        for frame in range(0, 400, 10):   # SCS reads one servo in turn per telemetry slot
            bus.service(frame)
            time.sleep(0.01)
    assert err.value.servo_id == 3 and err.value.kind == "hardware"
    assert str(err.value) == f"servo 'lower_lip' (id 3): {words}"


def test_reset_is_detected_by_torque_off(fbus):
    family, sim, bus = fbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    sim.trigger("brownout")
    with pytest.raises(BusFault, match=r"torque switched off by the servo") as err:
        for frame in range(0, 3000, 10):      # every 5th telemetry read checks Torque_Enable
            bus.service(frame)
            time.sleep(0.01)
    assert err.value.kind == "reset"


def test_sts_telemetry_does_not_block_the_frame_and_is_collected_before_the_next_write():
    with start_sim("feetech", [SimServoSpec(id=i, model="STS3215", position=2048) for i in NAMES]) as sim:
        bus = FeetechBus(sim.port, 1_000_000, "sts", NAMES)
        try:
            bus.prepare_streaming(NAMES, 100.0)
            bus.set_torque(NAMES, True)
            assert bus.service(0) is None                   # requested, not waited for
            time.sleep(0.01)
            bus.write_goals({1: 2048, 2: 2048, 3: 2048})    # collects the replies first
            assert bus.service(1) == {1: 2048, 2: 2048, 3: 2048}
            assert bus.telemetry_stats()["missing_replies"] == 0
        finally:
            bus.close()


def test_scs_reads_in_turn_as_many_servos_as_the_budget_allows():
    with start_sim("feetech", [SimServoSpec(id=i, model="SCS0009", position=512) for i in NAMES]) as sim:
        bus = FeetechBus(sim.port, 1_000_000, "scs", NAMES)
        try:
            bus.prepare_streaming(NAMES, 100.0)
            one = bus.read_estimate_s(1, 2)
            assert bus.service(0, budget_s=1.5 * one) == {1: 512}          # room for one
            assert bus.service(10, budget_s=1.5 * one) == {2: 512}         # the next in turn
            assert bus.service(20, budget_s=10 * one) == {3: 512, 1: 512, 2: 512}
        finally:
            bus.close()


def test_bauds_the_sdk_cannot_open_and_ports_that_do_not_open():
    with pytest.raises(BusError, match=r"^bus.baud: 76800 is not a baud rate feetech-servo-sdk opens"):
        FeetechBus("/dev/does-not-exist", 76800)
    with pytest.raises(BusError, match=r"^bus.protocol: 'sms' is not a Feetech protocol"):
        FeetechBus("/dev/does-not-exist", 1_000_000, "sms")
    with pytest.raises(BusError) as err:
        FeetechBus("/dev/does-not-exist", 1_000_000)
    assert re.match(r"^bus.port: cannot open /dev/does-not-exist: No such file or directory; "
                    r"(serial ports here: /dev/\S+|no serial ports found here)", str(err.value))


def test_the_port_listing_names_the_ports_pyserial_finds(monkeypatch):
    from serial.tools import list_ports
    from serial.tools.list_ports_common import ListPortInfo
    from animatronic.bus.base import open_failure
    a = ListPortInfo("/dev/ttyUSB0")
    a.description = "FT232R USB UART"
    b = ListPortInfo("/dev/ttyACM0")
    monkeypatch.setattr(list_ports, "comports", lambda: [a, b])
    text = str(open_failure("/dev/ttyUSB1", FileNotFoundError(2, "No such file or directory")))
    assert text == ("bus.port: cannot open /dev/ttyUSB1: No such file or directory; serial ports here: "
                    "/dev/ttyACM0, /dev/ttyUSB0 (FT232R USB UART)")


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_a_scan_finds_exactly_the_ids_that_answer(family):
    model, centre, number = FAMILIES[family]
    with start_sim("feetech", [SimServoSpec(id=i, model=model, position=centre) for i in (0, 4, 7, 253)]) as sim:
        bus = FeetechBus(sim.port, 1_000_000, family)
        try:
            sim.trigger("unplug", 7)
            before = sim.device.packets
            assert bus.scan(range(0, 254)) == {0: number, 4: number, 253: number}
            # STS: one broadcast ping, then the model of each of the three (PING + READ);
            # SCS, with no broadcast reply, pings every id once first.
            asked = sim.device.packets - before
            assert asked == (1 + 3 * 2 if family == "sts" else 254 + 3 * 2), asked
        finally:
            bus.close()


def test_check_scan_lists_the_ids_on_the_bus(capsys):
    from animatronic.cli import main
    from animatronic.paths import shipped
    assert main(["check", str(shipped("robots", "feetech-head.yaml")), "--port", "sim", "--scan"]) == 0
    out = capsys.readouterr().out
    assert ("scan of ids 0-253 on sim: 5 answer: 1 (STS3215), 2 (STS3215), 3 (STS3215), 4 (STS3215), "
            "5 (STS3215)") in out
    assert main(["check", str(shipped("robots", "feetech-head.yaml")), "--scan"]) == 2
    assert capsys.readouterr().err.strip() == "error: --scan: needs --port (the bus to scan)"


@pytest.mark.parametrize("bus_text, words", [
    ("{kind: feetech, protocol: scs}", r"servo 'jaw': model: a STS3215 is driven with protocol sts, "
                                       r"but bus.protocol is scs"),
    ("{kind: feetech, protocol: 2}", r"bus: protocol: must be sts \(STS/SMS series\) or scs \(SCS series\), not 2"),
    ("{kind: feetech, baud: 76800}", r"bus: baud: 76800 is not a feetech baud rate \(one of: 38400, 57600, "
                                     r"115200, 128000, 250000, 500000, 1000000\)"),
    ("{kind: maestro, protocol: sts}", r"bus: protocol: only Dynamixel and Feetech buses have a protocol"),
])
def test_the_robot_file_s_feetech_bus_is_checked(tmp_path, bus_text, words):
    from animatronic.errors import ConfigError
    from calib.robot import load_robot
    model = "hobby" if "maestro" in bus_text else "STS3215"
    p = tmp_path / "r.yaml"
    p.write_text(f"bus: {bus_text}\nservos:\n  jaw:\n    id: 1\n    model: {model}\n    drive: {{JO: 1.0}}\n"
                 f"    calibration: [[0, 2048], [10, 2300]]\n    limits: [2000, 2400]\n")
    with pytest.raises(ConfigError, match=words):
        load_robot(p)


def test_the_shipped_feetech_head_loads_with_the_family_s_defaults():
    from animatronic.paths import shipped
    from calib.robot import load_robot
    robot = load_robot(shipped("robots", "feetech-head.yaml"))
    assert (robot.bus.kind, robot.bus.baud, robot.bus.protocol) == ("feetech", 1_000_000, "sts")
    assert robot.neutral_speed == 400.0 and len(robot.servos) == 5
    assert {s.model for s in robot.servos.values()} == {"STS3215"}
    jaw = robot.servos["jaw"]
    # Datasheet dynamics: 0.222 s/60 deg = 3075 steps/s no-load, derated to 85 % under load.
    assert jaw.dynamics.speed == pytest.approx(4096 * 60 / 0.222 / 360 * 0.85)
    assert jaw.dynamics.lag_s == 0.006


@pytest.mark.parametrize("family, wire", [
    # The document's example: SYNC_WRITE addr 42, len 2, {1: 1000, 2: 3000}, little-endian (STS)...
    ("sts", "fffffe0a832a0201e80302b80b97"),
    # ... and the same goals big-endian (SCS): each value's high byte first, the checksum unchanged.
    ("scs", "fffffe0a832a020103e8020bb897"),
])
def test_a_frame_is_the_document_s_sync_write_bytes(family, wire):
    import os
    import pty
    import select
    import tty
    master, slave = pty.openpty()
    tty.setraw(slave)
    bus = FeetechBus(os.ttyname(slave), 1_000_000, family)
    try:
        bus.write_goals({1: 1000, 2: 3000})
        got = b""
        while select.select([master], [], [], 0.5)[0] and len(got) < len(wire) // 2:
            got += os.read(master, 256)
        assert got.hex() == wire
    finally:
        bus.close()
        os.close(master)
        os.close(slave)
