"""English forced alignment and phone recognition with pocketsphinx (its wheel ships the model).

    aligned = align_words(samples16k, words, name)

The text's words come from the front end (frontend.py): a word the CMU dictionary knows keeps its
dictionary pronunciations (pocketsphinx picks among the variants, "was" W AA Z / W AH Z, by the
audio), any other word is added with the front end's own pronunciation (never an unknown word).
Pocketsphinx aligns in two passes (words, then phones and states inside them) on 10 ms frames; the
boundaries it reports are frame starts. The phones come back in ARPAbet and are returned in the
parameter set's labels (Festival's radio set: the same symbols, lower case; silence `pau`).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from animatronic.align.accents import VOWELS, british
from animatronic.align.frontend import Word
from animatronic.errors import TimingError

RATE = 16000
FRAME = 0.01          # seconds per pocketsphinx frame (its default frame rate, 100 per second)

#: Festival radio phones -> ARPAbet (the acoustic model's phones); the others are the same symbol.
RADIO_TO_ARPABET = {"ax": "AH", "axr": "ER", "dx": "T", "el": "L", "em": "M", "en": "N", "nx": "N",
                    "hv": "HH", "h#": "SIL", "pau": "SIL", "brth": "SIL"}
ARPABET = frozenset("AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K L M N NG OW OY P R S SH "
                    "T TH UH UW V W Y Z ZH".split())
SILENCE = "pau"
_KEY = re.compile(r"[^a-z0-9'_-]+")


@dataclass(frozen=True)
class Aligned:
    """Phones `(label, start, end)`; words `(start, end, index into the input words, acoustic
    score per frame)` (pocketsphinx's score units: log base 1.0001, scaled down)."""

    phones: list[tuple[str, float, float]]
    words: list[tuple[float, float, int, float]]
    score_per_frame: float
    frames: int
    silences: list[tuple[float, float, float]]   # (start, end, score per frame) of each pause
    #: The forced score per frame of each phone of `phones` (nan for a pause): confidence.py's
    #: edge checks judge a text's first and last phones (empty when not recorded).
    phone_scores: tuple[float, ...] = ()


def decoder(**options: object):
    """A pocketsphinx decoder for alignment (no language model), logging off."""
    from pocketsphinx import Decoder
    return Decoder(**{"lm": None, "loglevel": "FATAL", "bestpath": False, **options})


#: Digital silence: a run of at least this many exact zeros (1 ms at 16 kHz; a real recording's
#: zero crossings are single samples, its pauses hold the microphone's noise).
ZERO_RUN = 16
#: ... is given a noise floor this far below the speech's RMS level (a quiet studio recording's).
NOISE_FLOOR_DB = -60.0


def to_pcm16(samples: np.ndarray) -> bytes:
    """16-bit PCM for pocketsphinx, digital silence given a noise floor (`fill_digital_silence`)."""
    return fill_digital_silence((np.clip(samples, -1.0, 1.0) * 32767.0).astype("<i2")).tobytes()


def fill_digital_silence(pcm: np.ndarray) -> np.ndarray:
    """`pcm` (int16) with every run of ZERO_RUN or more exact zeros replaced by Gaussian noise
    NOISE_FLOOR_DB below the speech's RMS (a fixed seed: the same audio aligns the same way).

    Synthesised speech (espeak-ng, Festival, most TTS) pauses in exact zeros, which no microphone
    records: the filterbank's log energy of a zero frame is the floor of the arithmetic, the
    model's silence was trained on room noise, and the utterance's cepstral mean (the model
    normalises by the whole utterance's) and the noise estimate are dragged by those frames.
    Measured (docs/performance.md): espeak-ng sentences that found no path through their words
    did; real recordings hold no such runs and are unchanged."""
    zero = np.concatenate([[False], pcm == 0, [False]])
    edges = np.flatnonzero(zero[1:] != zero[:-1])
    starts, ends = edges[0::2], edges[1::2]
    long = (ends - starts) >= ZERO_RUN
    if not long.any():
        return pcm
    voiced = pcm[pcm != 0].astype(np.float64)
    rms = float(np.sqrt(np.mean(voiced ** 2))) if voiced.size else 0.0
    sigma = max(rms * 10.0 ** (NOISE_FLOOR_DB / 20.0), 1.0)
    out = pcm.copy()
    rng = np.random.default_rng(0)
    for a, b in zip(starts[long], ends[long]):
        out[a:b] = np.clip(np.round(rng.normal(0.0, sigma, b - a)), -32768, 32767).astype(np.int16)
    return out


def arpabet(phones: tuple[tuple[str, float], ...]) -> list[str]:
    out = []
    for label, _ in phones:
        sym = RADIO_TO_ARPABET.get(label, label.upper())
        if sym != "SIL" and sym in ARPABET:
            out.append(sym)
    return out


#: Give each word its British pronunciation as a variant too (accents.py).
ACCENTS = True


def pronunciations(dec, key: str) -> list[str]:
    """The dictionary word `key`'s pronunciations: `key`, `key(2)`, `key(3)`... (pocketsphinx's
    alternates, among which the alignment picks by the audio)."""
    out: list[str] = []
    while (have := dec.lookup_word(key if not out else f"{key}({len(out) + 1})")) is not None:
        out.append(have)
    return out


def add_variant(dec, key: str, phones: tuple[str, ...], occurrence: int) -> str:
    """The dictionary word to align word number `occurrence` of the text as: `key` when `phones`
    is among its pronunciations already, else a word of this occurrence's own (`key__N`, as the
    front end's words are) with `key`'s pronunciations and `phones` as one more. Its own, not
    `key`'s: the variant belongs to this place in the text (a final r is dropped before a
    consonant, not before a vowel: accents.py)."""
    have = pronunciations(dec, key)
    pron = " ".join(phones)
    if pron in have:
        return key
    own = key if key.endswith(f"__{occurrence}") else f"{key}__{occurrence}"
    if own != key:
        if not pronunciations(dec, own):      # (a window of a long text may have made it)
            for n, p in enumerate(have, 1):
                dec.add_word(own if n == 1 else f"{own}({n})", p, update=False)
        have = pronunciations(dec, own)
        if pron in have:
            return own
    dec.add_word(f"{own}({len(have) + 1})", pron, update=True)
    return own


def align_words(samples: np.ndarray, words: list[Word], name: str,
                progress: Callable[[float], None] | None = None, dec=None, **options: object) -> Aligned:
    """Align the 16 kHz `samples` to `words` (their order). TimingError naming `name` when the
    alignment does not reach the end of the text. `progress(fraction)` is called as it goes."""
    dec = decoder(**options) if dec is None else dec
    keys = []
    firsts = [next(iter(arpabet(w.phones)), None) for w in words]
    accent = (british([w.name for w in words], [f in VOWELS for f in firsts[1:]] + [False])
              if ACCENTS else [None] * len(words))
    for i, word in enumerate(words):
        key = _KEY.sub("", word.name.lower()) or f"w{i}"
        if dec.lookup_word(key) is None:
            pron = arpabet(word.phones)
            if not pron:
                continue
            key = f"{key}__{i}"
            dec.add_word(key, " ".join(pron), update=True)
        if accent[i] is not None:
            key = add_variant(dec, key, accent[i], i)
        keys.append((key, i))
    if not keys:
        raise TimingError(f"{name}: the text has no words to align")
    pcm = to_pcm16(samples)
    try:
        dec.set_align_text(" ".join(k for k, _ in keys))
        _decode(dec, pcm, progress, 0.0)
        dec.set_alignment()
        _decode(dec, pcm, progress, 0.5)
        alignment = dec.get_alignment()
    except (RuntimeError, ValueError):
        # pocketsphinx's only word: "Failed to ..." when no path through the text survives
        raise TimingError(f"{name}: the text could not be aligned to the audio (no path through "
                          "its words survives): the text does not match the audio") from None
    if alignment is None:
        raise TimingError(f"{name}: the text could not be aligned to the audio")
    return _read(alignment, keys, dec.n_frames(), name)


def _decode(dec, pcm: bytes, progress: Callable[[float], None] | None, base: float) -> None:
    """One pass over the whole utterance, in one call: `progress(base)` as it starts,
    `progress(base + 0.5)` when it is done.

    Fed in pieces (to report progress as it goes), pocketsphinx places other phones: its
    cepstral mean is the whole utterance's only when the utterance comes in one call (measured,
    docs/performance.md: the MOCHA recording repeated ten times, 76.1 % of boundaries within
    20 ms in one call, 72.3 % in 10 s pieces). Recordings long enough to want finer progress
    are aligned a window at a time (english.align_windows), which reports each window."""
    if progress is not None:
        progress(base)
    dec.start_utt()
    dec.process_raw(pcm, full_utt=True)
    dec.end_utt()
    if progress is not None:
        progress(base + 0.5)


def _read(alignment, keys: list[tuple[str, int]], frames: int, name: str) -> Aligned:
    phones: list[tuple[str, float, float]] = []
    phone_scores: list[float] = []
    words: list[tuple[float, float, int]] = []
    k = 0
    score = 0
    speech_frames = 0
    silences: list[tuple[float, float, float]] = []
    for w in alignment:
        base = re.sub(r"\(\d+\)$", "", w.name)
        start, end = w.start * FRAME, (w.start + w.duration) * FRAME
        if k < len(keys) and base == keys[k][0]:
            words.append((start, end, keys[k][1], w.score / max(w.duration, 1)))
            k += 1
            for p in w:
                label = "pau" if p.name == "SIL" else p.name.lower()
                phones.append((label, p.start * FRAME, (p.start + p.duration) * FRAME))
                phone_scores.append(p.score / max(p.duration, 1) if label != SILENCE else float("nan"))
            score += w.score
            speech_frames += w.duration
        else:   # silence or a filler the aligner inserted between words
            phones.append((SILENCE, start, end))
            phone_scores.append(float("nan"))
            silences.append((start, end, w.score / max(w.duration, 1)))
    if k != len(keys):
        raise TimingError(f"{name}: the alignment ended before the text did "
                          f"({k} of {len(keys)} words placed): the text does not match the audio")
    return Aligned(phones, words, score / max(speech_frames, 1), frames, silences, tuple(phone_scores))


#: The phone loop's settings beyond pocketsphinx's own: none (its defaults measured best,
#: docs/performance.md).
PHONE_LOOP: dict = {}


def recognize_phones(samples: np.ndarray, name: str,
                     progress: Callable[[float], None] | None = None) -> list[tuple[str, float, float]]:
    """Phones recognised with the model's phone language model (no text): (label, start, end)."""
    import os

    from pocketsphinx import get_model_path
    dec = decoder(allphone=os.path.join(get_model_path(), "en-us", "en-us-phone.lm.bin"), **PHONE_LOOP)
    _decode(dec, to_pcm16(samples), None if progress is None else (lambda f: progress(2 * f)), 0.0)
    out = []
    for seg in dec.seg() or ():        # None when the decoder found no hypothesis (a click)
        label = seg.word
        start, end = seg.start_frame * FRAME, (seg.end_frame + 1) * FRAME
        if label in ("SIL", "<sil>", "<s>", "</s>", "+NSN+", "+SPN+") or label.startswith("+"):
            out.append((SILENCE, start, end))
        elif label in ARPABET:
            out.append((label.lower(), start, end))
    if not out:
        raise TimingError(f"{name}: no phones were recognised in the audio")
    return out
