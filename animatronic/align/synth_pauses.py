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

A pause before a voiceless stop runs into the stop's closure, which looks the same, and the
coarse path, pairing silence with silence at 20 ms, can give the recording's pause to the
template's closure (the comma pause of "fiume, poi" measured 0.08 s for 0.29 s: the template
pause was cut to that, and the fine path, its local rate bounded, stretched the phones before it
into the silence, 105 ms late). There the pause's end is what the levels say: where the coarse
path puts it inside a silent stretch of the recording (by more than a coarse frame), it goes to
that stretch's end, the stop's release, less the closure the template has after its own pause
(its silent stretch within the stop). Only there: measured as the whole silent stretch around
every pause, the template's /m/ murmur counted as silence in 10 dB noise (the recording's not)
and the lead-in of "Mia nonna..." was cut by 0.165 s, its /m/ missed.

A pause the voice does not make at all (a speaker stopping for breath mid-sentence) has no
template pause to stretch; the coarse path paired such pauses with stop closures rather than
word boundaries, so they are not invented here: a comma in the text at that point makes the
voice pause there, and then the pause is fitted (docs/align.md).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from animatronic.align.synth_features import WINDOW, frame_time
from animatronic.align.synth_path import Coarse
from animatronic.align.synth_refine import VOICELESS_CLOSURES
from animatronic.align.synth_template import Template
from animatronic.segments import Segment

MIN_CHANGE = 0.15     # s: a pause this close to the recording's is left as it is
MIN_KEPT = 0.04       # s of a template pause never cut


#: dB over the recording's noise floor (per mel band, its 5th percentile), on average over the
#: bands, that a frame must be to be sound rather than silence. The total level would not do:
#: white noise fills the wide high bands, and at 20 dB SNR whole words of the template ("fiume")
#: were within 6 dB of its floor.
QUIET_DB = 6.0


@dataclass(frozen=True)
class Speech:
    """Which frames of a recording hold sound (`loud`; the others silence), every `hop` s."""

    loud: np.ndarray
    hop: float

    @classmethod
    def of(cls, power: np.ndarray, hop: float, floor: np.ndarray) -> "Speech":
        """From a mel power spectrogram and the noise floor's power per band."""
        return cls((10 * np.log10(power / floor)).mean(axis=1) > QUIET_DB, hop)

    def silent_run(self, time: float) -> tuple[float, float] | None:
        """The silent stretch (s) that holds `time` (its end inf if it runs to the recording's
        end), or None if `time` is sound."""
        n = len(self.loud)
        k = int(np.clip(round((time - WINDOW / 2) / self.hop), 0, n - 1))
        if self.loud[k]:
            return None
        loud = np.nonzero(self.loud)[0]
        before, after = loud[loud < k], loud[loud > k]
        first = before[-1] + 1 if len(before) else 0
        last = after[0] - 1 if len(after) else n - 1
        # frame edges, the recording's ends where the run reaches them
        start = 0.0 if first == 0 else frame_time(first, self.hop) - self.hop / 2
        end = np.inf if last == n - 1 else frame_time(last, self.hop) + self.hop / 2
        return float(start), float(end)


def fit_pauses(template: Template, coarse: Coarse, duration: float, silence: str,
               speech: tuple[Speech, Speech] | None = None
               ) -> tuple[Template, Callable[[float], float]]:
    """`template` with its pauses edited to the recording's `duration` s (see the module
    docstring), and the function from a time of the template as it was to the edited one.
    `speech`: the template's sound frames (its noise made the recording's) and the recording's."""
    segs = template.segments
    edits: list[tuple[float, float]] = []     # (template time, seconds added there, or removed)
    for k, s in enumerate(segs):
        if s.label != silence:
            continue
        start = 0.0 if k == 0 else coarse.target_of(s.start)
        end = duration if k == len(segs) - 1 else coarse.target_of(s.end)
        if speech is not None and k + 1 < len(segs) and segs[k + 1].label in VOICELESS_CLOSURES:
            end = max(_end_in_silence(end, s, segs[k + 1], speech, coarse, duration), start)
        change = max(end - start, 0.0) - (s.end - s.start)
        if abs(change) >= MIN_CHANGE:
            edits.append((0.5 * (s.start + s.end), max(change, MIN_KEPT - (s.end - s.start))))

    def moved(time: float) -> float:
        # A segment end is never inside a removed stretch (a cut leaves MIN_KEPT of the pause
        # around its middle), so every edit before it shifts it by its whole change.
        return time + sum(change for t, change in edits if t < time - 1e-9)

    return (_apply(template, edits, moved) if edits else template), moved


def _end_in_silence(end: float, pause: Segment, stop: Segment, speech: tuple[Speech, Speech],
                    coarse: Coarse, duration: float) -> float:
    """The recording's pause `end` as the coarse path placed it before a voiceless `stop` (the
    template's), moved, if it lies inside a silent stretch of the recording by more than a
    coarse frame (the path's own resolution), to that stretch's end (the stop's release) less
    the template's closure (its silence from its pause's end, within the stop)."""
    ours, theirs = speech[0].silent_run(0.5 * (pause.start + pause.end)), speech[1].silent_run(end)
    if ours is None or theirs is None:
        return end
    release = min(theirs[1], duration)
    if release - end <= coarse.factor * coarse.target_hop:
        return end
    return release - (min(ours[1], stop.end) - pause.end)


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
