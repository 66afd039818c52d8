"""The shared steps of every command that plans: parameter set and segments from options, and an
utterance's plan -> shaped motion (`say`, `stream`, and what serves or previews speech)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from animatronic.engine.params import ParamSet, default_params_path, load_params
from animatronic.segments import Segment

if TYPE_CHECKING:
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


def load_param_set(path: str | None, lang: str = "it", model: str | None = None) -> ParamSet:
    """`--params` (or the shipped set for `--lang`), with an optional `--model` override."""
    params = load_params(path if path else default_params_path(lang))
    return params.with_model(model) if model else params


def load_segments(path: str, fmt: str = "auto", phoneset: str | None = None, fallback: str | None = None,
                  params: ParamSet | None = None, lang: str = "it",
                  note: Callable[[str], None] | None = None) -> list[Segment]:
    """Read a timing file and relabel it from a foreign phone set: the one asked for, or, when some
    labels are not the parameter set's and exactly one shipped reading of them fits, that one."""
    from animatronic.timings import detect_format, read_timings
    segments = read_timings(path, fmt=fmt)
    if not phoneset and params is not None:
        labels = {s.label for s in segments}
        if any(params.resolve_label(label) is None for label in labels):
            from animatronic.timings.phonesets import guess_phoneset
            phoneset = guess_phoneset(labels, lang, fmt if fmt != "auto" else detect_format(path))
            if phoneset:
                (note or _stderr)(f"note: {path}: labels read as phone set {phoneset} (--phoneset to choose)")
    if phoneset:
        from animatronic.timings.phonesets import map_labels
        segments = map_labels(segments, phoneset=phoneset, fallback=fallback)
    return segments


def _stderr(message: str) -> None:
    sys.stderr.write(message + "\n")


def plan_utterance(segments: Sequence[Segment], params: ParamSet, robot: "Robot", cal: "Calibration",
                   shaping: bool = True, note: Callable[[str], None] | None = None,
                   shaper: Callable[..., "ShapedMotion"] | None = None) -> Utterance:
    """Segments -> plan at the robot's rate -> shaped motion; each shaping warning is noted once."""
    from animatronic.engine.model import plan
    traj = plan(segments, params, rate=robot.rate_hz)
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
