"""A pause given back what pocketsphinx stretched a word's edge phone over.

Between words the alignment may insert a pause, but inside a word it cannot return to silence: a
breath or a click in a pause that the silence model fits worse than the next word's first sound
starts that word early, and its first phone then holds the rest of the pause (measured,
docs/performance.md: the MOCHA sentence repeated, the /dh/ of "This" took 300 ms of each pause
between the sentences; the last phone before a pause, the same backwards). Such a phone is far
longer than the front end expects of it (its Festival duration at the recording's speaking rate)
and is, at its pause side, as quiet as the pause. So an edge phone beside a pause, longer than
STRETCH times what is expected and EXCESS more, starts (or ends) where the recording's level first
rises RISE dB above the pause's own level for SUSTAIN, searching from the pause; it keeps at least what is
expected. A stop or affricate is left alone: its closure is silence of its own
(english.closures_from_pauses).
"""

from __future__ import annotations

import numpy as np

from animatronic.align.audio import frame_levels

STRETCH = 3.0
EXCESS = 0.10        # s
RISE = 6.0           # dB
SUSTAIN = 0.04       # s the rise must hold: a click or a pop is shorter
FRAME = 0.010        # s per level frame
CLOSURES = frozenset("p b t d k g ch jh".split())

Phones = list[tuple[str, float, float]]


def give_back(phones: Phones, spans: list[tuple[float, float, float, float, float]], x: np.ndarray,
              rate: int, silence: str) -> tuple[Phones, dict[float, float]]:
    """`phones` (touching end to end) with the edge phones of words beside a pause shortened as
    the module docstring says, and where each edge moved went (for the word spans that share
    them). `spans`: each placed word's (start, end, its expected seconds, its first phone's, its
    last phone's), at the front end's pace; word and phone edges are the same times
    (pocketsphinx's)."""
    placed = sum(w[1] - w[0] for w in spans)
    expected_total = sum(w[2] for w in spans)
    if not spans or placed <= 0 or expected_total <= 0 or len(phones) < 2:
        return phones, {}
    pace = placed / expected_total                  # recording seconds per front-end second
    firsts = {w[0]: w[3] * pace for w in spans}
    lasts = {w[1]: w[4] * pace for w in spans}
    level = frame_levels(x, int(round(FRAME * rate)), floor_db=-120.0)
    out = [list(p) for p in phones]
    moved: dict[float, float] = {}
    for i in range(len(out)):
        label, start, end = out[i]
        if label == silence or label in CLOSURES:
            continue
        if i > 0 and out[i - 1][0] == silence and out[i - 1][2] == start and start in firsts:
            expected = firsts[start]
            if end - start > max(STRETCH * expected, expected + EXCESS):
                t = _rise(level, _median(level, out[i - 1][1], start), start, end - expected, forward=True)
                if t is not None and t != start:
                    moved[start] = out[i - 1][2] = out[i][1] = t
        if i + 1 < len(out) and out[i + 1][0] == silence and out[i + 1][1] == end and end in lasts:
            start = out[i][1]
            expected = lasts[end]
            if end - start > max(STRETCH * expected, expected + EXCESS):
                t = _rise(level, _median(level, end, out[i + 1][2]), start + expected, end, forward=False)
                if t is not None and t != end:
                    moved[end] = out[i][2] = out[i + 1][1] = t
    return [(str(label), float(s), float(e)) for label, s, e in out], moved


def _median(level: np.ndarray, start: float, end: float) -> float:
    part = level[int(start / FRAME):max(int(end / FRAME), int(start / FRAME) + 1)]
    return float(np.median(part)) if len(part) else float("inf")


def _rise(level: np.ndarray, floor: float, lo: float, hi: float, forward: bool) -> float | None:
    """Forwards: the first frame edge in [lo, hi] from which the level stays RISE above `floor`
    for SUSTAIN (a sound, not a click). Backwards: the last frame edge in [lo, hi] up to which it
    has. None when there is none."""
    n = int(round(SUSTAIN / FRAME))
    runs = np.flatnonzero(np.convolve(level > floor + RISE, np.ones(n), mode="valid") == n)
    edges = runs if forward else runs + n             # where such a run starts (or ends)
    inside = edges[(edges >= round(lo / FRAME)) & (edges <= round(hi / FRAME))]
    if not len(inside):
        return None
    return float((inside[0] if forward else inside[-1]) * FRAME)
