"""HTK label files (`.lab`, `.rec`) and their seconds-based cousins (MOCHA-TIMIT, X-ray Microbeam).

A row is `START END LABEL [SCORE [AUXLABEL [AUXSCORE]...]]`; extra columns are ignored. HTK
writes times as integers in 100 ns units. Many corpora (MOCHA-TIMIT `fsew0_001.lab`, XRMB) write
the same three columns in *seconds* with a decimal point. The unit is decided once per file:

- every time is an integer  -> 100 ns (HTK), unless the whole file would then last under
  0.1 ms (last end < 1000), which no speech does: then seconds;
- some time has a fraction  -> seconds, unless the last end exceeds 36000 (10 hours of
  speech), which only 100 ns units reach: then 100 ns (HTK tools that print `2500000.0`).

HTK multiple-alternative files (`///` separators) keep the first alternative; `.` ends a file
(MLF style) and is honoured. Rows of only a label (HTK allows times to be omitted) are refused,
since they carry no timing. `parse_phn` reads TIMIT `.phn` files (sample indices at 16 kHz),
which only their extension distinguishes from HTK. Master label files (`#!MLF!#`) are refused
with a line saying so.
"""

from __future__ import annotations

import os

from animatronic.segments import Segment
from animatronic.timings.base import (HEADER, ROW, TimingFormat, content_head, data_lines, fail, finish,
                                      first_row, is_number, number, read_text, shown)

HTK_UNIT_S = 1e-7
TIMIT_RATE_HZ = 16000
_SECONDS_MAX = 36000.0
_INTEGER_MIN_HTK = 1000


def parse(text: str, path: str) -> list[Segment]:
    rows, last_line = _rows(text, path)
    integers = all(_is_integer(r[1]) and _is_integer(r[2]) for r in rows)
    last_end = max((float(r[2]) for r in rows), default=0.0)
    if integers:
        scale = HTK_UNIT_S if last_end >= _INTEGER_MIN_HTK else 1.0
    else:
        scale = HTK_UNIT_S if last_end > _SECONDS_MAX else 1.0
    segments = [Segment(label, _seconds(start, scale), _seconds(end, scale), path, line_no)
                for line_no, start, end, label in rows]
    return finish(segments, path, last_line, droppable=_skipped_pause)


def parse_phn(text: str, path: str, rate_hz: int = TIMIT_RATE_HZ) -> list[Segment]:
    """TIMIT `.phn`: `BEGIN_SAMPLE END_SAMPLE PHONE`, sample indices at 16 kHz. The rows look
    like HTK's, so only the extension tells them apart (detect.py); read as 100 ns units, a
    3 s utterance would last 5 ms."""
    rows, last_line = _rows(text, path)
    for line_no, start, end, _ in rows:
        for token in (start, end):
            if not _is_integer(token):
                raise fail(path, line_no, f"TIMIT .phn times are sample indices; {shown(token)} "
                                          "is not a whole number")
    segments = [Segment(label, int(start) / rate_hz, int(end) / rate_hz, path, line_no)
                for line_no, start, end, label in rows]
    return finish(segments, path, last_line, droppable=_skipped_pause)


def _rows(text: str, path: str) -> tuple[list[tuple[int, str, str, str]], int]:
    """(line, start, end, label) of every row, the times checked as numbers; the last line."""
    rows: list[tuple[int, str, str, str]] = []
    last_line = 1
    for line_no, content in data_lines(text):
        if content == "#!MLF!#":
            raise fail(path, line_no, "an HTK master label file (MLF) holds many utterances; "
                                      "split it into one .lab per utterance")
        if content in ("///", "."):
            break
        fields = content.split()
        if len(fields) < 3:
            raise fail(path, line_no, f"expected `START END LABEL`, got {shown(content)}")
        rows.append((line_no, fields[0], fields[1], fields[2]))
        last_line = line_no
    for line_no, start_s, end_s, _ in rows:
        number(start_s, path, line_no, "start time")
        number(end_s, path, line_no, "end time")
    return rows, last_line


def _seconds(token: str, scale: float) -> float:
    # Divide by 1e7 rather than multiply by 1e-7: 4000000 / 1e7 is exactly 0.4.
    return float(token) / 1e7 if scale == HTK_UNIT_S else float(token)


def _is_integer(token: str) -> bool:
    return is_number(token) and token.lstrip("+-").isdigit()


def read(path: str | os.PathLike[str]) -> list[Segment]:
    return parse(read_text(path), os.fspath(path))


def write(segments: list[Segment], f) -> None:
    """HTK proper: integer 100 ns units."""
    for seg in segments:
        f.write(f"{round(seg.start / HTK_UNIT_S)} {round(seg.end / HTK_UNIT_S)} {seg.label}\n")


def write_phn(segments: list[Segment], f, rate_hz: int = TIMIT_RATE_HZ) -> None:
    """TIMIT `.phn`: sample indices."""
    for seg in segments:
        f.write(f"{round(seg.start * rate_hz)} {round(seg.end * rate_hz)} {seg.label}\n")


def write_seconds(segments: list[Segment], f) -> None:
    """The MOCHA-TIMIT layout: seconds with a decimal point."""
    for seg in segments:
        f.write(f"{seg.start:.6f} {seg.end:.6f} {seg.label}\n")


#: HTK's short pause is a tee model: an aligner that skips it writes it with no duration.
SKIPPABLE_PAUSES = ("sp",)


def _skipped_pause(seg: Segment) -> bool:
    return seg.label in SKIPPABLE_PAUSES


def sniff(text: str) -> str | None:
    """A master label file's header (refused by the reader, with a line saying why), or a first
    row `NUMBER NUMBER LABEL...`."""
    if content_head(text).startswith("#!MLF!#"):
        return HEADER
    fields = first_row(text)
    if fields and is_number(fields[0]) and len(fields) >= 3 and is_number(fields[1]):
        return ROW
    return None


FORMAT = TimingFormat("htk", "HTK", parse, sniff,
                      {".rec": None, ".mlf": None, ".htk": None, ".lab": None})
#: TIMIT `.phn`: HTK-shaped rows in 16 kHz samples, told apart by its extension only.
PHN = TimingFormat("phn", "TIMIT .phn", parse_phn, None, {".phn": None}, listed=False)
