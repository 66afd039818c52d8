"""A stop's closure is one silence: a release heard inside it belongs to the phone before.

pocketsphinx's stop models start with the closure's silence, and a stop placed after a consonant
that is itself said with a closure takes that consonant's silence as its own. The case that showed
it (docs/align.md, "A consonant said as a stop"): /ð/ of "smooth planks", said as a dental stop,
as American English /ð/ often is (Zhao 2010, JASA 128: 2009-2020): silence with the tongue tip at
the teeth and the lips 5 mm apart (the Haskins recording's articulography), the tip's release, then
the lips' own silence. The /p/ was placed from the first silence, 40 ms before the lips met.

So a stop after /dh th/ is searched, from its start, for a release between two silences: a
level peak RISE dB over the quietest point before it, at most FIRST_MAX after the stop's start (a
short closure: a click in the middle of a longer one, a diphone join's or a lip smack, is not
this), with the level RISE dB under the peak for SECOND_MIN after it (the stop's own closure).
Then the stop starts where the release has died away, and the fricative is the closure and its
release: it starts where the stop did, and the phone before it keeps what the aligner had given
the fricative before the closure. Levels are of the 300-4000 Hz band (a voiced closure's murmur
lies below it) in WINDOW windows every HOP. Pure numpy: the English path does not import scipy
(docs/performance.md, "Speed").
"""

from __future__ import annotations

import numpy as np

STOPS = frozenset("p b t d k g".split())
#: The fricatives said as stops (Zhao 2010): /ð/ most often, /θ/ too. Not an affricate or a stop
#: before the stop: their release is their own, and a velar's bursts come several to a release.
STOPPED = frozenset("dh th".split())
WINDOW = 0.008          # s
HOP = 0.0025            # s
BAND = (300.0, 4000.0)  # Hz
RISE = 6.0              # dB between a release and the silences either side
FIRST_MAX = 0.035       # s from the stop's start to the inner release: a short closure
BURST = 0.030           # s: the peak is the top of this much (a release burst, not a vowel)
SECOND_MIN = 0.025      # s of silence after it: the stop's own closure
LEFT = 0.005            # s at least of the stop after its new start
REACH = 0.150           # s of the stop's start that is searched

Phones = list[tuple[str, float, float]]


def band_levels(x: np.ndarray, rate: int, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
    """Times (window centres, s) and 300-4000 Hz levels (dB) of `x` between t0 and t1."""
    length = max(8, int(round(WINDOW * rate)))
    step = max(1, int(round(HOP * rate)))
    first = max(0, int(t0 * rate) - length // 2)
    last = min(len(x), int(t1 * rate) + length // 2)
    seg = np.asarray(x[first:last], dtype=np.float64)
    if len(seg) < length:
        return np.zeros(0), np.zeros(0)
    frames = np.lib.stride_tricks.sliding_window_view(seg, length)[::step] * np.hanning(length)
    spectrum = np.abs(np.fft.rfft(frames, axis=1)) ** 2
    freqs = np.fft.rfftfreq(length, 1.0 / rate)
    power = spectrum[:, (freqs >= BAND[0]) & (freqs <= BAND[1])].sum(axis=1)
    times = (first + np.arange(len(frames)) * step + length / 2) / rate
    return times, 10 * np.log10(np.maximum(power, 1e-20))


def inner_release(times: np.ndarray, level: np.ndarray, start: float, end: float) -> float | None:
    """Where the stop's own closure begins when the stretch from `start` holds a release between
    two silences (module docstring); None when it does not."""
    inside = np.flatnonzero((times >= start) & (times <= end - SECOND_MIN))
    if len(inside) < 3:
        return None
    half = int(round(BURST / 2 / HOP))
    after = int(round(SECOND_MIN / HOP))
    for k in inside[1:]:
        if times[k] - start > FIRST_MAX:
            return None
        peak = level[k]
        if peak < level[max(k - half, 0):k + half + 1].max():
            continue                                   # not the burst's top
        if level[inside[0]:k].min() > peak - RISE:
            continue                                   # no silence before it
        quiet = level[k + half:k + half + after]
        if len(quiet) < after or quiet.max() > peak - RISE:
            continue                                   # no closure after it
        below = np.flatnonzero(level[k:] <= peak - RISE)
        return float(times[k + below[0]])
    return None


def split_closures(phones: Phones, x: np.ndarray, rate: int) -> tuple[Phones, dict[float, float]]:
    """`phones` with each stop after /dh th/ starting at its own closure, and where each moved
    edge went (for the word spans that share it)."""
    out = list(phones)
    moved_to: dict[float, float] = {}
    for i in range(1, len(out)):
        label, start, end = out[i]
        prev_label, prev_start, prev_end = out[i - 1]
        if label not in STOPS or prev_label not in STOPPED or prev_end != start:
            continue
        times, level = band_levels(x, rate, start, min(end, start + REACH))
        moved = inner_release(times, level, start, min(end, start + REACH))
        if moved is not None and start < moved < end - LEFT:
            out[i - 1] = (prev_label, start, moved)
            out[i] = (label, moved, end)
            moved_to[start] = moved
            if i >= 2 and out[i - 2][2] == prev_start:
                # said as a stop, the fricative is its closure and release: what was given to
                # it before the closure is the end of the phone before
                out[i - 2] = (out[i - 2][0], out[i - 2][1], start)
                moved_to[prev_start] = start
    return out, moved_to
