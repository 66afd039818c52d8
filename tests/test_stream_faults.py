"""One test per fault kind, injected by the simulator mid-sentence: every run ends in the safe pose.

The shipped Dynamixel head, and where a fault must end the same way on both packet families (a
servo unplugged, a brown-out, replies later than any timeout) the shipped Feetech head too; the
Feetech-only cases are tests/test_stream_faults_feetech.py's.

Faults that a robust driver rides out (a few dropped, corrupted or late telemetry replies) end the
run normally; the others raise a FaultError naming the servo, after every servo that still
answers was brought to neutral. Nothing is left running afterwards.
"""

from __future__ import annotations

import _thread
import threading

import pytest

from faultrun import FAULT_AT, assert_safe_pose, run, shipped_head, threads_now

from animatronic.bus.base import BusFault
from animatronic.errors import BusError
from animatronic.simbus import open_robot_bus
from animatronic.stream.session import RobotSession, unshaped

HEADS = {"dynamixel": "dynamixel-head.yaml", "feetech": "feetech-head.yaml"}


@pytest.fixture(scope="module")
def setup():
    return shipped_head(HEADS["dynamixel"])


@pytest.fixture(scope="module", params=sorted(HEADS))
def head(request):
    """The shipped head of each packet family, for the faults both end the same way."""
    return shipped_head(HEADS[request.param])


def test_dropped_telemetry_replies_are_ridden_out(setup):
    session, result, error = run(setup, "seed=3,drop=0.15")
    assert error is None
    assert result.telemetry["missing_replies"] > 0
    assert_safe_pose(session, setup[1])


def test_corrupted_telemetry_replies_are_ridden_out(setup):
    session, result, error = run(setup, "seed=5,corrupt=0.15")
    assert error is None
    assert result.telemetry["corrupt_replies"] > 0
    assert_safe_pose(session, setup[1])


def test_late_replies_within_the_timeout_are_ridden_out(setup):
    session, result, error = run(setup, "delay=2")
    assert error is None
    assert result.telemetry["telemetry_reads"] > 0
    assert_safe_pose(session, setup[1])


@pytest.mark.parametrize("family, message", [
    ("dynamixel", r"^servo 'jaw' \(id 1\) does not answer on sim \(nor 4 more\); tried Dynamixel protocol 2 "),
    ("feetech", r"^servo 'jaw' \(id 1\) does not answer on sim \(nor 4 more\); "
                r"tried Feetech STS at 1000000 baud: SCS servos \(bus.protocol\)"),
], ids=["dynamixel", "feetech"])
def test_replies_later_than_any_timeout_are_refused_before_anything_moves(family, message):
    robot, cal, traj = shipped_head(HEADS[family])
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", sim_faults="delay=200", log=lambda s: None)
    with pytest.raises(BusError, match=message):
        with session:
            pytest.fail("the session must not open")
    assert session.bus is None
    assert not any(session.sim.servo(i).torque_enabled for i in cal.ids)


def test_unplugged_servo_ends_the_run_and_the_others_go_to_neutral(head):
    session, result, error = run(head, f"unplug=2@{FAULT_AT}")
    assert isinstance(error, BusFault)
    assert str(error).startswith("servo 'upper_lip' (id 2): stopped answering")
    assert_safe_pose(session, head[1], skip={2})


@pytest.mark.parametrize("kind, words", [("overload", "overload"), ("overheat", "overheating")])
def test_hardware_error_names_the_servo_and_the_error(setup, kind, words):
    session, result, error = run(setup, f"{kind}=1@{FAULT_AT}")
    assert isinstance(error, BusFault)
    assert str(error).startswith("servo 'jaw' (id 1): ") and words in str(error)
    assert "Hardware Error Status" in str(error)
    assert_safe_pose(session, setup[1], skip={1})


def test_brownout_resets_every_servo_and_they_are_brought_back_to_neutral(head):
    session, result, error = run(head, f"brownout={FAULT_AT}")
    assert isinstance(error, BusFault)
    assert "torque switched off by the servo" in str(error)
    assert_safe_pose(session, head[1])


def test_ctrl_c_mid_sentence_ends_at_neutral_and_propagates(setup):
    robot, cal, traj = setup
    before = threads_now()
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", log=lambda s: None)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    with pytest.raises(KeyboardInterrupt):
        with session:
            timer.start()
            session.stream(unshaped(traj, cal, robot), status=False)
    timer.join()
    assert threads_now() <= before
    assert_safe_pose(session, cal)


def test_a_port_that_vanishes_mid_sentence_is_a_fault_naming_the_bus(setup):
    """A USB adapter pulled out: the driver's I/O errors become one BusFault (exit 1, `error: bus
    ...`), the shutdown that can no longer reach anything does not raise, nothing is left running."""
    from firmware_sim import SimServoSpec, start_sim
    robot, cal, traj = setup
    before = threads_now()
    sim = start_sim("dynamixel", [SimServoSpec(id=i, position=int(n)) for i, n in zip(cal.ids, cal.neutral)],
                    protocol=2, baud=1_000_000)
    port = sim.port
    session = RobotSession(robot, cal, opener=open_robot_bus, port=port, log=lambda s: None)
    unplug = threading.Timer(0.3, sim.stop)
    with pytest.raises(BusFault) as err:
        with session:
            unplug.start()
            session.stream(unshaped(traj, cal, robot), status=False)
    unplug.join()
    assert str(err.value).startswith(f"bus {port}: input/output failed: ")
    assert err.value.servo_id is None and not err.value.answering
    assert session.bus is None
    assert threads_now() <= before
