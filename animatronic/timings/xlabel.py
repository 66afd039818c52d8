"""Festival / ESPS xlabel files (`.segs`, `.lab` with a `#` line).

Layout: optional header lines (`signal ...`, `type 0`, `color 121`, `separator ;`, `nfields 1`),
a line that is exactly `#`, then one row per segment, `END_TIME COLOUR LABEL`. A segment starts
where the previous one ends; the first starts at 0. Anything after a `;` on a row is an extra
field (ESPS `nfields` > 1) and is ignored. A leading row with END_TIME 0 (some ESPS tools mark
the start that way, with or without a label) is a zero-length segment and is dropped.
"""

from __future__ import annotations

import os

from animatronic.segments import Segment
from animatronic.timings.base import HEADER, TimingFormat, data_lines, fail, finish, is_number, number, read_text, shown


def parse(text: str, path: str) -> list[Segment]:
    lines = data_lines(text)
    if not lines:
        raise fail(path, 1, "no segments (empty file)")
    separator = next((i for i, (_, content) in enumerate(lines) if content == "#"), None)
    if separator is None:
        raise fail(path, lines[0][0] if lines else 1,
                   "xlabel file has no `#` line before its segments")
    segments = []
    start = 0.0
    last_line = lines[separator][0]
    for line_no, content in lines[separator + 1:]:
        fields = content.split(";", 1)[0].split(None, 2)
        if len(fields) == 2 and not segments and _is_zero(fields[0]):
            continue  # the unlabelled `0 COLOUR` row some ESPS tools open with
        if len(fields) < 3:
            raise fail(path, line_no, f"expected `END_TIME COLOUR LABEL`, got {shown(content)}")
        end = number(fields[0], path, line_no, "end time")
        number(fields[1], path, line_no, "colour")
        label = fields[2].strip()
        if end < start:
            raise fail(path, line_no, f"end time {end:g} s goes backwards (previous segment "
                                      f"ended at {start:g} s)")
        segments.append(Segment(label, start, end, path, line_no))
        start = end
        last_line = line_no
    # A row ending at 0 marks where the file starts (ESPS), not a segment.
    return finish(segments, path, last_line, droppable=lambda seg: seg.end == 0.0)


def _is_zero(token: str) -> bool:
    try:
        return float(token) == 0.0
    except ValueError:
        return False


def read(path: str | os.PathLike[str]) -> list[Segment]:
    return parse(read_text(path), os.fspath(path))


def write(segments: list[Segment], f, gap_label: str = "#") -> None:
    """Write segments as Festival does. xlabel cannot hold a gap (each segment starts where the
    previous one ends), so a gap becomes a segment labelled `gap_label` (Festival Italian's
    silence, which the shipped English set also accepts as an alias of pau)."""
    f.write("#\n")
    t = 0.0
    for seg in segments:
        if seg.start > t + 1e-9:
            f.write(f"{seg.start:.6f} 100 {gap_label}\n")
        f.write(f"{seg.end:.6f} 100 {seg.label}\n")
        t = seg.end


_ESPS_HEADER_WORDS = ("signal", "type", "color", "colour", "font", "separator", "nfields",
                      "comment", "file")


def sniff(text: str) -> str | None:
    """A `#` line, preceded only by ESPS header lines, followed by a row starting with a number."""
    lines = data_lines(text)
    for i, (_, content) in enumerate(lines):
        if content == "#":
            after = lines[i + 1][1].split() if i + 1 < len(lines) else []
            return HEADER if not after or is_number(after[0]) else None
        if content.split()[0].lower() not in _ESPS_HEADER_WORDS:
            return None
    return None


def _has_hash_line(text: str) -> bool:
    return any(c == "#" for _, c in data_lines(text))


FORMAT = TimingFormat("xlabel", "xlabel", parse, sniff, {".segs": None, ".lab": _has_hash_line})
