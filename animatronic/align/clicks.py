"""Clicks taken out of a recording before it is aligned by synthesis: short spikes that are no phone.

A click (a lip smack, mouth noise, a digital glitch at an edit, a diphone voice's join) is a few
milliseconds of level far above everything around it. The aligner's 25 ms analysis windows smear
it over 30 ms, louder than the vowels, and the path and the phone models then take it for a
vowel (docs/align.md, "The steps" 2). A stop's burst is not one: it is followed by the sound it
releases, and it is weaker than the vowels (the bursts before the tapped /r/ of Italian "pr",
"tr", the nearest to a click of all the test voice's sounds, peaked 0-4 dB below its loud level).

So the recording's level above ENVELOPE_LOW_HZ is taken every millisecond in a 10 ms window; a
stretch of no more than LONGEST that stands RISE dB above the typical level (the median) of both
its sides, PEAK_RISE dB above the loudest of either side, and whose peak is louder than the
recording's loud frames (95th percentile) is a click. There the part above ENVELOPE_LOW_HZ is
scaled down to the louder side's typical level (the voice bar below it is left alone). A voice's
pulses are not clicks however low the voice, nor is a short vowel: each has its like, or its
own rise, within the sides (in espeak-ng's Italian pitch-shifted down, stretches of short vowels
stood 10 dB over the sides' medians, none 6 dB over their loudest). Brought to its louder
neighbour's level, a click at a closure's start becomes the end of the sound before the
closure, one inside a closure or a pause the silence around it. Only the recording: the
template declicked too, a 3 ms window, or no loud-level test each lost a bilabial or a share of
boundaries somewhere (docs/performance.md, "Alignment, Italian"); tests/test_align_clicks.py.
"""

from __future__ import annotations

import numpy as np

from animatronic.align.synth_features import ENVELOPE_STEP, highpass, level_of

WINDOW = 0.010       # s: the level's window (a voice period at 100 Hz)
GAP = 0.008          # s between a point and the stretches either side (past the window's half)
SIDE = 0.030         # s: each side's stretch, whose median is its typical level
RISE = 10.0          # dB over both sides' typical levels
LONGEST = 0.020      # s: a spike longer than this (its window included) is a sound
LOUD_PERCENTILE = 95  # the recording's loud level, as synth_refine.Envelope counts it
PEAK_RISE = 6.0      # dB over the loudest of either side: a voice's pulses have their like there


def click_gains(level: np.ndarray, step: float = ENVELOPE_STEP) -> np.ndarray:
    """The gain (dB, <= 0) for each value of `level` (dB, every `step` s): the louder side's
    typical level less the level where the level is a click (module docstring), 0 elsewhere."""
    gap, side = int(round(GAP / step)), max(1, int(round(SIDE / step)))
    n = len(level)
    pad = gap + side
    padded = np.concatenate([np.full(pad, level[0]), level, np.full(pad, level[-1])])
    # medians[i]: the median of padded[i:i + side]
    medians = np.median(np.lib.stride_tricks.sliding_window_view(padded, side), axis=1)
    at = np.arange(n) + pad
    louder_side = np.maximum(medians[at - gap - side], medians[at + gap + 1])
    peaks = np.lib.stride_tricks.sliding_window_view(padded, side).max(axis=1)
    hot = ((level > louder_side + RISE)
           & (level > np.maximum(peaks[at - gap - side], peaks[at + gap + 1]) + PEAK_RISE))
    loud = np.percentile(level, LOUD_PERCENTILE)
    gains = np.zeros(n)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], hot.astype(np.int8), [0]])))
    for start, end in zip(edges[::2], edges[1::2]):
        peak = start + int(np.argmax(level[start:end]))
        if level[peak] <= loud:
            continue
        # the spike's whole extent: where it stays RISE over the typical level at its peak (a
        # longer sound 10 dB over its sides looks hot only in its middle, where both sides'
        # stretches reach past its ends)
        reference = louder_side[peak]
        while start > 0 and level[start - 1] > reference + RISE:
            start -= 1
        while end < n and level[end] > reference + RISE:
            end += 1
        if (end - start) * step <= LONGEST:
            gains[start:end] = np.minimum(gains[start:end], reference - level[start:end])
    return gains


def declick(samples: np.ndarray, rate: int) -> np.ndarray:
    """`samples` (float64) with their clicks brought down to the level around them."""
    x = np.asarray(samples, dtype=np.float64)
    high = highpass(x, rate)
    gains = click_gains(level_of(high, rate, WINDOW))
    if not gains.any():
        return x
    # every sample the window of a click's level value saw gets its gain: the lowest within
    # half a window (the level's window spreads a click over that much either side)
    reach = int(round(WINDOW / 2 / ENVELOPE_STEP))
    padded = np.concatenate([np.zeros(reach), gains, np.zeros(reach)])
    gains = np.lib.stride_tricks.sliding_window_view(padded, 2 * reach + 1).min(axis=1)
    per_sample = np.interp(np.arange(len(x)) / rate, np.arange(len(gains)) * ENVELOPE_STEP, gains)
    return x + high * (10 ** (per_sample / 20) - 1)
