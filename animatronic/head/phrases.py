"""Where a long reply is cut into the parts the head prepares one after another (head/chain.py).

A reply's first frame waits for its first part only, so the first part is short: the first
sentence (with the next ones while it has fewer than `MIN_FIRST_WORDS` words), or, when that
sentence is long, its first clause (up to a comma, semicolon, colon or
dash). The rest is cut at sentence ends and gathered into parts of about `PART_WORDS` words:
fewer parts are fewer Festival requests and fewer joins, and a part is prepared in a small
fraction of the time the one before it takes to speak. Cuts are only where speech pauses anyway
(a sentence end, a clause's punctuation), since each part is synthesised as an utterance of its
own and so starts and ends with a pause.
"""

from __future__ import annotations

import re

#: A first sentence longer than this (words) is cut at its first clause boundary.
FIRST_WORDS = 16
#: A first clause has at least this many words (a lone "Sì," is no phrase to start on).
MIN_CLAUSE_WORDS = 3
#: A first part has at least this many words: short opening sentences ("Sì. Certo.") are joined
#: to the next, since the next part's phones reach about a second back into the part before
#: (docs/performance.md, long replies) and must be known before that much of it has played.
MIN_FIRST_WORDS = 4
#: Later parts gather sentences up to about this many words.
PART_WORDS = 40

# A sentence ends at . ! ? ... (and a closing quote or bracket after it) followed by white space
# and what starts a sentence: an abbreviation's full stop before a lower-case word ("ecc. e")
# does not cut.
_SENTENCE_END = re.compile(r"(?<=[.!?\u2026])[\"'\u00bb\u201d)\]]*\s+(?=[\"'\u00ab\u201c(\[]*[A-Z\u00c0-\u00de0-9])")
_CLAUSE_END = re.compile(r"(?<=[,;:])\s+|\s+(?=[\u2013\u2014-]\s)")


def _words(text: str) -> int:
    return len(text.split())


def sentences(text: str) -> list[str]:
    """The text's sentences, in order, each with its own punctuation; blank lines also cut."""
    out: list[str] = []
    for paragraph in re.split(r"\n\s*\n", text):
        out += [s.strip() for s in _SENTENCE_END.split(paragraph.strip()) if s.strip()]
    return out


def first_clause(sentence: str) -> tuple[str, str] | None:
    """(first clause, the rest) of a long sentence, or None where it has no boundary that leaves
    a clause of MIN_CLAUSE_WORDS words and a rest."""
    for m in _CLAUSE_END.finditer(sentence):
        head, rest = sentence[:m.start()].strip(), sentence[m.end():].strip()
        if _words(head) >= MIN_CLAUSE_WORDS and rest:
            return head, rest
    return None


def split_reply(text: str) -> list[str]:
    """The parts to prepare one after another; one part for a reply short enough to speak at once."""
    parts = sentences(text)
    if not parts:
        return [text]
    while len(parts) > 1 and _words(parts[0]) < MIN_FIRST_WORDS:
        parts[0:2] = [f"{parts[0]} {parts[1]}"]
    first = parts[0]
    if _words(first) > FIRST_WORDS and (cut := first_clause(first)) is not None:
        parts[0:1] = list(cut)
    out = [parts[0]]
    pending: list[str] = []
    for s in parts[1:]:
        if pending and _words(" ".join(pending + [s])) > PART_WORDS:
            out.append(" ".join(pending))
            pending = []
        pending.append(s)
    if pending:
        out.append(" ".join(pending))
    return out
