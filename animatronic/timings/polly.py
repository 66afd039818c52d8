"""Amazon Polly speech marks: JSON lines, `{"time": MS, "type": "viseme", "value": "p"}`.

Only `viseme` marks become segments; `sentence`, `word` and `ssml` marks are read (so a
malformed one is still reported) and otherwise ignored. A viseme lasts until the next viseme
mark. Polly gives no end time for the last viseme; it ends at the latest mark of any type if one
lies after it, else after `LAST_VISEME_S` (0.1 s, about one phone at conversational rate; Polly
streams normally end on `sil`, for which the exact length does not matter). Viseme values are
Polly's (`p t S T f k i r s u @ a e E o O sil`); map them with the `polly-it`/`polly-en`
phone sets (config/phonesets/).
"""

from __future__ import annotations

import json
import math
import os

from animatronic.segments import Segment
from animatronic.timings.base import (HEADER, TimingFormat, content_head, data_lines, fail, finish, read_text,
                                      refuse_json_constant, shown)

LAST_VISEME_S = 0.1
MARK_TYPES = ("sentence", "word", "viseme", "ssml")


def parse(text: str, path: str) -> list[Segment]:
    visemes: list[tuple[int, float, str]] = []
    latest = 0.0
    last_line = 1
    previous_time = 0.0
    for line_no, content in data_lines(text):
        try:
            mark = json.loads(content, parse_constant=refuse_json_constant)
        except json.JSONDecodeError as e:
            raise fail(path, line_no, f"not a JSON speech mark: {e.msg} at column {e.colno}") from None
        except ValueError as e:
            raise fail(path, line_no, f"not a JSON speech mark: {e}") from None
        except RecursionError:  # `[[[[...`: json recurses once per level
            raise fail(path, line_no, "not a JSON speech mark: nested too deeply") from None
        if not isinstance(mark, dict):
            raise fail(path, line_no, "a speech mark must be a JSON object")
        kind = mark.get("type")
        if kind not in MARK_TYPES:
            raise fail(path, line_no, f"speech mark type {shown(kind)} is not one of {', '.join(MARK_TYPES)}")
        time_ms = mark.get("time")
        if isinstance(time_ms, bool) or not isinstance(time_ms, (int, float)):
            raise fail(path, line_no, f"speech mark time {shown(time_ms)} is not a number (ms)")
        if not math.isfinite(time_ms):
            raise fail(path, line_no, f"speech mark time {shown(time_ms)} is not finite")
        if time_ms < 0:
            raise fail(path, line_no, f"negative speech mark time {shown(time_ms)} ms")
        t = time_ms / 1000.0
        if kind == "viseme":
            value = mark.get("value")
            if not isinstance(value, str) or not value.strip():
                raise fail(path, line_no, f"viseme value {shown(value)} is not a label")
            if t < previous_time:
                raise fail(path, line_no, f"times go backwards: viseme at {time_ms} ms after "
                                          f"one at {previous_time * 1000:g} ms")
            visemes.append((line_no, t, value.strip()))
            previous_time = t
        latest = max(latest, t)
        last_line = line_no
    segments = []
    for i, (line_no, t, value) in enumerate(visemes):
        if i + 1 < len(visemes):
            end = visemes[i + 1][1]
        else:
            end = latest if latest > t else t + LAST_VISEME_S
        segments.append(Segment(value, t, end, path, line_no))
    return finish(segments, path, last_line)


def read(path: str | os.PathLike[str]) -> list[Segment]:
    return parse(read_text(path), os.fspath(path))


def write(segments: list[Segment], f) -> None:
    """Contiguous segments; a final `sil` mark at the end time closes the last one."""
    for seg in segments:
        f.write(json.dumps({"time": round(seg.start * 1000, 6), "type": "viseme", "value": seg.label}) + "\n")
    if segments:
        f.write(json.dumps({"time": round(segments[-1].end * 1000, 6), "type": "viseme", "value": "sil"}) + "\n")


def sniff(text: str) -> str | None:
    """JSON lines whose first object has Polly's `time` and `type` keys (any other JSON is not
    speech marks: it is left to the format that knows it, or refused as unknown)."""
    head = content_head(text)
    first = head.split("\n", 1)[0]
    if head.startswith("{") and '"time"' in first and '"type"' in first:
        return HEADER
    return None


FORMAT = TimingFormat("polly", "Polly speech marks", parse, sniff, {".marks": None, ".jsonl": None})
