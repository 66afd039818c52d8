"""Boundary refinement: move each boundary an aligner placed onto the spectral change near it.

An HMM aligner on 10 ms frames places boundaries on its frame grid and, being trained on whole
phones rather than on their edges, often a frame or two off where the spectrum actually changes
(a fricative running into the vowel after it, a stop release). Where two phones meet, the short-
time spectrum changes most: the distance between the mean log-mel spectrum just before a point and
just after it peaks there. Each boundary is moved to the highest peak of that distance within
`SEARCH` of where the aligner put it, weighed by a prior that prefers staying (so a boundary with
no clear change nearby stays where the aligner's model put it), never past half-way to its
neighbours.
"""

from __future__ import annotations

import numpy as np

HOP = 0.0025          # seconds between spectral frames
WINDOW = 0.016        # analysis window (seconds): short, for timing
CONTEXT = 0.020       # the spans averaged either side of a candidate point
SEARCH = 0.030        # how far a boundary may move
PRIOR = 0.025         # the prior's width (seconds): a peak this far away must be ~1.6x higher
BANDS = 32


def log_mel(samples: np.ndarray, rate: int) -> np.ndarray:
    """Log mel energies, one row per HOP (row k centred at k * HOP seconds)."""
    hop = int(round(HOP * rate))
    win = int(round(WINDOW * rate))
    nfft = 1 << (win - 1).bit_length()
    pad = np.concatenate([np.zeros(win // 2, np.float32), samples, np.zeros(win, np.float32)])
    n = 1 + (len(pad) - win) // hop
    idx = np.arange(win)[None, :] + hop * np.arange(n)[:, None]
    frames = pad[idx] * np.hanning(win).astype(np.float32)
    power = np.abs(np.fft.rfft(frames, nfft, axis=1)) ** 2
    fb = _mel_bank(rate, nfft, BANDS)
    energies = power @ fb.T
    return np.log(energies + 1e-8).astype(np.float32)


def _mel_bank(rate: int, nfft: int, bands: int, fmin: float = 80.0, fmax: float | None = None) -> np.ndarray:
    fmax = fmax or rate / 2 * 0.95
    mel = lambda f: 2595.0 * np.log10(1 + f / 700.0)          # noqa: E731
    hz = lambda m: 700.0 * (10 ** (m / 2595.0) - 1)           # noqa: E731
    edges = hz(np.linspace(mel(fmin), mel(fmax), bands + 2))
    bins = np.fft.rfftfreq(nfft, 1.0 / rate)
    fb = np.zeros((bands, len(bins)))
    for b in range(bands):
        lo, mid, hi = edges[b], edges[b + 1], edges[b + 2]
        fb[b] = np.clip(np.minimum((bins - lo) / (mid - lo), (hi - bins) / (hi - mid)), 0, None)
    return fb


def change(features: np.ndarray) -> np.ndarray:
    """Spectral change at each row: distance between the mean of CONTEXT before and after it."""
    k = max(1, int(round(CONTEXT / HOP)))
    c = np.cumsum(np.vstack([np.zeros((1, features.shape[1]), features.dtype), features]), axis=0)
    n = len(features)
    out = np.zeros(n, np.float32)
    for t in range(k, n - k):
        before = (c[t] - c[t - k]) / k
        after = (c[t + k] - c[t]) / k
        out[t] = np.sqrt(np.mean((after - before) ** 2))
    return out


def refine(boundaries: list[float], samples: np.ndarray, rate: int,
           movable: list[bool] | None = None) -> list[float]:
    """`boundaries` (sorted, seconds) moved onto the nearby spectral change peak."""
    if not boundaries:
        return []
    d = change(log_mel(samples, rate))
    times = np.arange(len(d)) * HOP
    out = list(boundaries)
    for i, b in enumerate(boundaries):
        if movable is not None and not movable[i]:
            continue
        lo = b - SEARCH
        hi = b + SEARCH
        if i > 0:
            lo = max(lo, (boundaries[i - 1] + b) / 2)
        if i + 1 < len(boundaries):
            hi = min(hi, (boundaries[i + 1] + b) / 2)
        k0, k1 = int(np.ceil(lo / HOP)), int(np.floor(hi / HOP))
        k0, k1 = max(k0, 0), min(k1, len(d) - 1)
        if k1 <= k0:
            continue
        window = d[k0:k1 + 1] * np.exp(-0.5 * ((times[k0:k1 + 1] - b) / PRIOR) ** 2)
        out[i] = float(times[k0 + int(np.argmax(window))])
    return out
