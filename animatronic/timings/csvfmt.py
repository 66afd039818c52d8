"""CSV timings: a header naming `start`, `end`, `label` (any order, other columns ignored),
then one row per segment, times in seconds. Quoted labels may hold commas."""

from __future__ import annotations

import csv
import io
import os

from animatronic.segments import Segment
from animatronic.timings.base import HEADER, TimingFormat, data_lines, fail, finish, number, read_text

COLUMNS = ("start", "end", "label")


def parse(text: str, path: str) -> list[Segment]:
    reader = csv.reader(io.StringIO(text, newline=""))
    header = None
    segments = []
    try:
        for row in reader:
            line = reader.line_num
            if not any(cell.strip() for cell in row):
                continue
            if header is None:
                names = [cell.strip().lower() for cell in row]
                missing = [c for c in COLUMNS if c not in names]
                if missing:
                    hint = ("; the separator is a comma, this header uses ';'"
                            if len(row) == 1 and ";" in row[0] else "")
                    raise fail(path, line, f"CSV header must name start,end,label; missing "
                                           f"{','.join(missing)}{hint}")
                header = {c: names.index(c) for c in COLUMNS}
                width = len(names)
                continue
            if len(row) < width:
                raise fail(path, line, f"row has {len(row)} fields, the header {width} (truncated?)")
            start = number(row[header["start"]].strip(), path, line, "start time")
            end = number(row[header["end"]].strip(), path, line, "end time")
            label = row[header["label"]].strip()
            if not label:
                raise fail(path, line, "empty label")
            segments.append(Segment(label, start, end, path, line))
    except csv.Error as e:
        raise fail(path, reader.line_num, f"malformed CSV: {e}") from None
    if header is None:
        raise fail(path, 1, "no segments (empty file)")
    return finish(segments, path, reader.line_num)


def read(path: str | os.PathLike[str]) -> list[Segment]:
    return parse(read_text(path), os.fspath(path))


def write(segments: list[Segment], f) -> None:
    w = csv.writer(f, lineterminator="\n")
    w.writerow(COLUMNS)
    for seg in segments:
        w.writerow([repr(seg.start), repr(seg.end), seg.label])


def sniff(text: str) -> str | None:
    """A first line naming the columns start, end and label."""
    lines = data_lines(text)
    if not lines:
        return None
    first = lines[0][1]
    if "," in first and set(COLUMNS) <= {c.strip().strip('"').lower() for c in first.split(",")}:
        return HEADER
    return None


FORMAT = TimingFormat("csv", "CSV start,end,label", parse, sniff, {".csv": None})
