"""Rhubarb Lip Sync output: TSV `TIME<TAB>SHAPE` or JSON `{"mouthCues": [...]}`.

TSV: each shape lasts until the next row's time; the last row only marks the end (Rhubarb
writes it as `X`, the rest shape), so its shape is not a segment. JSON: every cue has its own
`start`, `end` (seconds) and `value`. Shapes are Rhubarb's `A`..`H` and `X`; map them with the
`rhubarb-it`/`rhubarb-en` phone sets (config/phonesets/).
"""

from __future__ import annotations

import json
import math
import os

from animatronic.segments import Segment
from animatronic.timings.base import (HEADER, ROW, TimingFormat, content_head, data_lines, fail, finish,
                                      first_row, is_number, number, read_text, refuse_json_constant,
                                      shown)

SHAPES = ("A", "B", "C", "D", "E", "F", "G", "H", "X")


def parse(text: str, path: str) -> list[Segment]:
    if text.lstrip().startswith("{"):
        return _parse_json(text, path)
    rows = []
    for line_no, content in data_lines(text):
        fields = content.split()
        if len(fields) != 2:
            raise fail(path, line_no, f"expected `TIME<TAB>SHAPE`, got {shown(content)}")
        rows.append((line_no, number(fields[0], path, line_no, "time"), fields[1]))
    if len(rows) == 1:
        raise fail(path, rows[0][0], "one row only: Rhubarb's last row marks the end, so "
                                     "there are no segments")
    segments = []
    for (line_no, t, shape), (next_line, t_next, _) in zip(rows, rows[1:]):
        if t_next < t:
            raise fail(path, next_line, f"times go backwards: {t_next:g} s after {t:g} s")
        segments.append(Segment(shape, t, t_next, path, line_no))
    return finish(segments, path, rows[-1][0] if rows else 1)


def _parse_json(text: str, path: str) -> list[Segment]:
    try:
        doc = json.loads(text, parse_constant=refuse_json_constant)
    except ValueError as e:
        line = getattr(e, "lineno", 1)
        raise fail(path, line, f"not valid JSON: {getattr(e, 'msg', e)}") from None
    except RecursionError:  # `[[[[...`: json recurses once per level
        raise fail(path, 1, "not valid JSON: nested too deeply") from None
    cues = doc.get("mouthCues") if isinstance(doc, dict) else None
    if not isinstance(cues, list):
        raise fail(path, 1, "Rhubarb JSON has no `mouthCues` list")
    # json gives no line numbers for values; find each cue's line by its position in the text.
    lines = _cue_lines(text, len(cues))
    segments = []
    for i, cue in enumerate(cues):
        line = lines[i]
        if not isinstance(cue, dict):
            raise fail(path, line, "a mouth cue must be an object with start, end, value")
        start, end, value = cue.get("start"), cue.get("end"), cue.get("value")
        for name, t in (("start", start), ("end", end)):
            if isinstance(t, bool) or not isinstance(t, (int, float)):
                raise fail(path, line, f"mouth cue {name} {shown(t)} is not a number (s)")
            if not math.isfinite(t):
                raise fail(path, line, f"mouth cue {name} {shown(t)} is not finite")
        if not isinstance(value, str) or not value.strip():
            raise fail(path, line, f"mouth cue value {shown(value)} is not a shape")
        segments.append(Segment(value.strip(), float(start), float(end), path, line))
    return finish(segments, path, text.count("\n") + 1)


def _cue_lines(text: str, n: int) -> list[int]:
    out = []
    pos = text.find("mouthCues")
    for _ in range(n):
        pos = text.find("{", pos + 1)
        out.append(text.count("\n", 0, max(pos, 0)) + 1)
    return out


def read(path: str | os.PathLike[str]) -> list[Segment]:
    return parse(read_text(path), os.fspath(path))


def write(segments: list[Segment], f) -> None:
    """TSV, contiguous segments; the closing row marks the end."""
    for seg in segments:
        f.write(f"{seg.start:.6f}\t{seg.label}\n")
    if segments:
        f.write(f"{segments[-1].end:.6f}\tX\n")


def write_json(segments: list[Segment], f) -> None:
    cues = [{"start": s.start, "end": s.end, "value": s.label} for s in segments]
    json.dump({"metadata": {"soundFile": ""}, "mouthCues": cues}, f, indent=2)


def sniff(text: str) -> str | None:
    """JSON with `mouthCues`, or a first row `NUMBER SHAPE`."""
    head = content_head(text)
    if head.startswith("{"):
        return HEADER if '"mouthCues"' in head else None
    fields = first_row(text)
    if fields and len(fields) == 2 and is_number(fields[0]) and fields[1] in SHAPES:
        return ROW
    return None


def _is_rhubarb_json(text: str) -> bool:
    return "mouthCues" in text


FORMAT = TimingFormat("rhubarb", "Rhubarb", parse, sniff, {".tsv": None, ".json": _is_rhubarb_json})
