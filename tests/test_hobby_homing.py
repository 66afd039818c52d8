"""Maestro and SSC-32 heads are homed gently (docs/robot.md, Safety): a simulator started away from neutral,
then the simulated horn's own motion before the first streamed frame is never faster than the
robot's neutral speed. (These boards report the pulse they generate; turning it off at start-up,
as the session once did for every bus, made the next pulse jump and the servo race to neutral.)"""

from __future__ import annotations

import csv

import numpy as np
import pytest

from animatronic.simbus import open_robot_bus
from animatronic.engine.params import load_default_params
from animatronic.paths import shipped
from animatronic.stream.session import RobotSession, unshaped
from animatronic.trajectory import Trajectory
from calib.robot import load_robot
from calib.transmission import Calibration


def approach_motion(robot_file: str, start: int, tmp_path):
    """(robot, cal, {servo: [(t, present)]} up to the voice mark) of a session whose simulated
    servos all start at `start`."""
    params = load_default_params("it")
    robot = load_robot(shipped("robots", robot_file), channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    t = np.arange(0, 0.2, 1 / robot.rate_hz)
    rest = Trajectory(t, np.zeros((len(t), len(params.channels))), params.channels)
    trace = tmp_path / "trace.csv"
    with RobotSession(robot, cal, opener=open_robot_bus, port="sim", trace_path=str(trace),
                      sim_start={i: start for i in cal.ids}, log=lambda s: None) as session:
        session.stream(unshaped(rest, cal, robot), status=False)
    with open(trace, newline="") as f:
        rows = [(float(a), int(b), c, int(float(d))) for a, b, c, d in list(csv.reader(f))[1:]]
    voice = next(t for t, _, c, _ in rows if c == "voice_start")
    present = {i: [(t, v) for t, s, c, v in rows if s == i and c == "present" and t <= voice]
               for i in cal.ids}
    return robot, cal, present


@pytest.mark.parametrize("robot_file, start", [("maestro-head.yaml", 7500), ("ssc32-head.yaml", 1900)])
def test_a_hobby_head_found_away_from_neutral_moves_there_at_the_neutral_speed(robot_file, start, tmp_path):
    robot, cal, present = approach_motion(robot_file, start, tmp_path)
    for j, i in enumerate(cal.ids):
        t, p = map(np.array, zip(*present[i]))
        # Where it was, then (clamped into its limits) all the way to neutral before the stream.
        assert abs(p[0] - start) <= 0.02 * abs(start - cal.neutral[j]) + 5, (i, p[:5])
        # Arrived: within its deadband, allowing for its lag and one sampling period.
        dyn = robot.servos[cal.servo_names[j]].dynamics
        assert abs(p[-1] - cal.neutral[j]) <= dyn.deadband + robot.neutral_speed * (
            dyn.lag_s + 1 / robot.rate_hz), (i, p[-5:])
        # The horn's speed over every window of 0.1 s (present is sampled at the stream rate).
        k = max(1, round(0.1 * robot.rate_hz))
        speed = np.abs(p[k:] - p[:-k]) / (t[k:] - t[:-k])
        assert speed.max() <= 1.15 * robot.neutral_speed, (i, speed.max(), robot.neutral_speed)


def test_a_separate_ssc32_sim_marks_the_voice_at_the_stream_not_at_the_approach():
    """The approach to neutral sends timed moves too (T with S); the stream's are T alone."""
    from firmware_sim.trace import first_stream_frame
    rows = [(0.01, 0, "velocity", 500), (0.01, 0, "goal", 1890), (0.01, 0, "time_ms", 20),
            (0.03, 0, "velocity", 500), (0.03, 0, "goal", 1880), (0.03, 0, "time_ms", 20),
            (0.07, 0, "goal", 1500), (0.07, 0, "time_ms", 20)]
    assert first_stream_frame(rows) == 0.07
