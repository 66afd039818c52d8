"""What every articulography importer shares: filtering and resampling to the model's frame rate,
lip channels from coil/pellet coordinates, splitting a recording into tokens, and writing a corpus.

A corpus (docs/cli.md, "Fit corpus") is a folder of tokens: `NAME.csv` (header
`time_s,<channel>,...`, mm) beside `NAME.lab` (HTK: `START END LABEL`, 100 ns units). A token's
labels may cover more than its recording (the whole utterance): the fitter evaluates the model over
all of them and scores only the recorded frames, so a repetition cut out of a running series keeps
its neighbours' coarticulation.

Channel conventions (docs/model.md: displacement from rest, positive = opening / protruding):

- `ULO` = upper-lip height above its height at closure, `LLO` = lower-lip depth below its height at
  closure, so that `ULO + LLO` is the coil-to-coil lip aperture minus the aperture at closure
  (zero at closure, as the model's `LA`). Closure is the smallest aperture during speech unless
  the caller gives the coil-to-coil aperture at closure (`closure_mm`). A recording without a
  bilabial closure (neither shared sample has one) is thus zeroed at its tightest constriction.
- `JO` = jaw (lower incisor) lowering from its mean position during the leading silence.
- `ULP`, `LLP` = forward displacement of each lip from its mean position during the leading silence.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from animatronic.errors import ConfigError, TimingError
from animatronic.fileio import atomic_write
from animatronic.segments import Segment
from animatronic.timings import htk
from animatronic.trajectory import Trajectory, write_csv

CHANNELS = ("ULO", "LLO", "ULP", "LLP", "JO")
SILENCES = frozenset({"sil", "pau", "#", "_", "sp", "breath"})


@dataclass(frozen=True)
class Midsagittal:
    """Head-fixed midsagittal coordinates in mm on one time base: x forward, y up."""

    times: np.ndarray
    ul: np.ndarray        # (frames, 2) upper lip x, y
    ll: np.ndarray        # (frames, 2) lower lip x, y
    jaw: np.ndarray       # (frames, 2) lower incisor x, y


def read_columns(path: Path, n_columns: int, what: str, layout: str) -> np.ndarray:
    """A whitespace-separated numeric table with exactly `n_columns` columns (a TimingError naming
    the file otherwise): the ASCII form both articulography formats share."""
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # numpy warns on an empty file; we say it below
            data = np.loadtxt(path, ndmin=2)
    except (OSError, ValueError) as e:
        raise TimingError(f"{path}: not {what}: {e}") from None
    if data.size == 0:
        raise TimingError(f"{path}: no frames")
    if data.shape[1] != n_columns:
        raise TimingError(f"{path}: expected {n_columns} columns ({layout}), found {data.shape[1]}")
    return data


def lowpass_resample(times: np.ndarray, values: np.ndarray, rate: float,
                     cutoff_hz: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Zero-phase Butterworth low-pass (4th order), then linear interpolation onto n / rate.

    The filter keeps lip and jaw movement (well below 15 Hz) and removes coil/pellet jitter, which
    would otherwise alias into the 100 Hz frames.
    """
    from scipy.signal import butter, sosfiltfilt

    source_rate = (len(times) - 1) / (times[-1] - times[0])
    if cutoff_hz is not None:
        if not 0 < cutoff_hz < source_rate / 2:
            raise ConfigError(f"--lowpass: {cutoff_hz} Hz is not between 0 and the Nyquist "
                              f"frequency {source_rate / 2:.1f} Hz of the recording")
        sos = butter(4, cutoff_hz, fs=source_rate, output="sos")
        values = sosfiltfilt(sos, values, axis=0)
    first = math.ceil(times[0] * rate - 1e-9)
    last = math.floor(times[-1] * rate + 1e-9)
    grid = np.arange(first, last + 1) / rate
    if len(grid) < 2:
        raise ConfigError(f"--rate: {rate:g} Hz gives fewer than two frames in the "
                          f"{times[-1] - times[0]:.3f} s recording")
    out = np.column_stack([np.interp(grid, times, values[:, c]) for c in range(values.shape[1])])
    return grid, out


def lip_channels(m: Midsagittal, segments: Sequence[Segment], closure_mm: float | None) -> np.ndarray:
    """(frames, 5) values of CHANNELS from head-fixed coordinates (conventions in the docstring).

    Closure is looked for in the speech only: lips at rest in a pause need not touch.
    """
    aperture = m.ul[:, 1] - m.ll[:, 1]
    speech = speech_frames(m.times, segments)
    candidates = np.flatnonzero(speech) if speech.any() else np.arange(len(aperture))
    at = int(candidates[np.argmin(aperture[candidates])])
    if closure_mm is None:
        ul_ref, ll_ref = m.ul[at, 1], m.ll[at, 1]
    else:
        # Split the known closure aperture's offset evenly: only the sum ULO + LLO is constrained.
        excess = aperture[at] - closure_mm
        ul_ref, ll_ref = m.ul[at, 1] - excess / 2, m.ll[at, 1] + excess / 2
    rest = rest_frames(m.times, segments)
    ulo = m.ul[:, 1] - ul_ref
    llo = ll_ref - m.ll[:, 1]
    ulp = m.ul[:, 0] - m.ul[rest, 0].mean()
    llp = m.ll[:, 0] - m.ll[rest, 0].mean()
    jo = m.jaw[rest, 1].mean() - m.jaw[:, 1]
    return np.column_stack([ulo, llo, ulp, llp, jo])


def speech_frames(times: np.ndarray, segments: Sequence[Segment]) -> np.ndarray:
    """Frames inside non-silence segments."""
    mask = np.zeros(len(times), dtype=bool)
    for seg in segments:
        if seg.label.lower() not in SILENCES:
            mask |= (times >= seg.start) & (times <= seg.end)
    return mask


def rest_frames(times: np.ndarray, segments: Sequence[Segment]) -> np.ndarray:
    """Frames of the leading silence (the speaker's rest pose); the first 0.1 s if there is none."""
    mask = np.zeros(len(times), dtype=bool)
    for seg in segments:
        if seg.label.lower() not in SILENCES:
            break
        mask |= (times >= seg.start) & (times < seg.end)
    if not mask.any():
        mask = times < times[0] + 0.1
    return mask


def split_tokens(segments: Sequence[Segment], split_at: str | None) -> list[tuple[float, float]]:
    """Time windows of the tokens: the whole speech, or one per segment labelled `split_at`.

    With `split_at`, a token runs from the start of a `split_at` segment to the start of the next
    one, or to the end of the last speech segment. Without, one token runs from the first to the
    last speech (non-silence) segment. Windows are in seconds.
    """
    speech = [s for s in segments if s.label.lower() not in SILENCES]
    if not speech:
        raise TimingError(f"{segments[0].source}: only silence in the labels")
    if split_at is None:
        return [(speech[0].start, speech[-1].end)]
    starts = [s.start for s in speech if s.label == split_at]
    if not starts:
        raise ConfigError(f"--split-at: no segment labelled {split_at!r} in {segments[0].source}")
    ends = starts[1:] + [max(s.end for s in speech if s.start >= starts[-1])]
    return list(zip(starts, ends))


@dataclass(frozen=True)
class CorpusToken:
    """One token ready to be written: its recorded frames and every label of its utterance."""

    name: str
    recording: Trajectory
    segments: tuple[Segment, ...]


def label_file(recording: Path, labels: str | os.PathLike[str] | None) -> Path:
    """The label file of a recording: `labels`, or the `.lab` beside it."""
    lab_path = Path(labels) if labels is not None else recording.with_suffix(".lab")
    if not lab_path.is_file():
        raise ConfigError(f"{recording}: no label file {lab_path.name} beside it (give --labels)")
    return lab_path


def recording_tokens(stem: str, times: np.ndarray, parts: np.ndarray, segments: Sequence[Segment],
                     corpus: str, *, rate: float, lowpass_hz: float | None, closure_mm: float | None,
                     split_at: str | None) -> list[CorpusToken]:
    """Head-fixed coordinates (frames x 6: upper lip, lower lip, jaw as x, y in mm) at `times` ->
    the tokens of one recording: filtered and resampled, lip channels, cut at `split_at`."""
    from animatronic.importers.labels import map_labels, merge_silences

    grid, res = lowpass_resample(times, parts, rate, lowpass_hz)
    m = Midsagittal(grid, res[:, 0:2], res[:, 2:4], res[:, 4:6])
    values = lip_channels(m, segments, closure_mm)
    windows = split_tokens(segments, split_at)
    return cut_tokens(stem, grid, values, merge_silences(map_labels(segments, corpus)), windows)


def cut_tokens(stem: str, times: np.ndarray, values: np.ndarray, segments: Sequence[Segment],
               windows: Sequence[tuple[float, float]]) -> list[CorpusToken]:
    """One token per window (the frames inside it, all the labels)."""
    tokens = []
    for k, (start, end) in enumerate(windows, start=1):
        # Half-open windows, the last one closed: consecutive repetitions share no frame.
        last = k == len(windows)
        inside = (times >= start - 1e-9) & ((times <= end + 1e-9) if last else (times < end - 1e-9))
        if inside.sum() < 2:
            continue
        name = stem if len(windows) == 1 else f"{stem}_{k:02d}"
        tokens.append(CorpusToken(name, Trajectory(times[inside], values[inside], CHANNELS), tuple(segments)))
    if not tokens:
        raise TimingError(f"{stem}: no recorded frames inside the labelled speech")
    return tokens


def write_tokens(out_dir: str | os.PathLike[str], tokens: Sequence[CorpusToken]) -> list[str]:
    """NAME.csv (the recording) and NAME.lab (HTK, 100 ns units) per token, each written atomically.

    Callers read and check every recording before calling this, so bad input writes nothing."""
    out = Path(out_dir)
    names = [t.name for t in tokens]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise ConfigError(f"-o: two recordings would both write token {clash[0]!r}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"-o: cannot create {out}: {e}") from None
    for t in tokens:
        write_csv(t.recording, out / f"{t.name}.csv")
        with atomic_write(out / f"{t.name}.lab") as f:
            htk.write(list(t.segments), f)
    return names
