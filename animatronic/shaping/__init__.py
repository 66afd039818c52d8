"""Servo-aware shaping (docs/shaping.md): from the plan (mm) to the goals to send, so the lips close on the
robot, and the measurement of what the servos achieved.

Between the engine and the stream. Modules, in the order they are used:

- `plant`: the planner's model of each servo and its controller (delay, speed, acceleration,
  deadband, from the robot file's resolved `dynamics`) and the prediction of the achieved motion;
- `closures`: where the parameter file's closure phones need the lips shut (or the lower lip at
  its labiodental target), as constraints on the predicted channels;
- `qp`: the sparse convex QP (OSQP) per utterance: close to the calibrated plan, within limits,
  `max_speed`, speed and acceleration, closed where the closures say;
- `stage`: the public `shape()`, returning a `ShapedMotion` (`motion`, with `servos_to_channels`);
- `achieved`: what the robot actually did, from a trace's `present` rows, and the closure report;
- `worker`: `shape()` in a forked process, for a one-shot command (`say`) whose first frame would
  otherwise wait for the solver's import.

The stage receives the robot and its `Calibration` from the caller and only reads them. The names
below are imported on first use (PEP 562), so that importing `worker` imports nothing heavy.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ShapedMotion", "servos_to_channels", "shape"]


def __getattr__(name: str) -> Any:
    if name in ("ShapedMotion", "servos_to_channels"):
        from animatronic.shaping import motion
        return getattr(motion, name)
    if name == "shape":
        from animatronic.shaping.stage import shape
        return shape
    raise AttributeError(f"module 'animatronic.shaping' has no attribute {name!r}")
