"""Boundary refinement where the signal marks the boundary sharply: a voiceless sibilant and a vowel.

An HMM aligner on 10 ms frames, whose features include differences over +-2 frames, smears the
edge between a hiss and a vowel: measured on real speech (docs/performance.md) it placed the
/s/-vowel boundary 10-30 ms into the vowel. Acoustically that edge is where the hiss gives way to
voicing: the ratio of the energy above HIGH_HZ to that below LOW_HZ falls (or rises) from the
sibilant's level to the vowel's. The boundary is moved to where that ratio (2.5 ms steps, 10 ms
windows) has made ONSET of the way from the first phone's level to the second's (each the median
of the phone's middle half),
at the crossing nearest to where the aligner put it and within SEARCH of it; when the two levels do
not differ by MIN_CONTRAST dB (no clear edge) it stays. Other boundaries (a nasal, a liquid, a
stop burst) have no such single measure, and are left as the aligner put them: measured, moving
them to the largest spectral change made them worse.
"""

from __future__ import annotations

import numpy as np

SIBILANTS = frozenset({"s", "sh"})
VOWELS = frozenset("aa ae ah ao aw ax axr ay eh er ey ih iy ow oy uh uw".split())
HOP = 0.0025
WINDOW = 0.010
HIGH_HZ = 3500.0
LOW_HZ = 1000.0
SEARCH = 0.030
MIN_CONTRAST = 6.0          # dB
#: Where between the two phones' levels the edge is: 30 % of the way from the first phone's level,
#: where the second phone's cue (the hiss, or the voicing) begins, not half-way through the
#: change. Measured (docs/performance.md): on Festival speech, whose edges are exact and which the
#: aligner was not developed on, /s sh/-vowel edges within 20 ms 59 % half-way, 65 % at 30 %
#: (62 % unrefined); on the real recordings 84 % and 85 % of all boundaries.
ONSET = 0.3


def hiss_ratio(samples: np.ndarray, rate: int) -> np.ndarray:
    """10 log10(energy above HIGH_HZ / energy in 100 Hz..LOW_HZ), one value per HOP (value k
    centred at k * HOP seconds)."""
    hop = max(1, int(round(HOP * rate)))
    win = int(round(WINDOW * rate))
    nfft = 1 << (win - 1).bit_length()
    pad = np.concatenate([np.zeros(win // 2, np.float32), samples.astype(np.float32), np.zeros(win, np.float32)])
    n = 1 + (len(pad) - win) // hop
    frames = np.lib.stride_tricks.sliding_window_view(pad, win)[::hop][:n]
    power = np.abs(np.fft.rfft(frames * np.hanning(win).astype(np.float32), nfft, axis=1)) ** 2
    freqs = np.fft.rfftfreq(nfft, 1.0 / rate)
    high = power[:, freqs >= HIGH_HZ].sum(axis=1)
    low = power[:, (freqs >= 100.0) & (freqs < LOW_HZ)].sum(axis=1)
    return (10.0 * np.log10(high + 1e-10) - 10.0 * np.log10(low + 1e-10)).astype(np.float32)


def refine_sibilants(phones: list[tuple[str, float, float]], samples: np.ndarray, rate: int
                     ) -> list[tuple[str, float, float]]:
    """`phones` (touching end to end where they meet) with each sibilant-vowel boundary moved
    onto the edge of the hiss."""
    pairs = [i for i in range(1, len(phones))
             if phones[i - 1][2] == phones[i][1] and _is_edge(phones[i - 1][0], phones[i][0])]
    if not pairs:
        return phones
    out = [list(p) for p in phones]
    for i in pairs:
        (_, a0, a1), (_, b0, b1) = phones[i - 1], phones[i]
        # the ratio over the two phones only (HOP-aligned, so times stay k * HOP): memory and
        # time follow the sibilants, not the recording's length
        k0 = max(int(a0 / HOP) - 1, 0)
        first = k0 * int(round(HOP * rate))
        piece = samples[first:int(np.ceil(b1 * rate)) + int(WINDOW * rate)]
        if len(piece) < int(WINDOW * rate):
            continue
        offset = k0 * HOP
        ratio = hiss_ratio(piece, rate)
        a0, a1, b0, b1 = a0 - offset, a1 - offset, b0 - offset, b1 - offset
        level_a, level_b = _level(ratio, a0, a1), _level(ratio, b0, b1)
        if level_a is None or level_b is None or abs(level_a - level_b) < MIN_CONTRAST:
            continue
        lo = max(a1 - SEARCH, (a0 + a1) / 2)
        hi = min(a1 + SEARCH, (b0 + b1) / 2)
        t = _crossing(ratio, level_a + ONSET * (level_b - level_a), level_b > level_a, lo, hi, a1)
        if t is not None:
            out[i - 1][2] = t + offset
            out[i][1] = t + offset
    return [(str(label), float(s), float(e)) for label, s, e in out]


def _is_edge(a: str, b: str) -> bool:
    return (a in SIBILANTS and b in VOWELS) or (a in VOWELS and b in SIBILANTS)


def _level(ratio: np.ndarray, start: float, end: float) -> float | None:
    quarter = (end - start) / 4
    k0, k1 = int(round((start + quarter) / HOP)), int(round((end - quarter) / HOP))
    part = ratio[max(k0, 0):min(max(k1, k0 + 1), len(ratio))]
    return float(np.median(part)) if len(part) else None


def _crossing(ratio: np.ndarray, level: float, rising: bool, lo: float, hi: float, near: float) -> float | None:
    k = np.arange(max(int(np.ceil(lo / HOP)), 1), min(int(np.floor(hi / HOP)), len(ratio) - 1) + 1)
    if len(k) == 0:
        return None
    above, before = ratio[k] > level, ratio[k - 1] > level
    hits = k[(above != before) & (above == rising)]
    if len(hits) == 0:
        return None
    return float(hits[np.argmin(np.abs(hits * HOP - near))] * HOP)
