"""What every timing reader shares: decoding a file, strict numbers, and the segment-list rules.

The rules (docs/model.md, "From timings ...") are enforced once, here, for every format: times are
finite and not negative, a segment ends after it starts, segments are sorted and do not overlap.
Every violation is a `TimingError("FILE:LINE: what is wrong")`, the line being the one that
holds the offending segment.
"""

from __future__ import annotations

import codecs
import math
import os
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace

from animatronic.errors import TimingError
from animatronic.inputs import read_bytes   # `-` and pipes too, read once
from animatronic.segments import Segment

# Two times closer than this (s) are the same instant: it absorbs the rounding of formats that
# store times in other units (100 ns, ms) without ever hiding a real overlap.
TIME_EPSILON = 1e-9

# No speech lasts a day: a later time is a wrong unit or a corrupt number (1e308 overflowed the
# engine's frame count; 1e307 s of silence kept it splitting pauses for ever).
MAX_TIME_S = 86400.0

# A timing file for an hour of speech is a few MB; the bound keeps a wrong file (a recording, a
# device such as /dev/zero) from being read whole into memory.
MAX_FILE_BYTES = 64 * 1024 * 1024

# Tokens quoted back in messages are clipped: a 100 MB "label" must not become the error line.
_SHOWN_CHARS = 40

# A plain decimal number. Python's float() also takes "nan", "inf", "1_000" and " 1 ": none of
# those is a time any label tool writes, so they are refused before float() sees them.
# `\d+(?:\.\d*)?`, not `\d+\.?\d*`: the latter splits a run of digits between `\d+` and `\d*` in
# n ways at every retry, so a long digit run followed by a letter took quadratic time (100 000
# digits: minutes).
_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?\Z")


#: How sure a format's `sniff` is: a header decides alone; the shape of a row yields to the extension.
HEADER = "header"
ROW = "row"


@dataclass(frozen=True)
class TimingFormat:
    """What a format module declares about itself (its `FORMAT`); detect.py loops over them.

    `name`: the `--format` name; `title`: how the unknown-format message names it; `extensions`:
    suffix -> None, or a test of the text that must also hold (`.lab` is xlabel only with a `#`
    line); `sniff(text)`: HEADER when the content shows the format by a header, ROW when only a
    row's shape does, None when it does not; `parse(text, path)`: the reader; `listed`: a
    `--format` choice (TIMIT .phn is read by extension only)."""

    name: str
    title: str
    parse: Callable[[str, str], list[Segment]]
    sniff: Callable[[str], str | None] | None = None
    extensions: Mapping[str, Callable[[str], bool] | None] = field(default_factory=dict)
    listed: bool = True


def content_head(text: str) -> str:
    """The text without a BOM and leading blank space: where headers are looked for."""
    return text.lstrip("\ufeff \t\r\n")


def first_row(text: str) -> list[str] | None:
    """The fields of the first data row (blank lines, `;` comments and MBROLA's lone `#` flush
    skipped), or None: what the row-shape sniffs look at, without splitting the whole file."""
    for raw in text.splitlines():
        if ";" in raw:
            raw = raw[: raw.index(";")]
        content = raw.strip()
        if content and content != "#":
            return content.split()
    return None


def fail(path: str, line: int | None, message: str) -> TimingError:
    """The error for `message` about `path` at `line` (1-based), formatted `FILE:LINE: ...`."""
    where = f"{path}:{line}" if line else path
    return TimingError(f"{where}: {message}")


def shown(value: object) -> str:
    """`repr(value)`, clipped to a readable length, for quoting file content in a message."""
    text = repr(value)
    if len(text) <= _SHOWN_CHARS:
        return text
    return f"{text[:_SHOWN_CHARS]}... ({len(text)} characters)"


def refuse_json_constant(name: str) -> float:
    """`json.loads(..., parse_constant=)`: NaN and Infinity are not numbers JSON allows."""
    raise ValueError(f"{name} is not a number JSON allows")


def is_number(token: str) -> bool:
    return bool(_NUMBER.match(token))


def number(token: str, path: str, line: int, what: str = "time") -> float:
    """`token` as a finite float, or a TimingError naming `what` it should have been."""
    if not _NUMBER.match(token):
        if token.strip().lstrip("+-").lower() in ("nan", "inf", "infinity"):
            raise fail(path, line, f"{what} {shown(token)} is not a finite number")
        raise fail(path, line, f"{what} {shown(token)} is not a number")
    value = float(token)
    if not math.isfinite(value):
        raise fail(path, line, f"{what} {shown(token)} is not a finite number")
    return value


def read_text(path: str | os.PathLike[str]) -> str:
    """The file's text: UTF-8 (BOM optional), or UTF-16 with a BOM (what Praat writes).

    A file that is not text (NUL bytes) or not valid UTF-8 is refused with the line of the first
    bad byte, since a label in the wrong encoding would otherwise surface later as an unknown
    phoneme with a garbled name.
    """
    name = os.fspath(path)
    data = read_bytes(name, MAX_FILE_BYTES)
    if len(data) > MAX_FILE_BYTES:
        raise TimingError(f"{name}: more than {MAX_FILE_BYTES // 2**20} MB: not a timing file")
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError as e:
            line = data[: e.start].decode("utf-16", errors="replace").count("\n") + 1
            raise fail(name, line, "not valid UTF-16 text") from None
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise fail(name, line, "binary data (NUL byte), not a timing file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise fail(name, line, f"not valid UTF-8 text (byte 0x{data[e.start]:02x}); "
                               "save the file as UTF-8") from None


def finish(segments: Iterable[Segment], path: str, last_line: int | None = None,
           droppable: Callable[[Segment], bool] | None = None) -> list[Segment]:
    """Check the segment-list rules and return the list.

    A zero-length segment (end == start) carries no interval to place a target in: it is an error
    (docs/cli.md, "Timing files": each `start < end`), named by its line, unless `droppable(seg)`
    says the format marks nothing by it: an HTK aligner's skipped optional pause (`sp`, a tee
    model), espeak-ng's own zero-length pause events. (An ESPS file's opening `0` row is skipped by
    the xlabel reader before it gets here.) Negative durations, times going backwards and overlaps
    are errors.
    """
    result: list[Segment] = []
    previous: Segment | None = None
    for seg in segments:
        if seg.end > MAX_TIME_S or seg.start > MAX_TIME_S:
            raise fail(path, seg.line, f"time {max(seg.start, seg.end):g} s for {shown(seg.label)} "
                                       f"is beyond {MAX_TIME_S / 3600:g} hours: not a speech "
                                       "timing (wrong unit?)")
        if seg.start < 0:
            raise fail(path, seg.line, f"negative time {seg.start:g} s for {shown(seg.label)}")
        if seg.end < seg.start - TIME_EPSILON:
            raise fail(path, seg.line, f"segment {shown(seg.label)} ends ({seg.end:g} s) before it "
                                       f"starts ({seg.start:g} s): negative duration")
        if previous is not None:
            if seg.start < previous.start - TIME_EPSILON:
                raise fail(path, seg.line, f"times go backwards: {shown(seg.label)} starts at "
                                           f"{seg.start:g} s, before {shown(previous.label)} "
                                           f"(line {previous.line}) at {previous.start:g} s")
            if seg.start < previous.end - TIME_EPSILON:
                raise fail(path, seg.line, f"segment {shown(seg.label)} ({seg.start:g}-{seg.end:g} s) "
                                           f"overlaps {shown(previous.label)} (line {previous.line}, "
                                           f"{previous.start:g}-{previous.end:g} s)")
            if seg.start < previous.end:  # within rounding: make it exactly contiguous
                seg = replace(seg, start=previous.end)
        if seg.end - seg.start <= TIME_EPSILON:
            if droppable is not None and droppable(seg):
                continue
            raise fail(path, seg.line, f"segment {shown(seg.label)} has no duration (it starts and "
                                       f"ends at {seg.start:g} s): each segment must end after it starts")
        result.append(seg)
        previous = seg
    if not result:
        raise fail(path, last_line or 1, "no segments")
    return result


def data_lines(text: str, comment: str | None = None) -> list[tuple[int, str]]:
    """(line number, stripped content) of every non-blank line, with `comment` tails removed."""
    out = []
    for number_, raw in enumerate(text.splitlines(), start=1):
        if comment is not None and comment in raw:
            raw = raw[: raw.index(comment)]
        stripped = raw.strip()
        if stripped:
            out.append((number_, stripped))
    return out
