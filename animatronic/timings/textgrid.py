"""Praat TextGrid files, long ("xmin = 0") and short (bare values) text forms.

Praat reads both forms the same way: it takes the quoted strings, numbers and `<flags>` in order
and skips the rest (`xmin =`, `item [1]:`, `intervals: size =`), so this reader does too. The
value stream is: "ooTextFile" "TextGrid" xmin xmax <exists> N, then per tier: class name xmin
xmax n, then n x (xmin xmax text) for an "IntervalTier" or n x (time mark) for a "TextTier".

The phone tier is the interval tier named `phones`, `phone` or `segments` (that order, any
case), else the last interval tier. Intervals whose text is empty or blank are gaps: docs/model.md
fills gaps with the parameter set's silence phoneme where it names one, so a gap is the faithful
reading of an unlabelled stretch. Trailing blank intervals are read as one `sil` segment (an
alias of silence in the shipped sets), since a gap at the end would end the plan early. Praat's UTF-16 files (BOM) are read as such.
"""

from __future__ import annotations

import bisect
import os
import re

from animatronic.segments import Segment
from animatronic.timings.base import HEADER, TimingFormat, content_head, fail, finish, number, read_text, shown

PHONE_TIER_NAMES = ("phones", "phone", "segments")

_TOKEN = re.compile(r'"((?:[^"]|"")*)"|(<[A-Za-z]+>)|(\[[^\]\n]*\])|(\S+)', re.S)
_NUMBERISH = re.compile(r"[+-]?(?:\d|\.\d|nan\Z|inf)", re.I)


class _Tokens:
    """The value stream of a TextGrid with the line of every value, for `FILE:LINE` errors."""

    def __init__(self, text: str, path: str):
        self.path = path
        newlines = [m.start() for m in re.finditer("\n", text)]
        self.items: list[tuple[str, str, int]] = []  # (kind, value, line)
        for m in _TOKEN.finditer(text):
            line = bisect.bisect_left(newlines, m.start()) + 1
            string, flag, _bracket, word = m.groups()
            if string is not None:
                self.items.append(("string", string.replace('""', '"'), line))
            elif flag is not None:
                self.items.append(("flag", flag, line))
            elif word is not None:
                if word.startswith('"'):
                    raise fail(path, line, "string is never closed (truncated file?)")
                if _NUMBERISH.match(word):
                    self.items.append(("number", word, line))
        self.index = 0
        self.last_line = bisect.bisect_left(newlines, len(text.rstrip())) + 1

    def _next(self, kind: str, what: str) -> tuple[str, int]:
        if self.index >= len(self.items):
            raise fail(self.path, self.last_line, f"file ends where {what} was expected (truncated?)")
        got_kind, value, line = self.items[self.index]
        self.index += 1
        if got_kind != kind:
            raise fail(self.path, line, f"expected {what} ({kind}), got {shown(value)}")
        return value, line

    def string(self, what: str) -> tuple[str, int]:
        return self._next("string", what)

    def number(self, what: str) -> tuple[float, int]:
        value, line = self._next("number", what)
        return number(value, self.path, line, what), line

    def count(self, what: str) -> tuple[int, int]:
        value, line = self.number(what)
        if value < 0 or value != int(value):
            raise fail(self.path, line, f"{what} {value:g} is not a count")
        return int(value), line


def parse(text: str, path: str) -> list[Segment]:
    tokens = _Tokens(text, path)
    file_type, line = tokens.string('the file type "ooTextFile"')
    if "chronological" in file_type:
        raise fail(path, line, "Praat's chronological TextGrid form is not read; save the "
                               "TextGrid from Praat as a text file (long or short)")
    # Praat before 5 wrote "ooTextFile short" for the short form; both forms read the same.
    if file_type not in ("ooTextFile", "ooTextFile short"):
        raise fail(path, line, f"file type {shown(file_type)} is not a Praat text file (ooTextFile)")
    object_class, line = tokens.string('the object class "TextGrid"')
    if object_class != "TextGrid":
        raise fail(path, line, f"object class {shown(object_class)} is not TextGrid")
    tokens.number("the TextGrid xmin")
    tokens.number("the TextGrid xmax")
    flag, line = tokens._next("flag", "<exists>")
    if flag != "<exists>":
        return finish([], path, line)
    n_tiers, _ = tokens.count("the number of tiers")
    tiers: list[tuple[str, list[Segment]]] = []
    for _ in range(n_tiers):
        tier_class, class_line = tokens.string("a tier class")
        name, _ = tokens.string("a tier name")
        tokens.number("the tier xmin")
        tokens.number("the tier xmax")
        n_items, _ = tokens.count("the number of intervals")
        if tier_class == "IntervalTier":
            intervals = []
            for _ in range(n_items):
                start, line = tokens.number("an interval xmin")
                end, _ = tokens.number("an interval xmax")
                label, _ = tokens.string("an interval text")
                intervals.append(Segment(label.strip(), start, end, path, line))
            tiers.append((name, intervals))
        elif tier_class == "TextTier":
            for _ in range(n_items):
                tokens.number("a point time")
                tokens.string("a point mark")
        else:
            raise fail(path, class_line, f"unknown tier class {shown(tier_class)}")
    if tokens.index < len(tokens.items):
        _, value, line = tokens.items[tokens.index]
        raise fail(path, line, f"{shown(value)} after the last of the {n_tiers} tiers the header "
                               "announces (wrong tier count?)")
    if not tiers:
        raise fail(path, tokens.last_line, "no interval tier (a phone tier is needed)")
    chosen = _phone_tier(tiers)
    # Blank intervals are gaps (the engine fills them with the set's silence), except trailing
    # ones: no segment follows them, so as gaps they would cut the utterance short and the plan
    # would end on the last phone, mouth open. They become one silence segment.
    labelled = [s for s in chosen if s.label]
    if labelled and chosen[-1] is not labelled[-1] and chosen[-1].end > labelled[-1].end:
        labelled.append(Segment(TRAILING_SILENCE, labelled[-1].end, chosen[-1].end, path,
                                chosen[chosen.index(labelled[-1]) + 1].line))
    return finish(labelled, path, tokens.last_line)


# The label a trailing blank interval is read as: an alias of silence in every shipped set.
TRAILING_SILENCE = "sil"


def _phone_tier(tiers: list[tuple[str, list[Segment]]]) -> list[Segment]:
    by_name = {name.strip().lower(): segs for name, segs in reversed(tiers)}
    for wanted in PHONE_TIER_NAMES:
        if wanted in by_name:
            return by_name[wanted]
    return tiers[-1][1]


def read(path: str | os.PathLike[str]) -> list[Segment]:
    return parse(read_text(path), os.fspath(path))


def write(segments: list[Segment], f, short: bool = False) -> None:
    """A one-tier (`phones`) TextGrid; gaps become blank intervals, as Praat requires."""
    intervals: list[tuple[float, float, str]] = []
    t = 0.0
    for seg in segments:
        if seg.start > t:
            intervals.append((t, seg.start, ""))
        intervals.append((seg.start, seg.end, seg.label))
        t = seg.end
    xmax = t
    q = lambda s: '"' + s.replace('"', '""') + '"'  # noqa: E731
    if short:
        f.write('File type = "ooTextFile"\nObject class = "TextGrid"\n\n')
        f.write(f"0\n{xmax!r}\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n{xmax!r}\n")
        f.write(f"{len(intervals)}\n")
        for a, b, label in intervals:
            f.write(f"{a!r}\n{b!r}\n{q(label)}\n")
        return
    f.write('File type = "ooTextFile"\nObject class = "TextGrid"\n\n')
    f.write(f"xmin = 0 \nxmax = {xmax!r} \ntiers? <exists> \nsize = 1 \nitem []: \n")
    f.write(f'    item [1]:\n        class = "IntervalTier" \n        name = "phones" \n')
    f.write(f"        xmin = 0 \n        xmax = {xmax!r} \n        intervals: size = {len(intervals)} \n")
    for i, (a, b, label) in enumerate(intervals, start=1):
        f.write(f"        intervals [{i}]:\n            xmin = {a!r} \n            xmax = {b!r} \n"
                f"            text = {q(label)} \n")


def sniff(text: str) -> str | None:
    head = content_head(text)
    if head.startswith(("File type", '"Praat chronological')) or '"ooTextFile' in head[:200]:
        return HEADER
    return None


FORMAT = TimingFormat("textgrid", "Praat TextGrid", parse, sniff, {".textgrid": None})
