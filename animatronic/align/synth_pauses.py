"""Pauses of alignment by synthesis: the template's pauses made as long as the recording's.

The fine path's slope constraint (synth_path) keeps the local rate within 2/3-3/2 of the global
one, which speech keeps to but pauses do not: a recording opens with a second of silence, or
a speaker pauses longer at a comma than Festival does. Measured without this step, a 1 s
lead-in before the speech made the path fail (refused as a mismatch); with it, 86.9 % of
boundaries came within 20 ms (docs/performance.md, "Alignment, Italian"). So before the fine pass each template pause (the
voice's silence phone: the lead-in, the tail, and those at punctuation) is made as long as the
stretch of recording the coarse path (no slope constraint) pairs with it, by adding silence to
its middle or cutting silence out of it (MIN_KEPT always remains). Differences under
MIN_CHANGE are left to the fine path, which measured better without them edited.

A pause the voice does not make at all (a speaker stopping for breath mid-sentence) has no
template pause to stretch; the coarse path paired such pauses with stop closures rather than
word boundaries, so they are not invented here: a comma in the text at that point makes the
voice pause there, and then the pause is fitted (docs/align.md).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from animatronic.align.synth_path import Coarse
from animatronic.align.synth_template import Template
from animatronic.segments import Segment

MIN_CHANGE = 0.15     # s: a pause this close to the recording's is left as it is
MIN_KEPT = 0.04       # s of a template pause never cut


def fit_pauses(template: Template, coarse: Coarse, duration: float, silence: str
               ) -> tuple[Template, Callable[[float], float]]:
    """`template` with its pauses edited to the recording's `duration` s (see the module
    docstring), and the function from a time of the template as it was to the edited one."""
    segs = template.segments
    edits: list[tuple[float, float]] = []     # (template time, seconds added there, or removed)
    for k, s in enumerate(segs):
        if s.label != silence:
            continue
        start = 0.0 if k == 0 else coarse.target_of(s.start)
        end = duration if k == len(segs) - 1 else coarse.target_of(s.end)
        change = max(end - start, 0.0) - (s.end - s.start)
        if abs(change) >= MIN_CHANGE:
            edits.append((0.5 * (s.start + s.end), max(change, MIN_KEPT - (s.end - s.start))))

    def moved(time: float) -> float:
        # A segment end is never inside a removed stretch (a cut leaves MIN_KEPT of the pause
        # around its middle), so every edit before it shifts it by its whole change.
        return time + sum(change for t, change in edits if t < time - 1e-9)

    return (_apply(template, edits, moved) if edits else template), moved


def _apply(template: Template, edits: list[tuple[float, float]],
           moved: Callable[[float], float]) -> Template:
    rate, x = template.rate, template.samples
    pieces, cursor = [], 0
    for t, change in edits:
        k = int(round(t * rate))
        if change > 0:
            pieces += [x[cursor:k], np.zeros(int(round(change * rate)), dtype=x.dtype)]
            cursor = k
        else:
            half = int(round(-change * rate / 2))
            pieces.append(x[cursor:max(k - half, cursor)])
            cursor = max(k + half, cursor)
    pieces.append(x[cursor:])
    segments, start = [], 0.0
    for s in template.segments:
        end = max(moved(s.end), start)
        segments.append(Segment(s.label, start, end))
        start = end
    return replace(template, samples=np.concatenate(pieces), segments=segments)
