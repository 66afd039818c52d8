"""What a head can do within its limits: each servo's travel in mm, the lips' aperture, the jaw.

The limits clamp last (after the calibration curve), so the millimetres a servo can really move
through are the curve's range intersected with the limits, mapped back through the curve. From
those per-servo ranges and the drive mix, two small linear programs (scipy's HiGHS) give what a
builder needs to know before plugging in:

- the smallest lip aperture ULO + LLO the servos can make (docs/model.md: closure is ULO + LLO <= 0),
  through the drive mix, so a lower-lip servo riding on the jaw counts the jaw's share;
- the largest jaw opening JO, and the largest jaw opening at which the lips can still close.

Channels that no servo drives cannot move on this head and stay at their rest value, 0 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from calib.transmission import Calibration

#: Millimetres below which two ends count as the same (display precision is 0.01 mm).
MM_TOLERANCE = 5e-3
APERTURE = ("ULO", "LLO")
JAW = "JO"


@dataclass(frozen=True)
class ServoTravel:
    """One servo's displacement range (mm, before the drive mix) as the curve and the limits leave it."""
    name: str
    mm: tuple[float, float]          # what the limits leave, ascending
    curve_mm: tuple[float, float]    # the calibration curve's own range, ascending
    units: tuple[int, int] | None    # device units ever commanded (curve within limits); None: none

    @property
    def narrowed(self) -> bool:
        """The limits cut into the curve: some measured millimetres are never reached."""
        return (self.mm[0] > self.curve_mm[0] + MM_TOLERANCE) or (self.mm[1] < self.curve_mm[1] - MM_TOLERANCE)

    def reaches_rest(self) -> bool:
        return self.mm[0] - MM_TOLERANCE <= 0.0 <= self.mm[1] + MM_TOLERANCE


@dataclass(frozen=True)
class HeadReach:
    """The lips' and jaw's extremes within the limits (None: the head has no such channel or servo)."""
    travel: list[ServoTravel]
    min_aperture: float | None       # smallest ULO + LLO, mm
    max_jaw: float | None            # largest JO, mm
    closure_max_jaw: float | None    # largest JO with ULO + LLO <= 0; None when closure is impossible

    @property
    def can_close(self) -> bool | None:
        return None if self.min_aperture is None else self.min_aperture <= MM_TOLERANCE


def servo_travel(cal: Calibration, index: int) -> ServoTravel:
    """The mm range servo `index` moves through: its curve clamped by its limits."""
    servo = cal.robot.servos[cal.servo_names[index]]
    units = [u for _, u in servo.calibration]
    mms = [mm for mm, _ in servo.calibration]
    lo, hi = max(servo.limits[0], min(units)), min(servo.limits[1], max(units))
    curve = (min(mms), max(mms))
    if lo > hi:                   # the limits miss the curve: the servo only ever sits at one limit
        at = float(cal.servo_to_mm(index, np.array([float(servo.limits[0])]))[0])
        return ServoTravel(servo.name, (at, at), curve, None)
    ends = cal.servo_to_mm(index, np.array([lo, hi], dtype=float))
    return ServoTravel(servo.name, (float(ends.min()), float(ends.max())), curve, (lo, hi))


def _extreme(cal: Calibration, travel: list[ServoTravel], objective: dict[str, float],
             extra: tuple[dict[str, float], float] | None = None) -> float | None:
    """min over channel values of sum(objective[c] * c), with every servo's displacement within its
    travel and undriven channels at 0 (plus `extra`: sum(coef * c) <= bound). None when infeasible
    or unbounded (the servos do not pin the quantity down)."""
    channels = cal.channels
    c = np.array([objective.get(ch, 0.0) for ch in channels])
    w = cal.weights
    a_ub = np.vstack([w, -w])
    b_ub = np.concatenate([[t.mm[1] for t in travel], [-t.mm[0] for t in travel]])
    if extra is not None:
        a_ub = np.vstack([a_ub, [extra[0].get(ch, 0.0) for ch in channels]])
        b_ub = np.append(b_ub, extra[1])
    driven = np.any(w != 0.0, axis=0)
    bounds = [(None, None) if d else (0.0, 0.0) for d in driven]
    result = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    return float(result.fun) if result.status == 0 else None


def head_reach(cal: Calibration) -> HeadReach:
    """Each servo's travel and what the lips and jaw can do with them."""
    travel = [servo_travel(cal, i) for i in range(cal.n_servos)]
    has = set(cal.channels)
    aperture = {ch: 1.0 for ch in APERTURE} if set(APERTURE) <= has else None
    min_aperture = _extreme(cal, travel, aperture) if aperture else None
    max_jaw = closure_jaw = None
    if JAW in has:
        neg = _extreme(cal, travel, {JAW: -1.0})
        max_jaw = None if neg is None else -neg
        if aperture and min_aperture is not None and min_aperture <= MM_TOLERANCE:
            neg = _extreme(cal, travel, {JAW: -1.0}, (aperture, 0.0))
            closure_jaw = None if neg is None else -neg
    return HeadReach(travel, min_aperture, max_jaw, closure_jaw)
