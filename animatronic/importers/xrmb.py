"""Wisconsin X-ray microbeam pellet tracks (`.txy` ASCII + `.lab`) -> corpus tokens.

`.txy` (docs/cli.md, "Getting the recordings"): one frame per line, 17 columns: a time stamp in
microseconds, then 16 pellet coordinates in micrometres: UL x, UL y, LL x, LL y, T1..T4 x/y,
MNI x, MNI y, MNM x, MNM y. 1000000 marks a missing sample. The coordinates are already in the
speaker's maxillary frame (x forward, y up), so no head correction is needed.

Missing samples: leading and trailing runs are dropped (the corpus simply starts later);
interior gaps are bridged by linear interpolation in time, at most `max_gap_s` long, since a
longer hole would be invented movement.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from animatronic.errors import TimingError
from animatronic.importers.common import (CorpusToken, label_file, read_columns, recording_tokens,
                                          write_tokens)
from animatronic.timings import htk

N_COLUMNS = 17
MISSING = 1000000
# 0-based array columns of (x, y) per pellet (column 0 is the time stamp).
UPPER_LIP = (1, 2)
LOWER_LIP = (3, 4)
MANDIBLE_INCISOR = (13, 14)


def read_txy(path: Path, max_gap_s: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """(times in s, coordinates in mm with gaps bridged) of a `.txy` file."""
    data = read_columns(path, N_COLUMNS, "an X-ray microbeam .txy file", "time, 16 coordinates")
    times = data[:, 0] * 1e-6
    if not np.isfinite(times).all() or np.any(np.diff(times) <= 0):
        raise TimingError(f"{path}: time stamps do not increase")
    used = [c for pair in (UPPER_LIP, LOWER_LIP, MANDIBLE_INCISOR) for c in pair]
    present = ((data[:, used] != MISSING) & np.isfinite(data[:, used])).all(axis=1)
    if present.sum() < 2:
        raise TimingError(f"{path}: fewer than two frames with every lip and jaw pellet present")
    first, last = np.flatnonzero(present)[[0, -1]]
    times, data, present = times[first:last + 1], data[first:last + 1], present[first:last + 1]
    known = times[present]
    holes = np.flatnonzero(~present)
    if holes.size:
        before = np.searchsorted(known, times[holes]) - 1
        widest = float(np.max(known[before + 1] - known[before]))
        if widest > max_gap_s:
            raise TimingError(f"{path}: a run of missing samples {widest:.3f} s long "
                              f"(longer than {max_gap_s} s) cannot be bridged")
    coords = np.column_stack([np.interp(times, known, data[present, c]) for c in range(1, N_COLUMNS)])
    # Back to the file's column numbering (column 0 = time), in mm.
    return times, np.column_stack([times, coords * 1e-3])


def read_xrmb(path: Path, labels: str | os.PathLike[str] | None = None):
    """(times, frames x 6: upper lip, lower lip, mandible incisor as forward x, up y in mm, segments)."""
    segments = htk.read(label_file(path, labels))
    times, coords = read_txy(path)
    return times, coords[:, [*UPPER_LIP, *LOWER_LIP, *MANDIBLE_INCISOR]], segments


def load_xrmb(txy: str | os.PathLike[str], *, rate: float = 100.0, lowpass_hz: float | None = 15.0,
               closure_mm: float | None = None, split_at: str | None = None,
               labels: str | os.PathLike[str] | None = None) -> list[CorpusToken]:
    """The tokens of one `.txy` recording (labels from `labels` or the `.lab` beside it), not yet written."""
    path = Path(txy)
    times, parts, segments = read_xrmb(path, labels)
    return recording_tokens(path.stem, times, parts, segments, "xrmb", rate=rate, lowpass_hz=lowpass_hz,
                            closure_mm=closure_mm, split_at=split_at)


def import_xrmb(txy: str | os.PathLike[str], out_dir: str | os.PathLike[str], **options) -> list[str]:
    """Import one `.txy` recording into the corpus folder `out_dir`; returns the token names."""
    return write_tokens(out_dir, load_xrmb(txy, **options))
