"""The Italian alignment benchmark's second test voice: espeak-ng's, its phone times by construction.

    segments, scored = espeak_truth.synthesize(text, "src.wav")
    pairs = espeak_truth.matched_ends(truth, scored, found)

espeak-ng (a formant synthesiser, nothing like the aligner's diphone template) reports each
phoneme's event at the sample where it starts generating it (animatronic/tts/espeak.py). Two of
its habits are not where a phonetician's label would be (espeak-ng synthesize.c, Generate()), and
are dealt with by a convention fixed before any alignment was scored (docs/align.md, "Bilabials
the aligner misses"):

* **Closures.** A consonant's `prepause` (a stop's closure: 48 or 60 ms nominal, 39-49 ms at the
  normal rate, a geminate's 121 ms; a word-initial nasal's or fricative's 9-12 ms gap) is
  written as digital silence *before* the phoneme's event, so it falls inside the previous
  phone. It is given back to its consonant: the consonant starts where that run of silence
  starts. After a pause the closure cannot be told from the pause; a voiceless stop there gets
  `AFTER_PAUSE_CLOSURE`, espeak's 48 ms nominal prepause at this rate (its 60 ms one, 49 ms, for
  a stressed monosyllable, is not told apart). Vowels get no prepause from espeak: silence before
  a vowel's event (the 13-18 ms after a stop's burst) stays with the stop.
* **Vowels after a nasal or liquid.** Their event is sent after the vowel's onset transition
  ("For vowels following a liquid or nasal, do the phoneme event after the vowel-start"), 15-30 ms
  after the nasal's murmur ends. Where the vowel really starts is not known by construction, so
  these boundaries are not scored (`scored` False); the segments keep espeak's times.

espeak-ng's output depends on what it said before in the same process (the second synthesis of a
text differs from the first, in its durations too), so each text is said by a fresh process:
a case is then the same whatever was built before it.

The recording gets the pauses Festival's voices open and close with (`LEAD`, `TAIL`, digital
silence: the benchmark adds its noise later), as the test voice lp_diphone's cases have them;
espeak's own audio starts with the first phone at its first sample.

The segments are mapped to the Italian parameter set's labels (config/phonesets/espeak-it.yaml),
so they differ from Festival's in ways the aligner cannot follow (espeak writes most geminates as
one phone, inserts /j/ in "mio", reads some vowels open where Festival reads them close, adds
pauses at commas twice). `matched_ends` pairs the two sequences by edit distance instead of
requiring equal labels; a boundary is scored when it is one espeak made (an event, or a closure
moved as above), its two phones are paired with two phones of the alignment that are next to
each other (pauses the aligner added aside) and neither is half of a geminate.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np

from animatronic.segments import Segment

#: espeak's nominal 48 ms prepause of a stop, at the normal rate (175 wpm): the silence it
#: writes before a voiceless stop after a vowel, measured (39 ms at every such /p t k/).
AFTER_PAUSE_CLOSURE = 0.039
#: espeak phoneme types that get a prepause (setlengths.c: stops, fricatives, nasals, liquids)
PREPAUSED = frozenset({"stop", "vstop", "fricative", "vfricative", "nasal", "liquid"})
SILENCE = "#"
SONORANT = frozenset({"nasal", "liquid"})
LEAD, TAIL = 0.3, 0.4   # s: the first and last pause of Festival's Italian voices
SILENT = 1            # |sample| at or below this (16-bit) is digital silence
MIN_CLOSURE = 0.004   # shorter runs are a waveform's zero crossing, not a pause


def synthesize(text: str, wav_path: str | os.PathLike[str]) -> tuple[list[Segment], list[bool]]:
    """espeak-ng's Italian saying `text` (the WAV at `wav_path`, 22050 Hz), its segments in the
    parameter set's labels with the closure convention applied, and per segment whether its
    end is a scored boundary."""
    import soundfile

    from animatronic.timings.phonesets import map_labels
    from animatronic.tts import espeak, phontab

    raw = _said_afresh(text, wav_path)
    pcm, rate = soundfile.read(str(wav_path), dtype="int16")
    kinds = phontab.inventory("it")
    kind = [kinds.get(s.label.lstrip(espeak.STRESS_MARK), "pause" if s.label.startswith("_") else "")
            for s in raw]
    starts = [s.start for s in raw]
    for i in range(1, len(raw)):
        if kind[i] not in PREPAUSED:
            continue
        if kind[i - 1] == "pause":
            if kind[i] == "stop":
                starts[i] = max(raw[i - 1].start, raw[i].start - AFTER_PAUSE_CLOSURE)
            continue
        k = int(round(raw[i].start * rate))
        j = k
        while j > int(round(raw[i - 1].start * rate)) and abs(int(pcm[j - 1])) <= SILENT:
            j -= 1
        if (k - j) / rate >= MIN_CLOSURE:
            starts[i] = j / rate
    moved = [replace(s, start=starts[i], end=starts[i + 1] if i + 1 < len(raw) else s.end)
             for i, s in enumerate(raw)]
    # the boundaries espeak's times say nothing true about: a vowel after a nasal or liquid
    unsure = {round(moved[i].start, 9) for i in range(1, len(raw))
              if kind[i] == "vowel" and kind[i - 1] in SONORANT}
    made = {round(s.start, 9) for s in moved[1:]}
    segments = map_labels(moved, phoneset=espeak.phoneset_for("it"))
    scored = [round(s.end, 9) in made and round(s.end, 9) not in unsure for s in segments]
    lead, tail = int(round(LEAD * rate)), int(round(TAIL * rate))
    soundfile.write(str(wav_path), np.concatenate([np.zeros(lead, pcm.dtype), pcm, np.zeros(tail, pcm.dtype)]),
                    rate, subtype="PCM_16")
    shift = lead / rate
    segments = [replace(s, start=s.start + shift, end=s.end + shift) for s in segments]
    # the added pauses join the pauses espeak opens or closes with, if it does
    if segments[0].label == SILENCE:
        segments[0] = replace(segments[0], start=0.0)
    else:
        segments.insert(0, Segment(SILENCE, 0.0, shift))
        scored.insert(0, True)
    end = (lead + len(pcm) + tail) / rate
    if segments[-1].label == SILENCE:
        segments[-1] = replace(segments[-1], end=end)
    else:
        segments.append(Segment(SILENCE, segments[-1].end, end))
        scored[-1] = True
        scored.append(False)
    return segments, scored


def _said_afresh(text: str, wav_path: str | os.PathLike[str]) -> list[Segment]:
    """espeak's raw segments for `text`, said by a new interpreter running this file."""
    run = subprocess.run([sys.executable, __file__, text, str(wav_path)], capture_output=True, text=True)
    if run.returncode:
        raise RuntimeError(f"espeak-ng saying {text!r}: {run.stderr.strip()}")
    return [Segment(label, start, end) for label, start, end in json.loads(run.stdout)]


# ---- pairing espeak's phones with the aligner's ----------------------------------------------
def _key(label: str) -> str:
    """Labels the two front ends may spell differently for one sound compare equal: stress
    (a1/a), open and close e and o (espeak and Festival disagree on them word by word)."""
    return label.rstrip("1").replace("E", "e").replace("O", "o")


def _runs(labels: list[str]) -> list[tuple[int, int]]:
    """[first, last] index of each run of equal keys (a geminate is one run)."""
    runs: list[tuple[int, int]] = []
    for i, label in enumerate(labels):
        if runs and _key(labels[runs[-1][0]]) == _key(label):
            runs[-1] = (runs[-1][0], i)
        else:
            runs.append((i, i))
    return runs


def _pairs(a: list[str], b: list[str]) -> list[tuple[int, int]]:
    """Index pairs of an edit-distance alignment of `a` and `b` (equal or substituted items;
    a substitution costs less than a deletion plus an insertion, so like with like is paired)."""
    n, m = len(a), len(b)
    cost = np.zeros((n + 1, m + 1))
    cost[:, 0], cost[0, :] = np.arange(n + 1), np.arange(m + 1)
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            cost[i, j] = min(cost[i - 1, j] + 1, cost[i, j - 1] + 1,
                             cost[i - 1, j - 1] + (0 if a[i - 1] == b[j - 1] else 1.5))
    pairs, i, j = [], n, m
    while i and j:
        if cost[i, j] == cost[i - 1, j - 1] + (0 if a[i - 1] == b[j - 1] else 1.5):
            pairs.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif cost[i, j] == cost[i - 1, j] + 1:
            i -= 1
        else:
            j -= 1
    return pairs[::-1]


def matched_ends(truth: list[Segment], scored: list[bool], found: list[Segment]
                 ) -> list[tuple[float, float]]:
    """(true end, found end) of every scored boundary that both sequences have (module doc)."""
    t_runs, f_runs = _runs([s.label for s in truth]), _runs([s.label for s in found])
    t_keys = [_key(truth[a].label) for a, _ in t_runs]
    f_keys = [_key(found[a].label) for a, _ in f_runs]
    partner = dict(_pairs(t_keys, f_keys))
    out = []
    for r in range(len(t_runs) - 1):
        last = t_runs[r][1]
        if not scored[last] or r not in partner or r + 1 not in partner:
            continue
        j, k = partner[r], partner[r + 1]
        if k <= j or any(f_keys[x] != "#" for x in range(j + 1, k)):
            continue
        out.append((truth[last].end, found[f_runs[j][1]].end))
    return out


if __name__ == "__main__":      # _said_afresh's child: the raw segments as JSON on stdout
    from animatronic.tts import espeak
    said = espeak.synthesize(sys.argv[1], lang="it", raw=True, wav_path=sys.argv[2])
    print(json.dumps([[seg.label, seg.start, seg.end] for seg in said]))
