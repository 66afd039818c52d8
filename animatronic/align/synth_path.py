"""The warping path of alignment by synthesis: which recording frame each template frame is.

Two passes, both dynamic time warping (the `dtw-python` library) on normalised log-mel spectra:

* coarse: frames pooled (20 ms, or more for long audio, so neither side has over COARSE_MAX
  frames), no slope constraint. It says where the recording's speech starts and ends, hence the
  global rate, and gives the anchors where a long recording is cut into chunks.
* fine: 5 ms frames, the template respaced to the global rate, Sakoe and Chiba's slope
  constraint P=2 (after a step off the diagonal, two diagonal steps: a local rate between 2/3 and
  3/2 of the global one), inside a band of BAND seconds around the diagonal. Without the
  constraint the path slid across stretches of similar syllables ("primavera porta profumi") by
  up to 400 ms in noise: 61.5 % of boundaries within 20 ms, against 87.5 % (docs/align.md).
  Chunks of about CHUNK seconds, cut in template pauses, keep the distance and cost matrices
  small (their size grows with the square of the length).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dtw import dtw, symmetricP2
from scipy.spatial.distance import cdist

from animatronic.align.synth_features import WINDOW, path_features, pool
from animatronic.errors import TimingError

COARSE = 4              # frames pooled in the coarse pass, at least
COARSE_MAX = 3000       # coarse frames per side, at most (memory: the square of it, three times)
CHUNK = 12.0            # s of recording per fine pass, at most
ANCHOR_SEARCH = 1.0     # s either side of a nominal cut where a quieter point is looked for
#: s either side of a chunk's diagonal the fine path may go: the template is respaced to the
#: global rate and its pauses fitted, so the path keeps near it; outside, no distance is computed
#: (the distance matrix and the path search were two thirds of the time on 10 s of speech).
BAND = 1.0
SAMPLED_PAIRS = 20000   # frame pairs drawn for the mean distance of all pairs
#: Seconds of Festival's speech per second of the recording's, beyond which the two cannot be the
#: same words: people speak up to about 1.6 times as fast or as slow as the voice's rate. (Half
#: the text, measured, was otherwise stretched over the whole recording at a path distance a
#: match can have.)
RATE_LIMITS = (0.6, 1.7)


@dataclass(frozen=True)
class Coarse:
    """A coarse path: template and recording coarse frame indices, the pooling factor, and the
    two recordings' (fine) frame spacings."""

    index1: np.ndarray
    index2: np.ndarray
    factor: int
    template_hop: float
    target_hop: float

    def target_of(self, template_time: float) -> float:
        """The recording time (s) the path pairs with `template_time`."""
        i = int(np.clip(round((template_time - WINDOW / 2) / (self.factor * self.template_hop)), 0,
                        self.index1[-1]))
        return float(self.index2[self.index1 == i].mean()) * self.factor * self.target_hop + WINDOW / 2


def coarse_path(template_power: np.ndarray, template_hop: float, target_power: np.ndarray,
                target_hop: float) -> Coarse:
    """The coarse path of two mel power spectrograms framed every `template_hop` and
    `target_hop` seconds (both about HOP)."""
    factor = max(COARSE, -(-max(len(template_power), len(target_power)) // COARSE_MAX))
    a = path_features(pool(template_power, factor))
    b = path_features(pool(target_power, factor))
    path = dtw(cdist(a, b))
    return Coarse(path.index1, path.index2, factor, template_hop, target_hop)


def speech_span(coarse: Coarse, speech_start: float, speech_end: float) -> tuple[float, float]:
    """Where the recording's speech starts and ends (s): where the coarse path puts the
    template's (which its segments give exactly)."""
    r0, r1 = coarse.target_of(speech_start), coarse.target_of(speech_end)
    if r1 - r0 < coarse.factor * coarse.target_hop:
        raise TimingError("the audio does not say the text: no stretch of it pairs with the text's speech")
    return r0, r1


def global_rate(template_speech: float, target_speech: float) -> float:
    """Seconds of template speech per second of recording speech (TimingError if it cannot be
    the same utterance)."""
    ratio = template_speech / target_speech
    if not RATE_LIMITS[0] <= ratio <= RATE_LIMITS[1]:
        raise TimingError(f"the audio does not say the text: its speech lasts about "
                          f"{target_speech:.2f} s, the text takes about {template_speech:.2f} s to say")
    return ratio


def anchors(coarse: Coarse, target_power: np.ndarray, duration: float,
            pauses: list[float]) -> list[tuple[float, float]]:
    """(template time, recording time) pairs where the fine pass is cut, about every CHUNK
    seconds of recording, plus both ends: at the middle of a template pause (`pauses`, template
    times), where both recordings are silent, so a coarse pairing a little off there costs
    nothing (a cut inside speech, measured, forced the path 100-140 ms off for a second around
    it); failing that, at the quietest coarse path point near the nominal cut."""
    hop1, hop2 = coarse.factor * coarse.template_hop, coarse.factor * coarse.target_hop
    level = pool(target_power, coarse.factor).sum(axis=1)
    in_recording = [(t, coarse.target_of(t)) for t in pauses]
    cuts = [(0.0, 0.0)]
    while duration - (cuts[-1][1] + CHUNK) > 0.5 * CHUNK:
        last = cuts[-1][1]
        nominal = last + CHUNK
        fitting = [(t, r) for t, r in in_recording if last + CHUNK / 3 < r <= nominal + ANCHOR_SEARCH]
        if fitting:
            cuts.append(max(fitting, key=lambda pair: pair[1]))
            continue
        lo, hi = (nominal - ANCHOR_SEARCH) / hop2, (nominal + ANCHOR_SEARCH) / hop2
        near = np.nonzero((coarse.index2 >= lo) & (coarse.index2 <= hi))[0]
        k = near[np.argmin(level[np.minimum(coarse.index2[near], len(level) - 1)])]
        cuts.append((coarse.index1[k] * hop1 + WINDOW / 2, coarse.index2[k] * hop2 + WINDOW / 2))
    cuts.append((np.inf, np.inf))
    return cuts


@dataclass(frozen=True)
class Fine:
    """Each template frame's recording frame (the mean of those the path pairs it with); the
    path's mean distance relative to the mean distance of all frame pairs; and the same for
    the template played backwards (the same sounds in the wrong order: what the distance is,
    in this recording's noise, when the words are not there)."""

    mapped: np.ndarray
    distance_ratio: float
    backwards_ratio: float

    @property
    def gain(self) -> float:
        """How much nearer the text's path is than the backwards one's: the match score."""
        return self.backwards_ratio - self.distance_ratio


def fine_path(template_feats: np.ndarray, template_hop: float, target_feats: np.ndarray,
              target_hop: float, cuts: list[tuple[float, float]]) -> Fine:
    """The fine path, chunk by chunk between the `cuts` (times, as `anchors` gives them)."""
    mapped = np.zeros(len(template_feats))
    along = backwards = pairs = 0.0
    edges1 = [_frame(t, template_hop, len(template_feats)) for t, _ in cuts]
    edges2 = [_frame(t, target_hop, len(target_feats)) for _, t in cuts]
    rng = np.random.default_rng(0)
    width = int(np.ceil(BAND / target_hop))
    for (a0, a1), (b0, b1) in zip(zip(edges1[:-1], edges1[1:]), zip(edges2[:-1], edges2[1:])):
        a, b = template_feats[a0:a1], target_feats[b0:b1]
        local = _banded_distances(a, b, width)
        path = _path(local, width)
        if path is None:
            # The slope constraint admits no path in the band: one is far longer than the other can be.
            raise TimingError("the audio does not say the text: no alignment of the text fits "
                              "the recording's length")
        counts = np.bincount(path.index1, minlength=a1 - a0)
        sums = np.bincount(path.index1, weights=path.index2, minlength=a1 - a0)
        mapped[a0:a1] = b0 + sums / np.maximum(counts, 1)
        # the mean distance of all pairs, from a sample of them (most were never computed)
        i, j = rng.integers(0, len(a), SAMPLED_PAIRS), rng.integers(0, len(b), SAMPLED_PAIRS)
        typical = np.sqrt(((a[i] - b[j]) ** 2).sum(axis=1)).mean()
        along += local[path.index1, path.index2].sum() / typical
        reverse_local = _banded_distances(a[::-1], b, width)
        reverse = _path(reverse_local, width)
        backwards += (reverse_local[reverse.index1, reverse.index2].mean() * len(path.index1)
                      if reverse is not None else np.inf) / typical
        pairs += len(path.index1)
    return Fine(mapped, along / pairs, backwards / pairs)


def _path(local: np.ndarray, width: int):
    """The slope-constrained path through `local` inside the band, or None if there is none.
    (The library's window keeps the search in the band: measured faster than letting it search
    every cell of OUT_OF_BAND distances, 0.09 s against 0.13 s on 10 s of speech.)"""
    try:
        return dtw(local, step_pattern=symmetricP2, window_type=band_window,
                   window_args={"window_size": width})
    except ValueError:
        return None


def band_window(iw: np.ndarray, jw: np.ndarray, query_size: int, reference_size: int,
                window_size: int) -> np.ndarray:
    """dtw-python's "slantedband" window, the same cells (tests/test_align_synthesis.py), a row's
    few columns at a time: the library's evaluates its test on every cell of the matrix (0.3 s
    of a 12 s chunk's 0.5 s). Each row's candidates are the band's columns and one more either
    side, on which the library's own expression decides."""
    n, m = query_size, reference_size
    mask = np.zeros((n, m), dtype=bool)
    for i in range(n):
        diagj = i * (m - 1) / (n - 1) if n > 1 else 0.0
        lo, hi = max(int(np.floor(diagj - window_size)) - 1, 0), min(int(np.ceil(diagj + window_size)) + 2, m)
        if lo < hi:
            j = np.arange(lo, hi)
            mask[i, lo:hi] = abs(j - diagj) <= window_size
    return mask


def _banded_distances(a: np.ndarray, b: np.ndarray, width: int) -> np.ndarray:
    """Distances between the rows of `a` and `b` within `width` columns of the diagonal from
    corner to corner; elsewhere a distance no path takes."""
    n, m = len(a), len(b)
    local = np.full((n, m), OUT_OF_BAND)
    slope = (m - 1) / (n - 1) if n > 1 else 0.0
    for r0 in range(0, n, ROWS_PER_BLOCK):
        r1 = min(r0 + ROWS_PER_BLOCK, n)
        c0 = max(int(np.floor(r0 * slope)) - width, 0)
        c1 = min(int(np.ceil((r1 - 1) * slope)) + width + 1, m)
        local[r0:r1, c0:c1] = cdist(a[r0:r1], b[c0:c1])
    return local


OUT_OF_BAND = 1e9
ROWS_PER_BLOCK = 64


def _frame(t: float, hop: float, n: int) -> int:
    return n if not np.isfinite(t) else int(np.clip(round((t - WINDOW / 2) / hop), 0, n))
