"""The shared step of every command that plans: a resolved input (animatronic.resolver) -> plan ->
shaped motion (`say`, `stream`, `plan --robot`, and what serves or previews speech)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from animatronic.engine.params import ParamSet
from animatronic.segments import Segment

if TYPE_CHECKING:
    from animatronic.resolver import Resolved
    from animatronic.shaping import ShapedMotion
    from animatronic.trajectory import Trajectory
    from calib.robot import Robot
    from calib.transmission import Calibration

#: `--shaping` values (say, stream): on = servo-aware goals (the default), off = the calibrated plan.
SHAPING_CHOICES = ("on", "off")


@dataclass(frozen=True)
class Utterance:
    """One utterance ready to stream: its segments, the plan (mm) and the motion for the robot."""
    segments: Sequence[Segment]
    plan: "Trajectory"
    motion: "ShapedMotion"


def _stderr(message: str) -> None:
    sys.stderr.write(message + "\n")


def plan_input(got: "Resolved", robot: "Robot", cal: "Calibration", shaping: bool = True,
               note: Callable[[str], None] | None = None,
               shaper: Callable[..., "ShapedMotion"] | None = None,
               params: ParamSet | None = None) -> Utterance:
    """A resolved input (animatronic.resolver) -> shaped motion: its segments planned at the robot's
    rate, or the plan it already is (FAP, trajectory CSV) shaped as it is. `params`: the set to plan
    with when the input did not bring one (TEXT synthesised apart from it)."""
    if got.plan is not None:
        return shape_plan(got.plan, got.segments, got.params, robot, cal, shaping, note, shaper)
    chosen = params if params is not None else got.params
    assert chosen is not None, "phones to plan without a parameter set"
    return plan_utterance(got.segments, chosen, robot, cal, shaping, note, shaper, got.fallback)


def plan_utterance(segments: Sequence[Segment], params: ParamSet, robot: "Robot", cal: "Calibration",
                   shaping: bool = True, note: Callable[[str], None] | None = None,
                   shaper: Callable[..., "ShapedMotion"] | None = None,
                   fallback: str | None = None) -> Utterance:
    """Segments -> plan at the robot's rate -> shaped motion; each shaping warning is noted once.
    `fallback`: the phoneme for labels the parameter set lacks (`--fallback`)."""
    from animatronic.engine.model import plan
    traj = plan(segments, params, rate=robot.rate_hz, fallback=fallback)
    return shape_plan(traj, segments, params, robot, cal, shaping, note, shaper)


def shape_plan(traj: "Trajectory", segments: Sequence[Segment], params: ParamSet | None, robot: "Robot",
               cal: "Calibration", shaping: bool = True,
               note: Callable[[str], None] | None = None,
               shaper: Callable[..., "ShapedMotion"] | None = None) -> Utterance:
    """A plan (mm) already made -> shaped motion (a planned CSV has no segments: no closures).
    `shaper`: `shaping.shape` or what runs it elsewhere (`shaping.worker.ShapingWorker.shape`)."""
    if shaper is None:
        from animatronic.shaping import shape as shaper
    motion = shaper(traj, segments, params, robot, cal, enabled=shaping)
    for warning in motion.warnings:
        (note or _stderr)(f"warning: {warning}")
    return Utterance(segments=segments, plan=traj, motion=motion)
