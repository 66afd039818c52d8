"""The safety stage applied last: limits, then the speed limit, on integers, whatever the input."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from animatronic.stream.safety import SafetyStage

LO = np.array([1990, 1650, 1000])
HI = np.array([2600, 2250, 3000])
SPEEDS = [3000.0, None, 450.0]   # ticks per second; None = no speed limit
RATE = 100.0

goals = st.lists(st.integers(-10**9, 10**9), min_size=3, max_size=3).map(np.array)


@settings(max_examples=200, deadline=None)
@given(st.lists(goals, min_size=1, max_size=40))
def test_goals_never_leave_limits_nor_exceed_the_speed_limit(sequence):
    stage = SafetyStage(LO, HI, SPEEDS, RATE)
    prev = np.array([2048, 2048, 2048])
    for goal in sequence:
        out = stage.apply(goal, prev)
        assert out.dtype == np.int64
        assert np.all(out >= LO) and np.all(out <= HI)
        step = np.abs(out - prev)
        assert step[0] <= 30 and step[2] <= 4            # 3000/100 and floor(450/100)
        # Where the clamped target is within one step it is reached exactly.
        target = np.clip(goal, LO, HI)
        reach = np.array([30, np.inf, 4]) >= np.abs(target - prev)
        assert np.all(out[reach] == target[reach])
        # Otherwise the servo moves by exactly one full step toward it.
        assert np.all(np.sign(out - prev)[~reach] == np.sign(target - prev)[~reach])
        prev = out


def test_the_first_goal_without_a_previous_one_is_only_clamped():
    stage = SafetyStage(LO, HI, SPEEDS, RATE)
    assert stage.apply(np.array([0, 9999, 2000]), None).tolist() == [1990, 2250, 2000]


def test_with_speed_takes_the_slower_of_the_servo_and_the_neutral_speed():
    stage = SafetyStage(LO, HI, SPEEDS, RATE).with_speed(400.0)
    assert stage.max_step.tolist() == [4.0, 4.0, 4.0]


def test_a_slow_servo_still_moves_one_unit_per_frame():
    stage = SafetyStage([0], [100], [10.0], 100.0)     # 0.1 unit per frame -> 1
    assert stage.apply(np.array([100]), np.array([0])).tolist() == [1]


# ---- Whatever the trajectory, on any valid robot: the goals the streaming layer sends ----------

import json  # noqa: E402

from animatronic.stream.session import RobotSession, frame_targets, unshaped  # noqa: E402
from animatronic.simbus import open_robot_bus
from animatronic.trajectory import Trajectory  # noqa: E402
from calib.robot import load_robot
from simtrace import goal_jumps  # noqa: E402
from calib.transmission import Calibration  # noqa: E402

CHANNELS = ("ULO", "LLO", "JO", "LW")
# (kind, protocol, model, units range): one servo model per family the robot file knows.
FAMILIES = [("dynamixel", 2, "XL330-M288-T", 0, 4095), ("dynamixel", 1, "AX-12A", 0, 1023),
            ("maestro", None, "hobby", 2000, 10000), ("ssc32", None, "hobby", 500, 2500)]

# Anything a planner, a CSV or a bug could put in a trajectory.
mm_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                      st.sampled_from([np.nan, np.inf, -np.inf, 1e308, -1e308, 5e-324, 0.0]),
                      st.floats(-30, 30))


@st.composite
def servo_nodes(draw, family, sid):
    _, _, model, umin, umax = family
    n = draw(st.integers(2, 4))
    lo = draw(st.integers(umin, umax - n))
    hi = draw(st.integers(lo + n, umax))
    # The curve within the limits, or anywhere the model reaches (limits narrowed after measuring).
    ulo, uhi = (lo, hi) if draw(st.booleans()) else (umin, umax)
    units = sorted(draw(st.lists(st.integers(ulo, uhi), min_size=n, max_size=n, unique=True)))
    if draw(st.booleans()):
        units.reverse()                                   # a servo mounted reversed
    mm = sorted(draw(st.lists(st.integers(-10_000, 10_000), min_size=n, max_size=n, unique=True)))
    chans = draw(st.lists(st.sampled_from(CHANNELS), min_size=1, max_size=3, unique=True))
    weights = [draw(st.floats(-1000, 1000).filter(lambda w: abs(w) > 1e-3)) for _ in chans]
    node = {"id": sid, "model": model, "drive": dict(zip(chans, weights)),
            "calibration": [[m / 10, u] for m, u in zip(mm, units)], "limits": [lo, hi]}
    if draw(st.booleans()):
        node["neutral"] = draw(st.integers(lo, hi))
    if draw(st.booleans()):
        node["max_speed"] = draw(st.floats(0.01, 1e6))
    return node


@st.composite
def robots(draw, tmp_dir):
    family = draw(st.sampled_from(FAMILIES))
    kind, protocol, *_ = family
    ids = draw(st.lists(st.integers(1, 5), min_size=1, max_size=4, unique=True))
    doc = {"name": "drawn", "bus": {"kind": kind, "port": "sim"},
           "rate_hz": draw(st.floats(1, 1000)), "lead_s": draw(st.floats(0, 1)),
           "servos": {f"s{i}": draw(servo_nodes(family, i)) for i in ids}}
    if protocol is not None:
        doc["bus"]["protocol"] = protocol
    path = tmp_dir / "robot.yaml"
    path.write_text(json.dumps(doc))                      # JSON is YAML: a robot file like any other
    return load_robot(path)


@st.composite
def trajectories(draw, channels=CHANNELS):
    n = draw(st.integers(0, 25))
    rate = draw(st.sampled_from([50.0, 100.0, 120.0]))
    values = draw(st.lists(st.lists(mm_values, min_size=len(channels), max_size=len(channels)),
                           min_size=n, max_size=n))
    return Trajectory(np.arange(n) / rate, np.array(values, dtype=float).reshape(n, len(channels)),
                      tuple(channels))


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_any_trajectory_on_any_valid_robot_is_sent_within_limits_and_speed(tmp_path_factory, data):
    """NaN, inf, huge, empty: through frame_targets (calibration) and the session's safety stage,
    with frames skipped at random, every goal is an integer within the limits and moves at most
    max_speed / rate (at least one unit) from the previous goal sent."""
    robot = data.draw(robots(tmp_path_factory.mktemp("robot")))
    traj = data.draw(trajectories())
    cal = Calibration(robot, channels=traj.channels)
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim")        # not opened: its safety stage only
    _, targets = frame_targets(traj, cal.to_device, robot.rate_hz, robot.lead_s)
    assert len(targets) == (0 if len(traj.times) == 0 else
                            int(round((traj.times[-1] - traj.times[0]) * robot.rate_hz)) + 1)
    rate = robot.rate_hz
    step = np.array([max(1.0, np.floor(robot.servos[n].max_speed / rate))
                     if robot.servos[n].max_speed else np.inf for n in cal.servo_names])
    previous = data.draw(st.lists(st.integers(-10**12, 10**12), min_size=cal.n_servos,
                                  max_size=cal.n_servos).map(np.array))   # even a wild start
    previous = session.stage.apply(previous, None)
    assert np.all((previous >= cal.lo) & (previous <= cal.hi))
    sent = sorted(data.draw(st.sets(st.integers(0, max(0, len(targets) - 1)))) if len(targets) else [])
    for k in sent:
        goal = session.stage.apply(targets[k], previous)
        assert goal.dtype == np.int64
        assert np.all((goal >= cal.lo) & (goal <= cal.hi)), (k, goal, cal.lo, cal.hi)
        assert np.all(np.abs(goal - previous) <= step), (k, goal, previous, step)
        previous = goal


@settings(max_examples=6, deadline=None)
@given(st.sampled_from(["dynamixel-head.yaml", "maestro-head.yaml", "ssc32-head.yaml"]),
       st.data())
def test_on_the_simulator_every_goal_received_is_within_limits_and_speed(tmp_path_factory, head, data):
    """The same, end to end: what the simulated servos received (the simulator's trace) while a
    trajectory of NaN, inf and huge values streamed, from the first goal to the last."""
    import csv
    import dataclasses

    from animatronic.paths import shipped
    base = load_robot(shipped("robots", head))
    speeds = data.draw(st.lists(st.floats(50, 5000), min_size=len(base.servos), max_size=len(base.servos)))
    robot = dataclasses.replace(base, servos={n: dataclasses.replace(s, max_speed=v)
                                              for (n, s), v in zip(base.servos.items(), speeds)})
    traj = data.draw(trajectories(robot.channels))
    cal = Calibration(robot, channels=traj.channels)
    trace = tmp_path_factory.mktemp("trace") / "trace.csv"
    with RobotSession(robot, cal, opener=open_robot_bus, port="sim", trace_path=str(trace), log=lambda s: None) as session:
        session.stream(unshaped(traj, cal, robot), status=False)
    with open(trace, newline="") as f:
        everything = list(csv.DictReader(f))
    rows = [r for r in everything if r["command"] == "goal"]
    record = [(float(r["time_s"]), int(r["servo"]), r["command"], float(r["value"])) for r in everything]
    for j, (i, name) in enumerate(zip(cal.ids, cal.servo_names)):
        goals = np.array([int(r["value"]) for r in rows if int(r["servo"]) == i])
        assert len(goals) >= 1 and goals[0] == cal.neutral[j]   # the simulated servos start at neutral
        assert np.all((goals >= cal.lo[j]) & (goals <= cal.hi[j])), name
        step = max(1.0, np.floor(robot.servos[name].max_speed / robot.rate_hz))
        assert not goal_jumps(record, i, step, robot.rate_hz), name
        assert goals[-1] == cal.neutral[j]                # neutral last
