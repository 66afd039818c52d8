"""MBROLA `.pho` files: `PHONE DURATION_MS [POS% F0]...` per line, `;` starts a comment.

Phones follow one another from time 0 (a `.pho` file has no gaps; `_` is MBROLA's silence).
The pitch pairs are checked (a position in 0..100 %, a positive frequency) so that a shifted
column is caught rather than silently misread. A line that is only `#` is MBROLA's flush
command and is skipped; `#` followed by a duration is a phone (Festival Italian's silence).
"""

from __future__ import annotations

import os

from animatronic.segments import Segment
from animatronic.timings.base import ROW, TimingFormat, data_lines, fail, finish, first_row, is_number, number, read_text, shown


def parse(text: str, path: str) -> list[Segment]:
    segments = []
    start = 0.0
    last_line = 1
    for line_no, content in data_lines(text, comment=";"):
        fields = content.split()
        if fields == ["#"]:
            continue
        if len(fields) < 2:
            raise fail(path, line_no, f"expected `PHONE DURATION_MS [POS% F0]...`, got {shown(content)}")
        duration_ms = number(fields[1], path, line_no, "duration")
        if duration_ms < 0:
            raise fail(path, line_no, f"negative duration {fields[1]} ms for {shown(fields[0])}")
        pitch = fields[2:]
        if len(pitch) % 2:
            raise fail(path, line_no, "pitch points come in pairs `POS% F0`; one value is missing")
        for i in range(0, len(pitch), 2):
            position = number(pitch[i], path, line_no, "pitch position")
            frequency = number(pitch[i + 1], path, line_no, "pitch frequency")
            if not 0 <= position <= 100:
                raise fail(path, line_no, f"pitch position {pitch[i]} is outside 0..100 %")
            if frequency <= 0:
                raise fail(path, line_no, f"pitch frequency {pitch[i + 1]} Hz is not positive")
        end = start + duration_ms / 1000.0
        segments.append(Segment(fields[0], start, end, path, line_no))
        start = end
        last_line = line_no
    return finish(segments, path, last_line)


def read(path: str | os.PathLike[str]) -> list[Segment]:
    return parse(read_text(path), os.fspath(path))


def write(segments: list[Segment], f) -> None:
    """Contiguous segments from 0; durations in ms with enough decimals to round-trip 1 us."""
    f.write("; written by animatronic\n")
    for seg in segments:
        f.write(f"{seg.label} {(seg.end - seg.start) * 1000:.4f} 50 120\n")


def sniff(text: str) -> str | None:
    """A first row `LABEL NUMBER...`."""
    fields = first_row(text)
    if fields and not is_number(fields[0]) and len(fields) >= 2 and is_number(fields[1]):
        return ROW
    return None


FORMAT = TimingFormat("pho", "MBROLA .pho", parse, sniff, {".pho": None})
