"""Timing files in: every label format people already have, read into one segment list.

    from animatronic.timings import read_timings, FORMATS
    segments = read_timings(path, fmt="auto")

One small module per format (xlabel, htk (+ TIMIT .phn), pho, textgrid, polly, csvfmt, rhubarb), each with
`parse(text, path)`, `read(path)` and its `FORMAT` declaration (name, extensions, how its content
shows: base.TimingFormat); registry.py lists them, detect.py loops over them to pick one; base.py
holds the rules every reader enforces. A new format is a module with its FORMAT and one line in
registry.py. Whatever the format, the result is sorted, each `start < end`, with no overlaps;
anything malformed is a `TimingError("FILE:LINE: what is wrong")`. Labels come back as written:
map foreign label sets with `animatronic.timings.phonesets.map_labels`.
"""

from __future__ import annotations

import os

from animatronic.errors import ConfigError
from animatronic.segments import Segment
from animatronic.timings.base import read_text
from animatronic.timings.detect import guess
from animatronic.timings.registry import BY_NAME, FORMATS

# FORMATS are the --format choices; "phn" (TIMIT samples) is also readable by name, though not a
# --format choice of the command line.


def read_timings(path: str | os.PathLike[str], fmt: str = "auto") -> list[Segment]:
    """Read a timing file into segments (labels as written, `source`/`line` set)."""
    if fmt != "auto" and fmt not in BY_NAME:
        raise ConfigError(f"--format: {fmt!r} is not one of {', '.join(FORMATS)}")
    name = os.fspath(path)
    text = read_text(name)
    chosen = guess(text, name) if fmt == "auto" else fmt
    return BY_NAME[chosen].parse(text, name)


def detect_format(path: str | os.PathLike[str]) -> str:
    """The format `read_timings(path)` would use."""
    name = os.fspath(path)
    return guess(read_text(name), name)


__all__ = ["FORMATS", "read_timings", "detect_format", "Segment"]
