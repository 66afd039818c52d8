"""Faults on a simulated Feetech head, injected mid-sentence: every run ends in the safe pose.

The shipped five-STS3215 head (config/robots/feetech-head.yaml) streams a short Italian phrase
through `--port sim`; a servo that stops answering, an overload, an overheat (the status byte's
error bits, which also cut that servo's torque) and a brown-out (every servo resets) each end the
run with a fault naming the servo, after every servo that still answers was brought to neutral.
Dropped and corrupted telemetry replies are ridden out. The faults that end the same way on a
Dynamixel head (a servo unplugged, a brown-out, servos that never answer) are checked on both
heads by tests/test_stream_faults.py.
"""

from __future__ import annotations

import pytest

from faultrun import FAULT_AT, assert_safe_pose, prepare, run, shipped_head

from animatronic.bus.base import BusFault


@pytest.fixture(scope="module")
def setup():
    return shipped_head("feetech-head.yaml")


def test_a_clean_run_streams_every_frame_and_ends_at_neutral(setup):
    session, result, error = run(setup, "")
    assert error is None and result.telemetry["telemetry_reads"] > 0
    assert_safe_pose(session, setup[1])


def test_dropped_and_corrupted_telemetry_replies_are_ridden_out(setup):
    session, result, error = run(setup, "seed=3,drop=0.1,corrupt=0.1")
    assert error is None
    assert result.telemetry["missing_replies"] > 0
    assert_safe_pose(session, setup[1])


@pytest.mark.parametrize("kind, words", [("overload", "overload (status 0x20)"),
                                         ("overheat", "overheating (status 0x04)")])
def test_a_hardware_error_names_the_servo_and_leaves_it_limp(setup, kind, words):
    session, result, error = run(setup, f"{kind}=1@{FAULT_AT}")
    assert isinstance(error, BusFault) and error.kind == "hardware"
    assert str(error) == f"servo 'jaw' (id 1): {words}"
    assert not session.sim.servo(1).torque_enabled          # cut by its firmware, left so
    assert_safe_pose(session, setup[1], skip={1})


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
    path = tmp_path / "scs-head.yaml"
    path.write_text(SCS_HEAD)
    robot, cal, traj = prepare(path)
    session, result, error = run((robot, cal, traj), faults)
    if silent is None:
        assert error is None and result.telemetry["telemetry_reads"] > 0
        assert result.telemetry["missing_replies"] == 0
    else:
        assert isinstance(error, BusFault) and error.servo_id == silent
        assert str(error).startswith("servo 'lower_lip' (id 3): stopped answering")
    assert_safe_pose(session, cal, skip={silent} if silent else ())
