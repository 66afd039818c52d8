"""English audio + text -> phones: the front end's words, pocketsphinx's alignment, then checks.

Boundaries: pocketsphinx reports the first frame of each phone; frame k is computed over the
25.6 ms window starting at sample k * 10 ms, so it describes the audio around k * 10 + 12.8 ms,
and the change between frame k-1 and frame k lies half-way between their centres, at
k * 10 + 7.8 ms. Every boundary is moved there (FRAME_CENTRE): a property of the feature
analysis, the same for every recording. (Measured in docs/performance.md: this, not any
per-recording tuning, is what moves the mean signed error towards zero.)

A text that does not match the audio is an error, and no timing is made up: pocketsphinx finds no
path through its words; or it places them with acoustic scores (per 10 ms frame, pocketsphinx's
units) that words really spoken do not get (the floors below, measured on the real recordings and
on Festival speech, MP3 and 20 dB noise included); speech the text leaves out, absorbed into a
pause, scores far below any pause. A voice the model fits badly (espeak-ng's) scores every word
low: low scores that do not stand out from the recording's own words get a second opinion from
the synthesis path's test, which compares the recording with Festival saying the text against
the same sounds backwards (docs/align.md).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from animatronic.align import accents
from animatronic.align.audio import SPEECH_IN_PAUSE, loud_frames, resampled
from animatronic.align.core import Alignment, assemble
from animatronic.align.frontend import Word, start_pronounce
from animatronic.align.pause_edges import give_back
from animatronic.align.refine import refine_sibilants
from animatronic.align.speaker_refine import refine_by_speaker
from animatronic.align.stop_onsets import split_closures
from animatronic.align.sphinx import FRAME, RATE, Aligned, align_words, decoder
from animatronic.errors import TimingError

SILENCE = "pau"
FRAME_CENTRE = 0.0078
#: Per-frame acoustic scores (pocketsphinx units) below which the text may not be what was said:
#: a placed word's (spoken words scored down to -37 on real speech and Festival's; substituted
#: ones -58 to -92, though one on the /sa/ series scored -43 and is not told apart), a pause of
#: MIN_SCORED_PAUSE or more (pauses: -1 to -7; speech the text leaves out: -50 and below), the
#: words' mean (spoken: down to -19 on real speech).
#: How well the model fits the voice moves every score: espeak-ng's formant voice scores the words
#: it says around -25 to -42 (median per sentence) and single ones down to -83 ("may" after "Bob"),
#: real speech around -8 to -17. So a low score is taken as the text's fault outright only when it
#: stands out from the same recording: a word WORD_BELOW_TYPICAL below the recording's median
#: word (spoken words came at most 53 below, on espeak-ng; substituted ones 51-80), speech in a
#: pause, or a mean MEAN_BELOW_TYPICAL below the median word (words stretched over speech that is
#: not theirs; a text's first half came down to 12 below, spoken words to 10.7 below: espeak-ng
#: en-us's "The juice of lemons...", once "of" fits as AA V, accents.py: a median of 7 words
#: moves with one word's score). Low scores that do not stand out may be the voice's: the
#: synthesis path's match test then decides (matches_by_synthesis). Measured in docs/performance.md.
WORD_SCORE_FLOOR = -50.0
WORD_BELOW_TYPICAL = 60.0
MEAN_SCORE_FLOOR = -30.0
MEAN_BELOW_TYPICAL = 12.0
PAUSE_SCORE_FLOOR = -25.0
MIN_SCORED_FRAMES = 8
MIN_SCORED_PAUSE = 0.3     # seconds: a short pause may hold a breath or a click
#: Long recordings are aligned WINDOW seconds of expected speech at a time (see align_windows).
WINDOW = 30.0
SLACK = 1.4
KEEP_BACK = 3
STOPS = frozenset("p b t d k g".split())
#: How much of a pause before a stop is the stop's closure (a stop closure lasts 50-100 ms).
STOP_CLOSURE = 0.08
MIN_PAUSE = 0.02


def align_english(samples: np.ndarray, rate: int, text: str, name: str, *,
                  progress: Callable[[float], None] | None = None, check: bool = True,
                  **options: object) -> Alignment:
    pending = start_pronounce(text, "en")
    accents.warm()                        # espeak-ng's voices, for the British variants (sphinx.py)
    dec = decoder(**options)              # the model loads while Festival reads the text
    x = resampled(samples, rate, RATE)
    words = list(pending.result().words)
    phones, spans = align_english_words(x, words, name, progress=progress, dec=dec, check=check, text=text)
    return assemble(phones, spans, SILENCE, len(x) / RATE, name)


def align_english_words(x: np.ndarray, words: list[Word], name: str, *,
                        progress: Callable[[float], None] | None = None, dec=None,
                        check: bool = True, text: str | None = None, **options: object
                        ) -> tuple[list[tuple[str, float, float]], list[tuple[float, float, str]]]:
    """Phones `(label, start, end)` and words `(start, end, name)` of the 16 kHz `x` aligned to
    `words`; TimingError when the words are not in the audio (not `check`: only when no
    alignment is found at all). `text`: the text the words are of, its punctuation for the
    second opinion (matches_by_synthesis)."""
    if dec is None:
        dec = decoder(**options)
    aligned = align_windows(x, words, name, dec, progress)
    if check:       # each word against a free phone loop over its frames (confidence.py)
        from animatronic.align.confidence import check_words
        # both checks may ask; it is an alignment by synthesis of its own (0.3-0.9 s): asked once
        second_opinion = functools.cache(lambda: matches_by_synthesis(x, words, text))
        check_words(dec, x, aligned.words, [w.name for w in words], name, second_opinion=second_opinion,
                    aligned=aligned, words=words)
        refusal, singled_out = score_check(aligned, words, name, x)
        if refusal is not None and (singled_out or not second_opinion()):
            raise TimingError(refusal)
    duration = len(x) / RATE
    phones = [(label, _shift(start), _shift(end, duration)) for label, start, end in aligned.phones]
    phones, given_back = give_back(phones, [(_shift(s), _shift(e, duration), sum(d for _, d in words[i].phones),
                                             words[i].phones[0][1], words[i].phones[-1][1])
                                            for s, e, i, _ in aligned.words if words[i].phones],
                                   x, RATE, SILENCE)
    phones = refine_sibilants(closures_from_pauses(phones), x, RATE)
    phones, split = split_closures(phones, x, RATE)
    phones, refined = refine_by_speaker(phones, x, RATE, SILENCE)

    def follow(t: float) -> float:
        """A word edge where the steps that moved its phone edge put it."""
        t = given_back.get(t, t)
        t = split.get(t, t)
        return refined.get(t, t)
    spans = [(follow(_shift(s)), follow(_shift(e, duration)), words[i].name) for s, e, i, _ in aligned.words]
    return phones, spans


def score_check(aligned: Aligned, words: list[Word], name: str,
                x: np.ndarray) -> tuple[str | None, bool]:
    """Why the scores (or the level of the 16 kHz `x` in a pause) say the text is not what was
    said (None: they do not), and whether the evidence is the text's own rather than possibly the
    voice's (every word of a voice the model fits badly scores low): a word far below the
    recording's other words, speech in a pause, or a mean below the typical word (words
    stretched over speech that is not theirs)."""
    scored = [(start, end, i, score) for start, end, i, score in aligned.words
              if (end - start) * 100 >= MIN_SCORED_FRAMES]
    typical = float(np.median([score for *_, score in scored])) if scored else 0.0
    reasons: list[str] = []
    own = False
    low = [(words[i].name, start, score) for start, end, i, score in scored if score < WORD_SCORE_FLOOR]
    if low:
        listed = ", ".join(f"{w!r} (at {t:.2f} s)" for w, t, _ in low[:5])
        reasons.append(f"{name}: the text does not match the audio: {listed} "
                       f"{'is' if len(low) == 1 else 'are'} not in it")
        own |= any(score < typical - WORD_BELOW_TYPICAL for *_, score in low)
    loud = loud_frames(x, int(round(FRAME * RATE)))
    unsaid = [(s, e) for s, e, score in aligned.silences
              if e - s >= MIN_SCORED_PAUSE
              and (score < PAUSE_SCORE_FLOOR
                   or loud[int(round(s / FRAME)):int(round(e / FRAME))].sum() * FRAME >= SPEECH_IN_PAUSE)]
    if unsaid:
        s, e = unsaid[0]
        reasons.append(f"{name}: the text does not match the audio: it has speech the text does "
                       f"not say ({s:.2f}-{e:.2f} s)")
        own = True
    if aligned.score_per_frame < MEAN_SCORE_FLOOR:
        reasons.append(f"{name}: the text does not match the audio (its words score "
                       f"{aligned.score_per_frame:.0f} per frame; words that are there score above "
                       f"{MEAN_SCORE_FLOOR:.0f})")
        own |= aligned.score_per_frame < typical - MEAN_BELOW_TYPICAL
    return (reasons[0] if reasons else None), own


def matches_by_synthesis(x: np.ndarray, words: list[Word], text: str | None = None) -> bool:
    """The second opinion when the scores could be the voice's: does the recording follow
    Festival's synthesis of the words better than the same sounds backwards (the test the
    Italian path applies, docs/align.md: it compares the recording with itself, so a voice the
    acoustic model fits badly does not count against the text). Festival says `text` when
    given, not the words joined: its punctuation is where the voice pauses, as the speaker
    did (without it, espeak-ng's pause between two sentences fell inside the template's words,
    and "served" of "Rice is often served in round bowls. The juice of lemons..." was refused)."""
    try:
        from animatronic.align.synthesis import align_by_synthesis
    except ImportError:
        return False
    try:
        # the whole-text test as measured for it (docs/performance.md): the edge rules, set on
        # Italian, refused espeak-ng's right texts here
        align_by_synthesis(x, RATE, text or " ".join(w.name for w in words), "en", edges_checked=False)
    except TimingError:
        return False
    return True


def align_windows(x: np.ndarray, words: list[Word], name: str, dec,
                  progress: Callable[[float], None] | None = None) -> Aligned:
    """`sphinx.align_words` over the whole recording, or, when it is longer than 1.5 WINDOW, a
    window at a time: pocketsphinx's time and memory grow faster than the audio (measured: 2
    minutes took 6 s and 0.5 GB in one pass, 4 minutes 25 s and 1 GB). Each window holds the words
    the front end's durations (scaled to the audio left) expect in WINDOW seconds, with SLACK more
    audio than that; its last KEEP_BACK words, which may have been stretched into audio that is
    the next words', are left to the next window, which starts where the last word kept ends."""
    duration = len(x) / RATE
    if duration <= 1.5 * WINDOW:
        return align_words(x, words, name, progress=progress, dec=dec)
    expected = [max(sum(d for _, d in w.phones), 0.01) for w in words]
    phones: list[tuple[str, float, float]] = []
    placed: list[tuple[float, float, int, float]] = []
    pauses: list[tuple[float, float, float]] = []
    phone_scores: list[float] = []
    t0, i0 = 0.0, 0
    while i0 < len(words):
        scale = max(duration - t0, 0.01) / sum(expected[i0:])
        i1, span = i0, 0.0
        while i1 < len(words) and (i1 == i0 or span + expected[i1] * scale <= WINDOW):
            span += expected[i1] * scale
            i1 += 1
        i1 = max(i1, min(i0 + KEEP_BACK + 1, len(words)))
        last = i1 >= len(words) or duration - (t0 + span * SLACK) < WINDOW / 2
        if last:
            i1 = len(words)
        a = _window(x, words[i0:i1], t0, duration if last else min(duration, t0 + span * SLACK), last, name, dec)
        keep = a.words if last else a.words[:max(1, len(a.words) - KEEP_BACK)]
        end = keep[-1][1] if not last else duration - t0
        phones += [(label, t0 + s, t0 + min(e, end)) for label, s, e in a.phones if s < end]
        phone_scores += [v for (_, s, _), v in zip(a.phones, a.phone_scores) if s < end]
        placed += [(t0 + s, t0 + e, i0 + i, score) for s, e, i, score in keep]
        pauses += [(t0 + s, t0 + min(e, end), score) for s, e, score in a.silences if s < end]
        i0 += keep[-1][2] + 1 if not last else len(words)
        t0 += end
        if progress is not None:
            progress(min(t0 / duration, 1.0))
    frames = sum(e - s for s, e, _, _ in placed) or 1.0
    mean = sum(score * (e - s) for s, e, _, score in placed) / frames
    return Aligned(phones, placed, mean, int(round(duration * 100)), pauses, tuple(phone_scores))


def _window(x: np.ndarray, words: list[Word], t0: float, t1: float, last: bool, name: str, dec) -> Aligned:
    """One window's alignment (times from the window's start); a window that finds no path through
    its words is tried once more with twice the audio (the speech ran slower than expected)."""
    for attempt in range(2):
        piece = x[int(t0 * RATE):int(np.ceil(t1 * RATE))]
        try:
            return align_words(piece, words, f"{name} ({t0:.1f}-{t1:.1f} s)", dec=dec)
        except TimingError:
            if attempt or last or t1 >= len(x) / RATE:
                raise
            t1 = min(len(x) / RATE, t0 + 2 * (t1 - t0))
    raise AssertionError("unreachable")


def closures_from_pauses(phones: list[tuple[str, float, float]]) -> list[tuple[str, float, float]]:
    """A stop's closure back from the silence the aligner put before it.

    The closure of a stop (/p b t d k g/) is near silence, so an aligner that may insert a pause
    between words often labels it pause, and the stop keeps only its burst: the midpoint of a /b/
    then falls in a pause, and the lips would not close for it. The stop takes back up to
    STOP_CLOSURE of the silence before it (all of a shorter one)."""
    out = list(phones)
    for i in range(1, len(out)):
        label, start, end = out[i]
        prev_label, prev_start, prev_end = out[i - 1]
        if label in STOPS and prev_label == SILENCE and prev_end == start:
            new_start = max(prev_start, start - STOP_CLOSURE)
            if new_start - prev_start < MIN_PAUSE:
                new_start = prev_start
            out[i - 1] = (prev_label, prev_start, new_start)
            out[i] = (label, new_start, end)
    return [p for p in out if p[2] > p[1]]


def _shift(t: float, duration: float | None = None) -> float:
    """A reported boundary at the frame change it stands for (0 and the end stay where they are)."""
    if t <= 0.0:
        return 0.0
    shifted = t + FRAME_CENTRE
    return min(shifted, duration) if duration is not None else shifted
