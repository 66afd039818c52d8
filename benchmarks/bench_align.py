"""Alignment benchmark: phone boundaries of `animatronic align` against reference labels, and its speed.

    python3 benchmarks/bench_align.py [--parts real,tts,edges,words,words-long,words-it,robot,speed,mismatch] [--verbose]

Parts:

- `real`: English recordings of real speakers with reference phone labels, read from
  `../shared/data/articulatory/` (or $ANIMATRONIC_ARTICULATORY; skipped when absent): MOCHA-TIMIT
  fsew0_001 (the one the aligner was developed on), X-ray microbeam jw11_tp005 and the Haskins
  F01 sample (held back to verify). Each recording is aligned to its text through
  `animatronic.align.align_audio`, the labels of both sides mapped to the English parameter set's
  phones. A reference boundary (between two phones, or a phone and silence; runs of silence and
  breath are one silence) is compared with the produced boundary between the phones matched to
  those two (the label sequences matched by edit distance); a reference phone left unmatched counts
  its boundaries as missed. Reported: the share of boundaries within 20 ms, the median and mean
  signed error, and the reference /p b m/ whose midpoint lies inside a produced bilabial.
  The same for pocketsphinx as it comes (one pass of `set_align_text`, its boundaries as they come),
  the baseline.
- `tts`: twelve sentences said by Festival and espeak-ng (two voices) and the real recordings:
  right texts accepted, boundaries against the voices' own phone times, wrong texts refused.
- `edges`: speech from the first sample and/or to the last: the `tts` sentences said by Festival
  and the real recordings, each as it is and cut at its reference's first phone, last phone, both.
- `words`: word-level inputs with no audio, made from a Festival utterance (whose phone timings are
  known): its words as an ElevenLabs REST JSON (characters), a WebSocket message stream, a Whisper
  JSON and a CSV, each read by `align` (the phones spread over each word by the synthesiser's
  proportions): boundaries against Festival's own, and bilabials found. And the Haskins sample's
  own word labels as a CSV, with and without its audio; with the audio also with every time
  moved by up to JITTER seconds (a rough recogniser's word times).
- `words-long`: the MOCHA recording repeated 2-20 times, its words (as the aligner places them)
  as a CSV with the audio, beside the audio with its text.
- `words-it`: Italian word files with their audio, made from bench_align_italian.py's held-out
  cases (their words' times from the known phone times), beside the same audio with its text.
- `speed`: `animatronic align REC.wav --text ...` from the command line (a new process: imports
  and model load included) on about 10 s of speech (the MOCHA recording repeated), seconds of
  audio per second of wall clock, and `align WORDS.csv --audio REC.wav` on the same recording with
  its words (as the aligner places them); beside it, the baseline `python -c "import numpy"` start-up.

- `mismatch`: texts that are not what the recording says, by one word (benchmarks/
  bench_align_mismatch.py, English and Italian; not in the default run: it takes minutes).

Markdown tables on stdout (for docs/performance.md), progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from animatronic.segments import Segment  # noqa: E402

BILABIALS = {"p", "b", "m", "em"}
SILENCE = "pau"
TOLERANCE = 0.020


def progress(text: str) -> None:
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def data_root() -> Path:
    """$ANIMATRONIC_ARTICULATORY, else `../shared/data/articulatory` beside the repository (for a
    git worktree: beside its main checkout), as tests/articulatory.py looks them up."""
    env = os.environ.get("ANIMATRONIC_ARTICULATORY")
    if env:
        return Path(env)
    checkouts = [ROOT]
    dot_git = ROOT / ".git"
    if dot_git.is_file():          # a worktree: "gitdir: MAIN/.git/worktrees/NAME"
        gitdir = Path(dot_git.read_text(encoding="utf-8").partition("gitdir:")[2].strip())
        if gitdir.parent.name == "worktrees":
            checkouts.append(gitdir.parent.parent.parent)
    candidates = [c.parent / "shared" / "data" / "articulatory" for c in checkouts]
    return next((c for c in candidates if c.is_dir()), candidates[0])


@dataclass
class Reference:
    name: str
    audio: Path
    text: str
    phones: list[Segment]                      # in the English parameter set's labels
    words: list[tuple[float, float, str]] | None = None


def _mapped(segments: list[Segment], phoneset: str) -> list[Segment]:
    from animatronic.timings.phonesets import map_labels
    return map_labels(segments, phoneset)


def _haskins(path: Path) -> Reference:
    """The Haskins sample (MVIEW .mat): its audio written to a WAV, ARPAbet phones and words."""
    import numpy as np
    import scipy.io
    import soundfile

    m = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    data = m[next(k for k in m if not k.startswith("_"))]
    audio = next(x for x in data if x.NAME == "AUDIO")
    wav = Path(tempfile.mkdtemp(prefix="bench-align-")) / "haskins.wav"
    signal = np.asarray(audio.SIGNAL, dtype=np.float64)
    soundfile.write(wav, signal / max(1e-9, float(np.max(np.abs(signal)))) * 0.9, int(audio.SRATE))
    phones = []
    for p in audio.PHONES:
        label = "".join(c for c in str(p.LABEL) if not c.isdigit()).lower()
        phones.append(Segment(SILENCE if label == "sp" else label, float(p.OFFS[0]), float(p.OFFS[1])))
    words = [(float(w.OFFS[0]), float(w.OFFS[1]), str(w.LABEL).lower()) for w in audio.WORDS
             if str(w.LABEL) != "sp"]
    return Reference("haskins F01", wav, str(audio.SENTENCE), phones, words)


def references(root: Path | None = None) -> list[Reference]:
    """The recordings present under `root` (default `data_root()`)."""
    from animatronic.timings import read_timings
    root = data_root() if root is None else root
    out = []
    mocha = root / "mocha" / "fsew0_001"
    if mocha.with_suffix(".wav").is_file():
        out.append(Reference("mocha fsew0", mocha.with_suffix(".wav"), "This was easy for us.",
                             _mapped(read_timings(mocha.with_suffix(".lab"), "htk"), "mocha")))
    xrmb = root / "xrmb" / "jw11_tp005"
    if xrmb.with_suffix(".wav").is_file():
        segs = read_timings(xrmb.with_suffix(".lab"), "htk")
        labels = {"sil": SILENCE, "s": "s", "a": "aa"}
        phones = [Segment(labels[s.label], s.start, s.end) for s in segs]
        text = " ".join(["sa"] * sum(1 for s in segs if s.label == "a"))
        out.append(Reference("xrmb jw11", xrmb.with_suffix(".wav"), text, phones))
    haskins = root / "haskins" / "F01_B01_S01_R01_N.mat"
    if haskins.is_file():
        out.append(_haskins(haskins))
    return out


# ---- scoring --------------------------------------------------------------------------------
def _units(segments: list[Segment]) -> list[Segment]:
    """Runs of silence merged into one; gaps are silence."""
    out: list[Segment] = []

    def add(label: str, start: float, end: float) -> None:
        if out and label == SILENCE and out[-1].label == SILENCE:
            out[-1] = Segment(SILENCE, out[-1].start, end)
        else:
            out.append(Segment(label, start, end))

    for s in sorted(segments, key=lambda s: s.start):
        if out and out[-1].end < s.start - 1e-6:
            add(SILENCE, out[-1].end, s.start)      # a gap: one silence with any beside it
        add(SILENCE if s.label in (SILENCE, "h#", "brth", "sil") else s.label, s.start, s.end)
    return out


def _match(ref: list[str], hyp: list[str]) -> dict[int, int]:
    """Edit-distance alignment of two label sequences: reference index -> produced index for
    every pair aligned (equal or substituted); silence only pairs with silence."""
    n, m = len(ref), len(hyp)
    inf = float("inf")
    cost = [[inf] * (m + 1) for _ in range(n + 1)]
    back = [[None] * (m + 1) for _ in range(n + 1)]
    cost[0][0] = 0.0
    for i in range(n + 1):
        for j in range(m + 1):
            c = cost[i][j]
            if c == inf:
                continue
            if i < n and j < m and (ref[i] == SILENCE) == (hyp[j] == SILENCE):
                step = c + (0.0 if ref[i] == hyp[j] else 1.0)
                if step < cost[i + 1][j + 1]:
                    cost[i + 1][j + 1], back[i + 1][j + 1] = step, (i, j, True)
            if i < n and c + 1.0 < cost[i + 1][j]:
                cost[i + 1][j], back[i + 1][j] = c + 1.0, (i, j, False)
            if j < m and c + 1.0 < cost[i][j + 1]:
                cost[i][j + 1], back[i][j + 1] = c + 1.0, (i, j, False)
    pairs: dict[int, int] = {}
    i, j = n, m
    while (i, j) != (0, 0):
        pi, pj, paired = back[i][j]
        if paired:
            pairs[pi] = pj
        i, j = pi, pj
    return pairs


def score(reference: list[Segment], produced: list[Segment]) -> dict:
    """Boundary errors of `produced` against `reference` (see the module docstring)."""
    ref, hyp = _units(reference), _units(produced)
    pairs = _match([s.label for s in ref], [s.label for s in hyp])
    errors = []
    for i in range(1, len(ref)):
        truth = ref[i].start
        if i in pairs:
            got = hyp[pairs[i]].start
        elif i - 1 in pairs:
            got = hyp[pairs[i - 1]].end
        else:
            got = None
        errors.append((f"{ref[i - 1].label}|{ref[i].label}", truth, got))
    diffs = [g - t for _, t, g in errors if g is not None]
    absolute = sorted([abs(d) for d in diffs] + [float("inf")] * sum(1 for e in errors if e[2] is None))
    bil = [s for s in reference if s.label in BILABIALS]
    found = sum(1 for s in bil if _label_at(produced, (s.start + s.end) / 2) in BILABIALS)
    return dict(n=len(errors), within20=sum(a <= TOLERANCE + 1e-9 for a in absolute) / max(1, len(absolute)),
                within40=sum(a <= 0.040 + 1e-9 for a in absolute) / max(1, len(absolute)),
                median=statistics.median(absolute) if absolute else float("nan"),
                mean_signed=statistics.fmean(diffs) if diffs else float("nan"),
                bilabials=len(bil), bilabials_found=found, errors=errors)


def _label_at(segments: list[Segment], t: float) -> str | None:
    for s in segments:
        if s.start <= t < s.end:
            return s.label
    return None


# ---- the aligners -----------------------------------------------------------------------------
def align_reference(ref: Reference, **options) -> list[Segment]:
    from animatronic.align import align_audio
    return align_audio(ref.audio, ref.text, "en", **options).phones


def recognize_reference(ref: Reference) -> list[Segment]:
    from animatronic.align import recognize_audio
    return recognize_audio(ref.audio, "en").phones


def baseline(ref: Reference) -> list[Segment]:
    """pocketsphinx as it comes: its own dictionary, two passes, boundaries as reported."""
    from pocketsphinx import Decoder

    from animatronic.align.audio import load_audio, resampled
    from animatronic.align.sphinx import to_pcm16
    samples, rate = load_audio(ref.audio)
    pcm = to_pcm16(resampled(samples, rate, 16000))
    dec = Decoder(lm=None, loglevel="FATAL")
    words = [w.strip(".,").lower() for w in ref.text.split()]
    dec.set_align_text(" ".join(words))
    dec.start_utt()
    dec.process_raw(pcm, full_utt=True)
    dec.end_utt()
    dec.set_alignment()
    dec.start_utt()
    dec.process_raw(pcm, full_utt=True)
    dec.end_utt()
    out = []
    for w in dec.get_alignment():
        for p in w:
            label = SILENCE if p.name == "SIL" else p.name.lower()
            out.append(Segment(label, p.start * 0.01, (p.start + p.duration) * 0.01))
    return out


def part_real(verbose: bool) -> list[str]:
    rows = ["| recording | aligner | boundaries | within 20 ms | within 40 ms | median | mean signed | /p b m/ found |",
            "|---|---|---|---|---|---|---|---|"]
    pooled: dict[str, list] = {}
    for ref in references():
        for name, fn in (("pocketsphinx as it comes", baseline), ("`animatronic align`", align_reference),
                         ("`align` with no text (phone recognition)", recognize_reference)):
            progress(f"{ref.name}: {name}")
            r = score(ref.phones, fn(ref))
            pooled.setdefault(name, []).extend(r["errors"])
            rows.append(f"| {ref.name} | {name} | {r['n']} | {r['within20']:.0%} | {r['within40']:.0%} | "
                        f"{r['median'] * 1000:.0f} ms | {r['mean_signed'] * 1000:+.0f} ms | "
                        f"{r['bilabials_found']} of {r['bilabials']} |")
            if verbose:
                for label, truth, got in r["errors"]:
                    progress(f"    {label:8s} {truth:6.3f} " + ("missed" if got is None else
                                                              f"{got:6.3f} {1000 * (got - truth):+5.0f} ms"))
    for name, errors in pooled.items():
        absolute = sorted(abs(g - t) if g is not None else float("inf") for _, t, g in errors)
        within = sum(a <= TOLERANCE + 1e-9 for a in absolute) / len(absolute)
        within40 = sum(a <= 0.040 + 1e-9 for a in absolute) / len(absolute)
        rows.append(f"| all, pooled | {name} | {len(absolute)} | {within:.0%} | {within40:.0%} | "
                    f"{statistics.median(absolute) * 1000:.0f} ms | | |")
    return rows


# ---- word-level inputs -------------------------------------------------------------------------
WORDS_TEXT = ("Maybe the bright puppy may bump my blue map, but Bob's mother buys a pumpkin pie "
              "for the 3 members of the camp.")


def _festival_words(text: str, tmp: Path):
    """A Festival utterance: its WAV, its phone segments and its words (start, end, text)."""
    from animatronic.align.frontend import pronounce
    from animatronic.tts.festival import synthesize
    wav = tmp / "festival.wav"
    segments = synthesize(text, lang="en", wav_path=wav)
    pron = pronounce(text, "en")
    speech = [s for s in segments if s.label not in (SILENCE, "h#")]
    words, k = [], 0
    by_token: dict[int, list] = {}
    for w in pron.words:
        n = len(w.phones)
        by_token.setdefault(w.token, []).extend(speech[k:k + n])
        k += n
    # the words as a TTS engine's timing file writes them: the text's own, punctuation kept
    written = text.split()
    for token, segs in by_token.items():
        words.append((segs[0].start, segs[-1].end,
                      written[token] if len(written) == len(pron.tokens) else pron.tokens[token]))
    return wav, segments, words


def word_files(words, tmp: Path) -> dict[str, Path]:
    """The same words as an ElevenLabs REST JSON, a WebSocket message stream, Whisper JSON, CSV."""
    chars, starts, ends = [], [], []
    for i, (s, e, w) in enumerate(words):
        step = (e - s) / len(w)
        for k, c in enumerate(w):
            chars.append(c)
            starts.append(round(s + k * step, 3))
            ends.append(round(s + (k + 1) * step, 3))
        if i + 1 < len(words):
            chars.append(" ")
            starts.append(round(e, 3))
            ends.append(round(words[i + 1][0], 3))
    files = {}
    rest = {"audio_base64": "", "alignment": {"characters": chars, "character_start_times_seconds": starts,
                                              "character_end_times_seconds": ends}}
    files["ElevenLabs REST"] = tmp / "eleven.json"
    files["ElevenLabs REST"].write_text(json.dumps(rest))
    half = len(chars) // 2
    chunk0 = 0.0
    chunk1 = starts[half]
    msgs = []
    for lo, hi, t0 in ((0, half, chunk0), (half, len(chars), chunk1)):
        msgs.append({"audio": "", "isFinal": False, "normalizedAlignment": {
            "chars": chars[lo:hi],
            "charStartTimesMs": [round((s - t0) * 1000) for s in starts[lo:hi]],
            "charDurationsMs": [round((e - s) * 1000) for s, e in zip(starts[lo:hi], ends[lo:hi])]}})
    files["ElevenLabs WebSocket"] = tmp / "eleven-ws.jsonl"
    files["ElevenLabs WebSocket"].write_text("\n".join(json.dumps(m) for m in msgs) + "\n")
    whisper = {"text": " ".join(w for _, _, w in words), "segments": [
        {"start": words[0][0], "end": words[-1][1], "text": "",
         "words": [{"word": " " + w, "start": round(s, 2), "end": round(e, 2), "probability": 0.9}
                   for s, e, w in words]}]}
    files["Whisper JSON"] = tmp / "whisper.json"
    files["Whisper JSON"].write_text(json.dumps(whisper))
    files["CSV"] = tmp / "words.csv"
    write_word_csv(files["CSV"], words)
    return files


def write_word_csv(path: Path, words) -> None:
    import csv
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["start", "end", "word"])
        w.writerows([f"{s:.3f}", f"{e:.3f}", word] for s, e, word in words)


#: How far (seconds, either way, uniformly) `jittered` moves each word time: a rough
#: recogniser's error (Whisper's own word times, with no forced alignment behind them).
JITTER = 0.3


def jittered(words, spread: float, seed: int = 0):
    """`words` with every start and end moved by up to `spread` seconds (a fixed seed), kept in
    order and at least 30 ms long."""
    import random
    rng = random.Random(seed)
    out = []
    for s, e, w in words:
        a = max(s + rng.uniform(-spread, spread), out[-1][1] if out else 0.0)
        out.append((a, max(e + rng.uniform(-spread, spread), a + 0.03), w))
    return out


def part_words(verbose: bool) -> list[str]:
    from animatronic.align import align_word_file
    rows = ["| input | audio | boundaries | within 20 ms | within 40 ms | median | /p b m/ found |",
            "|---|---|---|---|---|---|---|"]
    tmp = Path(tempfile.mkdtemp(prefix="bench-align-words-"))
    wav, segments, words = _festival_words(WORDS_TEXT, tmp)
    cases = [(f"Festival utterance, {kind}", path, None, segments) for kind, path in word_files(words, tmp).items()]
    cases.append(("Festival utterance, CSV", tmp / "words.csv", wav, segments))
    write_word_csv(tmp / "rough.csv", jittered(words, JITTER))
    cases.append((f"Festival utterance, CSV, times ±{JITTER} s", tmp / "rough.csv", wav, segments))
    for ref in references():
        if ref.words:
            path = tmp / f"{ref.name.replace(' ', '_')}.csv"
            write_word_csv(path, ref.words)
            rough = tmp / f"{ref.name.replace(' ', '_')}-rough.csv"
            write_word_csv(rough, jittered(ref.words, JITTER))
            cases += [(f"{ref.name} word labels, CSV", path, None, ref.phones),
                      (f"{ref.name} word labels, CSV", path, ref.audio, ref.phones),
                      (f"{ref.name} word labels, CSV, times ±{JITTER} s", rough, ref.audio, ref.phones)]
    for name, path, audio, truth in cases:
        progress(f"{name} {'with' if audio else 'without'} audio")
        produced = align_word_file(path, "en", audio=audio).phones
        r = score(truth, produced)
        rows.append(f"| {name} | {'yes' if audio else 'no'} | {r['n']} | {r['within20']:.0%} | {r['within40']:.0%} | "
                    f"{r['median'] * 1000:.0f} ms | {r['bilabials_found']} of {r['bilabials']} |")
        if verbose:
            for label, t, got in r["errors"]:
                if got is None or abs(got - t) > TOLERANCE:
                    progress(f"    {label:8s} {t:6.3f} " + ("missed" if got is None else f"{got:6.3f}"))
    return rows


def part_words_long(verbose: bool, times: tuple[int, ...] = (2, 5, 10, 20)) -> list[str]:
    """The MOCHA recording repeated `times` times (sentences with the pauses between them), its
    words as the aligner places them with the text written as a CSV: the word file with the
    audio beside the audio with its text, against the repeated reference labels."""
    import numpy as np
    import soundfile

    from animatronic.align import align_audio, align_word_file
    refs = {r.name: r for r in references()}
    if "mocha fsew0" not in refs:
        return ["(no MOCHA recording: part words-long skipped)"]
    ref = refs["mocha fsew0"]
    x, rate = soundfile.read(ref.audio, dtype="float32")
    length = len(x) / rate
    tmp = Path(tempfile.mkdtemp(prefix="bench-align-words-long-"))
    rows = ["| MOCHA fsew0_001 repeated | seconds | boundaries | audio + text within 20 ms | within 40 ms | "
            "largest error | word file + audio within 20 ms |",
            "|---|---|---|---|---|---|---|"]
    for n in times:
        progress(f"MOCHA x{n}")
        wav = tmp / f"x{n}.wav"
        soundfile.write(wav, np.tile(x, n), rate)
        truth = [Segment(s.label, s.start + k * length, s.end + k * length) for k in range(n) for s in ref.phones]
        by_text = align_audio(wav, " ".join([ref.text] * n), "en")
        write_word_csv(tmp / f"x{n}.csv", by_text.words)
        by_words = align_word_file(tmp / f"x{n}.csv", "en", audio=wav)
        a, b = score(truth, by_text.phones), score(truth, by_words.phones)
        worst = max(abs(g - t) if g is not None else float("inf") for _, t, g in a["errors"])
        rows.append(f"| {n} times | {n * length:.1f} | {a['n']} | {a['within20']:.1%} | {a['within40']:.1%} | "
                    f"{worst * 1000:.0f} ms | {b['within20']:.1%} |")
    return rows


def part_words_italian(verbose: bool) -> list[str]:
    """Italian word files with their audio: bench_align_italian's held-out and second bilabial
    cases (another Festival voice than the template, pitch-shifted, warped, noisy), each word's
    times those of its phones in the truth (the template's words over the same phones), written
    as the text's own words; aligned with `align WORDS --audio` and, beside it, the audio with
    its text."""
    import numpy as np

    import bench_align_italian as I
    from animatronic.align import core
    from animatronic.align.synth_template import synthesize_template
    from animatronic.align.synthesis import align_by_synthesis
    from animatronic.errors import TimingError
    cases = I.build(I.HELD_OUT_TEXTS + I.BILABIAL_TEXTS_2, 500)
    results: dict[str, list] = {"audio + text": [], "word file + audio": []}
    for n, c in enumerate(cases):
        progress(f"Italian word file {n + 1} of {len(cases)}")
        template = synthesize_template(c.text, "it")
        own = [k for k, s in enumerate(template.segments) if s.label != I.SILENCE]
        truth = [s for s in c.truth if s.label != I.SILENCE]
        at = {k: i for i, k in enumerate(own)}
        written = c.text.split()
        words = []
        for i, (w, first, last) in enumerate(template.words):
            inside = [at[k] for k in range(first, last + 1) if k in at]
            words.append((truth[inside[0]].start, truth[inside[-1]].end,
                          written[i] if len(written) == len(template.words) else w))
        tmp = Path(tempfile.mkdtemp(prefix="bench-align-words-it-"))
        write_word_csv(tmp / "words.csv", words)
        for name, run in (("audio + text", lambda: align_by_synthesis(c.samples, c.rate, c.text, "it")[0]),
                          ("word file + audio", lambda: core.align_words_samples(
                              tmp / "words.csv", "it", c.samples, c.rate, "case").phones)):
            try:
                results[name].append(I.score(c.truth, run()))
            except TimingError as e:
                results[name].append(None)
                if verbose:
                    progress(f"    {name}: refused: {e}")
    rows = ["| Italian input | cases | refused | boundaries | within 20 ms | within 40 ms | median | /p b m/ found |",
            "|---|---|---|---|---|---|---|---|"]
    for name, scored in results.items():
        kept = [r for r in scored if r is not None]
        e = np.concatenate([r["errors"] for r in kept])
        rows.append(f"| {name} | {len(scored)} | {len(scored) - len(kept)} | {len(e)} | "
                    f"{np.mean(e <= TOLERANCE):.1%} | {np.mean(e <= 0.040):.1%} | {np.median(e) * 1000:.0f} ms | "
                    f"{sum(r['found'] for r in kept)} of {sum(r['bilabials'] for r in kept)} |")
    return rows


# ---- TTS voices: accepted, accurate, and wrong texts still refused --------------------------------
TTS_SENTENCES = [
    "The birch canoe slid on the smooth planks.", "Glue the sheet to the dark blue background.",
    "It's easy to tell the depth of a well.", "These days a chicken leg is a rare dish.",
    "Rice is often served in round bowls.", "The juice of lemons makes fine punch.",
    "The box was thrown beside the parked truck.", "Four hours of steady work faced us.",
    "A large size in stockings is hard to sell.", "The boy was there when the sun rose.",
    "Maybe Bob may bump my blue map, but the puppy sleeps.", "Help the woman get back to her feet.",
]


def british_truth(text: str, tmp: Path) -> list[Segment]:
    """The phone times of `espeak-ng -w`'s audio (its default voice, British English): the library
    saying the text in the same voice gives the same samples (the command line's file only has
    more silence at the end) and its phone events; the phonemes labelled as British English says
    them (align.accents.BRITISH over the espeak-en phone set: `A@` is aa, not aa r)."""
    import yaml

    from animatronic.align.accents import BRITISH, VOICE
    from animatronic.timings.phonesets import map_labels, phoneset_path
    from animatronic.tts import espeak
    table = tmp / "espeak-en-gb.yaml"
    if not table.exists():
        doc = yaml.safe_load(phoneset_path("espeak-en").read_text(encoding="utf-8"))
        doc["name"] = "espeak-en-gb"
        doc["map"].update({k: (list(v) if v else None) for k, v in BRITISH.items()})
        table.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    return map_labels(espeak.synthesize(text, lang="en", voice=VOICE, raw=True), phoneset=table)


def part_tts(verbose: bool) -> list[str]:
    """Twelve Harvard-style sentences said by Festival (kal_diphone) and espeak-ng (en-us through
    its library, whose phone events give the truth; and its command line's default voice, British
    English, as a user runs `espeak-ng -w`, the truth from the library in that voice), plus the three real recordings: how many right texts
    `align` accepts, its boundaries against the voices' own, and how many wrong texts it refuses
    (the middle word replaced by "elephant", another sentence, the first half of the words)."""
    from animatronic.align import align_audio
    from animatronic.tts import espeak, festival
    tmp = Path(tempfile.mkdtemp(prefix="bench-align-tts-"))
    cases = []
    for i, text in enumerate(TTS_SENTENCES):
        cases.append(("Festival kal_diphone", tmp / f"f{i}.wav", text,
                      festival.synthesize(text, lang="en", wav_path=tmp / f"f{i}.wav")))
        cases.append(("espeak-ng en-us", tmp / f"e{i}.wav", text,
                      espeak.synthesize(text, lang="en", wav_path=tmp / f"e{i}.wav")))
        subprocess.run(["espeak-ng", "-w", str(tmp / f"g{i}.wav"), text], check=True)
        cases.append(("espeak-ng command line (en-gb)", tmp / f"g{i}.wav", text, british_truth(text, tmp)))
    cases += [("real recordings", r.audio, r.text, r.phones) for r in references()]

    def attempt(audio, text):
        try:
            return align_audio(audio, text, "en").phones
        except Exception as e:          # noqa: BLE001  (a refusal is a TimingError; count any failure)
            if verbose:
                progress(f"    refused {Path(audio).name} {text!r}: {e}")
            return None

    rows = ["| voice | right texts accepted | within 20 ms | median | /p b m/ found | wrong word refused | "
            "other sentence refused | half the text refused |", "|---|---|---|---|---|---|---|---|"]
    texts = [t for _, _, t, _ in cases]
    for voice in dict.fromkeys(v for v, *_ in cases):
        mine = [(j, c) for j, c in enumerate(cases) if c[0] == voice]
        progress(voice)
        accepted, errors, bil, found = 0, [], 0, 0
        refused = [0, 0, 0]
        for j, (_, audio, text, truth) in mine:
            got = attempt(audio, text)
            accepted += got is not None
            if got is not None and truth is not None:
                r = score(truth, got)
                errors += r["errors"]
                bil += r["bilabials"]
                found += r["bilabials_found"]
            words = text.split()
            words[len(words) // 2] = "elephant"
            other = next(t for t in texts[j + 1:] + texts[:j] if t != text)
            half = " ".join(text.split()[:max(2, len(text.split()) // 2)])
            for k, wrong in enumerate((" ".join(words), other, half)):
                refused[k] += attempt(audio, wrong) is None
        n = len(mine)
        if errors:
            absolute = sorted(abs(g - t) if g is not None else float("inf") for _, t, g in errors)
            within = f"{sum(a <= TOLERANCE + 1e-9 for a in absolute) / len(absolute):.0%} of {len(absolute)}"
            median = f"{statistics.median(absolute) * 1000:.0f} ms"
            bilabials = f"{found} of {bil}"
        else:
            within = median = bilabials = "–"
        rows.append(f"| {voice} | {accepted} of {n} | {within} | {median} | {bilabials} | "
                    + " | ".join(f"{k} of {n}" for k in refused) + " |")
    return rows


def trimmed(audio: Path, truth: list[Segment], lead: bool, tail: bool, out: Path
            ) -> tuple[Path, list[Segment]]:
    """`audio` cut at its truth's first phone's start (`lead`) and/or last phone's end (`tail`),
    as audio trimmed to its speech is; the truth cut the same (its edge silence dropped)."""
    import soundfile
    x, rate = soundfile.read(str(audio), dtype="float32", always_2d=True)
    speech = [s for s in truth if s.label not in (SILENCE, "h#", "sil", "breath")]
    t0 = speech[0].start if lead else 0.0
    t1 = speech[-1].end if tail else len(x) / rate
    k0, k1 = int(round(t0 * rate)), int(round(t1 * rate))
    soundfile.write(str(out), x[k0:k1], rate)
    t0, t1 = k0 / rate, k1 / rate
    cut = [Segment(s.label, max(s.start, t0) - t0, min(s.end, t1) - t0) for s in truth
           if s.end > t0 + 1e-6 and s.start < t1 - 1e-6]
    return out, cut


def part_edges(verbose: bool) -> list[str]:
    """Speech from the first sample and/or to the last: the twelve sentences of `tts` said by
    Festival (kal_diphone) and the real recordings, each as it is and cut at its truth's first
    phone, at its last, and at both. Right texts accepted, boundaries against the truth, bilabials."""
    from animatronic.align import align_audio
    from animatronic.tts import festival
    tmp = Path(tempfile.mkdtemp(prefix="bench-align-edges-"))
    cases = []
    for i, text in enumerate(TTS_SENTENCES):
        cases.append(("Festival kal_diphone", tmp / f"f{i}.wav", text,
                      festival.synthesize(text, lang="en", wav_path=tmp / f"f{i}.wav")))
    cases += [("real recordings", r.audio, r.text, r.phones) for r in references()]
    rows = ["| voice | recording | right texts accepted | boundaries | within 20 ms | median | /p b m/ found | first phone's start within 20 ms |",
            "|---|---|---|---|---|---|---|---|"]
    for voice in dict.fromkeys(v for v, *_ in cases):
        for name, lead, tail in (("as it is", False, False), ("speech from the first sample", True, False),
                                 ("speech to the last sample", False, True), ("both", True, True)):
            progress(f"{voice}: {name}")
            accepted, errors, bil, found, starts, n = 0, [], 0, 0, 0, 0
            for j, (v, audio, text, truth) in enumerate(cases):
                if v != voice:
                    continue
                n += 1
                wav, cut = trimmed(Path(audio), truth, lead, tail, tmp / f"cut{j}.wav")
                try:
                    got = align_audio(wav, text, "en").phones
                except Exception as e:      # noqa: BLE001  (a refusal is a TimingError; count any failure)
                    if verbose:
                        progress(f"    refused {text!r}: {e}")
                    continue
                accepted += 1
                r = score(cut, got)
                errors += r["errors"]
                bil += r["bilabials"]
                found += r["bilabials_found"]
                first = next(s for s in cut if s.label not in (SILENCE, "h#", "sil", "breath"))
                mine = next((s for s in got if s.label not in (SILENCE, "h#", "sil", "breath")), None)
                starts += mine is not None and abs(mine.start - first.start) <= TOLERANCE + 1e-9
            absolute = sorted(abs(g - t) if g is not None else float("inf") for _, t, g in errors)
            within = f"{sum(a <= TOLERANCE + 1e-9 for a in absolute) / max(1, len(absolute)):.1%}"
            median = f"{statistics.median(absolute) * 1000:.0f} ms" if absolute else "–"
            rows.append(f"| {voice} | {name} | {accepted} of {n} | {len(absolute)} | {within} | {median} | "
                        f"{found} of {bil} | {starts} of {accepted} |")
    return rows


# ---- on the robot --------------------------------------------------------------------------------
def part_robot(heads: list[str], verbose: bool) -> list[str]:
    """`animatronic stream REC --text ... --robot HEAD --port sim --trace T` from the command line;
    the closures judged on the trace's present positions (lip aperture ULO + LLO <= 0.5 mm inside
    the phone), for the bilabials the aligner produced and for the reference's own."""
    import soundfile

    from animatronic.align import align_audio
    from animatronic.simrun import ENGLISH_TEXT
    from animatronic.engine.params import load_default_params
    from animatronic.shaping.achieved import achieved_motion, closure_report
    from animatronic.tracefile import read_trace_csv
    from animatronic.tts.festival import synthesize
    from calib.robot import load_robot
    from calib.transmission import Calibration

    tmp = Path(tempfile.mkdtemp(prefix="bench-align-robot-"))
    truth = synthesize(ENGLISH_TEXT, lang="en", wav_path=tmp / "festival.wav")
    x, rate = soundfile.read(tmp / "festival.wav", dtype="float32")
    soundfile.write(tmp / "festival.mp3", x, rate, subtype="MPEG_LAYER_III")
    recordings = [("Festival English (MP3)", tmp / "festival.mp3", ENGLISH_TEXT, truth)]
    recordings += [(ref.name, ref.audio, ref.text, ref.phones) for ref in references()
                   if ref.name.startswith("haskins")]
    params = load_default_params("en")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    rows = ["| recording | head | aligned /p b m/ closed | reference /p b m/ closed | frames late or skipped |",
            "|---|---|---|---|---|"]
    for name, audio, text, reference in recordings:
        aligned = align_audio(audio, text, "en").phones
        for head in heads:
            robot_path = ROOT / "config" / "robots" / f"{head}-head.yaml"
            trace = tmp / f"{head}.csv"
            progress(f"{name} on {head}")
            run = subprocess.run([sys.executable, "-m", "animatronic", "stream", str(audio), "--text", text,
                                  "--lang", "en", "--robot", str(robot_path), "--port", "sim", "--no-audio",
                                  "--trace", str(trace)], env=env, capture_output=True, text=True)
            if run.returncode != 0:
                rows.append(f"| {name} | {head} | failed: {run.stderr.strip()} | | |")
                continue
            cal = Calibration(load_robot(robot_path, channels=params.channels), channels=params.channels)
            achieved = achieved_motion(read_trace_csv(trace), cal)
            cells = []
            for segs in (aligned, reference):
                report = closure_report(segs, params, achieved=achieved)
                made, total = report.count("achieved")
                missed = ", ".join(f"{c.label}@{c.start:.2f}" for c in report.missed("achieved"))
                cells.append(f"{made} of {total}" + (f" (missed {missed})" if missed else ""))
            import re
            m = re.search(r"(\d+) late, (\d+) skipped", run.stderr)
            late = f"{m.group(1)} late, {m.group(2)} skipped" if m else "?"
            rows.append(f"| {name} | {head} | {cells[0]} | {cells[1]} | {late} |")
    return rows


# ---- speed --------------------------------------------------------------------------------------
def part_speed(repeat: int = 3) -> list[str]:
    """`animatronic align` from the command line on about 10 s of speech, as a 16 kHz WAV and as a
    44.1 kHz MP3 (what ElevenLabs sends); best of `repeat`, beside the interpreter's own start."""
    import numpy as np
    import soundfile
    refs = {r.name: r for r in references()}
    tmp = Path(tempfile.mkdtemp(prefix="bench-align-speed-"))
    if "mocha fsew0" in refs:
        ref = refs["mocha fsew0"]
        x, rate = soundfile.read(ref.audio, dtype="float32")
        reps = 5
        text = " ".join([ref.text] * reps)
        source = "MOCHA fsew0_001 five times"
    else:   # no recordings: a Festival utterance
        from animatronic.tts.festival import synthesize
        text = " ".join([WORDS_TEXT] * 2)
        synthesize(text, lang="en", wav_path=tmp / "f.wav")
        x, rate = soundfile.read(tmp / "f.wav", dtype="float32")
        reps = 1
        source = "a Festival utterance"
    audio = np.tile(x, reps)
    wav = tmp / "long.wav"
    soundfile.write(wav, audio, rate)
    mp3 = tmp / "long.mp3"
    subprocess.run(["ffmpeg", "-v", "error", "-y", "-i", str(wav), "-ar", "44100", str(mp3)], check=True)
    seconds = len(audio) / rate
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # the words with their times, as a word timing file would give them (the aligner's own)
    from animatronic.align import align_audio
    words = tmp / "words.csv"
    write_word_csv(words, align_audio(wav, text, "en").words)
    rows = [f"| input ({source}, {seconds:.1f} s; Italian: {ITALIAN_SPEED_SOURCE}) | `align` wall clock, "
            f"best of {repeat} | real-time factor | baseline: `python -c 'import numpy'` |", "|---|---|---|---|"]
    text_args = ["--text", text, "--lang", "en"]
    cases = [(f"WAV {rate} Hz", wav, text_args, seconds), ("MP3 44.1 kHz", mp3, text_args, seconds),
             (f"word CSV + WAV {rate} Hz", words, ["--audio", str(wav), "--lang", "en"], seconds)]
    cases.append(_italian_speed_case(tmp))
    for name, path, args, length in cases:
        cmd = [sys.executable, "-m", "animatronic", "align", str(path), *args, "-o", str(tmp / "o.csv")]
        walls, bases = [], []
        for _ in range(repeat):
            t = time.perf_counter()
            run = subprocess.run(cmd, env=env, capture_output=True, text=True)
            walls.append(time.perf_counter() - t)
            if run.returncode != 0:
                raise SystemExit(f"align failed: {run.stderr}")
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", "import numpy"], check=True, env=env)
            bases.append(time.perf_counter() - t)
        wall, base = min(walls), min(bases)
        rows.append(f"| {name} | {wall:.2f} s | {length / wall:.1f}x | {base:.2f} s |")
    return rows


ITALIAN_SPEED_SOURCE = "bench_align_italian.py's speed case"


def _italian_speed_case(tmp: Path) -> tuple[str, Path, list[str], float]:
    """The Italian path's speed case (two texts as one recording, another voice than the
    template, pitch-shifted, warped, noise), from the command line as a user runs it."""
    import soundfile
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_align_italian as italian
    case = italian.make_case(" ".join(italian.TUNE_TEXTS[4:6]), 300, pitch_cents=-250)
    wav = tmp / "italian.wav"
    soundfile.write(wav, case.samples, case.rate)
    return (f"Italian WAV {case.rate} Hz (alignment by synthesis)", wav, ["--text", case.text, "--lang", "it"],
            len(case.samples) / case.rate)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", default="real,words,robot,speed")
    ap.add_argument("--heads", default="dynamixel,maestro,ssc32,feetech,pca9685")
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args()
    parts = args.parts.split(",")
    if "real" in parts:
        if not references():
            progress(f"no reference recordings under {data_root()}: part `real` skipped")
        else:
            print("\n".join(part_real(args.verbose)) + "\n")
    if "words" in parts:
        print("\n".join(part_words(args.verbose)) + "\n")
    if "words-long" in parts:
        print("\n".join(part_words_long(args.verbose)) + "\n")
    if "words-it" in parts:
        print("\n".join(part_words_italian(args.verbose)) + "\n")
    if "tts" in parts:
        print("\n".join(part_tts(args.verbose)) + "\n")
    if "edges" in parts:
        print("\n".join(part_edges(args.verbose)) + "\n")
    if "robot" in parts:
        print("\n".join(part_robot(args.heads.split(","), args.verbose)) + "\n")
    if "speed" in parts:
        print("\n".join(part_speed()) + "\n")
    if "mismatch" in parts:
        import bench_align_mismatch
        import bench_align_mismatch_it
        print("\n".join(bench_align_mismatch.part_english(False, args.verbose)) + "\n")
        print("\n".join(bench_align_mismatch_it.part_italian(False, args.verbose)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
