"""Is each word of the text in the recording? Word confidence for alignment by synthesis.

    scores = word_scores(template_feats, template_hop, target_feats, target_hop, mapped,
                         template_edges, edges, template.words)

The same idea as English's confidence.py, with the template in place of the acoustic model: over
each word's frames in the recording, how far the warping path's template frames are from them
(forced: the path must pair them with this word's template frames), against how far the nearest
frame of the whole template is (free: any sound the voice makes anywhere in the text). A word
the recording says is paired with its own sounds, about as near as the nearest; a word it does
not say leaves its recording frames paired with other sounds, while the sounds it does say are
somewhere in the template (another word's vowel, consonant, pause) far nearer. The score is the
word's mean forced distance over its mean free distance: about 1 for a word that is there.

Both distances are on the path's features (normalised log-mel spectra with deltas), so what the
noise or the voice adds to every frame is in both. Every word is judged, the text's last too
(its side at the final pause, like any side at a pause, from PAUSE_TRIM inside it).

At the text's first and last word (edge_evidence, unsaid_edges) a word the recording does not
say, or one it says that the text leaves out, has the pause beside it to go to: the edge word is
judged over its whole span however short, and its level, its length against the template's and
the loud frames in the pause beyond it are looked at (EDGE_MAX_RATIO and the bounds after it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animatronic.align.synth_features import WINDOW, distances

#: Forced over free distance above which a word is not in the recording, and the shortest word
#: judged (s), from the distributions on right texts (docs/performance.md, "A text the recording
#: does not say"): right words of 0.2 s or more scored up to 1.6 in noise but up to 1.97 in
#: clean audio (shorter ones, "e", "in", "fa", up to 1.77: not judged); a word replaced scored
#: up to 2.9 clean, less in noise (1.2-1.5 at 10 dB). Bounds from 1.55 (7 of 48 right texts
#: refused) to 2.5 were measured; 2.3 is above every right word seen, so the check is a safety
#: net for gross replacements in clean audio, not a detector of one wrong word.
MAX_RATIO = 2.3
MIN_WORD = 0.2
#: The free path works on pieces of PIECE seconds of the recording, each against the template
#: within REACH seconds of the stretch the warping path pairs with it.
PIECE = 6.0
REACH = 2.0
#: A word's side that meets a pause is judged from this far (s) inside it.
PAUSE_TRIM = 0.05
#: The cost of the free path's jump to another template phone, in multiples of the median
#: local distance of the forced path (a phone loop's insertion penalty).
JUMP = 3.0
BLOCK = 512      # recording frames per distance block (memory: BLOCK x template frames)
#: A recording frame more than SILENT_DB below the recording's loud frames is digital silence:
#: no microphone records it (a quiet studio's noise floor is about 60 dB below speech, as
#: sphinx.NOISE_FLOOR_DB gives pocketsphinx), a synthetic voice pauses and closes its stops in
#: exact zeros (espeak-ng: a fifth of its frames). Such frames say nothing of which word is
#: there, and their distances are extreme: the normalised log spectrum of a zero frame is far
#: from every template frame, nearest the template's pauses, so a right word whose span takes
#: in some of the recording's pause ("Glue" after espeak-ng's pause between two sentences,
#: docs/align.md) scored 4.1. A word's ratio is taken over its frames with sound (over all of
#: them when they are under half of MIN_WORD: a word placed in a pause).
SILENT_DB = 60.0


def word_scores(template_feats: np.ndarray, template_hop: float, target_feats: np.ndarray,
                target_hop: float, mapped: np.ndarray, template_edges: np.ndarray,
                edges: np.ndarray, words: list[tuple[str, int, int]],
                distances_out: dict | None = None, judge_last: bool = True,
                level_db: np.ndarray | None = None) -> list[float | None]:
    """Each word's forced/free distance ratio (None: shorter than MIN_WORD). `mapped`: each
    template frame's recording frame (the fine path); `template_edges`, `edges`: the phone
    edges (s) in the template and in the recording; `words`: (text, first phone, last phone).
    `distances_out` (a dict) is given the per-frame distances, "forced" and "free". Not
    `judge_last`: the text's last word is not judged (None), as before the edge rules.
    `level_db`: each recording frame's level, to leave out its digital silence (SILENT_DB)."""
    n = len(target_feats)
    frames = np.arange(n)
    # the template frame the path pairs with each recording frame (the path is monotone)
    order = np.maximum.accumulate(mapped)
    paired = np.clip(np.rint(np.interp(frames, order, np.arange(len(mapped)))).astype(int),
                     0, len(template_feats) - 1)
    forced = np.sqrt(((target_feats - template_feats[paired]) ** 2).sum(axis=1))
    starts = np.clip(np.rint((template_edges[:-1] - WINDOW / 2) / template_hop).astype(int),
                     0, len(template_feats) - 1)
    free = np.empty(n)
    # The free path runs on frames pooled in pairs (10 ms: a quarter of the work; its Python
    # loop is per frame), in pieces of PIECE s of the recording, each against the template
    # within REACH s of the stretch the warping path pairs with it (memory and time grow with
    # the product of the two lengths). Its distances are then taken at the full rate: each
    # recording frame against the nearer of the two template frames of its pair.
    a2 = _pairs(template_feats).astype(np.float32)       # float32: the distances twice as fast
    b2 = _pairs(target_feats).astype(np.float32)
    penalty = JUMP * float(np.median(forced))
    step = max(1, int(round(PIECE / (2 * target_hop))))
    reach = int(round(REACH / (2 * template_hop)))
    starts2 = np.unique(starts // 2)
    for j0 in range(0, len(b2), step):
        j1 = min(len(b2), j0 + step)
        i0 = max(0, paired[min(2 * j0, n - 1)] // 2 - reach)
        i1 = min(len(a2), paired[min(2 * j1 - 1, n - 1)] // 2 + reach + 1)
        local_starts = np.unique(np.concatenate([[0], starts2[(starts2 >= i0) & (starts2 < i1)] - i0]))
        path = i0 + free_path(b2[j0:j1], a2[i0:i1], local_starts, penalty)
        for half in (0, 1):
            rows = np.arange(2 * j0 + half, min(2 * j1, n), 2)
            cols = path[:len(rows)]
            d = [np.sqrt(((target_feats[rows] - template_feats[np.minimum(2 * cols + k, len(template_feats) - 1)]) ** 2)
                         .sum(axis=1)) for k in (0, 1)]
            free[rows] = np.minimum(d[0], d[1])
    if distances_out is not None:
        distances_out.update(forced=forced, free=free)
    in_words = {k for _w, first, last in words for k in range(first, last + 1)}
    sound = with_sound(level_db) if level_db is not None else None
    out: list[float | None] = []
    for k, (_word, first, last) in enumerate(words):
        t0, t1 = edges[first], edges[last + 1]
        if k == len(words) - 1 and not judge_last:
            out.append(None)
            continue
        # a side that meets a pause (a phone of no word) is judged from PAUSE_TRIM inside it: the
        # template's pause and the recording's meet there unevenly, and right words next to
        # pauses (the first, the last, one after a comma) scored 1.6-1.7 on their edge frames
        if first - 1 not in in_words:
            t0 += PAUSE_TRIM
        if last + 1 not in in_words:
            t1 -= PAUSE_TRIM
        if t1 - t0 < MIN_WORD:
            out.append(None)
            continue
        f0 = max(int(np.ceil((t0 - WINDOW / 2) / target_hop)), 0)
        f1 = min(int(np.floor((t1 - WINDOW / 2) / target_hop)) + 1, n)
        if f1 <= f0:
            out.append(None)
            continue
        keep = sound[f0:f1] if sound is not None else np.ones(f1 - f0, dtype=bool)
        if keep.sum() * target_hop < MIN_WORD / 2:
            keep[:] = True         # (nearly) all silence: judged on it, as a word put in a pause
        out.append(float(forced[f0:f1][keep].mean() / max(free[f0:f1][keep].mean(), 1e-9)))
    return out


def with_sound(level_db: np.ndarray) -> np.ndarray:
    """Which frames (levels in dB) are above the recording's digital silence: less than
    SILENT_DB below its loud frames (95th percentile)."""
    return level_db > np.percentile(level_db, 95) - SILENT_DB


#: The edge rules, their bounds set on the tuned-on texts' right cases (docs/performance.md, "A
#: text the recording does not say", the edge rows). At the text's first or last word:
#: - its forced over free distance over its whole span (not trimmed at the pause, however short:
#:   a word the recording lacks is pushed into a sliver beside the pause) above EDGE_MAX_RATIO
#:   (right edge words: 1.62 at the most, clean to 10 dB SNR);
#: - shorter than SQUEEZE of its template length at the global rate: the fine path's slope
#:   constraint lets a stretch of the template go at most 3:2 faster than the global rate
#:   (2/3 of its length), and a word the recording lacks is pressed to that limit (right edge
#:   words: 0.75 of it at the least);
#: - a loud run (audio.loud) of EDGE_LOUD s or more in the pause beyond it, touching it (within
#:   GAP): speech the text leaves out there, a short word ("Il") the pause check (synthesis.py,
#:   0.3 s of loud frames) is too coarse for (right texts: 0.01 s at the most).
#: The edge word's mean level (on the pause: near the floor) was measured too and is not used:
#: right words at 10 dB SNR came as low as words the path had put on the pause.
EDGE_MAX_RATIO = 1.9
SQUEEZE = 2 / 3
EDGE_LOUD = 0.05
GAP = 0.015


@dataclass(frozen=True)
class Edge:
    """The evidence at one end of the text: the word (`k`, its position), its length in the
    recording over its template length at the global rate, the share of its frames that are
    loud, and the loud run (s) in the pause beyond it that touches it."""

    k: int
    side: str
    duration_ratio: float
    loud_share: float
    loud_run: float
    ratio: float                # forced over free distance over the word's whole span
    level: float                # its mean level, 0 at the recording's floor, 1 at its loud frames


def edge_evidence(level_db: np.ndarray, hop: float, template_hop: float, template_edges: np.ndarray,
                  edges: np.ndarray, words: list[tuple[str, int, int]], forced: np.ndarray,
                  free: np.ndarray) -> list[Edge]:
    """The Edge of the text's first and last word; `level_db`: each recording frame's level
    (every `hop` s); `forced`, `free`: each frame's distances (word_scores' distances_out)."""
    from animatronic.align.audio import loud
    speech = loud(level_db)
    floor, top = np.percentile(level_db, [5, 95])
    if not words:
        return []
    ratios = duration_ratios(template_hop, hop, template_edges, edges, words)
    gap = int(round(GAP / hop))
    out = []
    for side, k in (("first", 0), ("last", len(words) - 1)):
        _w, first, last = words[k]
        f0, f1 = (min(max(int(round((t - WINDOW / 2) / hop)), 0), len(speech)) for t in (edges[first], edges[last + 1]))
        share = float(speech[f0:f1].mean()) if f1 > f0 else 0.0
        beyond = speech[:f0][::-1] if side == "first" else speech[f1:]
        start = next((i for i in range(min(gap + 1, len(beyond))) if beyond[i]), None)
        run = 0
        if start is not None:
            quiet = np.flatnonzero(~beyond[start:])
            run = int(quiet[0]) if len(quiet) else len(beyond) - start
        span = slice(f0, max(f1, f0 + 1))
        ratio = float(forced[span].mean() / max(free[span].mean(), 1e-9)) if f0 < len(forced) else np.inf
        level = float((level_db[span].mean() - floor) / max(top - floor, 1e-9)) if f0 < len(level_db) else 0.0
        out.append(Edge(k, side, ratios[k], share, run * hop, ratio, level))
    return out


@dataclass(frozen=True)
class EdgeBounds:
    """The edge rules' bounds (the module's constants by default; the benchmark sweeps them)."""

    max_ratio: float = EDGE_MAX_RATIO
    squeeze: float = SQUEEZE
    loud: float = EDGE_LOUD


def edge_rule(e: Edge, b: EdgeBounds | None = None) -> str | None:
    """Which edge rule `e` breaks: "ratio", "squeezed" (the word is not in the recording),
    "loud" (the recording says more beyond it); None."""
    b = b or EdgeBounds()
    if e.ratio > b.max_ratio:
        return "ratio"
    if e.duration_ratio < b.squeeze:
        return "squeezed"
    if e.loud_run >= b.loud:
        return "loud"
    return None


def unsaid_edges(evidence: list[Edge], bounds: EdgeBounds | None = None) -> list[tuple[Edge, str]]:
    """The ends of the text that do not fit the recording, with the rule each breaks."""
    return [(e, rule) for e in evidence if (rule := edge_rule(e, bounds)) is not None]


def duration_ratios(template_hop: float, target_hop: float, template_edges: np.ndarray,
                    edges: np.ndarray, words: list[tuple[str, int, int]]) -> list[float]:
    """Each word's length in the recording over its template length at the global rate
    (`template_hop` / `target_hop`: template seconds per recording second)."""
    rate = template_hop / target_hop
    return [float((edges[last + 1] - edges[first]) / max((template_edges[last + 1] - template_edges[first]) / rate, 1e-9))
            for _w, first, last in words]


def _pairs(feats: np.ndarray) -> np.ndarray:
    """Frames pooled in pairs (the mean of each two; an odd last frame alone)."""
    n = len(feats)
    out = feats[: n // 2 * 2].reshape(-1, 2, feats.shape[1]).mean(axis=1)
    return np.vstack([out, feats[n // 2 * 2:]]) if n % 2 else out



def free_path(target_feats: np.ndarray, template_feats: np.ndarray, starts: np.ndarray,
              penalty: float) -> np.ndarray:
    """The template frame, for each recording frame, of the best path through the template's
    phones in any order (`starts`: the phones' first frames): within a phone it stays,
    advances one frame or two; from any frame it may jump to the start of any phone at the
    cost `penalty`. The template's phone loop: the recording's frames matched to whatever
    sounds of the voice fit them best, a phone at a time."""
    n, m = len(target_feats), len(template_feats)
    is_start = np.zeros(m, dtype=bool)
    is_start[starts] = True
    local = np.empty((n, m), dtype=np.float32)
    for b0 in range(0, n, BLOCK):
        local[b0:b0 + BLOCK] = distances(target_feats[b0:b0 + BLOCK], template_feats)
    choice = np.zeros((n, m), dtype=np.int8)     # 0 stay, 1 advance, 2 skip one, 3 jump
    jump_from = np.zeros(n, dtype=np.int64)
    cost = local[0].astype(np.float64) + np.where(is_start, 0.0, penalty)
    adv1, adv2 = np.full(m, np.inf), np.full(m, np.inf)
    for j in range(1, n):
        adv1[1:], adv2[2:] = cost[:-1], cost[:-2]
        best = int(np.argmin(cost))
        jump_from[j] = best
        c = choice[j]
        new = cost.copy()
        for k, candidate in ((1, adv1), (2, adv2)):
            better = candidate < new
            new[better] = candidate[better]
            c[better] = k
        better = is_start & (cost[best] + penalty < new)
        new[better] = cost[best] + penalty
        c[better] = 3
        cost = new + local[j]
    path = np.empty(n, dtype=np.int64)
    i = int(np.argmin(cost))
    for j in range(n - 1, -1, -1):
        path[j] = i
        if j:
            c = choice[j, i]
            i = int(jump_from[j]) if c == 3 else i - int(c)
    return path


def unsaid(scores: list[float | None], max_ratio: float | None = None) -> list[int]:
    """The positions of the words whose ratio is above `max_ratio` (default MAX_RATIO)."""
    max_ratio = MAX_RATIO if max_ratio is None else max_ratio
    return [k for k, s in enumerate(scores) if s is not None and s > max_ratio]
