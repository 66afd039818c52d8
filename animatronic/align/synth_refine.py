"""Boundary refinement of alignment by synthesis: phone models learnt from the recording itself.

The warping path carries the template's boundaries over frame by frame, so where the two voices
differ (another speaker's formants, noise in the pauses and closures) a boundary lands where the
template's spectrum best matched, not where the recording's own spectrum changes. So the
recording is cut where the path says, a diagonal Gaussian per phone and half-phone (two states
per phone, tied across every occurrence of the phone) is estimated from those frames pooled
with the template's own (exactly labelled) frames, and the phone sequence is aligned again to
the recording by Viterbi under those models: each boundary moves to where the recording's
spectrum changes from one phone's model to the next. The search stays within BAND of the
path's placement of each phone, and every state lasts at least MIN_FRAMES frames.

The Viterbi search is a DTW between frames and states whose only steps are "stay in the state"
and "go to the next state" (a left-to-right HMM with equal transition costs), run by the same
DTW library as the path.

Two identical phones in a row (Italian geminates: `s s`, `t t`) have no spectral boundary
between them; their joint span is split in the proportions the template gives them.

Bilabials, which the lips must close for (docs/align.md, "The steps" 6): a /p b m/ never comes out
shorter than BILABIAL_SHARE of its template duration at the global rate (bilabial_floors), and a
voiceless stop after a pause is released where the recording's speech starts (Envelope), not
where the path left it in a silence no spectrum can divide.
"""

from __future__ import annotations

import numpy as np
from dtw import StepPattern, dtw

from animatronic.align.synth_features import HOP, frame_time

STATES = 2           # states per phone: onset and offset halves
MIN_FRAMES = 2       # frames per state at least: a phone lasts >= STATES * MIN_FRAMES * HOP
BAND = 0.020         # s a phone may move beyond where the path put it
TEMPLATE_WEIGHT = 1.0
VAR_FLOOR = 0.05     # of the unit variance the features are normalised to
VOICELESS_CLOSURES = frozenset({"p", "t", "k", "ts", "tS", "ch"})   # Italian and English sets
BILABIALS = frozenset({"p", "b", "m", "em"})                       # Italian and English sets
#: A bilabial lasts at least this share of its template duration at the global rate: the fine
#: path's slope constraint allows no stretch faster than 3/2 of the global rate, so a bilabial
#: the refinement makes shorter than 2/3 of the template's comes from the models, not the rate.
BILABIAL_SHARE = 2.0 / 3.0
OUTSIDE = 1e6        # cost of a state outside its band (finite: the library sums costs)

# Steps (frame, state): stay in the state, or advance one state; weight 1 each.
_LEFT_TO_RIGHT = StepPattern(np.array([[1, 1, 0, -1], [1, 0, 0, 1],
                                       [2, 1, 1, -1], [2, 0, 0, 1]], dtype=float), "N")


def state_labels(edges: np.ndarray, phone_types: np.ndarray, n_frames: int,
                 hop: float = HOP) -> np.ndarray:
    """The model index (phone type * STATES + half) of each frame, given phone edges in s."""
    t = frame_time(np.arange(n_frames), hop)
    seg = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(edges) - 2)
    position = (t - edges[seg]) / np.maximum(edges[seg + 1] - edges[seg], 1e-6)
    return phone_types[seg] * STATES + np.clip((position * STATES).astype(int), 0, STATES - 1)


def fit_models(pools: list[tuple[np.ndarray, np.ndarray, float]], n_models: int
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weighted mean and variance per model from (features, model index, weight) pools; the
    third array says which models had frames."""
    dim = pools[0][0].shape[1]
    sums = np.zeros((n_models, dim))
    squares = np.zeros((n_models, dim))
    weights = np.zeros(n_models)
    for feats, labels, w in pools:
        np.add.at(sums, labels, w * feats)
        np.add.at(squares, labels, w * feats ** 2)
        np.add.at(weights, labels, w)
    seen = weights > 0
    mean = np.zeros_like(sums)
    var = np.ones_like(sums)
    mean[seen] = sums[seen] / weights[seen, None]
    var[seen] = np.maximum(squares[seen] / weights[seen, None] - mean[seen] ** 2, VAR_FLOOR)
    return mean, var, seen


def neg_log_likelihood(feats: np.ndarray, mean: np.ndarray, var: np.ndarray) -> np.ndarray:
    """-log p(frame | model) up to a constant, models x frames (diagonal Gaussians)."""
    inv = 1.0 / var
    # sum_d (x - m)^2 / v expanded, so no models x frames x dims array is formed
    quad = (feats ** 2) @ inv.T - 2 * feats @ (mean * inv).T + (mean ** 2 * inv).sum(axis=1)
    return 0.5 * (quad.T + np.log(var).sum(axis=1)[:, None])


def viterbi_edges(feats: np.ndarray, hop: float, edges: np.ndarray, phone_types: np.ndarray,
                  mean: np.ndarray, var: np.ndarray, duration: float,
                  min_frames: np.ndarray | None = None) -> np.ndarray:
    """The phone edges (s) of the best left-to-right path through the phone sequence; phone k's
    states last at least `min_frames[k]` frames each (MIN_FRAMES by default)."""
    n = len(phone_types)
    repeats = np.full(n, MIN_FRAMES) if min_frames is None else np.maximum(min_frames, MIN_FRAMES)
    # each state is a chain of `repeats` sub-states that must each be visited: its minimum length
    phone_of = np.repeat(np.arange(n), STATES * repeats)
    half = np.concatenate([np.repeat(np.arange(STATES), r) for r in repeats])
    cost = neg_log_likelihood(feats, mean, var)[phone_types[phone_of] * STATES + half].T
    t = frame_time(np.arange(len(feats)), hop)
    inside = (t[:, None] >= edges[phone_of][None, :] - BAND) & (t[:, None] <= edges[phone_of + 1][None, :] + BAND)
    cost = np.where(inside, cost, OUTSIDE)
    cost -= cost[inside].min() if inside.any() else 0.0   # costs >= 0 for the library
    path = dtw(cost, step_pattern=_LEFT_TO_RIGHT)
    state = np.zeros(len(feats), dtype=int)
    state[path.index1] = path.index2
    phone = phone_of[state]
    new = np.empty(n + 1)
    new[0], new[n] = 0.0, duration
    # a phone starts half a hop before the centre of its first frame
    firsts = np.searchsorted(phone, np.arange(1, n))
    new[1:n] = frame_time(firsts, hop) - hop / 2
    return new


def split_geminates(edges: np.ndarray, labels: list[str], template_edges: np.ndarray) -> np.ndarray:
    """Runs of one phone repeated: their joint span divided as the template divides it."""
    edges = edges.copy()
    i, n = 0, len(labels)
    while i < n:
        j = i
        while j + 1 < n and labels[j + 1] == labels[i]:
            j += 1
        if j > i:
            tt = template_edges[i:j + 2]
            frac = (tt - tt[0]) / max(tt[-1] - tt[0], 1e-9)
            edges[i:j + 2] = edges[i] + frac * (edges[j + 1] - edges[i])
        i = j + 1
    return edges


def closures_after_pauses(edges: np.ndarray, labels: list[str], template_edges: np.ndarray,
                          rate: float, silence: str, envelope: "Envelope | None" = None) -> np.ndarray:
    """A voiceless stop after a pause starts its template length (at `rate` recording seconds per
    template second) before its release: silence and closure look the same, so the models put
    the boundary anywhere in the silence (measured late by 30 ms on average), and the release
    is what the recording shows. With the recording's `envelope`, the release itself is put
    where the speech after the pause starts (speech_onset): the spectra cannot place it when the
    path is further off than the refinement's band, since closure and pause are one silence."""
    edges = edges.copy()
    shortest = STATES * MIN_FRAMES * HOP
    for i in range(1, len(labels)):
        if labels[i - 1] == silence and labels[i] in VOICELESS_CLOSURES:
            if envelope is not None and i + 2 < len(edges):
                # the pause and the closure before the release, the phone after it, keep their minimum
                edges[i + 1] = envelope.speech_onset(edges[i + 1], edges[i - 1] + 2 * shortest,
                                                     edges[i + 2] - shortest)
            closure = (template_edges[i + 1] - template_edges[i]) * rate
            edges[i] = max(edges[i + 1] - closure, edges[i - 1] + shortest)
    return edges


class Envelope:
    """The recording's level in dB every `step` seconds (a short window: the time of a release
    to a few ms), and what counts as speech in it: over half-way in dB from the noise floor
    (5th percentile) to the loud frames (95th), as synthesis._check_pauses counts it."""

    def __init__(self, level: np.ndarray, step: float) -> None:
        self.level, self.step = level, step
        floor, loud = np.percentile(level, [5, 95])
        self.speech = level > 0.5 * (floor + loud)

    def speech_onset(self, near: float, earliest: float, latest: float) -> float:
        """Where the stretch of speech that holds `near` starts (no earlier than `earliest`), or
        if `near` is in silence, where the next speech starts (no later than `latest`); `near`
        itself when there is none."""
        k = int(np.clip(round(near / self.step), 0, len(self.speech) - 1))
        lo = max(int(np.ceil(earliest / self.step)), 0)
        hi = min(int(latest / self.step), len(self.speech) - 1)
        if self.speech[k]:
            while k > lo and self.speech[k - 1]:
                k -= 1
            return k * self.step if k > lo else near
        ahead = np.nonzero(self.speech[k:hi + 1])[0]
        return (k + ahead[0]) * self.step if len(ahead) else near


def bilabial_floors(labels: list[str], template_edges: np.ndarray, rate: float,
                    hop: float) -> np.ndarray:
    """Frames per state of each phone: MIN_FRAMES, and for a bilabial enough that the phone lasts
    BILABIAL_SHARE of its template duration at `rate` recording seconds per template second."""
    floors = np.full(len(labels), MIN_FRAMES)
    for k, label in enumerate(labels):
        if label in BILABIALS:
            seconds = BILABIAL_SHARE * (template_edges[k + 1] - template_edges[k]) * rate
            # whole frames, rounded up (less a hair: 4.0000000001 frames is 4)
            floors[k] = max(MIN_FRAMES, int(np.ceil(seconds / (STATES * hop) - 1e-6)))
    return floors


def refine(edges: np.ndarray, labels: list[str], target: np.ndarray, target_hop: float,
           template: np.ndarray, template_edges: np.ndarray, template_hop: float,
           duration: float, silence: str, envelope: Envelope | None = None) -> np.ndarray:
    """The refined phone edges (s) of the recording whose model features are `target` (frames
    every `target_hop` s), from the path's `edges`, with the template's features and exact edges."""
    types = {label: k for k, label in enumerate(dict.fromkeys(labels))}
    phone_types = np.array([types[label] for label in labels])
    n_models = len(types) * STATES
    pools = [(template, state_labels(template_edges, phone_types, len(template), template_hop),
              TEMPLATE_WEIGHT),
             (target, state_labels(edges, phone_types, len(target), target_hop), 1.0)]
    if len(target) < len(labels) * STATES * MIN_FRAMES:
        return split_geminates(edges, labels, template_edges)   # too fast for the models' minimum
    mean, var, _seen = fit_models(pools, n_models)
    floors = bilabial_floors(labels, template_edges, target_hop / template_hop, target_hop)
    if (STATES * floors).sum() > len(target):
        floors = None
    new = viterbi_edges(target, target_hop, edges, phone_types, mean, var, duration, floors)
    new = closures_after_pauses(new, labels, template_edges, target_hop / template_hop, silence,
                                envelope)
    return split_geminates(new, labels, template_edges)
