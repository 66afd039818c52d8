"""Word timings + the audio: the file's words aligned to the recording as its text would be; the
file's times cut a long recording into windows and check where each word was placed.

Cutting each stretch of words out of the recording and aligning it alone is not the same as
aligning the recording: pocketsphinx normalises the cepstra over the audio it is given (`cmn
batch`) and estimates the noise from it, so a crop with little silence around its words moves
boundaries well inside it (measured, docs/performance.md "Word timing files": the Haskins
sentence cropped to its words widened by 0.15 s placed 79 % of boundaries within 20 ms, the
whole recording 82 %). So:

- a recording of up to 1.5 WINDOW seconds is aligned whole, the file's words its text: the same
  alignment as `align REC --text` (its accuracy, its speed, its checks of words not in the audio);
- a longer one is aligned a window at a time (time and memory of one pass grow faster than the
  audio, english.align_windows): windows of at most WINDOW seconds of the file's words, cut in
  the middle of the widest pause between words in each window's second half, so every window
  has its own audio around its words and the cuts fall where nobody speaks;
- each word the alignment placed is checked against the file's span for it: a word whose middle
  is placed more than PLACE_TOLERANCE outside it is out of place (the file's times are not this
  recording's: another take, an offset timeline) and the file is refused rather than either
  believed. The file's times do not move a boundary: the recording places the words.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable

import numpy as np

from animatronic.align.core import SILENCE, Alignment, assemble
from animatronic.align.frontend import Word
from animatronic.align.spread import Phones, letters
from animatronic.errors import TimingError

#: Seconds of the file's words per window of a long recording (english.py's window, measured
#: there: as exact as one pass, a fraction of its time and memory).
WINDOW = 30.0
#: How far (seconds) outside its span in the file a word's middle may be placed before the file's
#: times are taken not to be this recording's. A synthesiser's or a forced aligner's word times
#: are off by tens of ms (the Festival and Haskins word files: middles at most 0.004 s outside,
#: docs/performance.md), a recogniser's own (Whisper's, no forced alignment behind them) by a few
#: hundred; a file of another take or timeline is off by more than a word lasts.
PLACE_TOLERANCE = 0.5


def windows(words: list[tuple[float, float, str]], keep: list[int], duration: float
            ) -> list[tuple[float, float, list[int]]]:
    """(start, end, indices of `keep`'s words) of each window, in time order, none overlapping.
    A recording of up to 1.5 WINDOW is one window, all of it; in a longer one, audio more than
    WINDOW / 2 from every word of the file is in no window (the file says nobody speaks there,
    and aligning it would cost the time the windows are there to bound)."""
    if duration <= 1.5 * WINDOW:
        return [(0.0, duration, list(keep))]
    out: list[tuple[float, float, list[int]]] = []
    t0, k = 0.0, 0
    while k < len(keep):
        first = words[keep[k]][0]
        lo = max(t0, first - WINDOW / 2)
        if words[keep[-1]][1] - first <= 1.5 * WINDOW:           # the rest is one window
            out.append((lo, min(duration, words[keep[-1]][1] + WINDOW / 2), keep[k:]))
            break
        j = k
        while j + 1 < len(keep) and words[keep[j + 1]][1] - first <= WINDOW:
            j += 1
        # the widest pause after a word ending in the window's second half (else after word j)
        gaps = [(words[keep[i + 1]][0] - words[keep[i]][1], i) for i in range(k, j + 1)
                if words[keep[i]][1] - first >= WINDOW / 2]
        _, cut = max(gaps) if gaps else (0.0, j)
        middle = min(duration, max(lo, (words[keep[cut]][1] + words[keep[cut + 1]][0]) / 2))
        out.append((lo, min(middle, words[keep[cut]][1] + WINDOW / 2), keep[k:cut + 1]))
        t0, k = middle, cut + 1
    return out


def align_in_spans(samples: np.ndarray, rate: int, words: list[tuple[float, float, str]],
                   per_word: list[Phones], lang: str, name: str, *,
                   progress: Callable[[float], None] | None = None, check: bool = True,
                   words_name: str | None = None, dec=None) -> Alignment:
    """The phones of `words` (each with its phones `per_word`, from the file `words_name`) in the
    recording `samples` at `rate` (`name`: where it came from); TimingError when the words are not
    in it or, `check`ed, not where the file says. `dec`: English's pocketsphinx decoder, if
    loaded already."""
    duration = len(samples) / rate
    keep = [i for i, p in enumerate(per_word) if p]
    if not keep:
        raise TimingError(f"{name}: the file's words have no phones to align")
    parts = windows(words, keep, duration)
    if lang == "en" and dec is None:          # one model load for every window
        from animatronic.align.sphinx import decoder
        dec = decoder()
    phones: list[tuple[str, float, float]] = []
    placed: list[tuple[float, float, str]] = []
    for n, (lo, hi, group) in enumerate(parts):
        piece = samples[int(lo * rate):int(np.ceil(hi * rate))]
        where = name if len(parts) == 1 else f"{name} ({lo:.2f}-{hi:.2f} s)"
        # Progress by window only: the window is decoded in one call, as `cmn batch` needs to
        # normalise over all of it (sphinx.py's decode in pieces, which reports progress as it
        # goes, placed phones otherwise on the same audio).
        if progress is not None:
            progress(n / len(parts))
        ph, sp = _align_piece(piece, rate, [words[i] for i in group], [per_word[i] for i in group],
                              lang, where, check, dec)
        phones += [(label, s + lo, e + lo) for label, s, e in ph if label != SILENCE[lang]]
        placed += [(s + lo, e + lo, w) for s, e, w in sp]
        if progress is not None:
            progress((n + 1) / len(parts))
    spans = named_as_the_file(placed, [words[i] for i in keep], lang)
    if check:
        check_places(spans, words_name or "the word timing file", name)
    return assemble(phones, [(s, e, w) for s, e, w, _ in spans], SILENCE[lang], duration, name)


def named_as_the_file(placed: list[tuple[float, float, str]], words: list[tuple[float, float, str]],
                      lang: str) -> list[tuple[float, float, str, tuple[float, float] | None]]:
    """The placed words `(start, end, name, the file's span or None)`: each matched to the
    file's word by their letters in order (the synthesis path names them as Festival reads them:
    "tre" for "3"), renamed by the file's spelling; unmatched ones keep their name, and no span."""
    a = [letters(w, lang) for *_, w in placed]
    b = [letters(w, lang) for *_, w in words]
    if len(a) == len(b):
        pairs = dict(enumerate(range(len(b))))
    else:
        pairs = {}
        for block in difflib.SequenceMatcher(None, a, b, autojunk=False).get_matching_blocks():
            pairs.update((block.a + i, block.b + i) for i in range(block.size))
    out = []
    for i, (s, e, w) in enumerate(placed):
        j = pairs.get(i)
        out.append((s, e, w, None) if j is None else (s, e, words[j][2], (words[j][0], words[j][1])))
    return out


def check_places(spans: list[tuple[float, float, str, tuple[float, float] | None]], words_name: str,
                 name: str) -> None:
    """TimingError naming the words the recording `name` has more than PLACE_TOLERANCE outside their
    spans in the file `words_name`."""
    off = [(w, s, e, span) for s, e, w, span in spans
           if span is not None and not span[0] - PLACE_TOLERANCE <= (s + e) / 2 <= span[1] + PLACE_TOLERANCE]
    if off:
        listed = ", ".join(f"{w!r} at {a:.2f}-{b:.2f} s in the file, {s:.2f}-{e:.2f} s in the audio"
                           for w, s, e, (a, b) in off[:3])
        raise TimingError(f"{words_name}: its times are not those of {name}: {listed}"
                          f"{', and more' if len(off) > 3 else ''} (more than {PLACE_TOLERANCE} s out "
                          "of place)")


def _align_piece(piece: np.ndarray, rate: int, words: list[tuple[float, float, str]],
                 per_word: list[Phones], lang: str, where: str, check: bool, dec):
    if lang == "en":
        from animatronic.align.audio import resampled
        from animatronic.align.english import align_english_words
        from animatronic.align.sphinx import RATE
        fe_words = [Word(k, w, tuple(p)) for k, ((_, _, w), p) in enumerate(zip(words, per_word))]
        return align_english_words(resampled(piece, rate, RATE), fe_words, where, check=check, dec=dec)
    from animatronic.align.core import by_synthesis
    text = " ".join(w for _, _, w in words)
    result = by_synthesis(piece, rate, text, lang, where, None, check)
    return [(s.label, s.start, s.end) for s in result.phones], result.words
