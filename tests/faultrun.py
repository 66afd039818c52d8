"""Streaming a short phrase to a simulated head with faults injected, and what ending at rest means.

Shared by tests/test_stream_faults.py (both packet families) and tests/test_stream_faults_feetech.py:
the phrase, the moment the faults strike, one run of a session that must leave no thread behind,
and the safe pose every run ends in (each servo that still answers at neutral, holding).
"""

from __future__ import annotations

import threading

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
FAULT_AT = 0.7     # seconds after the simulator started: mid-sentence


def prepare(robot_path):
    """(robot, calibration, trajectory of PHRASE) for the robot file at `robot_path`."""
    params = load_default_params("it")
    robot = load_robot(robot_path, channels=params.channels)
    traj = plan([Segment(lab, s, e) for lab, s, e in PHRASE], params, rate=robot.rate_hz)
    return robot, Calibration(robot, channels=traj.channels), traj


def shipped_head(name: str):
    """`prepare` for a shipped robot file, e.g. "dynamixel-head.yaml"."""
    return prepare(shipped("robots", name))


def threads_now() -> set[threading.Thread]:
    return {t for t in threading.enumerate() if t.is_alive()}


def run(setup, faults: str):
    """Stream the phrase on `--port sim` with `faults`: (session, result, the FaultError or None)."""
    robot, cal, traj = setup
    before = threads_now()
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", sim_faults=faults, log=lambda s: None)
    error = None
    result = None
    try:
        with session:
            result = session.stream(unshaped(traj, cal, robot), status=False)
    except FaultError as e:
        error = e
    assert threads_now() <= before, "a thread outlived the session"
    assert session.bus is None
    return session, result, error


def assert_safe_pose(session, cal, skip=()):
    for i, n in zip(cal.ids, cal.neutral):
        if i in skip:
            continue
        servo = session.sim.servo(i)
        assert abs(servo.present_position - n) <= 25, f"servo {i} not at neutral"
        assert servo.torque_enabled, f"servo {i} not holding (on_exit: hold)"
