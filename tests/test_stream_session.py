"""A streamed phrase, checked in the simulator's trace: what the servos actually received.

The real Dynamixel driver (dynamixel-sdk) talks to the in-process simulator on a pseudo-terminal.
The expected goals are computed here from the spec, independently of the session: the plan at
k / rate + lead through the calibration, clamped to the limits, then speed-limited from the
previous goal (max_speed / rate per frame, at least one unit).
"""

from __future__ import annotations

import csv
import dataclasses
import threading
from pathlib import Path

import numpy as np
import pytest

from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.paths import shipped
from animatronic.segments import Segment
from animatronic.stream.session import RobotSession, unshaped
from animatronic.simbus import open_robot_bus
from calib.robot import load_robot
from calib.transmission import Calibration

PHRASE = [("#", 0.0, 0.15), ("m", 0.15, 0.22), ("a1", 0.22, 0.36), ("m", 0.36, 0.42),
          ("m", 0.42, 0.48), ("a", 0.48, 0.60), ("p", 0.60, 0.67), ("u1", 0.67, 0.80),
          ("o", 0.80, 0.92), ("#", 0.92, 1.10)]


@pytest.fixture(scope="module")
def params():
    return load_default_params("it")


@pytest.fixture(scope="module")
def traj(params):
    return plan([Segment(l, s, e) for l, s, e in PHRASE], params, rate=100.0)


def head(params, **changes):
    robot = load_robot(shipped("robots", "dynamixel-head.yaml"), channels=params.channels)
    return dataclasses.replace(robot, **changes) if changes else robot


def read_trace(path: Path) -> list[tuple[float, int, str, int]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time_s", "servo", "command", "value"]
    return [(float(t), int(s), c, int(float(v))) for t, s, c, v in rows[1:]]


def goals_by_servo(rows, ids):
    return {i: [(t, v) for t, s, c, v in rows if s == i and c == "goal"] for i in ids}


def expected_stream(robot, cal, traj, sent_frames, start):
    """The spec, written out: target = calibration(plan(k/rate + lead)), limits, then speed limit."""
    rate = robot.rate_hz
    times = np.array(sent_frames) / rate + robot.lead_s
    targets = cal.to_device(traj.sample(times))
    step = np.array([max(1.0, np.floor(robot.servos[n].max_speed / rate)) if robot.servos[n].max_speed
                     else np.inf for n in cal.servo_names])
    prev = np.asarray(start, dtype=float)
    out = []
    for target in targets:
        target = np.clip(target, cal.lo, cal.hi)
        prev = prev + np.clip(target - prev, -step, step)
        out.append(prev.astype(np.int64))
    return np.array(out)


def test_streamed_phrase_trace_matches_the_calibrated_plan_at_t_plus_lead(tmp_path, params, traj):
    robot = head(params)
    cal = Calibration(robot, channels=traj.channels)
    trace = tmp_path / "trace.csv"
    # Servos power up away from neutral: the session must read them and approach gently.
    start = {i: n + 60 for i, n in zip(cal.ids, cal.neutral)}
    with RobotSession(robot, cal, opener=open_robot_bus, port="sim", trace_path=str(trace), sim_start=start,
                      log=lambda s: None) as session:
        result = session.stream(unshaped(traj, cal, robot), status=False)
        sim = session.sim
    stats = result.stats
    n_plan = len(traj.times)
    assert stats.frames_total == n_plan
    assert stats.frames_sent + stats.skipped == n_plan

    rows = read_trace(trace)
    goals = goals_by_servo(rows, cal.ids)
    before = result.writes_before
    expected = expected_stream(robot, cal, traj, stats.sent_frames, cal.neutral)
    for j, i in enumerate(cal.ids):
        values = [v for _, v in goals[i]]
        lo, hi = cal.lo[j], cal.hi[j]
        assert all(lo <= v <= hi for v in values), f"servo {i} outside its limits"
        # Start: the first goal is where the servo was, then a gentle approach ending at neutral.
        assert values[0] == start[i]
        steps = np.abs(np.diff(values[:before]))
        assert steps.max() <= robot.neutral_speed / robot.rate_hz
        assert values[before - 1] == cal.neutral[j]
        # The stream: exactly the frames sent, each the spec's goal.
        streamed = values[before:before + stats.frames_sent]
        assert streamed == expected[:, j].tolist()
        # End: neutral last.
        assert values[-1] == cal.neutral[j]
        # The stream's rate: the median period between this servo's streamed goals.
        t = np.array([tt for tt, _ in goals[i][before:before + stats.frames_sent]])
        ok = np.diff(stats.sent_frames) == 1
        assert np.median(np.diff(t)[ok]) == pytest.approx(1 / robot.rate_hz, rel=0.1)
    # The simulated servos really are at neutral, holding (on_exit: hold).
    for i, n in zip(cal.ids, cal.neutral):
        assert abs(sim.servo(i).present_position - n) <= 25
        assert sim.servo(i).torque_enabled
    assert not [t for t in threading.enumerate() if t is not threading.main_thread() and t.is_alive()
                and not t.daemon]


def test_speed_limit_is_applied_last_even_against_a_step_in_the_plan(tmp_path, params):
    from animatronic.trajectory import Trajectory
    robot = head(params, lead_s=0.0)
    cal = Calibration(robot, channels=params.channels)
    t = np.arange(0, 0.5, 0.01)
    values = np.zeros((len(t), len(params.channels)))
    values[t >= 0.1, params.channels.index("JO")] = 100.0      # far past the jaw's calibration
    traj = Trajectory(t, values, params.channels)
    trace = tmp_path / "trace.csv"
    with RobotSession(robot, cal, opener=open_robot_bus, port="sim", trace_path=str(trace), log=lambda s: None) as s:
        result = s.stream(unshaped(traj, cal, robot), status=False)
    jaw = [v for _, v in goals_by_servo(read_trace(trace), [1])[1]]
    streamed = jaw[result.writes_before:result.writes_before + result.stats.frames_sent]
    assert max(streamed) == 2560              # the calibration's last point (clamped beyond it)
    assert np.abs(np.diff(streamed)).max() <= 30                  # 3000 ticks/s at 100 Hz
    assert max(jaw) <= 2600


def test_release_on_exit_goes_limp_only_at_neutral(tmp_path, params, traj):
    robot = head(params, on_exit="release")
    cal = Calibration(robot, channels=traj.channels)
    trace = tmp_path / "trace.csv"
    with RobotSession(robot, cal, opener=open_robot_bus, port="sim", trace_path=str(trace), log=lambda s: None) as s:
        s.stream(unshaped(traj, cal, robot), status=False)
        sim = s.sim
    rows = read_trace(trace)
    for i, n in zip(cal.ids, cal.neutral):
        assert not sim.servo(i).torque_enabled
        off = [t for t, s, c, v in rows if s == i and c == "torque" and v == 0]
        last_goal = [(t, v) for t, s, c, v in rows if s == i and c == "goal"][-1]
        assert off and off[-1] >= last_goal[0] and last_goal[1] == n


def test_on_a_real_port_the_driver_records_what_it_sent(tmp_path, params, traj):
    """A simulator started apart is, to the session, hardware: the trace is then the driver's."""
    from firmware_sim import SimServoSpec, start_sim
    robot = head(params)
    cal = Calibration(robot, channels=traj.channels)
    trace = tmp_path / "driver.csv"
    with start_sim("dynamixel", [SimServoSpec(id=i, position=int(n)) for i, n in zip(cal.ids, cal.neutral)],
                   protocol=2, baud=1_000_000) as sim:
        with RobotSession(robot, cal, opener=open_robot_bus, port=sim.port, trace_path=str(trace), log=lambda s: None) as s:
            result = s.stream(unshaped(traj, cal, robot), status=False)
        received = [(int(servo), int(v)) for _, servo, c, v in sim.trace_rows() if c == "goal"]
    sent = [(s_, v) for _, s_, c, v in read_trace(trace) if c == "goal"]
    assert sent == received                      # every goal the driver sent arrived, in order
    assert len(sent) >= 5 * result.stats.frames_sent
    assert {c for _, _, c, _ in read_trace(trace)} >= {"goal", "torque", "present"}


def test_a_bus_speaking_the_other_protocol_is_named_with_the_protocol_and_baud_tried(params, traj):
    """A simulator serving protocol 1 (AX-12A), the robot file asking protocol 2: the error says what
    was tried and that the other protocol or another baud may be why (a newcomer's first error)."""
    from animatronic.errors import BusError
    from firmware_sim import SimServoSpec, start_sim
    robot = head(params)
    cal = Calibration(robot, channels=traj.channels)
    with start_sim("dynamixel", [SimServoSpec(id=i, model="AX-12A") for i in cal.ids],
                   protocol=1, baud=robot.bus.baud) as sim:
        session = RobotSession(robot, cal, opener=open_robot_bus, port=sim.port, log=lambda s: None)
        with pytest.raises(BusError) as e:
            with session:
                pytest.fail("the session must not open")
    message = str(e.value)
    assert "\n" not in message and "does not answer on " + sim.port in message
    assert (f"tried Dynamixel protocol 2 at {robot.bus.baud} baud: servos set to protocol 1 (bus.protocol) "
            "or to a different baud (bus.baud) do not answer") in message


def test_a_port_given_as_option_is_named_as_the_option(params, traj):
    """`--port /dev/x` that cannot be opened is `--port: cannot open`, not the file's `bus.port`."""
    from animatronic.errors import BusError
    robot = head(params)
    cal = Calibration(robot, channels=traj.channels)
    with pytest.raises(BusError, match=r"^--port: cannot open /dev/does-not-exist"):
        with RobotSession(robot, cal, opener=open_robot_bus, port="/dev/does-not-exist", log=lambda s: None):
            pytest.fail("the session must not open")
