"""The planner's model of each servo with its controller, and the prediction it makes.

A goal sent at time t reaches the horn `delay_s` later: the servo's own response lag (`lag_s` of its
dynamics) plus what the controller does with a frame, its family record's `hold_frames` (frames)
and `pulse_wait_s` (animatronic/families):

- Dynamixel: the goal is taken at once and held until the next frame: on average half a frame late
  against the straight line through the goals the planner works with;
- Pololu Maestro (speed 0 while streaming, as the driver sets it): the target jumps and is held for
  the frame (half a frame, like a Dynamixel), and goes out with the channel's next pulse, one every
  20 ms (half of one on average);
- SSC-32: each frame is a group move with T = the frame period, a linear ramp from the last pulse to
  the new one over one period, which its pulses sample as they go: exactly one frame late.

Behind that the horn moves at most at the servo's `speed` and changes speed at most by its `accel`
(a rate limiter, so goals that ask for more than the servo can do are predicted as what it does), and
goal changes inside its `deadband` do not move it. The numbers are the robot file's resolved
`dynamics` (datasheet defaults from calib/models.py), never the simulator's.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

import animatronic.families as families

if TYPE_CHECKING:
    from calib.robot import Robot
    from calib.transmission import Calibration

#: The prediction integrates each horn's motion in steps of at most this (s), and at least this many
#: per frame: with the braking speed exact for the step (below), the coarsest steps that stay close
#: to the continuous motion (measured: docs/performance.md, "How the QP's settings were chosen").
SUBSTEP_S = 0.007
MIN_SUBSTEPS = 2


@dataclass(frozen=True)
class Plant:
    """One servo as the planner sees it, in device units and seconds."""

    name: str
    lo: int
    hi: int
    neutral: int
    speed: float            # what the servo itself can do (units/s)
    accel: float            # units/s^2
    deadband: float         # units
    delay_s: float          # goal sent -> horn following (lag + the controller's hold)
    lead_s: float           # the robot file's optional extra offset: frames go this much earlier still
    max_step: float         # the robot file's max_speed per frame, as SafetyStage applies it (inf: none)

    @property
    def advance_s(self) -> float:
        """How early the goal for time t is sent: the delay, plus the optional lead."""
        return self.delay_s + self.lead_s

    def step_limit(self, rate_hz: float) -> float:
        """The largest change per frame of the motion the planner asks for: the servo's speed and
        the user's max_speed, whichever is lower."""
        return min(self.speed / rate_hz, self.max_step)


def plants(robot: "Robot", cal: "Calibration", rate_hz: float) -> list[Plant]:
    """The servos of `cal` (in its order) as plants streamed at `rate_hz`."""
    family = families.get(robot.bus.kind)
    hold = family.hold_frames / rate_hz + family.pulse_wait_s
    out = []
    for i, name in enumerate(cal.servo_names):
        s = robot.servos[name]
        d = s.dynamics
        step = math.inf if s.max_speed is None else max(1.0, math.floor(s.max_speed / rate_hz))
        out.append(Plant(name=name, lo=int(cal.lo[i]), hi=int(cal.hi[i]), neutral=int(cal.neutral[i]),
                         speed=d.speed, accel=d.accel, deadband=d.deadband,
                         delay_s=d.lag_s + hold, lead_s=robot.lead_s, max_step=step))
    return out


def delayed_at(values: np.ndarray, times: np.ndarray, at: np.ndarray, shift_s: np.ndarray,
               before: np.ndarray) -> np.ndarray:
    """values[:, i] (on `times`) read at `at - shift_s[i]`: the straight line through them, held
    at the end, `before[i]` before the first."""
    out = np.empty((len(at), values.shape[1]), dtype=float)
    for i in range(values.shape[1]):
        out[:, i] = np.interp(at - shift_s[i], times, values[:, i], left=before[i])
    return out


def delayed(values: np.ndarray, times: np.ndarray, shift_s: np.ndarray, before: np.ndarray) -> np.ndarray:
    """values[k, i] read at times[k] - shift_s[i] (linear interpolation, held at the end; `before[i]`
    before the first frame): the goals as the horn receives them (positive shift), or the motion
    to send early (negative shift)."""
    return delayed_at(values, times, times, shift_s, before)


def predict(goals: np.ndarray, times: np.ndarray, servo_plants: list[Plant], rate_hz: float,
            start: np.ndarray | None = None,
            reuse: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Where the servos will be at each frame time, for goals sent at those times (float units).

    The goals reach each horn `delay_s` later (held between frames, or ramped on an SSC-32, as
    the straight line through them), and the horn chases that goal as fast as its speed and
    acceleration let it, braking so as to stop on it (a trapezoidal profile, in steps of `SUBSTEP_S`
    or less). `reuse` = (goals, prediction) of an earlier call on the same times, plants and
    start: a servo whose goals are the same keeps its prediction (the shaping stage's later
    solves change only the servos the closures involve).
    """
    n, m = goals.shape
    start = np.array([p.neutral for p in servo_plants], float) if start is None else np.asarray(start, float)
    if n == 0:
        return np.zeros((0, m))
    out = np.empty((n, m))
    todo = list(range(m))
    if reuse is not None and reuse[0].shape == goals.shape:
        same = np.all(reuse[0] == goals, axis=0)
        out[:, same] = reuse[1][:, same]
        todo = np.flatnonzero(~same).tolist()
    if not todo:
        return out
    sub = max(MIN_SUBSTEPS, int(np.ceil(1.0 / (rate_hz * SUBSTEP_S))))
    dt = 1.0 / (rate_hz * sub)
    fine = times[0] + np.arange((n - 1) * sub + 1) * dt
    desired = delayed_at(np.asarray(goals[:, todo], float), times, fine,
                         np.array([servo_plants[i].delay_s for i in todo]), start[todo])
    for j, i in enumerate(todo):
        plant = servo_plants[i]
        out[:, i] = _chase(desired[:, j].tolist(), float(start[i]), plant.speed * dt, plant.accel * dt * dt,
                           plant.deadband)[::sub]
    return out


def _chase(desired: list[float], pos: float, v_max: float, a_max: float, band: float) -> list[float]:
    """One horn chasing `desired` (one value per step), from rest at `pos`: positions per step.

    Each step: the speed wanted is the fastest from which the horn can still brake to a stop on
    the goal in steps of this size (v + the braking distance from v - a_max at most the distance:
    sqrt(a^2 / 4 + 2 a distance) - a / 2, at most v_max; none inside the deadband), reached by
    changing the speed by at most a_max; a step as long as the distance left or longer (whichever
    its direction) puts the horn on the goal, at rest.
    Plain floats and branches rather than numpy (a few thousand steps on one scalar each) or
    min/abs/copysign calls: this loop is most of the shaping stage's time."""
    out = [pos]
    append = out.append
    sqrt = math.sqrt
    vel = 0.0
    two_a = 2.0 * a_max
    half_a = 0.5 * a_max
    quarter_a2 = half_a * half_a
    below = -band
    for goal in desired[1:]:
        error = goal - pos
        if error > band:
            dist = error
            wanted = sqrt(quarter_a2 + two_a * error) - half_a
            if wanted > v_max:
                wanted = v_max
        elif error < below:
            dist = -error
            wanted = half_a - sqrt(quarter_a2 - two_a * error)
            if wanted < -v_max:
                wanted = -v_max
        else:
            dist = error if error >= 0.0 else -error
            wanted = 0.0
        dv = wanted - vel
        if dv > a_max:
            vel += a_max
        elif dv < -a_max:
            vel -= a_max
        else:
            vel += dv
        if (vel if vel >= 0.0 else -vel) >= dist:
            pos = goal                 # arrives: never past the goal
            vel = 0.0
        else:
            pos += vel
        append(pos)
    return out


def limit_goals(goals: np.ndarray, servo_plants: list[Plant], start: np.ndarray | None = None) -> np.ndarray:
    """Integer goals within the limits, each change from the one before (from `start`, the
    neutral the session starts at) at most the servo's max_speed per frame: exactly what the
    stream's SafetyStage lets through, so it then changes nothing."""
    g = np.rint(np.asarray(goals, float))
    lo = np.array([p.lo for p in servo_plants], float)
    hi = np.array([p.hi for p in servo_plants], float)
    step = np.array([p.max_step for p in servo_plants])
    g = np.clip(np.where(np.isfinite(g), g, np.array([p.neutral for p in servo_plants], float)), lo, hi)
    if np.all(np.isinf(step)) or len(g) == 0:
        return g.astype(np.int64)
    prev = np.clip(np.array([p.neutral for p in servo_plants], float) if start is None else start, lo, hi)
    within = np.all(np.abs(np.diff(np.vstack([prev, g]), axis=0)) <= step, axis=0)
    for i in np.flatnonzero(~within):         # (shaped goals mostly are within every step already)
        g[:, i] = _step_limited(g[:, i].tolist(), float(prev[i]), float(step[i]), float(lo[i]), float(hi[i]))
    return g.astype(np.int64)


def _step_limited(goals: list[float], prev: float, step: float, lo: float, hi: float) -> list[float]:
    """One servo's goals, each at most `step` from the one before (from `prev`), within [lo, hi].

    Only the stretches that need it are stepped through: from a change larger than `step` until
    the limited goal has caught up with the goals again (from there it is the goals themselves,
    up to the next such change: exact because `limit_goals` has put them within [lo, hi] first)."""
    g = np.asarray(goals, float)
    jumps = np.flatnonzero(np.abs(np.diff(np.concatenate([[prev], g]))) > step).tolist()
    out = list(goals)
    k = 0
    while True:
        j = bisect.bisect_left(jumps, k)
        if j == len(jumps):
            return out
        k = jumps[j]
        if k > 0:
            prev = out[k - 1]
        while k < len(out):
            prev = min(max(prev + min(max(goals[k] - prev, -step), step), lo), hi)
            out[k] = prev
            k += 1
            if prev == goals[k - 1]:
                break
