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
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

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


def check_words(dec: Decoder, x: np.ndarray, placed: Sequence[Placed], names: Sequence[str], name: str,
                second_opinion: Callable[[], bool] | None = None) -> None:
    """TimingError naming the recording `name` and the words of `placed` (their text in `names`,
    by the index each carries) that the audio does not say. When the model fits the voice badly
    (POOR_FIT), `second_opinion()` returning True (the recording matches the text another way)
    takes the text."""
    from animatronic.errors import TimingError
    unsaid = unsaid_words(dec, x, placed)
    if not unsaid:
        return
    if fits_badly(placed) and second_opinion is not None and second_opinion():
        return
    listed = ", ".join(f'"{names[placed[k][2]]}" (word {placed[k][2] + 1} of {len(names)})'
                       for k, _ in unsaid[:5])
    raise TimingError(f"{name}: the audio does not seem to say {listed}: the text does not "
                      "match the audio")
