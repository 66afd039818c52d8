"""Faults on a simulated Feetech head, injected mid-sentence: every run ends in the safe pose.

The shipped five-STS3215 head (config/robots/feetech-head.yaml) streams a short Italian phrase
through `--port sim`; a servo that stops answering, an overload, an overheat (the status byte's
error bits, which also cut that servo's torque) and a brown-out (every servo resets) each end the
run with a fault naming the servo, after every servo that still answers was brought to neutral.
Dropped and corrupted telemetry replies are ridden out.
"""

from __future__ import annotations

import threading

import pytest

from animatronic.bus.base import BusFault
from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.errors import FaultError
from animatronic.paths import shipped
from animatronic.segments import Segment
from animatronic.simbus import open_robot_bus
from animatronic.stream.session import RobotSession, unshaped
from calib.robot import load_robot
from calib.transmission import Calibration

# "mamma mia, che pupa" - about 1.6 s, lips and jaw busy all the way through.
PHRASE = [("#", 0.0, 0.1), ("m", 0.1, 0.17), ("a1", 0.17, 0.3), ("m", 0.3, 0.36), ("m", 0.36, 0.42),
          ("a", 0.42, 0.54), ("m", 0.54, 0.61), ("i1", 0.61, 0.72), ("a", 0.72, 0.84),
          ("k", 0.84, 0.9), ("e", 0.9, 1.0), ("p", 1.0, 1.07), ("u1", 1.07, 1.2), ("p", 1.2, 1.27),
          ("a", 1.27, 1.45), ("#", 1.45, 1.6)]
FAULT_AT = 0.7


@pytest.fixture(scope="module")
def setup():
    params = load_default_params("it")
    robot = load_robot(shipped("robots", "feetech-head.yaml"), channels=params.channels)
    traj = plan([Segment(lab, s, e) for lab, s, e in PHRASE], params, rate=robot.rate_hz)
    return robot, Calibration(robot, channels=traj.channels), traj


def run(setup, faults: str):
    robot, cal, traj = setup
    before = {t for t in threading.enumerate() if t.is_alive()}
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", sim_faults=faults, log=lambda s: None)
    error = result = None
    try:
        with session:
            result = session.stream(unshaped(traj, cal, robot), status=False)
    except FaultError as e:
        error = e
    assert {t for t in threading.enumerate() if t.is_alive()} <= before, "a thread outlived the session"
    assert session.bus is None
    return session, result, error


def assert_safe_pose(session, cal, skip=()):
    for i, n in zip(cal.ids, cal.neutral):
        if i in skip:
            continue
        servo = session.sim.servo(i)
        assert abs(servo.present_position - n) <= 25, f"servo {i} not at neutral"
        assert servo.torque_enabled, f"servo {i} not holding (on_exit: hold)"


def test_a_clean_run_streams_every_frame_and_ends_at_neutral(setup):
    session, result, error = run(setup, "")
    assert error is None and result.telemetry["telemetry_reads"] > 0
    assert_safe_pose(session, setup[1])


def test_dropped_and_corrupted_telemetry_replies_are_ridden_out(setup):
    session, result, error = run(setup, "seed=3,drop=0.1,corrupt=0.1")
    assert error is None
    assert result.telemetry["missing_replies"] > 0
    assert_safe_pose(session, setup[1])


def test_a_servo_that_stops_answering_ends_the_run_and_the_others_go_to_neutral(setup):
    session, result, error = run(setup, f"unplug=2@{FAULT_AT}")
    assert isinstance(error, BusFault)
    assert str(error).startswith("servo 'upper_lip' (id 2): stopped answering")
    assert_safe_pose(session, setup[1], skip={2})


@pytest.mark.parametrize("kind, words", [("overload", "overload (status 0x20)"),
                                         ("overheat", "overheating (status 0x04)")])
def test_a_hardware_error_names_the_servo_and_leaves_it_limp(setup, kind, words):
    session, result, error = run(setup, f"{kind}=1@{FAULT_AT}")
    assert isinstance(error, BusFault) and error.kind == "hardware"
    assert str(error) == f"servo 'jaw' (id 1): {words}"
    assert not session.sim.servo(1).torque_enabled          # cut by its firmware, left so
    assert_safe_pose(session, setup[1], skip={1})


def test_a_brownout_resets_every_servo_and_they_are_brought_back_to_neutral(setup):
    session, result, error = run(setup, f"brownout={FAULT_AT}")
    assert isinstance(error, BusFault)
    assert "torque switched off by the servo" in str(error)
    assert_safe_pose(session, setup[1])


def test_servos_that_never_answer_are_refused_before_anything_moves_naming_the_line_settings(setup):
    from animatronic.errors import BusError
    robot, cal, traj = setup
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", sim_faults="delay=200", log=lambda s: None)
    with pytest.raises(BusError, match=r"^servo 'jaw' \(id 1\) does not answer on sim \(nor 4 more\); "
                                       r"tried Feetech STS at 1000000 baud: SCS servos \(bus.protocol\)"):
        with session:
            pytest.fail("the session must not open")
    assert session.bus is None
    assert not any(session.sim.servo(i).torque_enabled for i in cal.ids)


SCS_HEAD = """name: scs-head
bus: {kind: feetech, port: sim, baud: 1000000, protocol: scs}
servos:
  jaw: {id: 1, model: SCS0009, drive: {JO: 1.0}, calibration: [[0.0, 512], [16.0, 640]], limits: [500, 650]}
  upper_lip: {id: 2, model: SCS0009, drive: {ULO: 1.0}, calibration: [[-2.0, 550], [6.0, 430]], limits: [420, 560]}
  lower_lip: {id: 3, model: SCS0009, drive: {LLO: 1.0, JO: -0.5}, calibration: [[-5.0, 440], [6.0, 605]],
              limits: [430, 610]}
"""


@pytest.mark.parametrize("faults, silent", [("", None), (f"unplug=3@{FAULT_AT}", 3)])
def test_an_scs_head_reads_its_servos_in_turn_and_ends_in_the_safe_pose(tmp_path, faults, silent):
    params = load_default_params("it")
    path = tmp_path / "scs-head.yaml"
    path.write_text(SCS_HEAD)
    robot = load_robot(path, channels=params.channels)
    traj = plan([Segment(lab, s, e) for lab, s, e in PHRASE], params, rate=robot.rate_hz)
    cal = Calibration(robot, channels=traj.channels)
    session, result, error = run((robot, cal, traj), faults)
    if silent is None:
        assert error is None and result.telemetry["telemetry_reads"] > 0
        assert result.telemetry["missing_replies"] == 0
    else:
        assert isinstance(error, BusFault) and error.servo_id == silent
        assert str(error).startswith("servo 'lower_lip' (id 3): stopped answering")
    assert_safe_pose(session, cal, skip={silent} if silent else ())
