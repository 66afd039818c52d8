"""The alignment written as a timing file, its format chosen by the output's extension.

`.TextGrid` (Praat, long text form) with two interval tiers, `phones` and `words`; `.lab` (or
`.segs`) Festival xlabel; `.csv` `start,end,label` with a header; stdout (`-`, the default) CSV,
as is a device or pipe named with no extension (`/dev/stdout`, `/dev/null`, a FIFO).
Every one of them is read back by the timing readers (`plan`, `stream`, ...), the labels being
the parameter set's phones.
"""

from __future__ import annotations

import os

from animatronic.align.core import Alignment
from animatronic.errors import ConfigError
from animatronic.fileio import STDOUT, atomic_write, writes_in_place
from animatronic.timings import csvfmt, xlabel

EXTENSIONS = {".textgrid": "textgrid", ".lab": "xlabel", ".segs": "xlabel", ".csv": "csv"}


def output_format(path: str | os.PathLike[str]) -> str:
    name = os.fspath(path)
    ext = os.path.splitext(name)[1].lower()
    if name == STDOUT or (not ext and writes_in_place(name)):
        # stdout, and a device or pipe with no extension (/dev/stdout, /dev/null, a FIFO) as stdout is
        return "csv"
    if ext not in EXTENSIONS:
        raise ConfigError(f"-o {name}: the extension picks the format: .TextGrid, .lab or .csv "
                          f"(not {ext or 'none'!r})")
    return EXTENSIONS[ext]


def write(result: Alignment, path: str | os.PathLike[str], silence: str) -> None:
    fmt = output_format(path)
    with atomic_write(path, "w") as f:
        if fmt == "csv":
            csvfmt.write(result.phones, f)
        elif fmt == "xlabel":
            xlabel.write(result.phones, f, gap_label=silence)
        else:
            write_textgrid(result, f)


def write_textgrid(result: Alignment, f) -> None:
    """A two-tier TextGrid: phones, then words (blank intervals between words, as Praat wants)."""
    xmax = max([s.end for s in result.phones] + [e for _, e, _ in result.words] + [0.0])
    phones = [(s.start, s.end, s.label) for s in result.phones]
    words = _filled(_no_overlap(result.words), xmax)
    tiers = [("phones", _filled(phones, xmax)), ("words", words or [(0.0, xmax, "")])]
    q = lambda s: '"' + s.replace('"', '""') + '"'  # noqa: E731
    f.write('File type = "ooTextFile"\nObject class = "TextGrid"\n\n')
    f.write(f"xmin = 0 \nxmax = {xmax!r} \ntiers? <exists> \nsize = {len(tiers)} \nitem []: \n")
    for n, (name, intervals) in enumerate(tiers, start=1):
        f.write(f'    item [{n}]:\n        class = "IntervalTier" \n        name = "{name}" \n')
        f.write(f"        xmin = 0 \n        xmax = {xmax!r} \n        intervals: size = {len(intervals)} \n")
        for i, (a, b, label) in enumerate(intervals, start=1):
            f.write(f"        intervals [{i}]:\n            xmin = {a!r} \n            xmax = {b!r} \n"
                    f"            text = {q(label)} \n")


def _no_overlap(words: list[tuple[float, float, str]]) -> list[tuple[float, float, str]]:
    """Each word from where the one before it ended at the earliest; a word left empty is dropped."""
    out: list[tuple[float, float, str]] = []
    t = 0.0
    for s, e, w in words:
        s = max(s, t)
        if e <= s:
            continue
        out.append((s, e, w))
        t = e
    return out


def _filled(intervals: list[tuple[float, float, str]], xmax: float) -> list[tuple[float, float, str]]:
    out, t = [], 0.0
    for a, b, label in intervals:
        if a > t:
            out.append((t, a, ""))
        out.append((a, b, label))
        t = b
    if xmax > t:
        out.append((t, xmax, ""))
    return out
