"""The one data type between pipeline stages: a time base, a frames x channels array, channel names.

Also owns the trajectory CSV of docs/cli.md (`time_s,<channel>,...`, mm, at least 6 decimals).
"""

from __future__ import annotations

import csv
import io
import math
import os
import sys
from dataclasses import dataclass
from typing import IO

import numpy as np

from animatronic.errors import TimingError
from animatronic.fileio import atomic_write
from animatronic.inputs import read_bytes

MAX_CSV_BYTES = 2**30   # a recording for `fit` at 1 kHz for hours is far below this


@dataclass(frozen=True)
class Trajectory:
    """`values[n, c]` is channel `channels[c]` at time `times[n]` (seconds), in mm."""

    times: np.ndarray
    values: np.ndarray
    channels: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.values.ndim != 2 or self.values.shape != (len(self.times), len(self.channels)):
            raise ValueError(f"values shape {self.values.shape} does not match "
                             f"{len(self.times)} frames x {len(self.channels)} channels")

    @property
    def rate(self) -> float:
        """Frames per second (the time base is uniform: t_n = n / rate)."""
        if len(self.times) < 2:
            return math.nan
        return (len(self.times) - 1) / (self.times[-1] - self.times[0])

    def channel(self, name: str) -> np.ndarray:
        return self.values[:, self.channels.index(name)]

    def sample(self, t: float | np.ndarray) -> np.ndarray:
        """Linear interpolation of every channel at time(s) t, held at the ends."""
        t_arr = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((len(t_arr), len(self.channels)))
        for c in range(len(self.channels)):
            out[:, c] = np.interp(t_arr, self.times, self.values[:, c])
        return out[0] if np.ndim(t) == 0 else out


def format_csv(traj: Trajectory, decimals: int = 9) -> str:
    """The trajectory as CSV text. One %-format over the whole array: far faster than csv/savetxt."""
    header = ",".join(("time_s",) + traj.channels) + "\n"
    cols = 1 + len(traj.channels)
    row = ",".join([f"%.{decimals}f"] * cols) + "\n"
    data = np.column_stack([traj.times, traj.values])
    # Chunked so a one-hour trajectory never needs one giant tuple.
    parts = [header]
    chunk = 20000
    for i in range(0, len(data), chunk):
        block = data[i:i + chunk]
        parts.append((row * len(block)) % tuple(block.ravel().tolist()))
    return "".join(parts)


def write_csv(traj: Trajectory, path: str | os.PathLike[str] | None) -> None:
    """Write the CSV atomically to `path`, or to stdout when `path` is None or '-'."""
    text = format_csv(traj)
    if path is None or str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_write(path) as f:
        f.write(text)


def read_csv(path: str | os.PathLike[str]) -> Trajectory:
    """Read a trajectory CSV (as written by `plan` or recorded for `fit`): `time_s` first, then channels."""
    data = read_bytes(path, MAX_CSV_BYTES)     # `-` and pipes too: read once, kept (inputs.py)
    if len(data) > MAX_CSV_BYTES:
        raise TimingError(f"{path}: more than {MAX_CSV_BYTES // 2**30} GB: not a trajectory CSV")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise TimingError(f"{path}: cannot read trajectory: {e}") from None
    return _parse_csv(io.StringIO(text, newline=""), str(path))


def _parse_csv(f: IO[str], name: str) -> Trajectory:
    reader = csv.reader(f)
    header = next(reader, None)
    if not header or header[0].strip() != "time_s" or len(header) < 2:
        raise TimingError(f"{name}:1: expected a header 'time_s,<channel>,...'")
    channels = tuple(h.strip() for h in header[1:])
    rows: list[list[float]] = []
    for lineno, rec in enumerate(reader, start=2):
        if not rec or all(not x.strip() for x in rec):
            continue
        if len(rec) != len(header):
            raise TimingError(f"{name}:{lineno}: expected {len(header)} values, found {len(rec)}")
        try:
            vals = [float(x) for x in rec]
        except ValueError:
            raise TimingError(f"{name}:{lineno}: not a number in {rec!r}") from None
        if not all(math.isfinite(v) for v in vals):
            raise TimingError(f"{name}:{lineno}: NaN or infinite value")
        if rows and vals[0] <= rows[-1][0]:
            raise TimingError(f"{name}:{lineno}: time {vals[0]} does not increase")
        rows.append(vals)
    if not rows:
        raise TimingError(f"{name}: no frames")
    arr = np.asarray(rows, dtype=float)
    return Trajectory(arr[:, 0].copy(), arr[:, 1:].copy(), channels)
