"""Boundary refinement on phone models of the recording's own speaker (English forced alignment).

pocketsphinx scores every frame against speaker-independent models, on 10 ms frames: where this
speaker's sounds differ from the average American's (a fronted /uw/, a British vowel, a formant
synthesiser's buzz) a boundary drifts a frame or two towards whichever model fits less badly. The
speaker's own sounds are in the recording, cut by that alignment: a diagonal Gaussian per phone
and half-phone is estimated from the frames the alignment gave each phone (pooled over every
occurrence of the phone), and the phone sequence is aligned again by Viterbi under those models on
5 ms frames, each phone kept within BAND of where pocketsphinx put it (embedded re-estimation, one
pass). The features, the models and the search are the synthesis path's refinement
(synth_features.model_features, synth_refine: settings chosen on Italian, docs/align.md), with the
recording's first alignment where that path has its template; they are not tuned again here.

Why not import them from there: those modules stand on python_speech_features, scipy and
dtw-python, whose imports cost about 0.5 s of CPU (measured: as much as the whole English
alignment of 10 s of speech, docs/performance.md), and the English path keeps to its speed
target on numpy alone. tests/test_align_speaker.py checks these features and this search against theirs.

Long recordings are refined a stretch of at most CHUNK phones at a time (the search holds a
frames x states array), with the models learnt from the whole recording; a stretch ends before
the last pause it can, and the edge between two stretches stays where pocketsphinx put it.
"""

from __future__ import annotations

import numpy as np

# the synthesis path's settings (synth_features, synth_refine), as the module docstring says
HOP = 0.005
WINDOW = 0.025
BANDS = 26
CEPSTRA = 13
DELTA_SPAN = 2
FLOOR = 1e-10
PREEMPHASIS = 0.97
STATES = 2
MIN_FRAMES = 2
BAND = 0.020
VAR_FLOOR = 0.05
CHUNK = 60          # phones per search at most

Phones = list[tuple[str, float, float]]


def refine_by_speaker(phones: Phones, x: np.ndarray, rate: int, silence: str
                      ) -> tuple[Phones, dict[float, float]]:
    """`phones` (touching end to end, `(label, start, end)`) with their inner boundaries
    re-placed under models of the recording `x` at `rate` Hz, and where each old boundary time
    went (for the word spans that share them). The first start and the last end stay."""
    if len(phones) < 2 or any(phones[i][2] != phones[i + 1][1] for i in range(len(phones) - 1)):
        return phones, {}
    hop = max(1, round(HOP * rate)) / rate
    feats = model_features(x, rate)
    labels = [p[0] for p in phones]
    edges = np.array([phones[0][1]] + [p[2] for p in phones], dtype=float)
    types = {label: k for k, label in enumerate(dict.fromkeys(labels))}
    kinds = np.array([types[label] for label in labels])
    mean, var = fit_models(feats, state_labels(edges, kinds, len(feats), hop), len(types) * STATES)
    new = edges.copy()
    for first, last in chunks(labels, silence):
        t0, t1 = edges[first], edges[last + 1]
        f0 = max(int(np.ceil((t0 - WINDOW / 2) / hop)), 0)        # frames centred in the stretch
        f1 = min(int(np.floor((t1 - WINDOW / 2) / hop)) + 1, len(feats))
        if f1 - f0 < (last + 1 - first) * STATES * MIN_FRAMES:
            continue                     # faster than the models' minimum: left as it is
        offset = f0 * hop
        inner = viterbi_edges(feats[f0:f1], hop, edges[first:last + 2] - offset, kinds[first:last + 1],
                              mean, var)
        new[first + 1:last + 1] = np.clip(inner + offset, t0, t1)
    new = np.maximum.accumulate(new)          # in order, should a clip at a stretch's edge cross
    moved = {float(a): float(b) for a, b in zip(edges, new)}
    return [(label, float(new[i]), float(new[i + 1])) for i, label in enumerate(labels)], moved


def model_features(x: np.ndarray, rate: int) -> np.ndarray:
    """synth_features.model_features(synth_features.mel_power(x, rate, rate / 2)), in numpy: 13
    cepstra of 26 mel bands (25 ms windows every 5 ms, pre-emphasis 0.97, python_speech_features'
    filterbank), normalised over the utterance, with deltas and delta-deltas."""
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    x = np.append(x[:1], x[1:] - PREEMPHASIS * x[:-1])
    length, step = int(np.floor(WINDOW * rate + 0.5)), max(1, round(HOP * rate))
    nfft = 1 << int(np.ceil(np.log2(WINDOW * rate)))
    count = 1 if len(x) <= length else 1 + int(np.ceil((len(x) - length) / step))
    padded = np.concatenate([x, np.zeros((count - 1) * step + length - len(x))])
    frames = np.lib.stride_tricks.sliding_window_view(padded, length)[::step][:count]
    power = np.square(np.abs(np.fft.rfft(frames, nfft))) / nfft @ mel_filterbank(nfft, rate).T
    logs = np.log(np.maximum(power, FLOOR))
    c = _normalise(logs @ _dct_matrix(BANDS, CEPSTRA).T)
    d = _delta(c)
    return np.hstack([c, d, _delta(d)])


def mel_filterbank(nfft: int, rate: int) -> np.ndarray:
    """python_speech_features.get_filterbanks(BANDS, nfft, rate, 0, rate / 2): BANDS triangles
    on FFT bins, evenly spaced in mel."""
    mel = np.linspace(0.0, 2595 * np.log10(1 + (rate / 2) / 700.0), BANDS + 2)
    bins = np.floor((nfft + 1) * (700 * (10 ** (mel / 2595.0) - 1)) / rate)
    k = np.arange(nfft // 2 + 1)[None, :]
    lo, mid, hi = bins[:-2, None], bins[1:-1, None], bins[2:, None]
    rising = np.where((k >= lo) & (k < mid), (k - lo) / np.maximum(mid - lo, 1e-12), 0.0)
    falling = np.where((k >= mid) & (k < hi), (hi - k) / np.maximum(hi - mid, 1e-12), 0.0)
    return rising + falling


def _dct_matrix(n: int, keep: int) -> np.ndarray:
    """The orthonormal DCT-II (scipy.fft.dct(type=2, norm="ortho")), its first `keep` rows."""
    k, i = np.arange(keep)[:, None], np.arange(n)[None, :]
    m = np.sqrt(2.0 / n) * np.cos(np.pi * k * (2 * i + 1) / (2 * n))
    m[0] /= np.sqrt(2.0)
    return m


def _normalise(f: np.ndarray) -> np.ndarray:
    return (f - f.mean(axis=0)) / (f.std(axis=0) + 1e-8)


def _delta(f: np.ndarray) -> np.ndarray:
    """Regression deltas over +-DELTA_SPAN frames, the edge frames repeated."""
    n = DELTA_SPAN
    padded = np.concatenate([np.repeat(f[:1], n, axis=0), f, np.repeat(f[-1:], n, axis=0)])
    out = sum(k * (padded[n + k:len(padded) - n + k] - padded[n - k:len(padded) - n - k])
              for k in range(1, n + 1))
    return out / (2.0 * sum(k * k for k in range(1, n + 1)))


def frame_time(i: np.ndarray, hop: float) -> np.ndarray:
    """The centre (s) of frame `i`."""
    return np.asarray(i) * hop + WINDOW / 2


def state_labels(edges: np.ndarray, kinds: np.ndarray, n_frames: int, hop: float) -> np.ndarray:
    """The model (phone kind * STATES + half) of each frame, given the phone edges in s."""
    t = frame_time(np.arange(n_frames), hop)
    seg = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(edges) - 2)
    position = (t - edges[seg]) / np.maximum(edges[seg + 1] - edges[seg], 1e-6)
    return kinds[seg] * STATES + np.clip((position * STATES).astype(int), 0, STATES - 1)


def fit_models(feats: np.ndarray, labels: np.ndarray, n_models: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance (floored at VAR_FLOOR) of each model's frames; a model with none: 0, 1."""
    member = np.zeros((n_models, len(labels)))
    member[labels, np.arange(len(labels))] = 1.0       # one matrix product, not np.add.at's loop
    counts, sums, squares = member.sum(axis=1), member @ feats, member @ feats ** 2
    seen = counts > 0
    mean, var = np.zeros_like(sums), np.ones_like(sums)
    mean[seen] = sums[seen] / counts[seen, None]
    var[seen] = np.maximum(squares[seen] / counts[seen, None] - mean[seen] ** 2, VAR_FLOOR)
    return mean, var


def viterbi_edges(feats: np.ndarray, hop: float, edges: np.ndarray, kinds: np.ndarray,
                  mean: np.ndarray, var: np.ndarray) -> np.ndarray:
    """The inner phone edges (s) of the best left-to-right path through the phones `kinds` over
    the frames `feats`: each half-phone a chain of MIN_FRAMES states that must each be visited
    (its minimum length), every step "stay" or "advance one", every state within BAND of where
    `edges` put its phone (synth_refine.viterbi_edges' search, the same path).

    A state at a time, not a frame at a time: the best cost of being in state j at frame t is
    min over its entry frame s <= t of (best in j-1 at s-1) + (j's costs from s to t), a running
    minimum over s of a cumulative sum (numpy, no loop over frames); ties go to the earliest
    entry, as "stay" wins a tie frame by frame."""
    n = len(kinds)
    phone_of = np.repeat(np.arange(n), STATES * MIN_FRAMES)
    half = np.tile(np.repeat(np.arange(STATES), MIN_FRAMES), n)
    inv = 1.0 / var
    quad = (feats ** 2) @ inv.T - 2 * feats @ (mean * inv).T + (mean ** 2 * inv).sum(axis=1)
    model_cost = 0.5 * (quad + np.log(var).sum(axis=1))          # frames x models
    t = frame_time(np.arange(len(feats)), hop)
    lo = np.searchsorted(t, edges[:-1] - BAND - 1e-12)               # each phone's band, in frames
    hi = np.searchsorted(t, edges[1:] + BAND + 1e-12, side="right")  # (exclusive)
    last = len(feats)
    if lo[0] > 0 or hi[-1] < last:
        return edges[1:-1]
    prev_start, prev = 0, None
    entries: list[tuple[int, np.ndarray]] = []
    for j in range(len(phone_of)):
        a, b = int(lo[phone_of[j]]), int(hi[phone_of[j]])
        c = np.cumsum(model_cost[a:b, kinds[phone_of[j]] * STATES + half[j]])
        if prev is None:                         # the path starts in state 0 at frame 0
            came = np.full(b - a, np.inf)
            came[0] = 0.0
        else:                                    # entered at s from state j-1 at s-1
            k = np.arange(a, b) - 1 - prev_start
            ok = (k >= 0) & (k < len(prev))
            came = np.where(ok, prev[np.clip(k, 0, len(prev) - 1)], np.inf)
        v = came - np.concatenate([[0.0], c[:-1]])
        best = np.minimum.accumulate(v)
        record = np.concatenate([[True], v[1:] < best[:-1]])
        entries.append((a, np.maximum.accumulate(np.where(record, np.arange(b - a), 0)) + a))
        prev_start, prev = a, c + best
    if prev_start + len(prev) < last or not np.isfinite(prev[last - 1 - prev_start]):
        return edges[1:-1]                       # no path keeps every phone in its band: as it was
    firsts = np.zeros(n, dtype=int)
    frame = last - 1
    for j in range(len(phone_of) - 1, -1, -1):
        a, entry = entries[j]
        frame = int(entry[frame - a])
        firsts[phone_of[j]] = frame              # the last written for a phone: its first state's
        frame -= 1
    # a phone starts half a hop before the centre of its first frame
    return frame_time(firsts[1:], hop) - hop / 2


def chunks(labels: list[str], silence: str) -> list[tuple[int, int]]:
    """(first, last) phone indices of stretches of at most CHUNK phones covering all of them;
    each ends before the last pause it holds (one that does not start it), else after CHUNK."""
    out: list[tuple[int, int]] = []
    first = 0
    while first < len(labels):
        last = min(first + CHUNK, len(labels)) - 1
        if last < len(labels) - 1:
            pauses = [i for i in range(first + 1, last + 1) if labels[i] == silence]
            if pauses:
                last = pauses[-1] - 1
        out.append((first, last))
        first = last + 1
    return out
