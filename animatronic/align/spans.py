"""Word timings + the audio: each stretch of words aligned to the recording inside its own span.

The words of a timing file are cut into stretches at the pauses between them (and at most
STRETCH_WORDS words each); each stretch is aligned to the audio between its first word's start
and its last word's end, widened by MARGIN (the file's times are a recogniser's or a
synthesiser's, a few tens of ms off), never into the next stretch. So the file's times bound the
alignment and a long recording is aligned piece by piece. Words that are not in their span's
audio are an error, as for a text that does not match its recording.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from animatronic.align.core import SILENCE, Alignment, assemble
from animatronic.align.frontend import Word
from animatronic.align.spread import Phones

MARGIN = 0.15
PAUSE = 0.15
STRETCH_WORDS = 12


def stretches(words: list[tuple[float, float, str]], per_word: list[Phones]) -> list[list[int]]:
    """Indices of the words with phones, grouped at pauses."""
    groups: list[list[int]] = []
    for i, ((s, e, _), phones) in enumerate(zip(words, per_word)):
        if not phones:
            continue
        if groups and s - words[groups[-1][-1]][1] < PAUSE and len(groups[-1]) < STRETCH_WORDS:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def align_in_spans(samples: np.ndarray, rate: int, words: list[tuple[float, float, str]],
                   per_word: list[Phones], lang: str, name: str, *,
                   progress: Callable[[float], None] | None = None, check: bool = True) -> Alignment:
    duration = len(samples) / rate
    groups = stretches(words, per_word)
    phones: list[tuple[str, float, float]] = []
    spans: list[tuple[float, float, str]] = []
    for g, group in enumerate(groups):
        prev_end = words[groups[g - 1][-1]][1] if g else 0.0
        next_start = words[groups[g + 1][0]][0] if g + 1 < len(groups) else duration
        lo = max(0.0, words[group[0]][0] - MARGIN, (prev_end + words[group[0]][0]) / 2 if g else 0.0)
        hi = min(duration, words[group[-1]][1] + MARGIN,
                 (words[group[-1]][1] + next_start) / 2 if g + 1 < len(groups) else duration)
        if hi - lo < 0.03:
            continue
        piece = samples[int(lo * rate):int(np.ceil(hi * rate))]
        where = f"{name} ({lo:.2f}-{hi:.2f} s)"
        ph, sp = _align_piece(piece, rate, [words[i] for i in group], [per_word[i] for i in group], lang,
                              where, check)
        phones += [(label, s + lo, e + lo) for label, s, e in ph if label != SILENCE[lang]]
        spans += [(s + lo, e + lo, w) for s, e, w in sp]
        if progress is not None:
            progress((g + 1) / len(groups))
    return assemble(phones, spans, SILENCE[lang], duration)


def _align_piece(piece: np.ndarray, rate: int, words: list[tuple[float, float, str]],
                 per_word: list[Phones], lang: str, where: str, check: bool = True):
    if lang == "en":
        from animatronic.align.audio import resampled
        from animatronic.align.english import align_english_words
        from animatronic.align.sphinx import RATE
        fe_words = [Word(k, w, tuple(p)) for k, ((_, _, w), p) in enumerate(zip(words, per_word))]
        ph, sp = align_english_words(resampled(piece, rate, RATE), fe_words, where, check=check)
        # the span's words by the file's spelling ("23", not "twenty")
        return ph, [(s, e, words[k][2]) for k, (s, e, _) in enumerate(sp)] if len(sp) == len(words) else sp
    from animatronic.align.core import by_synthesis
    text = " ".join(w for _, _, w in words)
    result = by_synthesis(piece, rate, text, lang, where, None, check)
    return [(s.label, s.start, s.end) for s in result.phones], result.words
