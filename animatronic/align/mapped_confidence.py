"""Is each word in the recording? A second word check for alignment by synthesis, on the English model.

    scores = word_scores(samples, rate, labels, edges, words)    # per frame, one per word (or None)
    bad = unsaid(scores)                                          # the words the audio does not say

No acoustic model of Italian is packaged, but pocketsphinx's US English one (its wheel ships it)
knows sounds near most of Italian's. Each of the text's phones (Festival's Italian set,
config/params/it.yaml) is mapped to its nearest ARPAbet phone (ARPABET below), and each word the
alignment by synthesis placed is scored by the model over its span as placed: the acoustic score
per 10 ms frame of the word's mapped phones forced onto those frames (pauses allowed at its
ends). Pocketsphinx scores each frame against that frame's best-scoring state, so the score is
already one against the freest competitor. A word the recording says scores about as its
neighbours do; one it does not say forces the wrong sounds onto them, or finds no path at all
(its phones do not fit the frames: -inf).

The English model fits Italian (and Festival's diphone voices) imperfectly, and every word of a
recording sits lower than an English word would (a recording's median word -30 to -60), so the
bound is relative to the recording's own words, MAX_DROP below their median, as english.py's
floors are for voices the model fits badly. English's confidence.py subtracts a free phone
loop's score over the same frames; here that caught no more replaced words at the same bound and
took three times as long (docs/performance.md, "A text the recording does not say", which has
the bound swept).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import numpy as np

#: Festival's Italian phones -> the nearest ARPAbet phones of pocketsphinx's en-us model. Vowels
#: by quality (Italian's closed e and o are monophthongs; English's nearest are the diphthongs EY
#: and OW, nearer than EH and AO, which are the open E and O); stress is not marked (the model's
#: phones have none). Consonants by place and manner: the trill r has no English counterpart (R,
#: the nearest approximant), the palatal nasal and lateral (J: "gn", L: "gli") are their
#: alveolar with a glide, the affricates ts dz are two phones, the labiodental nasal nf (before f
#: v) is M. The silence `#` is not mapped (a word holds none).
ARPABET: dict[str, tuple[str, ...]] = {
    "a": ("AA",), "a1": ("AA",), "e": ("EY",), "e1": ("EY",), "E": ("EH",), "E1": ("EH",),
    "i": ("IY",), "i1": ("IY",), "o": ("OW",), "o1": ("OW",), "O": ("AO",), "O1": ("AO",),
    "u": ("UW",), "u1": ("UW",), "j": ("Y",), "w": ("W",),
    "p": ("P",), "b": ("B",), "m": ("M",), "f": ("F",), "v": ("V",), "nf": ("M",),
    "t": ("T",), "d": ("D",), "s": ("S",), "z": ("Z",), "ts": ("T", "S"), "dz": ("D", "Z"),
    "k": ("K",), "g": ("G",), "n": ("N",), "r": ("R",), "ng": ("NG",), "J": ("N", "Y"),
    "l": ("L",), "L": ("L", "Y"), "tS": ("CH",), "S": ("SH",), "dZ": ("JH",), "Z": ("ZH",),
}

#: Below the recording's median word score by more than this (pocketsphinx's units per frame),
#: a word is not in the recording: on the tuning set (docs/performance.md, "A text the recording
#: does not say") 40 is the smallest bound of those swept (25-50) that refuses no right text;
#: right words fell up to 33 below the median ("tre", "mentre" with their trilled r), words
#: replaced 20-55 below or had no path.
MAX_DROP = 45.0
#: Words shorter than this (s) are not judged: a few frames score loosely (a right "in" of
#: 0.15 s fell 43 below its recording's median).
MIN_WORD = 0.2
#: Fewer judged words than this give no median to stand on: nothing is refused.
MIN_WORDS = 3
#: Beams far wider than pocketsphinx's defaults (1e-48, 1e-48, 7e-29): right words forced onto
#: their spans in noise (10 dB SNR) found no path at the defaults ("bisogna", "soprattutto")
#: and at 1e-80 ("impermeabile", "mentre"); one word on its own frames is cheap to search.
BEAMS = {"beam": 1e-200, "pbeam": 1e-200, "wbeam": 1e-180}
#: How far (s) a word's side that meets a pause is searched into the pause: the espeak-ng voice's
#: first word ("abbiamo") fell 93-109 below its recording's median as placed.
PAUSE_SLACK = 0.1
#: The frames each of the model's phones takes at the least (its three states).
MIN_FRAMES = 3
RATE = 16000
HOP = 160
WINDOW = 410


def variants(phones: list[str]) -> list[list[str]]:
    """Other pronunciations the aligner may choose: Italian's tapped r as the model's D (its
    flap, as in "ladder"), every R of the word at once."""
    return [[("D" if p == "R" else p) for p in phones]] if "R" in phones else []


def pronunciation(labels: Sequence[str]) -> list[str]:
    """The ARPAbet phones of a word's Italian phones (unmapped labels, silences, dropped). A
    geminate of a phone mapped to several (Festival's "gn" J J, "zz" ts ts) is its first part
    long and its glide or release once: N N Y, T T S."""
    out: list[str] = []
    for i, label in enumerate(labels):
        phones = ARPABET.get(label, ())
        if len(phones) > 1 and i + 1 < len(labels) and labels[i + 1] == label:
            phones = phones[:-1]
        out.extend(phones)
    return out


def word_scores(samples: np.ndarray, rate: int, labels: Sequence[str], edges: np.ndarray,
                words: Sequence[tuple[str, int, int]], dec=None) -> list[float | None]:
    """Each word's forced acoustic score per 10 ms frame (None: not judged; -inf: its phones
    have no path through its frames): `labels` the phones, `edges` their len(labels)+1
    boundaries (s) in the recording `samples` at `rate` Hz, `words` (text, first phone, last
    phone); `dec` a decoder made with BEAMS (else the process's own, made once)."""
    if dec is None:
        with _LOCK:
            return word_scores(samples, rate, labels, edges, words, _decoder())
    from animatronic.align.audio import resampled
    from animatronic.align.sphinx import to_pcm16
    x = np.asarray(samples, dtype=np.float32)
    x = resampled(x, rate, RATE) if rate != RATE else x
    pcm = np.frombuffer(to_pcm16(x), dtype="<i2")
    n_frames = max(1, (len(pcm) - WINDOW) // HOP + 1)
    logmath = dec.get_logmath()
    # the whole recording's cepstral mean (features only, no search), put back before each
    # word, so every word is normalised as the recording is (a word's own mean would take its
    # vowel's colour away)
    dec.set_align_text("<sil>")     # the decoder needs a search to start an utterance
    dec.start_utt()
    dec.process_raw(pcm.tobytes(), no_search=True, full_utt=True)
    dec.end_utt()
    cmn = dec.get_cmn()
    in_words = {k for _w, first, last in words for k in range(first, last + 1)}
    out: list[float | None] = []
    for _text, first, last in words:
        t0, t1 = float(edges[first]), float(edges[last + 1])
        phones = pronunciation(labels[first:last + 1])
        if t1 - t0 < MIN_WORD or not phones:
            out.append(None)
            continue
        # a side that meets a pause (a phone of no word) is searched PAUSE_SLACK into it: the
        # synthesis path places a word's edge at a pause less surely than between words, and
        # the forced search may take the pause's frames as silence
        if first > 0 and first - 1 not in in_words:
            t0 = max(float(edges[first - 1]), t0 - PAUSE_SLACK)
        if last + 1 < len(labels) and last + 1 not in in_words:
            t1 = min(float(edges[last + 2]), t1 + PAUSE_SLACK)
        f0 = int(round(t0 * RATE / HOP))
        f1 = min(int(round(t1 * RATE / HOP)), n_frames)
        if f1 - f0 < MIN_FRAMES * len(phones):
            # the word's phones do not fit its frames: the recording has no room for them
            out.append(-np.inf)
            continue
        # keyed by the pronunciation: a decoder given again (the benchmarks) has it already
        key = "it_" + "_".join(phones).lower()
        if dec.lookup_word(key) is None:
            dec.add_word(key, " ".join(phones), update=True)
            for n, variant in enumerate(variants(phones), start=2):
                dec.add_word(f"{key}({n})", " ".join(variant), update=True)
        forced = _forced(dec, pcm[f0 * HOP:(f1 - 1) * HOP + WINDOW].tobytes(), cmn, logmath, key)
        out.append(-np.inf if forced is None else forced / (f1 - f0))
    dec.set_cmn(cmn)
    return out


_LOCK = threading.Lock()     # one decoder, one utterance at a time (serve's and a head's threads)
_DECODER = []


def _decoder():
    """The process's decoder for this check, made on first use (loading the model takes 0.2 s; a
    head or serve process aligning many replies loads it once). Its dictionary grows by the
    pronunciations scored, each added once."""
    if not _DECODER:
        from animatronic.align.sphinx import decoder
        _DECODER.append(decoder(**BEAMS))
    return _DECODER[0]


def _forced(dec, piece: bytes, cmn: str, logmath, key: str) -> float | None:
    """The summed acoustic score of the word `key` forced onto `piece`, pauses allowed at its
    ends (None: no path)."""
    try:
        dec.set_align_text(key)
        dec.set_cmn(cmn)
        dec.start_utt()
        dec.process_raw(piece, full_utt=True)
        dec.end_utt()
        segs = list(dec.seg() or [])
    except (RuntimeError, ValueError):
        return None
    if not segs:
        return None
    return float(sum(logmath.log(max(s.ascore, 1e-300)) for s in segs))


def unsaid(scores: Sequence[float | None], max_drop: float | None = None) -> list[int]:
    """The positions of the words scored more than `max_drop` (default MAX_DROP) below the
    median judged word, or with no path at all."""
    max_drop = MAX_DROP if max_drop is None else max_drop
    judged = [s for s in scores if s is not None]
    if len(judged) < MIN_WORDS:
        return []
    floor = float(np.median(judged)) - max_drop
    return [k for k, s in enumerate(scores) if s is not None and (s < floor or s == -np.inf)]
