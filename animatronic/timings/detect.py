"""Which timing format a file is in, from its content first and its extension second.

Detection loops over the formats' own declarations (registry.py; each module's `FORMAT` says its
extensions and how its content shows). Content decides whenever it is unambiguous, so a `.lab`
may be Festival xlabel (it has a `#` line), HTK (integer 100 ns times) or MOCHA-style seconds
(both read by the `htk` reader, which picks the unit; see htk.py). The extension is consulted when
the content matches nothing, or only the shape of a row (see `guess`), so that a malformed file
still reaches the reader of its format and gets that reader's precise `FILE:LINE` error instead of
a vague "unknown format" or a misreading by another format's reader.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from animatronic.timings.base import HEADER, ROW, TimingFormat, data_lines, fail
from animatronic.timings.registry import REGISTERED


def sniff(text: str, formats: Sequence[TimingFormat] = REGISTERED) -> tuple[str, str] | None:
    """(format, HEADER or ROW) the content shows, or None when it matches none. A header found by
    any format wins over a row shape found by another."""
    rows = None
    for fmt in formats:
        if fmt.sniff is None:
            continue
        strength = fmt.sniff(text)
        if strength == HEADER:
            return fmt.name, HEADER
        if strength == ROW and rows is None:
            rows = fmt.name
    return (rows, ROW) if rows else None


def by_extension(text: str, path: str, formats: Sequence[TimingFormat] = REGISTERED) -> str | None:
    """The format `path`'s extension names (with its declared test of the text, if any)."""
    ext = os.path.splitext(path)[1].lower()
    for fmt in formats:
        if ext in fmt.extensions:
            test = fmt.extensions[ext]
            if test is None or test(text):
                return fmt.name
    return None


def guess(text: str, path: str, formats: Sequence[TimingFormat] = REGISTERED) -> str:
    """The format to read `path` with; TimingError when neither content nor extension tells.

    A header (TextGrid, JSON, CSV, xlabel's `#` line) decides by itself. The shape of a row
    alone (htk, pho, rhubarb TSV) is weaker: a broken xlabel row `abc 100 a` looks like pho and
    a headerless `0.1 100 a` like HTK. So when the extension names a different format, the
    extension wins and the file meets its own reader, whose error then names the real fault.
    """
    found = sniff(text, formats)
    extension = by_extension(text, path, formats)
    if found and not (found[1] == ROW and extension not in (None, found[0])):
        return found[0]
    if extension:
        return extension
    lines = data_lines(text)
    titles = [f.title for f in formats if f.listed]
    raise fail(path, lines[0][0] if lines else 1,
               f"unknown timing format (not {', '.join(titles[:-1])} or {titles[-1]}); "
               "name it with --format")
