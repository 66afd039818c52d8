"""Where the lips must be shut on the robot: the parameter file's closure phones as linear rows on
the servos' predicted positions, and whether the head can close at all.

Which phones are closures is the parameter file's `closures:` (never a list in code). Consecutive
phones of one kind (a geminate /m m/, /m p/) are one closure. Through the middle `MIDDLE` of each:

- bilabial: the predicted lip aperture ULO + LLO at most `-margin_mm` (lips pressed, a little);
- labiodental: the predicted LLO within `LABIODENTAL_TOL_MM` of the phone's own LLO target (the
  lower lip at the upper teeth).

The channels come from the servos through the inverted drive mix (as `servos_to_channels`), and each
servo's inverse calibration curve is linearised at the plan: exact while the motion stays on the same
segment of the curve, which `problem.ShapingProblem` checks and re-linearises if not. Rows are sampled at
every frame inside the middle and at its centre (between two frames: their linear interpolation), so
a 25 ms phone at 50 Hz still gets its row.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:   # scipy.sparse is imported where rows are built (it takes ~0.1 s to import)
    import scipy.sparse as sp

    from animatronic.engine.params import ParamSet
    from animatronic.segments import Segment
    from calib.transmission import Calibration

#: The part of a closure (by duration, centred) through which it is held ...
MIDDLE = 0.6
#: ... but at least this many frame periods (or the whole phone, if shorter): a 25 ms /m/ at 2x
#: streamed at 50 Hz is otherwise closed for less than a frame, between two frames' goals.
MIN_HOLD_FRAMES = 1.1
#: Bilabials: aperture at most minus this (mm): the lips pressed slightly, as speakers do.
CLOSURE_MARGIN_MM = 0.5
#: Labiodentals: LLO within this (mm) of the phone's target.
LABIODENTAL_TOL_MM = 0.5


@dataclass(frozen=True)
class Span:
    kind: str             # bilabial | labiodental
    start: float          # the closure's middle part, s (voice clock)
    end: float
    labels: tuple[str, ...]
    llo_target: float     # labiodental: the LLO target of its (first) phone


def closure_spans(segments: Sequence["Segment"], params: "ParamSet | None", rate_hz: float = 100.0) -> list[Span]:
    """The middles of the closures in `segments`, merged across consecutive phones of one kind."""
    if params is None or not params.closures:
        return []
    llo = params.channels.index("LLO") if "LLO" in params.channels else None
    raw: list[tuple[str, float, float, str, float]] = []
    for s in segments:
        kind = params.closure_kind(s.label)
        if kind is None or not s.end > s.start:
            continue
        target = np.nan
        if llo is not None:
            from animatronic.engine.params import IDX
            target = float(params.table[IDX["target"], params.phoneme_index(params.resolve_label(s.label)), llo])
        if raw and raw[-1][0] == kind and abs(raw[-1][2] - s.start) < 1e-9:
            k, a, _, lab, t = raw[-1]
            raw[-1] = (k, a, s.end, lab + " " + s.label, t)
        else:
            raw.append((kind, s.start, s.end, s.label, target))
    spans = []
    for kind, a, b, labels, target in raw:
        hold = max(MIDDLE * (b - a), min(b - a, MIN_HOLD_FRAMES / rate_hz))
        mid = 0.5 * (a + b)
        spans.append(Span(kind, mid - hold / 2, mid + hold / 2, tuple(labels.split()), target))
    return spans


def channel_rows(cal: "Calibration", channels: Sequence[str]) -> np.ndarray:
    """(servos,) coefficients giving the sum of `channels` from the servos' displacements (mm)."""
    inverse = np.linalg.pinv(cal.weights)           # channels <- servo displacement
    pick = np.zeros(len(cal.channels))
    for ch in channels:
        if ch in cal.channels:
            pick[cal.channels.index(ch)] = 1.0
    coef = pick @ inverse
    coef[np.abs(coef) < 1e-12] = 0.0
    return coef


def ascending_curve(cal: "Calibration", i: int) -> tuple[np.ndarray, np.ndarray]:
    """Servo i's calibration points as (units ascending, mm): what np.interp reads."""
    mm, u = cal.curve(i)
    order = np.argsort(u)
    return u[order], mm[order]


def segment_slope(us: np.ndarray, ms: np.ndarray, units: np.ndarray) -> np.ndarray:
    """d mm / d unit of the curve segment each of `units` is on (the end segment's beyond the
    curve's ends, where the displacement clamps)."""
    seg = np.clip(np.searchsorted(us, units, side="right") - 1, 0, len(us) - 2)
    return (ms[seg + 1] - ms[seg]) / (us[seg + 1] - us[seg])


def displacement_and_slope(cal: "Calibration", units: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per frame and servo: displacement (mm) at `units` and d mm / d unit of the curve there
    (`segment_slope`)."""
    disp = cal.to_mm(units)
    slope = np.empty_like(disp)
    for i in range(cal.n_servos):
        slope[:, i] = segment_slope(*ascending_curve(cal, i), units[:, i])
    return disp, slope


@dataclass
class Rows:
    """Soft linear rows `A p <= b` on the stacked positions p[i * frames + k] (device units)."""
    A: "sp.csr_matrix"
    b: np.ndarray
    kinds: list[str]


@dataclass
class RowLayout:
    """What every closure row samples, for one set of spans on one time grid: each row's signed
    channel coefficients per servo, its bound and kind, and the two frames it lies between. It does
    not depend on the motion the rows are linearised around, so the QP's re-linearisations and the
    stage's corrections reuse it (building it per span took most of the rows' time)."""
    n: int                      # frames
    m: int                      # servos
    coef: np.ndarray            # (rows, servos)
    bound: np.ndarray           # (rows,) mm
    kinds: list[str]
    k0: np.ndarray
    k1: np.ndarray
    f: np.ndarray               # position between k0 and k1, 0..1


def row_layout(spans: Sequence[Span], times: np.ndarray, cal: "Calibration", m: int,
               margin_mm: float = CLOSURE_MARGIN_MM, floor_mm: float | None = None) -> RowLayout:
    """The rows of every span on the frames `times`. `floor_mm`: the smallest aperture the head
    can reach; a bilabial row then asks for no less than a little above it (so the QP does not
    press against the impossible)."""
    n = len(times)
    empty = RowLayout(n, m, np.zeros((0, m)), np.zeros(0), [], np.zeros(0, int), np.zeros(0, int), np.zeros(0))
    if not spans or n == 0:
        return empty
    aperture = channel_rows(cal, ("ULO", "LLO"))
    lower = channel_rows(cal, ("LLO",))
    dt = times[1] - times[0] if n > 1 else 1.0
    # Each span samples the frames inside its middle and its centre (once), all within the grid:
    # built for every span at once (a loop of small numpy calls per span took most of the set-up).
    starts = np.array([s.start for s in spans])
    ends = np.array([s.end for s in spans])
    centres = 0.5 * (starts + ends)
    first = np.searchsorted(times, starts, side="left")
    stop = np.searchsorted(times, ends, side="right")
    at = np.searchsorted(times, centres, side="left")
    on_frame = (at < stop) & (times[np.minimum(at, n - 1)] == centres)
    extra = ~on_frame & (centres >= times[0]) & (centres <= times[-1])
    inside = np.maximum(stop - first, 0)
    span_of = np.concatenate([np.repeat(np.arange(len(spans)), inside), np.flatnonzero(extra)])
    frame = np.repeat(first - np.cumsum(inside) + inside, inside) + np.arange(inside.sum())
    t_all = np.concatenate([times[frame], centres[extra]])
    order = np.lexsort((t_all, span_of))
    samples = t_all[order]
    count = inside + extra
    offset = np.cumsum(count) - count
    # The rows, span by span and side by side: (span, coefficients, sign, bound) per side.
    sides: list[tuple[int, np.ndarray, float, float]] = []
    for j, span in enumerate(spans):
        if span.kind == "bilabial":
            limit = -margin_mm if floor_mm is None else max(-margin_mm, floor_mm + 0.1)
            mine = [(aperture, 1.0, limit)]
        elif np.isfinite(span.llo_target):
            mine = [(lower, 1.0, span.llo_target + LABIODENTAL_TOL_MM),
                    (lower, -1.0, -(span.llo_target - LABIODENTAL_TOL_MM))]
        else:
            continue
        sides += [(j, coef, sign, bound) for coef, sign, bound in mine if count[j] and np.any(coef)]
    if not sides:
        return empty
    side_span = np.array([j for j, _, _, _ in sides])
    per_side = count[side_span]
    side_of = np.repeat(np.arange(len(sides)), per_side)
    t = samples[np.repeat(offset[side_span] - np.cumsum(per_side) + per_side, per_side) + np.arange(per_side.sum())]
    coef = np.array([c * sign for _, c, sign, _ in sides])[side_of]                 # (rows, servos)
    bound = np.array([b for _, _, _, b in sides])[side_of]
    kinds = [spans[j].kind for j, c in zip(side_span.tolist(), per_side.tolist()) for _ in range(c)]
    k0 = np.minimum(np.floor((t - times[0]) / dt + 1e-9).astype(int), n - 1)
    k1 = np.minimum(k0 + 1, n - 1)
    f = np.where(k1 == k0, 0.0, (t - times[k0]) / dt)
    return RowLayout(n, m, coef, bound, kinds, k0, k1, f)


def no_rows(frames: int, servos: int) -> Rows:
    """No rows, on `servos` servos' positions at `frames` frames."""
    import scipy.sparse as sp
    return Rows(sp.csr_matrix((0, frames * servos)), np.zeros(0), [])


class ClosureRows:
    """A layout's rows on the solved servos: linearised where a motion is (`at`, for the QP), and
    their exact values for a motion (`values`: what the rows linearised there would give it, with
    no matrix built: the shaping stage checks every solve and prediction so, and only rarely needs
    the rows anew). `deadband` (units per servo): a horn may stop anywhere within it of its goal,
    so each row keeps that much more margin. `servos`: the rows on these servos' variables only
    (the servos solved together, in order; every servo a row involves must be among them)."""

    def __init__(self, layout: RowLayout, cal: "Calibration", deadband: np.ndarray | None = None,
                 servos: Sequence[int] | np.ndarray | None = None) -> None:
        self.layout, self.deadband = layout, deadband
        self.servos = np.arange(layout.m) if servos is None else np.asarray(servos, int)
        left_out = np.setdiff1d(np.arange(layout.m), self.servos)
        if np.any(layout.coef[:, left_out]):
            raise ValueError(f"closure rows involve servos {left_out.tolist()} that are not solved")
        r = len(layout.bound)
        # The curves are read only at the frames the rows lie between (a few per closure).
        self.frames, where = np.unique(np.concatenate([layout.k0, layout.k1]), return_inverse=True)
        self.k0, self.k1 = where[:r], where[r:]
        # Only the servos some row involves are read (the others' coefficients are 0).
        self.used = np.flatnonzero(np.any(layout.coef != 0, axis=0)).tolist()
        self.curves = {i: ascending_curve(cal, i) for i in self.used}

    def _curves_at(self, units: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(displacement mm, d mm / d unit of the segment the point is on) of each servo the rows
        involve at `units` (frames, servos; 0 for the others); beyond the curve's ends the
        displacement clamps."""
        disp = np.zeros(units.shape)
        slope = np.zeros(units.shape)
        for i, (us, ms) in self.curves.items():
            disp[:, i] = np.interp(units[:, i], us, ms)
            slope[:, i] = segment_slope(us, ms, units[:, i])
        return disp, slope

    def _margin(self, slope: np.ndarray) -> np.ndarray:
        """Per row, the deadband's share (mm): the channel may stop that far from where it is sent."""
        if self.deadband is None:
            return np.zeros(len(self.layout.bound))
        near = np.where(self.layout.f < 0.5, self.k0, self.k1)
        return (np.abs(self.layout.coef * slope[near]) * self.deadband).sum(axis=1)

    def values(self, positions: np.ndarray) -> np.ndarray:
        """Per row, how far the motion `positions` (frames, servos) is past its bound (mm; <= 0:
        the row holds): the channel linear between the frames the row lies between."""
        layout = self.layout
        if len(layout.bound) == 0:
            return np.zeros(0)
        disp, slope = self._curves_at(positions[self.frames])
        f = layout.f[:, np.newaxis]
        channel = (layout.coef * ((1.0 - f) * disp[self.k0] + f * disp[self.k1])).sum(axis=1)
        return channel + self._margin(slope) - layout.bound

    def at(self, around: np.ndarray) -> Rows:
        """The rows linearised at positions `around` (frames, servos)."""
        import scipy.sparse as sp
        layout, servos = self.layout, self.servos
        n, r = layout.n, len(layout.bound)
        if r == 0:
            return no_rows(n, len(servos))
        near_frames = around[self.frames]
        disp, slope = self._curves_at(near_frames)
        k0, k1 = self.k0, self.k1
        coef, f = layout.coef, layout.f
        # channel(t) ~ sum_i coef_i * (disp_i + slope_i * (p_i - around_i)), linear between frames
        g0 = (1.0 - f)[:, np.newaxis] * coef * slope[k0]
        g1 = f[:, np.newaxis] * coef * slope[k1]
        const = ((1.0 - f)[:, np.newaxis] * coef * (disp[k0] - slope[k0] * near_frames[k0])).sum(axis=1) \
            + (f[:, np.newaxis] * coef * (disp[k1] - slope[k1] * near_frames[k1])).sum(axis=1) \
            + self._margin(slope)
        block = np.arange(len(servos))
        rows_i = np.repeat(np.arange(r), 2 * len(servos))
        cols = np.stack([block[np.newaxis, :] * n + layout.k0[:, np.newaxis],
                         block[np.newaxis, :] * n + layout.k1[:, np.newaxis]], axis=1)
        vals = np.stack([g0[:, servos], g1[:, servos]], axis=1)
        # Zeros are kept (a servo whose coefficient is 0 in a row, or a flat stretch of its curve): the
        # pattern then depends on the layout alone, and the QP takes re-linearised rows as an update.
        A = sp.csr_matrix((vals.reshape(-1), (rows_i, cols.reshape(-1))), shape=(r, n * len(servos)))
        return Rows(A, layout.bound - const, layout.kinds)


def rows_around(layout: RowLayout, around: np.ndarray, cal: "Calibration",
                deadband: np.ndarray | None = None, servos: Sequence[int] | np.ndarray | None = None) -> Rows:
    """The layout's rows linearised at positions `around` (frames, servos), once (`ClosureRows`)."""
    return ClosureRows(layout, cal, deadband, servos).at(around)


def reachable_aperture(cal: "Calibration") -> tuple[float, list[tuple[str, float]]]:
    """The smallest lip aperture ULO + LLO (mm) the servos can make within their limits and curves,
    and for each servo that moves it, the displacement (mm) it then stands at."""
    coef = channel_rows(cal, ("ULO", "LLO"))
    best = 0.0
    used: list[tuple[str, float]] = []
    for i in np.flatnonzero(coef):
        ends = cal.servo_to_mm(i, np.array([cal.lo[i], cal.hi[i]], float))
        d = float(ends.min() if coef[i] > 0 else ends.max())
        best += float(coef[i]) * d
        used.append((cal.servo_names[i], d))
    return best, used
