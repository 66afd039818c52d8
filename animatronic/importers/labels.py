"""Corpus phone labels -> the shipped English parameter set's phonemes (Festival's radio phone set).

MOCHA-TIMIT labels go through the shared phone-set map `config/phonesets/mocha.yaml`, the Haskins
database's ARPAbet through `config/phonesets/arpabet.yaml` (`animatronic.timings.phonesets.map_labels`),
so an unmapped label is an error naming it. The
X-ray microbeam task labels have no shared map; the few they use are mapped here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from animatronic.errors import TimingError
from animatronic.segments import Segment

#: X-ray microbeam task labels (lower-case ARPAbet-like, plus `a` for the /sa/ tasks).
XRMB_TO_RADIO: dict[str, str] = {"sil": "pau", "sp": "pau", "a": "aa", "i": "iy", "u": "uw"}
SHARED = {"mocha": "mocha", "haskins": "arpabet"}


def map_labels(segments: Sequence[Segment], corpus: str) -> list[Segment]:
    """Every segment with its label mapped from the corpus' label set to the radio phone set."""
    if corpus in SHARED:
        from animatronic.timings.phonesets import map_labels as shared_map
        return shared_map(list(segments), phoneset=SHARED[corpus])
    table = XRMB_TO_RADIO
    out = []
    for s in segments:
        label = table.get(s.label.lower(), s.label.lower())
        if not label:
            raise TimingError(f"{s.where}: empty label")
        out.append(replace(s, label=label))
    return out


def merge_silences(segments: Sequence[Segment], silence: str = "pau") -> list[Segment]:
    """Adjacent silence segments as one (MOCHA's `sil breath sil` is one pause for the lips)."""
    out: list[Segment] = []
    for s in segments:
        if out and s.label == silence and out[-1].label == silence and s.start - out[-1].end < 1e-9:
            out[-1] = replace(out[-1], end=s.end)
        else:
            out.append(s)
    return out
