"""`shape()`: the plan (mm) -> the goals to stream (device units), servo-aware or as calibrated.

    motion = shape(traj, segments, params, robot, cal)                  # shaped (the default)
    motion = shape(traj, segments, params, robot, cal, enabled=False)   # --shaping off

Frame k is sent at voice-clock time `times[k] = start + k / rate` (one frame per plan frame at the
robot's rate, the plan held at its ends). Unshaped, it carries the calibrated plan at
`times[k] + lead_s`, as the stream always did. Shaped, each servo's goals are the QP's motion sent
that servo's own delay early (plant.py), so the horn arrives on the voice's time.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from animatronic.shaping.motion import ShapedMotion
from animatronic.shaping.problem import ShapingProblem
from animatronic.shaping.plant import Plant, delayed, limit_goals, plants, predict
from animatronic.trajectory import Trajectory

if TYPE_CHECKING:
    from animatronic.engine.params import ParamSet
    from animatronic.segments import Segment
    from calib.robot import Robot
    from calib.transmission import Calibration


#: Solves again, at most this many times, where the prediction misses a closure the QP made.
CORRECTIONS = 2
#: ... where the prediction misses some closure row by at least this much (mm) more than the QP's motion.
ENOUGH_MM = 0.02


def frame_times(traj: Trajectory, rate_hz: float) -> np.ndarray:
    """start + k / rate for frames 0..round(duration * rate); none for an empty plan."""
    if len(traj.times) == 0:
        return np.zeros(0)
    if not np.all(np.isfinite(traj.times)):
        raise ValueError("trajectory times must be finite")
    start = float(traj.times[0])
    n = int(round((float(traj.times[-1]) - start) * rate_hz)) + 1
    return start + np.arange(n) / rate_hz


def planned_units(cal: "Calibration", values_mm: np.ndarray) -> np.ndarray:
    """The calibrated plan in device units without rounding: drive mix, curve, limits (float).
    Frames where an input the servo uses is not finite give its neutral (as `to_device` does)."""
    v = np.asarray(values_mm, float).reshape(-1, len(cal.channels))
    disp, broken = cal.displacement(v)
    out = np.empty(disp.shape)
    for i in range(cal.n_servos):
        mm, units = cal.curve(i)
        with np.errstate(invalid="ignore", over="ignore"):
            u = np.interp(np.where(broken[:, i], 0.0, disp[:, i]), mm, units)
        u = np.where(broken[:, i] | ~np.isfinite(u), cal.neutral[i], u)
        out[:, i] = np.clip(u, cal.lo[i], cal.hi[i])
    return out


def shape(traj: Trajectory, segments: Sequence["Segment"], params: "ParamSet | None", robot: "Robot",
          cal: "Calibration", *, enabled: bool = True,
          start: tuple[np.ndarray, np.ndarray] | None = None) -> ShapedMotion:
    """The motion to stream for `traj` (planned from `segments` with `params`) on `robot`.
    `start`: (the servos' predicted position, the last goal sent) where the motion begins, for a
    motion that continues another one (a long reply's next part, head/chain.py); default: at
    neutral, as a stream starts."""
    rate = float(robot.rate_hz)
    servo_plants = plants(robot, cal, rate)
    times = frame_times(traj, rate)
    m = cal.n_servos
    if len(times) == 0:
        empty = np.zeros((0, m))
        return ShapedMotion(rate, times, empty.astype(np.int64), empty, empty, cal.servo_names,
                            channels=cal.channels, cal=cal, shaped=enabled)
    planned = planned_units(cal, traj.sample(times))
    warnings: list[str] = []
    position, last_goal = (None, None) if start is None else (np.asarray(start[0], float),
                                                              np.asarray(start[1], float))
    if not enabled:
        goals = limit_goals(cal.to_device(traj.sample(times + robot.lead_s)), servo_plants, last_goal)
        predicted = predict(goals, times, servo_plants, rate, start=position)
    else:
        problem = ShapingProblem(planned, times, segments, params, cal, servo_plants, rate, start=position)
        warnings += problem.warnings
        tighten = None
        advance = -np.array([p.advance_s for p in servo_plants])
        last_goals: np.ndarray | None = None
        for attempt in range(CORRECTIONS + 1):
            wanted = problem.solve(tighten)
            sent = delayed(wanted + braking_lead(wanted, servo_plants, rate), times, advance, wanted[0])
            goals = limit_goals(sent, servo_plants, last_goal)
            predicted = predict(goals, times, servo_plants, rate, start=position,
                                reuse=None if last_goals is None else (last_goals, predicted))
            last_goals = goals
            # The QP plans on a linear model of the servos; where the prediction (the servos'
            # own braking and acceleration) misses a closure the QP's motion made, ask for that
            # much more there, and solve again.
            shortfall = problem.shortfall(predicted, wanted)
            if attempt == CORRECTIONS or shortfall is None or np.max(shortfall, initial=0.0) < ENOUGH_MM:
                break
            tighten = shortfall if tighten is None else tighten + shortfall
    return ShapedMotion(rate, times, goals, predicted, planned, cal.servo_names, tuple(warnings),
                        channels=cal.channels, cal=cal, shaped=enabled)


def braking_lead(positions: np.ndarray, servo_plants: list[Plant], rate: float) -> np.ndarray:
    """How far ahead of where a servo should be its goal must be while it moves: a servo that
    brakes so as to stop on its goal runs at speed v only while the goal is v^2 / (2 accel) ahead."""
    v = np.gradient(positions, axis=0) * rate if len(positions) > 1 else np.zeros_like(positions)
    accel = np.array([p.accel for p in servo_plants])
    return v * np.abs(v) / (2.0 * accel)


