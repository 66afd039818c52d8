"""From timing segments to the engine's timeline (docs/model.md "From timings to the
engine's input").

Maps every label to a phoneme (itself or through the parameter file's `aliases`), fills gaps with
the `silence` phoneme and cuts long silences into pieces no longer than `silence_max`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from animatronic.errors import ConfigError, TimingError
from animatronic.engine.params import ParamSet, default_params_path, shipped_set_knowing
from animatronic.segments import Segment
from animatronic.timings.base import shown

#: A gap longer than this (seconds) is silence in real speech (docs/model.md).
GAP_EPS = 1e-9
#: Segment times beyond this (seconds, 11.6 days) are refused: no speech is that long, and it
#: keeps every power of a time difference in the engine finite.
MAX_TIME = 1e6
#: The highest frame rate accepted (Hz).
MAX_RATE = 100_000
#: A plan longer than this many frames is refused rather than exhausting memory (a day at 500 Hz).
MAX_FRAMES = 50_000_000


@dataclass(frozen=True)
class Timeline:
    """The engine's input: sorted, non-overlapping segments as phoneme indices into a ParamSet."""

    phoneme: np.ndarray  # int, index into ParamSet.phonemes
    start: np.ndarray
    end: np.ndarray
    labels: tuple[str, ...]  # the label each segment came from (the silence phoneme for filled gaps)

    def __len__(self) -> int:
        return len(self.phoneme)

    @property
    def duration(self) -> float:
        return float(self.end[-1])


def check_segments(segments: Sequence[Segment]) -> tuple[np.ndarray, np.ndarray]:
    """The ordering rules of docs/model.md: N >= 1, finite, 0 <= start < end <= next start.

    Returns the (start, end) arrays; the error names the first segment that breaks a rule.
    """
    if not segments:
        raise TimingError("no segments")
    n = len(segments)
    start = np.fromiter((s.start for s in segments), dtype=float, count=n)
    end = np.fromiter((s.end for s in segments), dtype=float, count=n)
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(start) & np.isfinite(end)) | (start < 0) | (end > MAX_TIME) | ~(start < end)
        bad[1:] |= start[1:] < end[:-1]
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        s = segments[k]
        if not (math.isfinite(s.start) and math.isfinite(s.end)):
            raise TimingError(f"{s.where}: time is not finite ({s.start}, {s.end})")
        if s.start < 0:
            raise TimingError(f"{s.where}: segment starts before 0 s ({s.start})")
        if s.end > MAX_TIME:
            raise TimingError(f"{s.where}: segment ends at {s.end:g} s, beyond {MAX_TIME:g} s")
        if not s.start < s.end:
            raise TimingError(f"{s.where}: segment '{s.label}' has no duration ({s.start} .. {s.end})")
        raise TimingError(f"{s.where}: segment '{s.label}' starts at {s.start}, "
                          f"before the previous one ends ({segments[k - 1].end})")
    return start, end


def label_phonemes(segments: Sequence[Segment], params: ParamSet, fallback: str | None = None) -> np.ndarray:
    """Phoneme index per segment; every unknown label listed with where it first occurs."""
    fb_index: int | None = None
    if fallback is not None:
        fb = params.resolve_label(fallback)
        if fb is None:
            raise ConfigError(f"--fallback: {fallback!r} is not a phoneme or alias of {params.path}")
        fb_index = params.phoneme_index(fb)
    lut: dict[str, int] = {}
    unknown: dict[str, str] = {}
    for s in segments:  # one look-up per distinct label, the first occurrence kept for messages
        if s.label in lut or s.label in unknown:
            continue
        ph = params.resolve_label(s.label)
        if ph is not None:
            lut[s.label] = params.phoneme_index(ph)
        elif fb_index is not None:
            lut[s.label] = fb_index
        else:
            unknown[s.label] = s.where
    if unknown:
        listed = ", ".join(f"{shown(lab)} (first at {where})" for lab, where in unknown.items())
        raise TimingError(f"{len(unknown)} label{'s' if len(unknown) > 1 else ''} not in {params.path}: {listed}"
                          + _other_set_hint(unknown))
    return np.fromiter((lut[s.label] for s in segments), dtype=np.intp, count=len(segments))


def _other_set_hint(labels: Iterable[str]) -> str:
    """'; config/params/en.yaml knows them all ...' when a shipped set does (the usual slip: English
    timings with the Italian default)."""
    lang = shipped_set_knowing(labels)
    if lang is None:
        return ""
    path = default_params_path(lang)
    return f"; {path} knows them all: try --lang {lang} (or --params {path})"


def resolve(segments: Sequence[Segment], params: ParamSet, fallback: str | None = None) -> Timeline:
    """Segments -> Timeline: labels to phonemes, gaps to silence, long silences cut (docs/model.md)."""
    start, end = check_segments(segments)
    phon = label_phonemes(segments, params, fallback)
    labels = np.array([s.label for s in segments], dtype=object)
    if params.silence is not None:
        sil = params.phoneme_index(params.silence)
        prev_end = np.r_[0.0, end[:-1]]
        gap = np.flatnonzero(start - prev_end > GAP_EPS)
        # Each gap becomes a silence segment just before the segment that follows it.
        phon = np.insert(phon, gap, sil)
        labels = np.insert(labels, gap, params.silence)
        start, end = np.insert(start, gap, prev_end[gap]), np.insert(end, gap, start[gap])
        if params.silence_max is not None:
            phon, start, end, labels = _split_silences(phon, start, end, labels, sil, params.silence_max)
    return Timeline(phon, start, end, tuple(labels.tolist()))


def silence_pieces(duration: float | np.ndarray, silence_max: float) -> int | np.ndarray:
    """The fewest equal pieces no longer than silence_max (a 1e-9 tolerance absorbs float noise,
    so that 0.6 s at silence_max 0.3 is two pieces, not three)."""
    return np.maximum(1, np.ceil(np.asarray(duration) / silence_max - 1e-9)).astype(np.intp)


def _split_silences(phon: np.ndarray, start: np.ndarray, end: np.ndarray, labels: np.ndarray,
                    sil: int, silence_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Piece k of n spans start + d k / n .. start + d (k + 1) / n, the last ending at `end`."""
    d = end - start
    pieces = np.where(phon == sil, silence_pieces(d, silence_max), 1)
    src = np.repeat(np.arange(len(phon)), pieces)
    k = np.arange(len(src)) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    n = pieces[src]
    a, dd = start[src], d[src]
    new_start = a + dd * k / n
    new_end = np.where(k == n - 1, end[src], a + dd * (k + 1) / n)
    return phon[src], new_start, new_end, labels[src]


def frame_times(timeline: Timeline, rate: float) -> np.ndarray:
    """t_n = n / rate for n = 0 .. floor(end_{N-1} * rate + 1e-9), inclusive (docs/model.md)."""
    if not (math.isfinite(rate) and 0 < rate <= MAX_RATE):
        raise ConfigError(f"--rate: {rate:g} is not a frame rate in (0, {MAX_RATE:g}] Hz")
    n = math.floor(timeline.duration * rate + 1e-9)
    if n + 1 > MAX_FRAMES:
        raise TimingError(f"the timings last {timeline.duration:g} s: {n + 1} frames at {rate:g} Hz "
                          f"is more than {MAX_FRAMES} frames")
    return np.arange(n + 1, dtype=float) / rate
