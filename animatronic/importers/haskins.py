"""Haskins IEEE rate-comparison database (MVIEW `.mat` files) -> corpus tokens.

One `.mat` file (MATLAB 5, read with scipy.io.loadmat) holds one variable: a struct array with one
element per signal and the fields `NAME`, `SRATE`, `SIGNAL`, `SOURCE`, `SENTENCE`, `WORDS`, `PHONES`,
`LABELS` (docs/cli.md, "Getting the recordings"):

- the element named `AUDIO` carries the labels: `PHONES` (and `WORDS`) is a struct array of
  `LABEL` + `OFFS` (`[start, end]` in seconds); phones are ARPAbet with stress digits and `sp`
  for pauses, relabelled here through the shipped phone set `config/phonesets/arpabet.yaml`;
- the sensors `UL`, `LL` (upper, lower lip) and `JAW` (lower incisors), among others (tongue `TR`
  `TB` `TT`, mouth corner `ML`, left jaw `JAWL`): `SIGNAL` is frames x 6 at `SRATE` (100 Hz), columns
  0-2 positions in mm with x forward, y lateral (left), z up, origin near the upper incisor and head
  movement already removed; columns 3-5 orientation angles (unused).

The midsagittal plane the channels are computed in is (x, z). Sensor dropouts are NaN in the
distributed files: leading and trailing runs are dropped, interior runs up to `max_gap_s` bridged by
linear interpolation (a longer hole would be invented movement), as for the X-ray microbeam.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from animatronic.errors import TimingError
from animatronic.importers.common import CorpusToken, recording_tokens, write_tokens
from animatronic.segments import Segment
from animatronic.timings.base import finish

SENSORS = ("UL", "LL", "JAW")
#: Columns of a sensor's SIGNAL used: x (forward) and z (up), mm.
MIDSAGITTAL = (0, 2)
MAX_GAP_S = 0.1


def _field(element, name: str, path: Path):
    try:
        return getattr(element, name)
    except AttributeError:
        raise TimingError(f"{path}: signal {getattr(element, 'NAME', '?')!r} has no field {name}") from None


def read_mat(path: Path) -> dict[str, object]:
    """The MVIEW struct array of a `.mat` file, by signal NAME; a TimingError naming the file otherwise."""
    from scipy.io import loadmat

    try:
        doc = loadmat(path, squeeze_me=True, struct_as_record=False)
    except Exception as e:   # noqa: BLE001  scipy's reader raises many kinds on foreign bytes
        raise TimingError(f"{path}: not a MATLAB .mat file scipy can read: {e}") from None
    arrays = [v for k, v in doc.items() if not k.startswith("__")]
    if len(arrays) != 1:
        raise TimingError(f"{path}: expected one MVIEW variable (a struct array of signals), "
                          f"found {len(arrays)} variables")
    signals = np.atleast_1d(arrays[0])
    out: dict[str, object] = {}
    for element in signals:
        name = getattr(element, "NAME", None)
        if not isinstance(name, str):
            raise TimingError(f"{path}: not the MVIEW layout (a struct array with NAME, SRATE, SIGNAL, ...)")
        out[name] = element
    return out


def read_phones(audio, path: Path) -> list[Segment]:
    """The AUDIO element's PHONES as segments (labels as written, times in seconds)."""
    phones = np.atleast_1d(_field(audio, "PHONES", path))
    segments = []
    for k, ph in enumerate(phones, start=1):
        label, offs = _field(ph, "LABEL", path), np.atleast_1d(np.asarray(_field(ph, "OFFS", path), dtype=float))
        if not isinstance(label, str) or not label.strip() or offs.shape != (2,) or not np.isfinite(offs).all():
            raise TimingError(f"{path}: PHONES({k}) is not a LABEL with OFFS [start, end] in seconds")
        segments.append(Segment(label.strip(), float(offs[0]), float(offs[1]), str(path), k))
    if not segments:
        raise TimingError(f"{path}: AUDIO has no PHONES")
    return finish(segments, str(path))


def read_sensors(signals: dict[str, object], path: Path,
                 max_gap_s: float = MAX_GAP_S) -> tuple[np.ndarray, np.ndarray]:
    """(times in s, frames x 6: UL x z, LL x z, JAW x z in mm) with dropouts handled (module doc)."""
    columns, rate, n = [], None, None
    for name in SENSORS:
        if name not in signals:
            raise TimingError(f"{path}: no sensor {name} (found {', '.join(sorted(signals))})")
        el = signals[name]
        sig = np.asarray(_field(el, "SIGNAL", path), dtype=float)
        srate = float(_field(el, "SRATE", path))
        if sig.ndim != 2 or sig.shape[1] < 3 or not (np.isfinite(srate) and srate > 0):
            raise TimingError(f"{path}: sensor {name}: SIGNAL is not frames x 6 positions at a positive SRATE")
        if rate is not None and (srate != rate or len(sig) != n):
            raise TimingError(f"{path}: sensors {SENSORS[0]} and {name} differ in rate or length")
        rate, n = srate, len(sig)
        columns.append(sig[:, list(MIDSAGITTAL)])
    data = np.column_stack(columns)
    times = np.arange(len(data)) / rate
    present = np.isfinite(data).all(axis=1)
    if present.sum() < 2:
        raise TimingError(f"{path}: fewer than two frames with every lip and jaw sensor present")
    first, last = np.flatnonzero(present)[[0, -1]]
    times, data, present = times[first:last + 1], data[first:last + 1], present[first:last + 1]
    known = times[present]
    if not present.all():
        widest = float(np.max(np.diff(known)))
        if widest > max_gap_s + 1e-9:
            raise TimingError(f"{path}: a sensor dropout {widest:.3f} s long (longer than {max_gap_s} s) "
                              f"cannot be bridged")
        data = np.column_stack([np.interp(times, known, data[present, c]) for c in range(data.shape[1])])
    return times, data


def read_haskins(path: Path, labels: str | os.PathLike[str] | None = None):
    """(times, frames x 6: UL, LL, JAW as forward x, up z in mm, segments as labelled)."""
    signals = read_mat(path)
    if labels is not None:
        from animatronic.timings import read_timings
        segments = read_timings(Path(labels))
    else:
        if "AUDIO" not in signals:
            raise TimingError(f"{path}: no AUDIO signal, so no phone labels (give --labels)")
        segments = read_phones(signals["AUDIO"], path)
    times, parts = read_sensors(signals, path)
    return times, parts, segments


def load_haskins(mat: str | os.PathLike[str], *, rate: float = 100.0, lowpass_hz: float | None = 15.0,
                 closure_mm: float | None = None, split_at: str | None = None,
                 labels: str | os.PathLike[str] | None = None) -> list[CorpusToken]:
    """The tokens of one MVIEW `.mat` recording, not yet written (labels from its AUDIO element, or
    from the timing file `labels`, in ARPAbet)."""
    path = Path(mat)
    times, parts, segments = read_haskins(path, labels)
    return recording_tokens(path.stem, times, parts, segments, "haskins", rate=rate, lowpass_hz=lowpass_hz,
                            closure_mm=closure_mm, split_at=split_at)


def import_haskins(mat: str | os.PathLike[str], out_dir: str | os.PathLike[str], **options) -> list[str]:
    """Import one `.mat` recording into the corpus folder `out_dir`; returns the token names."""
    return write_tokens(out_dir, load_haskins(mat, **options))
