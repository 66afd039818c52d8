"""Each timed word's phones, and the phones laid over the word's span.

The words of a timing file are read by the front end as one text (numbers and abbreviations
expand as `say` expands them: "23" is "twenty three", both words inside the span of "23"). The
front end's tokens are matched back to the file's words by their letters: a word of the file is
the run of tokens whose letters spell it. A word with no phones (punctuation) keeps no phones;
its span is silence.

Inside its span a word's phones take the shares of its duration the synthesiser gives them: the
proportions of Festival's own durations for that word, so a long vowel stays longer than the
stop beside it, whatever the word's speed.
"""

from __future__ import annotations

import unicodedata

from animatronic.align.frontend import Pronounced

Phones = list[tuple[str, float]]


def letters(s: str, lang: str) -> str:
    """`s` as the letters that spell it (lower-case ASCII, accents and punctuation dropped)."""
    from animatronic.tts.festival import to_latin1
    try:
        s = to_latin1(s, lang)
    except Exception:       # a letter Festival cannot read: keep what it reads (ASCII letters)
        pass
    s = unicodedata.normalize("NFKD", s)
    return "".join(c for c in s.lower() if c.isalnum() and ord(c) < 128)


def word_phones(words: list[tuple[float, float, str]], pron: Pronounced, lang: str) -> list[Phones]:
    """The phones of each of `words` (in order), from the front end's reading of them all."""
    tokens = [letters(t, lang) for t in pron.tokens]
    phones_of_token: dict[int, Phones] = {}
    for w in pron.words:
        phones_of_token.setdefault(w.token, []).extend(w.phones)
    targets = [letters(w, lang) for _, _, w in words]
    owner: dict[int, int] = {}           # token -> index of the file's word
    j, spelled = 0, ""
    for t, spelling in enumerate(tokens):
        if not spelling:
            if t in phones_of_token and targets:
                owner[t] = min(j, len(targets) - 1)
            continue
        # skip the file's words with no letters (punctuation) and resync on a mismatch
        while j < len(targets) and not targets[j]:
            j += 1
        if j >= len(targets):
            owner[t] = len(targets) - 1
            continue
        if targets[j].startswith(spelled + spelling):
            spelled += spelling
            owner[t] = j
            if spelled == targets[j]:
                j, spelled = j + 1, ""
            continue
        # the front end split or changed the word: look ahead for a word this token starts
        ahead = next((k for k in range(j + 1, min(j + 4, len(targets))) if targets[k].startswith(spelling)), None)
        if ahead is not None and not spelled:
            j = ahead
        owner[t] = j
        spelled += spelling
        if j < len(targets) and len(spelled) >= len(targets[j]):
            j, spelled = j + 1, ""
    out: list[Phones] = [[] for _ in words]
    for t in sorted(phones_of_token):
        if t in owner:
            out[owner[t]].extend(phones_of_token[t])
    return out


def spread(words: list[tuple[float, float, str]], per_word: list[Phones]) -> list[tuple[str, float, float]]:
    """The phones of each word over its span, in the synthesiser's proportions."""
    out = []
    for (start, end, _), phones in zip(words, per_word):
        phones = [(label, d) for label, d in phones if label not in ("pau", "#", "h#")]
        if not phones or end <= start:
            continue
        total = sum(d for _, d in phones)
        weights = [d / total if total > 0 else 1 / len(phones) for _, d in phones]
        t = start
        for k, ((label, _), w) in enumerate(zip(phones, weights)):
            e = end if k == len(phones) - 1 else t + w * (end - start)
            out.append((label, t, e))
            t = e
    return out
