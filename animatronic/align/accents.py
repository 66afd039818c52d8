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
import threading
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
    # non-rhotic: START /ɑː/, NORTH-FORCE /ɔː/, SQUARE /ɛː/, NEAR /ɪə/, CURE /ʊə/, fire /aɪə/,
    # hour /aʊə/: the r of espeak-en.yaml's vowel + r is not said. Not lettER (`3`, unstressed
    # /ə/): as AH it let an added "letter" through on a real recording and gained nothing on the
    # British voice's sentences (docs/performance.md, "British English"); the model's unstressed
    # ER stays.
    "A@": ("aa",),
    "O@": ("ao",),
    "o@": ("ao",),
    "e@": ("eh",),
    "i@": ("ih", "ax"),
    "i@3": ("ih", "ax"),
    "U@": ("uh", "ax"),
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


#: espeak-ng's General American voice, whose spelling of the same word is the comparison.
AMERICAN_VOICE = "en-us"
#: en-us phonemes whose value differs from espeak-en.yaml's: BATH's `aa` is /æ/ in en-us (its
#: phoneme table), the map's aa being British.
AMERICAN: dict[str, tuple[str, ...]] = {"aa": ("ae",)}


def british(words: Sequence[str], before_vowel: Sequence[bool] | None = None) -> list[tuple[str, ...] | None]:
    """Each word's British pronunciation in ARPAbet where the accents differ in it (None: they do
    not, or there is none to give: espeak-ng or its data missing, a phoneme without a label).
    `before_vowel[i]`: the next word begins with a vowel.

    "The accents differ" is read off espeak-ng itself: its en voice's spelling of the word in
    British values against its en-us voice's spelling in General American ones ("map" m a p in
    both, M AA P against M AE P; "of" 0 v against V v). A word both say alike ("elephant") gets
    no variant: espeak-ng's lexicon differing from CMUdict's in a reduced vowel is not an accent,
    and every variant is one more way for a word the audio does not say to fit it.

    Linking r: a British speaker drops a word's final r before a consonant or a pause, but says
    it before a vowel ("for us" /fɔːrʌs/, as espeak-ng's en voice does in a sentence: `r-`), so
    there the British word keeps the American final R (and is then often the same word)."""
    missing = [w for w in dict.fromkeys(words) if w not in _cache]
    if missing:
        if len(_cache) > CACHE:     # a long-running head meets new words forever
            _cache.clear()
        from animatronic.errors import TTSError
        from animatronic.tts import espeak
        try:
            gb = espeak.phonemes(missing, VOICE)
            us = espeak.phonemes(missing, AMERICAN_VOICE)
        except (TTSError, OSError):
            gb = us = [[] for _ in missing]
        for word, g, u in zip(missing, gb, us):
            _cache[word] = (_arpabet(tuple(g), BRITISH), _arpabet(tuple(u), AMERICAN))
    out: list[tuple[str, ...] | None] = []
    for i, word in enumerate(words):
        gb_word, us_word = _cache[word]
        if (gb_word and us_word and before_vowel is not None and before_vowel[i]
                and us_word[-1] == "R" and gb_word[-1] != "R"):
            gb_word = gb_word + ("R",)
        out.append(gb_word if gb_word != us_word else None)
    return out


def warm() -> None:
    """Load espeak-ng and its two voices in the background, once per process: on a first call
    that is most of british()'s cost (0.1-0.3 s), which then overlaps the caller's own loading
    (Festival reading the text, the acoustic model); espeak-ng's lock orders the two."""
    global _warming
    if _warming is None:
        _warming = threading.Thread(target=_load_voices, name="animatronic-accents", daemon=True)
        _warming.start()


def _load_voices() -> None:
    from animatronic.errors import TTSError
    from animatronic.tts import espeak
    try:
        espeak.phonemes(["a"], VOICE)
        espeak.phonemes(["a"], AMERICAN_VOICE)
    except (TTSError, OSError):
        pass        # british() then finds the same and gives no variants


_warming: threading.Thread | None = None
#: word -> (British, American) ARPAbet (None: none); espeak-ng's answer does not change.
_cache: dict[str, tuple[tuple[str, ...] | None, tuple[str, ...] | None]] = {}
CACHE = 50000
#: ARPAbet's vowels (linking r comes before these).
VOWELS = frozenset("AA AE AH AO AW AY EH ER EY IH IY OW OY UH UW".split())


@functools.lru_cache(maxsize=1)
def _phoneset():
    from animatronic.timings.phonesets import load_phoneset
    return load_phoneset("espeak-en")


def _arpabet(mnemonics: tuple[str, ...], accent: dict[str, tuple[str, ...]]) -> tuple[str, ...] | None:
    """`mnemonics` in ARPAbet, `accent`'s values where it has them, else espeak-en.yaml's."""
    from animatronic.align.sphinx import arpabet
    radio: list[str] = []
    for m in mnemonics:
        labels = accent.get(m)
        if labels is None:
            labels = _phoneset().labels_for(m)
            if labels is None:
                return None
        radio += labels
    phones = arpabet(tuple((label, 0.0) for label in radio))
    return tuple(phones) or None
