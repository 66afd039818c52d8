"""The shaping stage's shortcuts give what the long way gives: a prediction kept for a servo whose
goals did not change, closure rows built on the solved servos only, the closure rows' layout built
for every span at once, their values read without building them, and max_speed applied only where
the goals jump."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.paths import shipped
from hypothesis import given, settings, strategies as st

from animatronic.shaping.closures import (LABIODENTAL_TOL_MM, ClosureRows, Span, channel_rows, closure_spans,
                                          row_layout, rows_around)
from animatronic.shaping.plant import _step_limited, plants, predict
from animatronic.shaping.stage import frame_times, planned_units, shape
from animatronic.timings import read_timings
from calib.robot import load_robot
from calib.transmission import Calibration

PARAMS = load_default_params("it")
SEGMENTS = read_timings(str(Path(__file__).resolve().parents[1] / "docs" / "papa.segs"))


@pytest.fixture(params=["dynamixel-head", "maestro-head", "ssc32-head"])
def head(request):
    robot = load_robot(shipped("robots", f"{request.param}.yaml"), channels=PARAMS.channels)
    cal = Calibration(robot, channels=PARAMS.channels)
    traj = plan(SEGMENTS, PARAMS, rate=robot.rate_hz)
    return robot, cal, traj


def test_a_kept_prediction_is_the_prediction(head):
    robot, cal, traj = head
    rate = float(robot.rate_hz)
    motion = shape(traj, SEGMENTS, PARAMS, robot, cal)
    servo_plants = plants(robot, cal, rate)
    fresh = predict(motion.goals, motion.times, servo_plants, rate)
    assert np.array_equal(fresh, motion.predicted)
    changed = motion.goals.copy()
    changed[len(changed) // 2:, 0] += 40          # one servo's goals differ: only it is predicted anew
    stale = np.full_like(fresh, np.nan)
    stale[:, 1:] = fresh[:, 1:]
    assert np.array_equal(predict(changed, motion.times, servo_plants, rate, reuse=(motion.goals, stale))[:, 1:],
                          fresh[:, 1:])
    again = predict(changed, motion.times, servo_plants, rate, reuse=(motion.goals, fresh))
    assert np.array_equal(again, predict(changed, motion.times, servo_plants, rate))
    assert not np.array_equal(again[:, 0], fresh[:, 0])


def plan_and_layout(head):
    """(calibration, frame times, the plan in units, the closure rows' layout) of papa.segs."""
    robot, cal, traj = head
    rate = float(robot.rate_hz)
    times = frame_times(traj, rate)
    units = planned_units(cal, traj.sample(times))
    return cal, times, units, row_layout(closure_spans(SEGMENTS, PARAMS, rate), times, cal, cal.n_servos)


def test_rows_on_the_solved_servos_are_the_full_rows_restricted(head):
    cal, times, units, layout = plan_and_layout(head)
    full = rows_around(layout, units, cal)
    involved = np.flatnonzero(np.any(layout.coef != 0, axis=0))
    n = len(times)
    cols = np.concatenate([np.arange(i * n, (i + 1) * n) for i in involved])
    sub = rows_around(layout, units, cal, servos=involved)
    assert len(sub.b) > 0 and np.array_equal(sub.b, full.b)
    assert np.array_equal(sub.A.toarray(), full.A[:, cols].toarray())
    with pytest.raises(ValueError, match="not solved"):
        rows_around(layout, units, cal, servos=involved[1:])


def layout_span_by_span(spans, times, cal, margin_mm=0.5):
    """The closure rows' layout the long way: each span's frames inside it and its centre."""
    aperture, lower = channel_rows(cal, ("ULO", "LLO")), channel_rows(cal, ("LLO",))
    coef, bound, kinds, t_all = [], [], [], []
    for span in spans:
        inside = times[(times >= span.start) & (times <= span.end)]
        samples = np.unique(np.append(inside, 0.5 * (span.start + span.end)))
        samples = samples[(samples >= times[0]) & (samples <= times[-1])]
        if span.kind == "bilabial":
            sides = [(aperture, 1.0, -margin_mm)]
        else:
            sides = [(lower, 1.0, span.llo_target + LABIODENTAL_TOL_MM),
                     (lower, -1.0, -(span.llo_target - LABIODENTAL_TOL_MM))]
        for c, sign, b in sides:
            for t in samples:
                coef.append(sign * c)
                bound.append(b)
                kinds.append(span.kind)
                t_all.append(t)
    return np.array(coef).reshape(-1, cal.n_servos), np.array(bound), kinds, np.array(t_all)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["bilabial", "labiodental"]), st.floats(-0.2, 3.0),
                          st.floats(0.0, 0.3), st.floats(-3.0, 1.0)), max_size=12),
       st.sampled_from([0.0, 0.005, 0.013]))
def test_the_layout_of_all_spans_at_once_is_the_layout_span_by_span(drawn, offset):
    """Spans anywhere (partly or wholly off the frames, shorter than a frame, centred on one)."""
    robot = load_robot(shipped("robots", "dynamixel-head.yaml"), channels=PARAMS.channels)
    cal = Calibration(robot, channels=PARAMS.channels)
    times = offset + np.arange(201) / 50.0
    spans = [Span(kind, a, a + d, ("m",), target) for kind, a, d, target in drawn]
    spans.append(Span("bilabial", times[7], times[9], ("m",), np.nan))     # a centre on a frame
    layout = row_layout(spans, times, cal, cal.n_servos)
    coef, bound, kinds, t = layout_span_by_span(spans, times, cal)
    assert np.array_equal(layout.coef, coef) and np.array_equal(layout.bound, bound) and layout.kinds == kinds
    assert np.allclose(times[layout.k0] + layout.f * (times[1] - times[0]), t, atol=1e-9)


def test_the_rows_values_are_the_rows_linearised_at_the_motion(head):
    cal, times, units, layout = plan_and_layout(head)
    rows = ClosureRows(layout, cal, deadband=np.full(cal.n_servos, 2.0))
    moved = units + 40.0 * np.sin(np.arange(len(units)) / 7.0)[:, np.newaxis]   # onto other segments
    for p in (units, moved):
        at = rows.at(p)
        assert len(at.b) > 0
        np.testing.assert_allclose(rows.values(p), at.A @ p.T.reshape(-1) - at.b, atol=1e-9)


def step_limited_long_way(goals, prev, step, lo, hi):
    out = []
    for goal in goals:
        prev = min(max(prev + min(max(goal - prev, -step), step), lo), hi)
        out.append(prev)
    return out


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(0, 1000), max_size=60), st.integers(0, 1000), st.integers(1, 60))
def test_max_speed_applied_where_the_goals_jump_is_max_speed_applied_everywhere(goals, prev, step):
    g = [float(x) for x in goals]
    assert _step_limited(g, float(prev), float(step), 0.0, 1000.0) == \
        step_limited_long_way(g, float(prev), float(step), 0.0, 1000.0)
