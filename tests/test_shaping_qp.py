"""The shaping QP's guarantees, from any input on any accepted robot file, and its behaviour:
goals within the limits and max_speed, sent each servo's own delay early; closures held in the
prediction; a head that cannot close says so once. (Closure on the simulated servos themselves:
tests/test_shaping_sim.py.)"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.paths import shipped
from animatronic.segments import Segment
from animatronic.shaping import shape
from animatronic.shaping.closures import closure_spans
from animatronic.shaping.plant import plants
from animatronic.shaping.stage import braking_lead
from animatronic.trajectory import Trajectory
from calib.robot import load_robot
from calib.transmission import Calibration
from test_stream_safety import FAMILIES, servo_nodes, trajectories

ROOT = Path(__file__).resolve().parents[1]
PARAMS = load_default_params("it")
LABELS = ["#", "a", "m", "p", "b", "f", "v", "i", "o", "t"]


@st.composite
def robots_with_dynamics(draw, tmp_dir):
    """Any robot file the loader accepts, `dynamics:` blocks included."""
    family = draw(st.sampled_from(FAMILIES))
    kind, protocol, *_ = family
    ids = draw(st.lists(st.integers(1, 5), min_size=1, max_size=4, unique=True))
    servos = {}
    for i in ids:
        node = draw(servo_nodes(family, i))
        if draw(st.booleans()):
            dyn = {}
            for key, strat in (("speed", st.floats(0.5, 1e7)), ("accel", st.floats(0.5, 1e9)),
                               ("lag_s", st.floats(0, 0.5)), ("deadband", st.floats(0, 1))):   # spans >= 2
                if draw(st.booleans()):
                    dyn[key] = draw(strat)
            if dyn:
                node["dynamics"] = dyn
        servos[f"s{i}"] = node
    doc = {"name": "drawn", "bus": {"kind": kind, "port": "sim"}, "rate_hz": draw(st.sampled_from([50, 100, 120])),
           "lead_s": draw(st.sampled_from([0.0, 0.02])), "servos": servos}
    if protocol is not None:
        doc["bus"]["protocol"] = protocol
    path = tmp_dir / "robot.yaml"
    path.write_text(json.dumps(doc))
    return load_robot(path)


@st.composite
def segments_over(draw, duration: float):
    """Phones (closures among them) tiling [0, duration]."""
    cuts = sorted(draw(st.lists(st.floats(0.0, max(duration, 1e-3)), max_size=12)))
    edges = [0.0] + [c for c in cuts if 0.0 < c < duration] + [max(duration, 1e-3)]
    out = []
    for a, b in zip(edges, edges[1:]):
        if b - a > 1e-4:
            out.append(Segment(draw(st.sampled_from(LABELS)), a, b))
    return out or [Segment("#", 0.0, max(duration, 1e-3))]


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_no_goal_outside_the_limits_or_above_max_speed(tmp_path_factory, data):
    """NaN, inf, huge values, closures anywhere: every shaped goal is an integer within the limits,
    moving at most max_speed / rate (at least one unit) per frame from the neutral the stream
    starts at: exactly what SafetyStage would let through."""
    robot = data.draw(robots_with_dynamics(tmp_path_factory.mktemp("robot")))
    raw = data.draw(trajectories(("ULO", "LLO", "JO", "LW")))
    channels = PARAMS.channels
    values = np.zeros((len(raw.times), len(channels)))
    for j, ch in enumerate(raw.channels):
        values[:, channels.index(ch)] = raw.values[:, j]
    traj = Trajectory(raw.times, values, channels)
    segments = data.draw(segments_over(float(raw.times[-1]) if len(raw.times) else 0.0))
    cal = Calibration(robot, channels=channels)
    motion = shape(traj, segments, PARAMS, robot, cal)
    goals = motion.goals
    assert goals.dtype == np.int64 and goals.shape[1] == cal.n_servos
    assert np.all((goals >= cal.lo) & (goals <= cal.hi))
    step = np.array([max(1.0, np.floor(robot.servos[n].max_speed / robot.rate_hz))
                     if robot.servos[n].max_speed else np.inf for n in cal.servo_names])
    path = np.vstack([cal.neutral[np.newaxis, :], goals])
    assert np.all(np.abs(np.diff(path, axis=0)) <= step)
    assert np.all(np.isfinite(motion.predicted)) and np.all(np.isfinite(motion.planned))


def head(name: str):
    robot = load_robot(shipped("robots", f"{name}.yaml"), channels=PARAMS.channels)
    return robot, Calibration(robot, PARAMS.channels)


def test_goals_are_sent_each_servos_own_delay_early() -> None:
    """A slow plan the servos can follow as it is: each servo's goal for time t goes out at
    t - delay (its lag plus the controller's hold), and the prediction is the plan."""
    for name in ("dynamixel-head", "ssc32-head"):
        robot, cal = head(name)
        t = np.arange(0, 2.5, 1 / robot.rate_hz)
        values = np.zeros((len(t), 6))
        moving = (t >= 0.25) & (t <= 2.25)       # from rest to rest, as an utterance goes
        values[:, PARAMS.channels.index("JO")] = np.where(moving, 4.0 * (1 - np.cos(2 * np.pi * (t - 0.25))), 0.0)
        traj = Trajectory(t, values, PARAMS.channels)
        m = shape(traj, [], PARAMS, robot, cal)
        plain = shape(traj, [], PARAMS, robot, cal, enabled=False)
        jaw = cal.servo_names.index("jaw")
        plant = plants(robot, cal, robot.rate_hz)[jaw]
        delay = plant.delay_s
        # (plus, while it moves, the braking distance a servo that stops on its goal keeps ahead)
        lead = braking_lead(m.planned, plants(robot, cal, robot.rate_hz), robot.rate_hz)[:, jaw]
        expected = np.rint(np.interp(t + delay, t, m.planned[:, jaw] + lead))
        np.testing.assert_array_equal(m.goals[:, jaw], expected)
        # (a horn comes to rest anywhere within its deadband of the goal)
        assert np.max(np.abs(m.predicted[:, jaw] - m.planned[:, jaw])) < 1.5 + plant.deadband
        # Unshaped (lead_s 0 on the shipped heads) the horn trails the plan by the delay.
        lag_error = np.max(np.abs(plain.predicted[:, jaw] - plain.planned[:, jaw]))
        assert lag_error > 3 * np.max(np.abs(m.predicted[:, jaw] - m.planned[:, jaw]))
        assert delay >= 0.5 / robot.rate_hz


def fast_papa(speed: float) -> list[Segment]:
    from animatronic.timings import read_timings
    segs = read_timings(str(ROOT / "docs" / "papa.segs"))
    return [Segment(s.label, s.start / speed, s.end / speed) for s in segs]


@pytest.mark.parametrize("name", ["dynamixel-head", "maestro-head", "ssc32-head"])
def test_predicted_lips_close_through_the_middle_of_every_bilabial(name: str) -> None:
    robot, cal = head(name)
    segs = fast_papa(1.5)
    traj = plan(segs, PARAMS, rate=robot.rate_hz)
    m = shape(traj, segs, PARAMS, robot, cal)
    pred = m.predicted_mm()
    spans = [s for s in closure_spans(segs, PARAMS, robot.rate_hz) if s.kind == "bilabial"]
    assert len(spans) == 5
    for s in spans:
        v = pred.sample(np.array([0.5 * (s.start + s.end)]))[0]
        assert v[0] + v[1] <= -0.4, (s, v[0] + v[1])
    assert m.warnings == ()


def test_goals_differ_from_the_unshaped_plan_where_the_servos_cannot_follow() -> None:
    robot, cal = head("dynamixel-head")
    segs = fast_papa(2.0)
    traj = plan(segs, PARAMS, rate=robot.rate_hz)
    shaped, plain = shape(traj, segs, PARAMS, robot, cal), shape(traj, segs, PARAMS, robot, cal, enabled=False)
    speed = np.array([robot.servos[n].dynamics.speed for n in cal.servo_names]) / robot.rate_hz
    assert np.any(np.abs(np.diff(plain.goals, axis=0)) > speed + 1)         # the plan asks too much
    assert np.all(np.abs(np.diff(shaped.goals, axis=0)) <= np.ceil(speed) + 1)   # shaped never does


CANNOT_CLOSE = """\
name: stiff-head
bus: {kind: dynamixel, port: sim, baud: 1000000, protocol: 2}
rate_hz: 100
servos:
  jaw:
    id: 1
    model: XL330-M288-T
    drive: {JO: 1.0}
    calibration: [[0.0, 2048], [16.0, 2560]]
    limits: [2048, 2600]
  lower_lip:
    id: 3
    model: XL330-M288-T
    drive: {LLO: 1.0, JO: -0.5}
    calibration: [[0.3, 2067], [6.0, 2420]]     # a lip that cannot come down to the other
    limits: [2067, 2460]
"""


def stiff_head(tmp_path: Path, enabled: bool = True):
    """(robot file, calibration, shaped motion of docs/papa.segs) of a head that cannot close."""
    robot_file = tmp_path / "stiff.yaml"
    robot_file.write_text(CANNOT_CLOSE)
    robot = load_robot(robot_file, channels=PARAMS.channels)
    cal = Calibration(robot, PARAMS.channels)
    segs = fast_papa(1.0)
    return robot_file, cal, shape(plan(segs, PARAMS, rate=100.0), segs, PARAMS, robot, cal, enabled=enabled)


def test_a_head_that_cannot_close_says_so_once_and_streams(tmp_path: Path) -> None:
    robot_file, cal, m = stiff_head(tmp_path)
    assert len(m.warnings) == 1
    w = m.warnings[0]
    assert "cannot close the lips" in w and "servo 'lower_lip' reaches +0.30 mm" in w, w
    assert "servo 'jaw' reaches +0.00 mm" in w and "at least +0.30 mm" in w, w
    # ... and the best it can: the lower lip at its limit through the closures.
    lower = cal.servo_names.index("lower_lip")
    assert m.goals[:, lower].min() == cal.lo[lower]
    # The CLI: one warning line, exit 0, and the stream ran.
    r = subprocess.run([sys.executable, "-m", "animatronic", "stream", str(ROOT / "docs" / "papa.segs"),
                        "--robot", str(robot_file), "--no-audio"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    warnings = [line for line in r.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "servo 'lower_lip'" in warnings[0]
    assert "frames sent" in r.stderr


def test_shaping_off_has_no_warning_and_no_qp(tmp_path: Path) -> None:
    _, _, m = stiff_head(tmp_path, enabled=False)
    assert m.warnings == () and not m.shaped


def test_rows_linearised_anew_update_the_solver_as_a_new_setup_would_solve(monkeypatch) -> None:
    """A re-linearisation updates the closure rows' coefficients and bounds in the solver instead
    of setting it up again: it must solve the problem a fresh setup with those rows solves. (The
    Dynamixel head: its lips' curves bend, so rows around another motion have other slopes.) Both
    are solved to a tolerance far below the stage's, so that the two ADMM runs from their different
    starts end on the same solution, and are compared closely."""
    from animatronic.shaping import qp as qp_module
    monkeypatch.setitem(qp_module.SETTINGS, "eps_abs", 1e-4)
    monkeypatch.setitem(qp_module.SETTINGS, "eps_rel", 1e-4)
    monkeypatch.setitem(qp_module.SETTINGS, "max_iter", 100000)
    name = "dynamixel-head"
    from animatronic.shaping.problem import ShapingProblem
    from animatronic.shaping.qp import ShapingQP
    robot, cal = head(name)
    segs = fast_papa(2.0)
    traj = plan(segs, PARAMS, rate=robot.rate_hz)
    times = np.arange(len(traj.times)) / robot.rate_hz
    from animatronic.shaping.stage import planned_units
    problem = ShapingProblem(planned_units(cal, traj.sample(times)), times, segs, PARAMS, cal,
                             plants(robot, cal, robot.rate_hz), robot.rate_hz)
    sel = problem.solve_for
    qp = ShapingQP(problem.on_grid[:, sel], problem.weights[:, sel], problem.bounds.select(sel), problem.closing.rows)
    first, _, _ = qp.solve()
    moved = problem.on_grid.copy()
    moved[:, sel] = first                              # rows around the first solution: new slopes
    again = problem.closure_rows.at(moved)
    assert np.max(np.abs(again.A.toarray() - problem.closing.rows.A.toarray())) > 1e-6   # they did change
    assert qp.relinearise(again)
    updated, _, status = qp.solve()
    fresh, _, _ = ShapingQP(problem.on_grid[:, sel], problem.weights[:, sel], problem.bounds.select(sel),
                            again).solve()
    assert status.startswith("solved")

    # The same problem solved (ADMM from another start: equal within its tolerances): the closure
    # rows met alike (mm), and the same tracking cost (least squares in mm).
    def row_excess(p: np.ndarray) -> np.ndarray:
        return again.A @ p.T.reshape(-1) - again.b

    def cost(p: np.ndarray) -> float:
        return float(np.sum(problem.weights[:, sel] * (p - problem.on_grid[:, sel]) ** 2))

    active = row_excess(fresh) > -0.1                  # the rows that bind (the others have slack)
    assert active.any()
    assert np.max(np.abs(row_excess(updated) - row_excess(fresh))[active]) < 0.01
    assert max(np.max(row_excess(updated)), np.max(row_excess(fresh))) < 0.01
    assert cost(updated) == pytest.approx(cost(fresh), rel=0.002)
    # Rows with another pattern are refused (the caller then sets up anew).
    fewer = type(again)(again.A[:-1], again.b[:-1], again.kinds[:-1])
    assert not qp.relinearise(fewer)


def test_limits_left_out_of_the_qp_are_added_where_a_solution_passes_them(tmp_path: Path, monkeypatch) -> None:
    """The QP gets limit rows only where the motion comes near a limit (problem.LIMIT_BAND); a
    solution that passes a limit where it had none is solved again with rows there. The stiff
    head's lower lip is pressed against its limit through every closure: with no band at all,
    the first solution passes it, and the one `solve` returns does not."""
    import animatronic.shaping.problem as problem_module
    from animatronic.shaping.problem import ShapingProblem
    from animatronic.shaping.qp import ShapingQP
    from animatronic.shaping.stage import frame_times, planned_units
    monkeypatch.setattr(problem_module, "LIMIT_BAND", 0.0)
    robot_file, cal, _ = stiff_head(tmp_path)
    robot = load_robot(robot_file, channels=PARAMS.channels)
    segs = fast_papa(1.0)
    traj = plan(segs, PARAMS, rate=robot.rate_hz)
    times = frame_times(traj, robot.rate_hz)
    problem = ShapingProblem(planned_units(cal, traj.sample(times)), times, segs, PARAMS, cal,
                             plants(robot, cal, robot.rate_hz), robot.rate_hz)
    sel = problem.solve_for
    b = problem.bounds.select(sel)
    first_limited = problem.closing.limited.copy()
    unguarded, _, _ = ShapingQP(problem.on_grid[:, sel], problem.weights[:, sel], b, problem.closing.rows,
                                limited=first_limited).solve()
    assert np.any(unguarded < b.lo - 1.0)                 # the case the rows are added for
    problem.solve()
    solved = problem.last[:, sel]
    assert problem.closing.limited.sum() > first_limited.sum()
    assert np.all(solved >= b.lo - 1.0) and np.all(solved <= b.hi + 1.0)   # (within the solver's tolerance)
