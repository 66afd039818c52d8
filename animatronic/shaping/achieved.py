"""What the robot actually did: a trace's `present` rows on the voice clock, in mm, and closures.

Shaping's check on the robot. From a trace (docs/cli.md rows `time_s,servo,command,value`,
with its `voice_start` mark), the calibration and the timings:

- `achieved_motion`: every servo's present position on the voice clock (time zero = the audio's
  first sample), on one common time base, mapped back to the six channels in mm through each
  servo's calibration and the inverted drive mix (`servos_to_channels`);
- `closure_report`: for every closure phone the parameter file declares (`closures:`), whether the
  plan, the prediction and the servos made it. Bilabials (/p b m/): the lip aperture ULO + LLO is
  at most `CLOSED_MM` somewhere inside the phone's acoustic segment, as the closure
  benchmark counts it (docs/performance.md);
  labiodentals (/f v/): the lower lip (LLO) comes within `LABIODENTAL_MM` of the phone's target;
- `rms_mm`: the RMS distance between two motions in mm over the channels the servos move (tracking:
  achieved vs the calibrated plan; model fidelity: predicted vs achieved).

Pure arithmetic on rows already read (animatronic.tracefile.read_trace_csv reads a file); no bus.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from animatronic.engine.params import IDX, ParamSet
from animatronic.errors import ConfigError
from animatronic.segments import Segment
from animatronic.shaping.motion import servos_to_channels
from animatronic.tracefile import VOICE_START, TraceRow
from animatronic.trajectory import Trajectory
from calib.transmission import Calibration

#: Bilabial closed: lip aperture ULO + LLO at most this (mm) inside the segment (the closure
#: benchmark's criterion, docs/performance.md; shaping aims at -0.5 mm, a 1 mm margin).
CLOSED_MM = 0.5
#: Labiodental made: LLO within this (mm) of the phone's LLO target inside the segment.
LABIODENTAL_MM = 1.0
#: Motions are compared inside a segment on a grid this fine (s): short phones at 2x last 25 ms.
GRID_S = 0.001
#: The sources a closure is judged in, in the order the report shows them.
SOURCES = ("plan", "predicted", "achieved")


def voice_start(rows: Iterable[TraceRow]) -> float:
    """Trace time of the `voice_start` row; a trace without one cannot be put on the voice clock."""
    marks = [t for t, _, command, _ in rows if command == VOICE_START]
    if not marks:
        raise ConfigError("the trace has no voice_start row: it cannot be lined up with the speech")
    if len(marks) > 1:
        raise ConfigError(f"the trace has {len(marks)} voice_start rows: which utterance is meant?")
    return marks[0]


def present_readings(rows: Sequence[TraceRow], cal: Calibration) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per servo of `cal`: (voice-clock times, positions in device units) of its `present` rows,
    as recorded (a lost reply is a missing row); a servo with fewer than two is a ConfigError."""
    t_voice = voice_start(rows)
    series: list[tuple[np.ndarray, np.ndarray]] = []
    for servo_id, name in zip(cal.ids, cal.servo_names):
        pts = np.array([(t, v) for t, s, c, v in rows if c == "present" and s == servo_id], dtype=float)
        if len(pts) < 2:
            raise ConfigError(f"the trace has no present positions of servo '{name}' (id {servo_id})")
        series.append((pts[:, 0] - t_voice, pts[:, 1]))
    return series


def achieved_units(rows: Sequence[TraceRow], cal: Calibration) -> tuple[np.ndarray, np.ndarray]:
    """(voice-clock times, present positions [samples, servos] in device units, float).

    The time base is the first servo's `present` samples; the other servos (read a little later by
    a real driver's telemetry, or not at all in some sample) are interpolated onto it.
    """
    series = present_readings(rows, cal)
    times = series[0][0]
    units = np.column_stack([np.interp(times, t, v, left=np.nan, right=np.nan) for t, v in series])
    return times, units


def achieved_motion(rows: Sequence[TraceRow], cal: Calibration) -> Trajectory:
    """The channels (mm) as the servos moved them, on the voice clock."""
    times, units = achieved_units(rows, cal)
    return units_to_mm(cal, times, units)


def units_to_mm(cal: Calibration, times: np.ndarray, units: np.ndarray) -> Trajectory:
    """Servo positions at `times` -> channels in mm (the shaping stage's servos_to_channels)."""
    reference = Trajectory(np.asarray(times, float), np.zeros((len(times), len(cal.channels))), cal.channels)
    return servos_to_channels(cal, units, reference)


def planned_mm(plan: Trajectory, cal: Calibration, times: np.ndarray) -> Trajectory:
    """The plan as the servos can express it at `times`: through the calibration (limits included)
    and back, so that it compares with an achieved motion channel for channel."""
    return units_to_mm(cal, times, cal.to_device(plan.sample(times)).astype(float))


# ---- closures ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Closure:
    """One closure phone and, per source, its measure in mm (bilabial: smallest aperture;
    labiodental: closest distance of LLO to its target), None where the source was not given."""

    label: str
    kind: str
    start: float
    end: float
    measure: dict[str, float | None]

    def made(self, source: str) -> bool | None:
        value = self.measure.get(source)
        if value is None or np.isnan(value):
            return None
        return value <= (CLOSED_MM if self.kind == "bilabial" else LABIODENTAL_MM)


@dataclass(frozen=True)
class ClosureReport:
    closures: tuple[Closure, ...]

    def of(self, kind: str) -> tuple[Closure, ...]:
        return tuple(c for c in self.closures if c.kind == kind)

    def count(self, source: str, kind: str = "bilabial") -> tuple[int, int]:
        """(made, total) closures of `kind` in `source`."""
        mine = self.of(kind)
        return sum(bool(c.made(source)) for c in mine), len(mine)

    def missed(self, source: str, kind: str = "bilabial") -> list[Closure]:
        return [c for c in self.of(kind) if c.made(source) is False]

    def summary(self, kind: str = "bilabial") -> str:
        parts = []
        for source in SOURCES:
            if any(c.measure.get(source) is not None for c in self.of(kind)):
                made, total = self.count(source, kind)
                parts.append(f"{source} {made}/{total}")
        return f"{kind} closures: " + ", ".join(parts)

    def table(self) -> str:
        """One line per closure phone: time, label, each source's measure (mm) and verdict."""
        lines = [f"{'t (s)':>7} {'phone':6} {'kind':11} " + " ".join(f"{s:>13}" for s in SOURCES)]
        for c in self.closures:
            cells = []
            for s in SOURCES:
                v, ok = c.measure.get(s), c.made(s)
                cells.append(f"{'':>13}" if v is None else f"{v:8.2f} {'ok' if ok else 'MISS':>4}")
            lines.append(f"{c.start:7.3f} {c.label:6} {c.kind:11} " + " ".join(cells))
        return "\n".join(lines)


def closure_segments(segments: Iterable[Segment], params: ParamSet | None) -> list[tuple[Segment, str]]:
    """The segments whose phone the parameter file declares a closure, with the closure's kind
    (none without a parameter file: a planned CSV carries no phones)."""
    if params is None:
        return []
    return [(s, kind) for s in segments if (kind := params.closure_kind(s.label)) is not None]


def closure_report(segments: Iterable[Segment], params: ParamSet | None, **motions: Trajectory | None) -> ClosureReport:
    """Judge every closure phone in each motion given by source name (plan=, predicted=, achieved=)."""
    unknown = set(motions) - set(SOURCES)
    if unknown:
        raise ValueError(f"unknown sources {sorted(unknown)} (known: {', '.join(SOURCES)})")
    out = []
    for seg, kind in closure_segments(segments, params):
        measure = {name: (None if traj is None else _measure(traj, seg, kind, params))
                   for name, traj in motions.items()}
        out.append(Closure(seg.label, kind, seg.start, seg.end, measure))
    return ClosureReport(tuple(out))


def _measure(traj: Trajectory, seg: Segment, kind: str, params: ParamSet) -> float:
    # Both ends and a fine grid between: a linear motion's extreme inside the segment is on it.
    t = np.unique(np.concatenate([np.arange(seg.start, seg.end, GRID_S), [seg.end]]))
    inside = (t >= traj.times[0]) & (t <= traj.times[-1])
    if not np.any(inside):
        return float("nan")
    values = traj.sample(t[inside])
    llo = values[:, traj.channels.index("LLO")]
    if kind == "bilabial":
        return float(np.nanmin(values[:, traj.channels.index("ULO")] + llo))
    phoneme = params.phoneme_index(params.resolve_label(seg.label))
    target = params.table[IDX["target"], phoneme, params.channels.index("LLO")]
    return float(np.nanmin(np.abs(llo - target)))


# ---- distances -----------------------------------------------------------------------------

def rms_mm(a: Trajectory, b: Trajectory, cal: Calibration, start: float | None = None,
           end: float | None = None) -> float:
    """RMS difference (mm) of `b` against `a` on `a`'s times in [start, end], over the channels
    some servo moves (a channel no servo moves is not the robot's to track)."""
    t = a.times
    keep = np.ones(len(t), bool)
    if start is not None:
        keep &= t >= start
    if end is not None:
        keep &= t <= end
    moved = [j for j, ch in enumerate(cal.channels) if np.any(cal.weights[:, j] != 0)]
    cols_b = [b.channels.index(cal.channels[j]) for j in moved]
    cols_a = [a.channels.index(cal.channels[j]) for j in moved]
    diff = a.values[keep][:, cols_a] - b.sample(t[keep])[:, cols_b]
    return float(np.sqrt(np.nanmean(diff ** 2)))
