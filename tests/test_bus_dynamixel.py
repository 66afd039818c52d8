"""The Dynamixel driver (real dynamixel-sdk) against the simulated firmware on a pseudo-terminal."""

from __future__ import annotations

import re
import time

import pytest

from animatronic.bus.base import BusFault
from animatronic.bus.dynamixel import AX_SERIES, X_SERIES, DynamixelBus, describe_hardware_error
from animatronic.errors import BusError
from firmware_sim import SimServoSpec, start_sim

NAMES = {1: "jaw", 2: "upper_lip", 3: "lower_lip"}


@pytest.fixture
def xbus():
    with start_sim("dynamixel", [SimServoSpec(id=i, position=2048) for i in NAMES], protocol=2,
                   baud=1_000_000) as sim:
        bus = DynamixelBus(sim.port, 1_000_000, 2, NAMES)
        try:
            yield sim, bus
        finally:
            bus.close()


def test_streaming_settings_return_delay_zero_and_watchdog_armed_then_disarmed(xbus):
    sim, bus = xbus
    assert all(sim.servo(i).get("Return Delay Time") == 250 for i in NAMES)   # factory default
    bus.prepare_streaming(NAMES, 100.0)
    assert all(sim.servo(i).get("Return Delay Time") == 0 for i in NAMES)
    bus.begin_frames(list(NAMES))
    assert all(sim.servo(i).get("Bus Watchdog") == 5 for i in NAMES)          # 100 ms / 20 ms
    bus.end_frames(list(NAMES))
    assert all(sim.servo(i).get("Bus Watchdog") == 0 for i in NAMES)


@pytest.mark.parametrize("protocol, model", [(2, "XL330-M288-T"), (1, "AX-12A")])
def test_a_servo_already_at_return_delay_zero_keeps_its_torque(protocol, model):
    """Return Delay Time is EEPROM (writable with torque off only): a servo that already has 0
    must not go limp at every start (a held head would sag); one that has another value must."""
    with start_sim("dynamixel", [SimServoSpec(id=i, model=model, position=512) for i in NAMES],
                   protocol=protocol, baud=1_000_000) as sim:
        bus = DynamixelBus(sim.port, 1_000_000, protocol, NAMES)
        try:
            bus.prepare_streaming(NAMES, 100.0)                  # first start: 250 -> 0, torque off
            assert [sim.servo(i).get("Torque Enable") for i in NAMES] == [0, 0, 0]
            assert [sim.servo(i).get("Return Delay Time") for i in NAMES] == [0, 0, 0]
            bus.set_torque(NAMES, True)
            sim.servo(2).set("Return Delay Time", 250)           # e.g. changed by another tool
            bus.prepare_streaming(NAMES, 100.0)
            assert [sim.servo(i).get("Torque Enable") for i in NAMES] == [1, 0, 1]
            assert [sim.servo(i).get("Return Delay Time") for i in NAMES] == [0, 0, 0]
        finally:
            bus.close()


def test_one_sync_write_per_frame_sets_every_goal(xbus):
    sim, bus = xbus
    bus.set_torque(NAMES, True)
    before = sim.device.packets
    bus.write_goals({1: 2100, 2: 1990, 3: 2300})
    time.sleep(0.05)
    assert sim.device.packets - before == 1
    assert [sim.servo(i).goal_position for i in NAMES] == [2100, 1990, 2300]


def test_read_positions_reports_the_simulated_horns(xbus):
    sim, bus = xbus
    assert bus.read_positions(NAMES) == {i: sim.servo(i).present_position for i in NAMES}
    assert bus.ping([1, 2, 3, 9]) == {1: 1200, 2: 1200, 3: 1200, 9: None}


def test_silent_servo_is_reported_after_consecutive_misses_and_others_still_read(xbus):
    sim, bus = xbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    sim.trigger("unplug", 2)
    misses = 0
    with pytest.raises(BusFault) as err:
        for frame in range(0, 1000, 10):
            bus.service(frame)
            misses += 1
            time.sleep(0.01)
    assert misses >= 4
    assert err.value.servo_id == 2 and not err.value.answering
    m = re.fullmatch(r"servo 'upper_lip' \(id 2\): stopped answering \((\d+) telemetry reads without a reply\)",
                     str(err.value))
    assert m and int(m.group(1)) >= 5      # at least silent_limit misses, spanning >= 0.15 s
    # A silent servo does not hide the replies of the servos after it.
    assert bus.read_positions([1, 3]) == {1: 2048, 3: 2048}


def test_alert_bit_reads_hardware_error_status_and_names_the_servo(xbus):
    sim, bus = xbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    sim.trigger("overheat", 3)
    bus.service(0)            # telemetry requested after this frame's write ...
    with pytest.raises(BusFault) as err:
        bus.service(1)        # ... and checked at the next frame
    assert err.value.servo_id == 3 and err.value.kind == "hardware"
    assert str(err.value) == "servo 'lower_lip' (id 3): overheating (Hardware Error Status 0x04)"


def test_reset_is_detected_by_torque_off(xbus):
    sim, bus = xbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    sim.trigger("brownout")
    with pytest.raises(BusFault, match=r"torque switched off by the servo") as err:
        for frame in range(0, 600, 10):       # every 5th telemetry read checks Torque Enable
            bus.service(frame)
            time.sleep(0.01)                  # the servos are deaf while they boot
    assert err.value.kind == "reset"


def test_telemetry_does_not_block_the_frame_and_is_collected_before_the_next_write(xbus):
    sim, bus = xbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    assert bus.service(0) is None                   # requested, not waited for
    time.sleep(0.01)                                # the rest of the frame period
    bus.write_goals({1: 2100, 2: 2048, 3: 2048})    # collects the replies first
    assert bus.service(1) == {1: 2048, 2: 2048, 3: 2048}
    assert bus.telemetry_stats()["missing_replies"] == 0


def test_watchdog_stops_a_servo_when_the_host_goes_quiet_and_rearming_recovers(xbus):
    sim, bus = xbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    bus.begin_frames(list(NAMES))
    bus.write_goals({1: 2048, 2: 2048, 3: 2048})
    time.sleep(0.25)                          # the host "dies" for longer than 100 ms
    bus.read_positions([1])                   # any traffic lets the firmware notice the expiry
    assert sim.servo(2).get("Bus Watchdog") == 0xFF      # expired: goals are refused
    bus.write_goals({1: 2200, 2: 2200, 3: 2200})          # the driver clears and re-arms first
    time.sleep(0.02)
    assert sim.servo(2).goal_position == 2200
    assert sim.servo(2).get("Bus Watchdog") == 5


def test_a_reset_during_a_stall_is_not_hidden_by_arming_the_watchdog_again(xbus):
    # The health read looks at the watchdog while it is armed (0 after a reset); the re-arm after
    # a stall would set it again, so it first checks that torque is still on.
    sim, bus = xbus
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    bus.begin_frames(list(NAMES))
    bus.write_goals({1: 2048, 2: 2048, 3: 2048})
    sim.trigger("brownout")
    time.sleep(0.4)                                     # booted again, torque off; the host stalled
    with pytest.raises(BusFault, match=r"torque switched off by the servo") as err:
        bus.write_goals({1: 2050, 2: 2050, 3: 2050})
    assert err.value.kind == "reset"


def test_a_watchdog_tripped_while_the_host_kept_sending_is_found_rearmed_and_the_pose_resynced(xbus):
    """A goal packet that reached the servos late (a USB hiccup) trips their watchdog although
    the host never stalled: they freeze and refuse goals. Here the simulated firmware's watchdog
    runs out mid-stream. The health read finds it, re-arms, and reports where each servo holds,
    so the stream steps on from there; the servos take goals again."""
    sim, bus = xbus
    ids = list(NAMES)
    bus.watchdog_s = 1.0          # so that a stall of this loaded machine never re-arms it first
    bus.prepare_streaming(NAMES, 100.0)
    bus.set_torque(NAMES, True)
    bus.begin_frames(ids)
    held: dict[int, int] = {}
    for k in range(120):
        if k == 25:
            with sim.lock:
                for i in ids:
                    sim.servo(i).expire_watchdog(sim.now())
        bus.write_goals({i: 2048 + 2 * k for i in ids})
        bus.service(k)
        held.update(bus.held_goals())
        time.sleep(0.01)
    assert bus.telemetry_stats()["watchdog_trips"] == 3
    assert set(held) == set(ids) and all(2048 + 2 * 24 - 10 <= v <= 2048 + 2 * 24 for v in held.values()), held
    time.sleep(0.03)
    assert [sim.servo(i).goal_position for i in ids] == [2048 + 2 * 119] * 3   # following again
    assert all(sim.servo(i).get("Bus Watchdog") == 50 for i in ids)


def test_the_simulator_judges_the_watchdog_by_when_a_packet_can_have_arrived():
    """A simulator starved of CPU (here: held still for 150 ms) reads the host's packets late; the
    firmware it stands for would have read them on time: no trip, no refused goal. (A run where
    this loaded machine stalled the host itself past the watchdog proves nothing: run again.)"""
    import threading

    for _ in range(3):
        with start_sim("dynamixel", [SimServoSpec(id=i, position=2048) for i in NAMES], protocol=2,
                       baud=1_000_000) as sim, DynamixelBus(sim.port, 1_000_000, 2, NAMES) as bus:
            ids = list(NAMES)
            bus.prepare_streaming(NAMES, 100.0)
            bus.set_torque(NAMES, True)
            bus.begin_frames(ids)
            starve = threading.Thread(target=lambda: (sim.lock.acquire(), time.sleep(0.15), sim.lock.release()))
            sent = []
            for k in range(60):
                if k == 15:
                    starve.start()
                bus.write_goals({i: 2048 + 2 * k for i in ids})
                sent.append(time.monotonic())
                time.sleep(0.01)
            starve.join()
            time.sleep(0.03)
            if max(b - a for a, b in zip(sent, sent[1:])) < 0.08:
                break
    assert not any(row[2] == "watchdog_expired" for row in sim.trace_rows())
    assert [sim.servo(i).goal_position for i in ids] == [2048 + 2 * 59] * 3


def test_protocol_1_ax12_sync_write_and_reads():
    with start_sim("dynamixel", [SimServoSpec(id=i, model="AX-12A", position=512) for i in (1, 2)],
                   protocol=1, baud=1_000_000) as sim:
        with DynamixelBus(sim.port, 1_000_000, 1, {1: "jaw", 2: "lip"}) as bus:
            assert bus.table is AX_SERIES
            bus.prepare_streaming([1, 2], 100.0)
            assert sim.servo(1).get("Return Delay Time") == 0
            bus.set_torque([1, 2], True)
            bus.write_goals({1: 600, 2: 400})
            time.sleep(0.05)
            assert (sim.servo(1).goal_position, sim.servo(2).goal_position) == (600, 400)
            time.sleep(0.2)                   # let them arrive: positions are then steady
            assert bus.read_positions([1, 2]) == {i: sim.servo(i).present_position for i in (1, 2)}
            sim.trigger("overload", 2)
            with pytest.raises(BusFault, match=r"^servo 'lip' \(id 2\): overload$"):
                bus.service(0)


def test_speed_units_follow_the_control_tables():
    # X series: 0.229 rpm per unit and 4096 ticks per turn; AX: 0.111 rpm per unit, 1228.8 per turn.
    assert X_SERIES.units_per_speed_unit == pytest.approx(15.63, abs=0.01)
    assert AX_SERIES.units_per_speed_unit == pytest.approx(2.273, abs=0.001)
    assert describe_hardware_error(0x24) == "overheating, overload"


def test_a_port_that_stops_working_is_a_bus_fault_not_an_os_error():
    sim = start_sim("dynamixel", [SimServoSpec(id=1, position=2048)], protocol=2, baud=1_000_000)
    bus = DynamixelBus(sim.port, 1_000_000, 2, {1: "jaw"})
    bus.prepare_streaming([1], 100.0)
    sim.stop()                                  # the pty's other end is gone: I/O errors from now on
    try:
        for action in (lambda: bus.write_goals({1: 2048}), lambda: bus.ping([1]),
                       lambda: bus.read_positions([1]), lambda: bus.set_torque([1], True),
                       lambda: bus.service(0)):
            bus.recover()
            with pytest.raises(BusFault, match=rf"^bus {sim.port}: input/output failed: "):
                action()
    finally:
        bus.close()


def test_a_port_that_does_not_open_is_a_bus_error():
    with pytest.raises(BusError, match=r"^bus.port: cannot open /dev/does-not-exist"):
        DynamixelBus("/dev/does-not-exist", 1_000_000, 2, NAMES)


AX_ROBOT = """\
name: ax-head
bus: {kind: dynamixel, port: sim, baud: 1000000, protocol: 1}
rate_hz: 50
lead_s: 0.04
on_exit: release
servos:
  jaw:
    id: 1
    model: AX-12A
    drive: {JO: 1.0}
    calibration: [[0.0, 512], [15.0, 640]]
    limits: [500, 660]
    neutral: 512
    max_speed: 600
  lips:
    id: 2
    model: AX-12A
    drive: {LW: 1.0}
    calibration: [[-8.0, 450], [0.0, 512], [6.0, 560]]
    limits: [440, 570]
    neutral: 512
"""


@pytest.mark.parametrize("faults", [None, "unplug=2@0.5"])
def test_an_ax12_head_streams_over_protocol_1_and_ends_safely(tmp_path, faults):
    import numpy as np

    from animatronic.errors import FaultError
    from animatronic.stream.session import RobotSession, unshaped
    from animatronic.simbus import open_robot_bus
    from animatronic.trajectory import Trajectory
    from calib.robot import load_robot
    from calib.transmission import Calibration

    path = tmp_path / "ax.yaml"
    path.write_text(AX_ROBOT)
    robot = load_robot(path)
    cal = Calibration(robot)
    t = np.arange(0, 1.2, 0.02)
    values = np.zeros((len(t), len(robot.channels)))
    values[:, robot.channels.index("JO")] = 6 * (1 - np.cos(2 * np.pi * 3 * t))
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", sim_faults=faults, log=lambda s: None,
                           sim_start={1: 530, 2: 500})
    try:
        with session:
            session.stream(unshaped(Trajectory(t, values, robot.channels), cal, robot), status=False)
        assert faults is None
    except FaultError as e:
        assert faults and str(e).startswith("servo 'lips' (id 2): stopped answering")
    jaw = session.sim.servo(1)
    assert abs(jaw.present_position - 512) <= 10
    assert not jaw.torque_enabled                      # on_exit: release, once at neutral
