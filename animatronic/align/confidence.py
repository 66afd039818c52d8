"""Is each aligned word in the audio? Word confidence for English forced alignment.

    scores = word_llr(dec, x, aligned.words)        # per frame, one per aligned word
    unsaid = unsaid_words(dec, x, aligned.words)    # the words whose score says they are not there

The measure is the standard log-likelihood ratio of forced alignment against free recognition:
over each aligned word's frames, the forced alignment's acoustic score (pocketsphinx's, per
10 ms frame) minus the score of an unconstrained phone loop (every phone may follow any other,
uniform: pocketsphinx's allphone search with no language model) over the same frames. A word
that is in the audio scores about as well forced as free (the loop can only do as well or a
little better: it may pick any phones); a word that is not there forces its phones onto audio
that says others, and the loop finds those others: the ratio falls far below zero. Dividing by
the frames makes it comparable across words and recordings; the noise, the voice and the
microphone move both scores alike.

The loop's score per frame is taken as at most 0, the best it can be (pocketsphinx normalises
each frame's scores by the frame's best), so the ratio is never below the forced score itself:
a word whose forced score per frame is at or above the bound cannot fall below it, and only the
words forced below it are decoded again, by the loop on the same decoder (its acoustic model and
its cepstral mean, saved and put back), over each such word's stretch of audio. On speech that
matches its text that is a word or two, if any (3 of 25 on the speed benchmark's 11 s: 0.07-0.16 s
beside the alignment's 0.5-0.7 s, under load), not a second decode of the recording (docs/performance.md, "A text the recording
does not say", which also has the distributions the bounds were chosen from).

At the text's edges a word that does not match has somewhere else to go, and the ratio alone
misses it (edge_evidence, unsaid_edges): a word the audio does not say is squeezed into the
pause beside it at the model's minimum, 3 frames a phone; a word the text leaves out before its
first word or after its last goes into the pause (loud frames there, too few for english.py's
pause check) or into the edge word's outer phone, stretched far past what the front end expects
of it and scoring below the loop.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from animatronic.align.audio import SPEECH_IN_PAUSE

if TYPE_CHECKING:
    from pocketsphinx import Decoder

#: Log-likelihood ratio per frame (pocketsphinx's units) below which a word is not in the audio,
#: chosen on right texts (docs/performance.md, "A text the recording does not say"): words of
#: real speakers scored -13 at the lowest, Festival's voice -37; each of the tuning set's bounds
#: between -25 and -40 was measured, and -30 is where it stops adding refusals of right texts
#: that the whole-text floors (english.py) had not made already (3 of 90 on the tuning set).
MIN_LLR = -30.0
#: Words shorter than MIN_FRAMES frames (a function word, or a word of the text the aligner had
#: to squeeze into 3-7 frames because the audio has no room for it) are judged against
#: SHORT_MIN_LLR: their few frames score more loosely (right ones down to -32 on real speech,
#: -85 on espeak-ng's), but a word the audio does not say, squeezed in, scored -77 to -108.
MIN_FRAMES = 8
SHORT_MIN_LLR = -60.0
#: Frames of audio decoded on each side of a word by the loop, so it starts and ends in context.
MARGIN = 15
#: The name the phone loop's search is added to the decoder under.
LOOP = "animatronic-confidence-loop"
HOP = 160              # samples per 10 ms frame at 16 kHz
WINDOW = 410           # samples of the analysis window (25.6 ms)

#: An aligned word as sphinx.Aligned gives it: (start s, end s, index into the words, score/frame).
Placed = tuple[float, float, int, float]


def frames_of(word: Placed) -> tuple[int, int]:
    """The first and one-past-the-last 10 ms frame of `word`."""
    return int(round(word[0] * 100)), int(round(word[1] * 100))


def word_llr(dec: Decoder, x: np.ndarray, placed: Sequence[Placed]) -> list[float]:
    """The log-likelihood ratio per frame of each word of `placed`, the 16 kHz `x` as aligned by
    `dec` (whose model the loop uses)."""
    from animatronic.align.sphinx import to_pcm16
    if not placed:
        return []
    n_frames = max(1, (len(x) - WINDOW) // HOP + 1)
    # stretches of audio to decode: each word's frames with MARGIN either side, overlaps merged
    spans: list[list[int]] = []
    for word in placed:
        f0, f1 = frames_of(word)
        lo, hi = max(0, f0 - MARGIN), min(n_frames, f1 + MARGIN)
        if spans and lo <= spans[-1][1]:
            spans[-1][1] = max(spans[-1][1], hi)
        else:
            spans.append([lo, hi])
    free = np.zeros(n_frames)
    cmn = dec.get_cmn()
    # (re)adding a search of the same name replaces it; the next alignment activates its own
    dec.add_allphone_file(LOOP, None)
    dec.activate_search(LOOP)
    logmath = dec.get_logmath()
    pcm = np.frombuffer(to_pcm16(x), dtype="<i2")
    try:
        for lo, hi in spans:
            dec.set_cmn(cmn)      # each stretch normalised as the whole recording was
            dec.start_utt()
            dec.process_raw(pcm[lo * HOP:(hi - 1) * HOP + WINDOW].tobytes(), full_utt=True)
            dec.end_utt()
            for seg in dec.seg():
                s, e = seg.start_frame, seg.end_frame + 1
                if e > s:
                    # the segment's acoustic score spread evenly over its frames
                    free[lo + s:lo + e] = logmath.log(max(seg.ascore, 1e-300)) / (e - s)
    finally:
        dec.set_cmn(cmn)
    out = []
    for word in placed:
        f0, f1 = frames_of(word)
        out.append(word[3] - min(float(free[f0:max(f1, f0 + 1)].mean()), 0.0))
    return out


def bound(word: Placed, min_llr: float = MIN_LLR, short_min_llr: float = SHORT_MIN_LLR) -> float:
    """The ratio below which `word` is not in the audio: MIN_LLR, or SHORT_MIN_LLR for a short word."""
    f0, f1 = frames_of(word)
    return min_llr if f1 - f0 >= MIN_FRAMES else short_min_llr


def unsaid_words(dec: Decoder, x: np.ndarray, placed: Sequence[Placed], *, min_llr: float = MIN_LLR,
                 short_min_llr: float = SHORT_MIN_LLR) -> list[tuple[int, float]]:
    """(position in `placed`, ratio) of each word whose ratio is below its bound: the words the
    audio does not say. Only the words whose forced score is below the bound are decoded again."""
    bounds = [bound(w, min_llr, short_min_llr) for w in placed]
    suspects = [k for k, w in enumerate(placed) if w[3] < bounds[k]]
    scores = word_llr(dec, x, [placed[k] for k in suspects])
    return [(k, s) for k, s in zip(suspects, scores) if s < bounds[k]]


#: The recording's median word score (forced, per frame) below which the acoustic model fits the
#: voice badly: real speakers' and Festival's recordings had medians of -8 to -17, espeak-ng's
#: formant voices -25 to -42 (english.py). Such a voice's right words stand out as low as a wrong
#: word does on real speech (espeak-ng's "may" after "Bob"), so there a refusal by the word check
#: needs the synthesis path's second opinion, as english.py's floors do.
POOR_FIT = -20.0


def fits_badly(placed: Sequence[Placed]) -> bool:
    """Does the acoustic model fit the voice badly: the median forced score per frame of the
    words of MIN_FRAMES or more below POOR_FIT?"""
    scored = [w[3] for w in placed if frames_of(w)[1] - frames_of(w)[0] >= MIN_FRAMES]
    return bool(scored) and float(np.median(scored)) < POOR_FIT


#: Frames a phone lasts at the least: the model's phones are three HMM states with no skip, each
#: holding at least one 10 ms frame. A word of the text that the audio does not say, at the
#: text's edge, is squeezed to this: the aligner puts it where it costs least, in the pause or
#: in a sliver of its neighbour.
MIN_PHONE_FRAMES = 3
#: The edge rules, their bounds set on the tuning set's right texts (docs/performance.md, "A text
#: the recording does not say", the edge rows):
#: - a word of the text that the audio does not say, at its edge: the text's first or last
#:   word squeezed to the minimum (every phone MIN_PHONE_FRAMES long) with a ratio below
#:   SQUEEZED_MIN_LLR (no right edge word of the tuning set was squeezed; on the held-out ones
#:   two were, at +6 and +11; a short word added at an edge, squeezed, scored -4 to -114);
#: - speech the text leaves out at its edge, too short for the pause checks (english.py's
#:   SPEECH_IN_PAUSE): a loud run (audio.loud) of EDGE_LOUD_FRAMES or more in the pause,
#:   touching the edge word (right texts: 7 frames at the most; a word left out: most 10-60);
#:   or the outer phone STRETCHED times as long as the front end expects (and
#:   MIN_STRETCHED_FRAMES or more) with a ratio below STRETCHED_MIN_LLR: it has taken the
#:   left-out word's audio (right phones that long scored +2 and above on the tuning set).
SQUEEZED_MIN_LLR = -20.0
EDGE_LOUD_FRAMES = 10
STRETCHED = 2.0
MIN_STRETCHED_FRAMES = 10
STRETCHED_MIN_LLR = -12.0
#: Loud frames beyond the edge word that add up to this (audio.SPEECH_IN_PAUSE) are refused as
#: english.py's pause check refuses speech in a pause, naming the stretch's times.
PAUSE_CHECK_FRAMES = int(round(SPEECH_IN_PAUSE * 100))


@dataclass(frozen=True)
class Edge:
    """The evidence at one edge of the text: its first or last word (`k`, its position in the
    placed words), whether it is squeezed to the minimum, its ratio; its outer phone's (the
    first phone of the first word, the last of the last) ratio, frames and the frames the front
    end expects of it at the recording's speech rate; and the loud frames (audio.loud) in the
    pause beyond that phone, in one run that touches it (up to GAP quiet frames between)."""

    k: int
    side: str                   # "first" or "last"
    squeezed: bool
    llr: float
    phone_llr: float
    phone_frames: int
    phone_expected: float
    loud_run: int
    loud_beyond: int = 0        # all the loud frames between the word and the recording's edge
    start: float = 0.0          # the word's start and end (s)
    end: float = 0.0


#: Quiet frames allowed between an edge word and the loud run beyond it that is counted as
#: touching it (a stop's closure, a short gap between two words said together).
GAP = 3


def edge_evidence(dec: Decoder, x: np.ndarray, aligned, words: Sequence | None = None) -> list[Edge]:
    """The Edge of the first and the last word of `aligned` (sphinx.Aligned, with its phones'
    scores), `words` the front end's words it was aligned to (their phones' durations; without
    them nothing is expected); none when the phones' scores were not recorded."""
    from animatronic.align.audio import loud_frames
    placed, phones, scores = aligned.words, aligned.phones, aligned.phone_scores
    if not placed or len(scores) != len(phones):
        return []
    rate = 1.0
    if words is not None:
        said = sum(frames_of(w)[1] - frames_of(w)[0] for w in placed)
        expected = sum(d for w in placed for _, d in words[w[2]].phones) * 100
        rate = said / expected if expected > 0 else 1.0
    is_loud = loud_frames(x, HOP)
    found = []
    for side, k in (("first", 0), ("last", len(placed) - 1)):
        w = placed[k]
        inside = [i for i, (label, s, e) in enumerate(phones)
                  if s >= w[0] - 1e-6 and e <= w[1] + 1e-6 and not np.isnan(scores[i])]
        if not inside:
            continue
        i = inside[0] if side == "first" else inside[-1]
        lengths = [int(round((phones[j][2] - phones[j][1]) * 100)) for j in inside]
        exp = 0.0
        if words is not None and words[w[2]].phones:
            exp = words[w[2]].phones[0 if side == "first" else -1][1] * 100 * rate
        f0, f1 = frames_of(w)
        beyond = is_loud[:f0][::-1] if side == "first" else is_loud[f1:]
        found.append((side, k, all(n <= MIN_PHONE_FRAMES for n in lengths),
                      (phones[i][1], phones[i][2], w[2], scores[i]), lengths[0 if side == "first" else -1],
                      exp, _run(beyond), int(beyond.sum())))
    if not found:
        return []
    ratios = word_llr(dec, x, [placed[f[1]] for f in found] + [f[3] for f in found])
    n = len(found)
    return [Edge(k, side, squeezed, ratios[j], ratios[n + j], nf, exp, run, total, placed[k][0], placed[k][1])
            for j, (side, k, squeezed, _p, nf, exp, run, total) in enumerate(found)]


def _run(flags: np.ndarray) -> int:
    """The length of the first run of True in `flags` that starts within GAP of its start."""
    start = next((i for i in range(min(GAP + 1, len(flags))) if flags[i]), None)
    if start is None:
        return 0
    rest = flags[start:]
    ends = np.flatnonzero(~rest)
    return int(ends[0]) if len(ends) else len(rest)


@dataclass(frozen=True)
class EdgeBounds:
    """The edge rules' bounds (the module's constants by default; the benchmark sweeps them)."""

    squeezed_min_llr: float = SQUEEZED_MIN_LLR
    edge_loud_frames: int = EDGE_LOUD_FRAMES
    stretched: float = STRETCHED
    min_stretched_frames: int = MIN_STRETCHED_FRAMES
    stretched_min_llr: float = STRETCHED_MIN_LLR


def edge_rule(e: Edge, b: EdgeBounds | None = None) -> str | None:
    """Which edge rule `e` breaks: "squeezed" (the text's word is not in the audio), "loud" or
    "stretched" (the audio says more there than the text); None. (A last phone held to the
    minimum where the front end expects 4-6 times as long, with a low ratio, caught a short
    word added last too, but espeak-ng's right texts in noise end that way: not used.)"""
    b = b or EdgeBounds()
    if e.squeezed and e.llr < b.squeezed_min_llr:
        return "squeezed"
    if e.loud_run >= b.edge_loud_frames:
        return "loud"
    if (e.phone_frames >= max(b.min_stretched_frames, b.stretched * e.phone_expected)
            and e.phone_llr < b.stretched_min_llr):
        return "stretched"
    return None


#: The rules whose evidence is the audio's level, not the acoustic model's fit: a voice the model
#: fits badly does not make them fire, so they take no second opinion.
LEVEL_RULES = frozenset({"loud"})


def unsaid_edges(edges: Sequence[Edge], bounds: EdgeBounds | None = None) -> list[tuple[Edge, str]]:
    """The edges whose evidence says the text and the audio differ there, with the rule broken."""
    return [(e, rule) for e in edges if (rule := edge_rule(e, bounds)) is not None]


def check_words(dec: Decoder, x: np.ndarray, placed: Sequence[Placed], names: Sequence[str], name: str,
                second_opinion: Callable[[], bool] | None = None, aligned=None,
                words: Sequence | None = None) -> None:
    """TimingError naming the recording `name` and the words of `placed` (their text in `names`,
    by the index each carries) that the audio does not say. When the model fits the voice badly
    (POOR_FIT), `second_opinion()` returning True (the recording matches the text another way)
    takes the text."""
    from animatronic.errors import TimingError
    unsaid = unsaid_words(dec, x, placed)
    edges = unsaid_edges(edge_evidence(dec, x, aligned, words)) if aligned is not None else []
    if not unsaid and not edges:
        return
    if fits_badly(placed) and second_opinion is not None and not any(r in LEVEL_RULES for _, r in edges) \
            and second_opinion():
        return

    def named(k: int) -> str:
        return f'"{names[placed[k][2]]}" (word {placed[k][2] + 1} of {len(names)})'

    if unsaid:
        listed = ", ".join(named(k) for k, _ in unsaid[:5])
        raise TimingError(f"{name}: the audio does not seem to say {listed}: the text does not "
                          "match the audio")
    edge, rule = edges[0]
    if rule == "squeezed":
        raise TimingError(f"{name}: the audio does not seem to say {named(edge.k)} (it fits only squeezed "
                          f"to the shortest its phones can be, at the {'start' if edge.side == 'first' else 'end'}): "
                          "the text does not match the audio")
    if rule == "loud" and edge.loud_beyond >= PAUSE_CHECK_FRAMES:
        # as english.py's pause check words it (the pause before the first word, or after the last)
        t0, t1 = (0.0, edge.start) if edge.side == "first" else (edge.end, len(x) / (HOP * 100))
        raise TimingError(f"{name}: the text does not match the audio: it has speech the text does "
                          f"not say ({t0:.2f}-{t1:.2f} s)")
    where = "before" if edge.side == "first" else "after"
    how = (f"{edge.loud_run * 10} ms of speech in the pause {where} it" if rule == "loud" else
           f"its {'first' if edge.side == 'first' else 'last'} phone stretched to {edge.phone_frames * 10} ms "
           "over sounds that are not it")
    raise TimingError(f"{name}: the audio seems to say more {where} {named(edge.k)} than the text does "
                      f"({how}): the text does not match the audio")
