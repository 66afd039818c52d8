"""One utterance's shaping problem: the QP's grid, bounds, weights and closure rows, solved.

`ShapingProblem(planned, times, ...)` builds what does not change between solves; `solve(tighten)`
returns the servos' motion on the frames; `shortfall(predicted, wanted)` says, per closure row, how
much the plant's prediction misses what the QP's own (linear) model of it made.

Above `KNOT_RATE_HZ` the QP's variables are knots every few frames (the motion straight between
them): a servo's acceleration shapes its motion over tens of milliseconds anyway, and half the
variables is half the solve. Servos the closures involve are solved together (the rows couple
them); a servo whose plan asks for more than it can do and that no closure involves is solved once,
in a QP of its own (nothing couples it to the others, and the corrections then leave it as it is);
any other servo follows its plan. A servo's limits are rows of the QP only at the knots near them
(`LIMIT_BAND`): every solution is checked against the limits it was not given, and solved again
with those rows where it passed one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from animatronic.shaping.closures import (ClosureRows, Rows, channel_rows, closure_spans, displacement_and_slope,
                                          no_rows, reachable_aperture, row_layout)
from animatronic.shaping.plant import Plant
from animatronic.shaping.qp import Bounds, ShapingQP

if TYPE_CHECKING:
    from animatronic.engine.params import ParamSet
    from animatronic.segments import Segment
    from calib.transmission import Calibration

#: The QP asks for at most this share of a servo's acceleration between frames: the horn chases
#: goals that step once a frame, braking to stop on each, so following the straight line through
#: them takes more than the line's own acceleration.
ACCEL_SHARE = 0.5
#: The QP's time grid is at most this fine.
KNOT_RATE_HZ = 50.0
#: Closure rows are linearised on the plan's curve segments; re-linearised at most this many times.
RELINEARISE = 2
#: The QP gets a servo's limits as rows only at the knots where the motion comes within this share
#: of its range of one (the plan's, then any solution's that passed a limit where it had none):
#: speech keeps the servos well inside their limits, and a third fewer rows is less work in every
#: iteration, and fewer iterations (over `bench_closure.py`'s 18 cases: 2 330 instead of 2 760).
LIMIT_BAND = 0.1
#: ... and after this many solutions that passed a limit, every limit is a row.
LIMIT_ROUNDS = 2


@dataclass
class Group:
    """Servos solved together in one QP: their closure rows (none for servos no closure involves),
    the knots whose limits are rows of it (knots, servos), and the QP once set up."""
    servos: list[int]
    rows: Rows
    limited: np.ndarray
    qp: ShapingQP | None = None


class ShapingProblem:
    def __init__(self, planned: np.ndarray, times: np.ndarray, segments: Sequence["Segment"],
                 params: "ParamSet | None", cal: "Calibration", servo_plants: list[Plant], rate: float,
                 start: np.ndarray | None = None) -> None:
        self.cal, self.times, self.planned = cal, times, planned
        self.stride = max(1, int(round(rate / KNOT_RATE_HZ)))
        if self.stride > 1 and len(times) > 2 * self.stride:
            self.grid = times[0] + np.arange(int(np.ceil((len(times) - 1) / self.stride)) + 1) * self.stride / rate
        else:
            self.stride, self.grid = 1, times
        self.on_grid = self._to_grid(planned)
        grid_rate = rate / self.stride
        self.spans = closure_spans(segments, params, rate)
        self.floor, used = reachable_aperture(cal)
        self.warnings: list[str] = []
        if used and self.floor > 0.0 and any(s.kind == "bilabial" for s in self.spans):
            reach = ", ".join(f"servo '{name}' reaches {mm:+.2f} mm" for name, mm in used)
            self.warnings.append(f"robot '{cal.robot.name}' cannot close the lips: at its limits {reach}, "
                                 f"so the lip aperture is at least {self.floor:+.2f} mm; streaming the closest it can")
        self.bounds = Bounds(lo=cal.lo.astype(float), hi=cal.hi.astype(float), start=(cal.neutral.astype(float) if start is None
                                                                     else np.clip(start, cal.lo, cal.hi).astype(float)),
                             step=np.array([_step(p, rate) * self.stride for p in servo_plants]),
                             acc=np.array([ACCEL_SHARE * p.accel / grid_rate ** 2 for p in servo_plants]))
        _, slope = displacement_and_slope(cal, self.on_grid)
        self.weights = np.maximum(slope ** 2, 1e-9)
        self.band = np.array([p.deadband for p in servo_plants])
        involved = np.flatnonzero((channel_rows(cal, ("ULO", "LLO")) != 0) | (channel_rows(cal, ("LLO",)) != 0))
        coupled = set(involved.tolist()) if self.spans else set()
        self.solve_for = sorted(coupled)
        alone = [i for i in range(cal.n_servos) if i not in coupled and not _followable(self.on_grid[:, i], self.bounds, i)]
        self.last = self.on_grid.copy()
        self.layout = row_layout(self.spans, self.grid, cal, cal.n_servos, floor_mm=self.floor)
        self.closure_rows = ClosureRows(self.layout, cal, deadband=self.band, servos=self.solve_for)
        self.closing = (Group(self.solve_for, self.closure_rows.at(self.on_grid),
                              self._near_limits(self.on_grid[:, self.solve_for], self.solve_for))
                        if self.solve_for else None)
        self.alone = (Group(alone, no_rows(len(self.grid), len(alone)), self._near_limits(self.on_grid[:, alone], alone))
                      if alone else None)
        self._alone_solved = False

    def _to_grid(self, frames: np.ndarray) -> np.ndarray:
        if self.stride == 1:
            return frames
        return np.column_stack([np.interp(self.grid, self.times, frames[:, i]) for i in range(frames.shape[1])])

    def solve(self, tighten: np.ndarray | None = None) -> np.ndarray:
        """The motion (frames, servos; device units): the plan where the QP leaves a servo alone.
        `tighten` (mm per closure row) asks that much more of the rows, from the last solution."""
        out = self.planned.copy()
        positions = self.last.copy()
        if self.alone is not None and not self._alone_solved:
            positions[:, self.alone.servos] = self._solve_within_limits(self.alone, positions[:, self.alone.servos])
            self._alone_solved = True
        group = self.closing
        for _ in range(RELINEARISE + 1 if group is not None else 0):
            sel = group.servos
            solved = self._solve_within_limits(group, positions[:, sel], tighten)
            positions[:, sel] = solved
            # Rows linearised on another segment of some servo's curve than the motion is on (they
            # then misjudge it): again, linearised where the motion is (the solver's tolerance is
            # no reason to).
            x = solved.T.reshape(-1)
            exact = self.closure_rows.values(positions)
            if len(exact) == 0 or np.max(np.abs(exact - (group.rows.A @ x - group.rows.b))) < 0.05:
                break
            group.rows = self.closure_rows.at(positions)
            if not group.qp.relinearise(group.rows):
                group.qp = None
        self.last = positions
        for g in (self.closing, self.alone):
            for i in (g.servos if g is not None else ()):
                out[:, i] = positions[:, i] if self.stride == 1 else np.interp(self.times, self.grid, positions[:, i])
        return out

    def _near_limits(self, units: np.ndarray, servos: list[int]) -> np.ndarray:
        """(knots, `servos`): where `units` (knots, those servos) come within LIMIT_BAND of a limit."""
        b = self.bounds.select(servos)
        band = LIMIT_BAND * (b.hi - b.lo)
        return (units <= b.lo + band) | (units >= b.hi - band)

    def _solve_within_limits(self, group: Group, warm: np.ndarray, tighten: np.ndarray | None = None) -> np.ndarray:
        """The group's QP solution (knots, its servos), set up anew with more limit rows for as long
        as it passes a limit where it has none: the knots near where it did, then, after
        LIMIT_ROUNDS, every knot (so at most that many set-ups more)."""
        sel = group.servos
        b = self.bounds.select(sel)
        rounds = 0
        while True:
            if group.qp is None:
                group.qp = ShapingQP(self.on_grid[:, sel], self.weights[:, sel], b, group.rows, limited=group.limited)
            solved, _, _status = group.qp.solve(warm=warm, tighten=tighten)
            outside = ((solved < b.lo) | (solved > b.hi)) & ~group.limited
            if not outside.any():
                return solved
            rounds += 1
            if rounds >= LIMIT_ROUNDS:
                group.limited[:] = True          # (then every limit is a row: no more rounds)
            else:
                group.limited |= outside | self._near_limits(solved, sel)
            group.qp, warm = None, solved

    def shortfall(self, predicted: np.ndarray, wanted: np.ndarray) -> np.ndarray | None:
        """Per closure row (mm): how much further from closed the prediction is than the QP's
        motion, where the prediction misses the row; None without rows."""
        if self.closing is None or len(self.layout.bound) == 0:
            return None
        miss_p = self.closure_rows.values(self._to_grid(predicted))
        miss_w = self.closure_rows.values(self._to_grid(wanted))
        return np.where(miss_p > 0.0, np.maximum(miss_p - miss_w, 0.0), 0.0)


def _followable(units: np.ndarray, bounds: Bounds, i: int) -> bool:
    """True when one servo's plan is already within its limits, speed and acceleration."""
    if abs(units[0] - bounds.start[i]) > 1.0 or units.min() < bounds.lo[i] or units.max() > bounds.hi[i]:
        return False
    d1 = np.diff(units)
    return bool(np.all(np.abs(d1) <= bounds.step[i]) and np.all(np.abs(np.diff(d1)) <= bounds.acc[i]))


def _step(plant: Plant, rate: float) -> float:
    """Largest change per frame the QP may ask for: the servo's speed, and one unit under the
    robot's max_speed step so that rounding the goals can never exceed it."""
    step = plant.speed / rate
    if np.isfinite(plant.max_step):
        step = min(step, max(plant.max_step - 1.0, 0.5))
    return step
