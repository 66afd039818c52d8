"""Pronunciation variants of another accent for English alignment: British English, by espeak-ng.

    british(["of", "hot", "car"])   # -> [("AA", "V"), ("HH", "AA", "T"), ("K", "AA")]

The acoustic model's dictionary (CMUdict) is General American: "of" only AH V, "car" K AA R,
"map" M AE P. A British voice or speaker says /ɒv/, /kɑː/, [map], and the word scores far below
the recording's other words or the alignment finds no path at all (docs/performance.md, "British
English"). Each word is therefore also given the pronunciation espeak-ng's British English voice
(`en`, the voice its command line speaks by default; the library knows it by that name) gives it,
from espeak-ng's own lexicon and letter-to-sound rules, as a dictionary alternative (`word(2)`):
pocketsphinx then picks, word by word, the variant the audio says (sphinx.align_words).

espeak-ng spells both accents with the same phoneme mnemonics (its en-us table changes how they
sound): `A@` is /ɑː/ in en and /ɑɹ/ in en-us. The shipped espeak-en phone set
(config/phonesets/espeak-en.yaml) maps them as General American; BRITISH below gives the values
that differ in British English, in the radio labels sphinx.arpabet turns into ARPAbet. A word with
a phoneme neither knows (a word espeak-ng reads as another language) gets no variant.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

#: espeak-ng's British voice (file gmw/en; `en-gb` is its language code, which the library's
#: SetVoiceByName does not resolve).
VOICE = "en"

#: espeak-ng en phonemes whose British value differs from espeak-en.yaml's General American one
#: (radio labels; ARPAbet has no /ɒ/, /ɜː/ without r, or centring diphthongs, so each is the
#: nearest ARPAbet vowel, or vowel + schwa):
BRITISH: dict[str, tuple[str, ...]] = {
    # TRAP: British [a] is open, as open as the model's AA; General American /æ/ is raised
    "a": ("aa",),
    # non-rhotic: START /ɑː/, NORTH-FORCE /ɔː/, SQUARE /ɛː/, NEAR /ɪə/, CURE /ʊə/, lettER /ə/,
    # fire /aɪə/, hour /aʊə/: the r of espeak-en.yaml's vowel + r is not said
    "A@": ("aa",),
    "O@": ("ao",),
    "o@": ("ao",),
    "e@": ("eh",),
    "i@": ("ih", "ax"),
    "i@3": ("ih", "ax"),
    "U@": ("uh", "ax"),
    "3": ("ax",),
    # NURSE /ɜː/ without r: its first two formants are General American ER's, the third is not
    # lowered; of the vowels without r, UH's F1-F2 are nearest (RP /ɜː/ 478, 1436 Hz, Deterding
    # 1997; American /ʊ/ 469, 1122 Hz, /ʌ/ 623, 1200 Hz, Hillenbrand et al. 1995, men)
    "3:": ("uh",),
    "aI@": ("ay", "ax"),
    "aI3": ("ay", "ax"),
    "aU@": ("aw", "ax"),
    # linking r: said only before a vowel, and a word alone has none after it
    "r-": (),
}


def british(words: Sequence[str]) -> list[tuple[str, ...] | None]:
    """Each word's British pronunciation in ARPAbet (None: none to give: espeak-ng or its data
    missing, a phoneme without a label, or a word with no phonemes)."""
    missing = [w for w in dict.fromkeys(words) if w not in _cache]
    if missing:
        if len(_cache) > CACHE:     # a long-running head meets new words forever
            _cache.clear()
        from animatronic.errors import TTSError
        from animatronic.tts import espeak
        try:
            spelled = espeak.phonemes(missing, VOICE)
        except (TTSError, OSError):
            spelled = [[] for _ in missing]
        for word, mnemonics in zip(missing, spelled):
            _cache[word] = _arpabet(tuple(mnemonics))
    return [_cache[w] for w in words]


#: word -> its British ARPAbet (None: none); espeak-ng's answer for a word does not change.
_cache: dict[str, tuple[str, ...] | None] = {}
CACHE = 50000


@functools.lru_cache(maxsize=1)
def _phoneset():
    from animatronic.timings.phonesets import load_phoneset
    return load_phoneset("espeak-en")


def _arpabet(mnemonics: tuple[str, ...]) -> tuple[str, ...] | None:
    from animatronic.align.sphinx import arpabet
    radio: list[str] = []
    for m in mnemonics:
        labels = BRITISH.get(m)
        if labels is None:
            labels = _phoneset().labels_for(m)
            if labels is None:
                return None
        radio += labels
    phones = arpabet(tuple((label, 0.0) for label in radio))
    return tuple(phones) or None
