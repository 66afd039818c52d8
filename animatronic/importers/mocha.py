"""MOCHA-TIMIT electromagnetic articulography (`.ema` ASCII + `.lab`) -> corpus tokens.

`.ema` (docs/cli.md, "Getting the recordings"): one frame per line, 22 columns: time (s), a
validity flag, then 20 coil coordinates in 1/100 mm. 1-based columns used here: lower incisor
x 4, y 9; upper lip x 5, y 10; lower lip x 6, y 11. The distributed files are already head-fixed
(upper incisor at the origin), with x running front to back and y upwards; the importer turns x
round so that forward (protrusion) is positive. Frames flagged invalid (flag 0) are dropped and
bridged by interpolation.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from animatronic.errors import TimingError
from animatronic.importers.common import (CorpusToken, label_file, read_columns, recording_tokens,
                                          write_tokens)
from animatronic.timings import htk

N_COLUMNS = 22
SCALE_MM = 0.01
# 0-based array columns of (x, y) for each coil.
LOWER_INCISOR = (3, 8)
UPPER_LIP = (4, 9)
LOWER_LIP = (5, 10)


def read_ema(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(times, coordinates in mm) of the valid frames of an ASCII `.ema` file."""
    data = read_columns(path, N_COLUMNS, "a MOCHA ASCII .ema file", "time, flag, 20 coordinates")
    valid = (data[:, 1] != 0) & np.isfinite(data).all(axis=1)
    data = data[valid]
    if len(data) < 2 or np.any(np.diff(data[:, 0]) <= 0):
        raise TimingError(f"{path}: fewer than two valid frames, or times that do not increase")
    return data[:, 0], data * SCALE_MM


def _xy(coords: np.ndarray, cols: tuple[int, int]) -> np.ndarray:
    # x runs front -> back in MOCHA: negate it so that forward is positive.
    return np.column_stack([-coords[:, cols[0]], coords[:, cols[1]]])


def read_mocha(path: Path, labels: str | os.PathLike[str] | None = None):
    """(times, frames x 6: upper lip, lower lip, lower incisor as forward x, up y in mm, segments)."""
    segments = htk.read(label_file(path, labels))
    times, coords = read_ema(path)
    parts = np.column_stack([_xy(coords, UPPER_LIP), _xy(coords, LOWER_LIP), _xy(coords, LOWER_INCISOR)])
    return times, parts, segments


def load_mocha(ema: str | os.PathLike[str], *, rate: float = 100.0, lowpass_hz: float | None = 15.0,
               closure_mm: float | None = None, split_at: str | None = None,
               labels: str | os.PathLike[str] | None = None) -> list[CorpusToken]:
    """The tokens of one `.ema` recording (labels from `labels` or the `.lab` beside it), not yet written."""
    path = Path(ema)
    times, parts, segments = read_mocha(path, labels)
    return recording_tokens(path.stem, times, parts, segments, "mocha", rate=rate, lowpass_hz=lowpass_hz,
                            closure_mm=closure_mm, split_at=split_at)


def import_mocha(ema: str | os.PathLike[str], out_dir: str | os.PathLike[str], **options) -> list[str]:
    """Import one `.ema` recording into the corpus folder `out_dir`; returns the token names."""
    return write_tokens(out_dir, load_mocha(ema, **options))
