"""Mismatch benchmark: does `align` refuse a text the recording does not say, word by word?

    python3 benchmarks/bench_align_mismatch.py [--lang en,it] [--quick] [--verbose]
    python3 benchmarks/bench_align.py --parts mismatch        (the same, English and Italian)

English (animatronic/align/confidence.py): every word's log-likelihood ratio per frame, forced
alignment against a free phone loop over the word's frames, on

- right texts (false alarms): the three real recordings beside the repository (read as
  bench_align.py reads them, skipped when absent), each also with white noise at 20 dB SNR and
  slowed or sped up (sox `tempo` 0.8 and 1.25); and ten Harvard sentences spoken by Festival
  (kal_diphone, and the same pitch-shifted up 400 cents by resampling) and by espeak-ng (en-us,
  en-gb-x-rp, en-gb-scotland, en-us+f3), each clean, with noise at 15 dB SNR, and at a tempo of
  0.8 (odd sentences) or 1.25 (even ones);
- wrong texts (detection): for each recording, single words replaced by an unrelated word
  (several places), by a near-homophone ("planks" -> "plank", reported apart: a word that sounds
  the same cannot be told from the audio), a word deleted and a word inserted.

The first five sentences are the tuning set the bound (confidence.MIN_LLR) was chosen on; the
other five and the real recordings are held out. A wrong text is detected when any refusal
fires: the new word check, the older whole-text floors (english.py), or no alignment at all.

Italian (alignment by synthesis): the same measure of each word of the synthesis path
(synthesis.py), on the Italian benchmark's cases (bench_align_italian.py: Festival's other
voice, pitch-shifted, time-warped, with noise at 100, 30, 20 and 10 dB SNR), right texts and
texts one word off as for English (benchmarks/bench_align_mismatch_it.py).

Markdown tables on stdout, progress on stderr.
"""

from __future__ import annotations

import argparse
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_align  # noqa: E402

#: Harvard sentences (IEEE 1969, list 1), each with a near-homophone substitution (index, word).
SENTENCES = [
    ("The birch canoe slid on the smooth planks.", (7, "plank")),
    ("Glue the sheet to the dark blue background.", (6, "blew")),
    ("It's easy to tell the depth of a well.", (3, "tel")),
    ("These days a chicken leg is a rare dish.", (0, "this")),
    ("Rice is often served in round bowls.", (6, "bowl")),
    ("The juice of lemons makes fine punch.", (4, "make")),
    ("The box was thrown beside the parked truck.", (3, "throne")),
    ("The hogs were fed chopped corn and garbage.", (1, "hog")),
    ("Four hours of steady work faced us.", (0, "for")),
    ("A large size in stockings is hard to sell.", (9, "cell")),
]
TUNING = 5          # the first five sentences: the bound was chosen on them
#: Unrelated replacement words (and inserted ones), drawn at random for each substitution.
POOL = ("yellow garden minute trouble window silver market engine pocket river candle number "
        "morning kitchen doctor letter simple orange basket famous monkey paper rough tiger "
        "button winter quickly table jungle finger").split()
SUBSTITUTIONS = 3   # unrelated-word substitutions per recording, at different places
ESPEAK_VOICES = ("en-us", "en-gb-x-rp", "en-gb-scotland", "en-us+f3")


def progress(text: str) -> None:
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


@dataclass
class Case:
    """One recording and the texts to align it to: its own and the wrong ones."""

    name: str
    group: str                    # "tuning", "held out", "real"
    samples: np.ndarray           # 16 kHz
    text: str
    wrong: list[tuple[str, str, str]] = field(default_factory=list)   # (kind, text, changed word)


# ---- the recordings ------------------------------------------------------------------------------
def _read16k(path: Path) -> np.ndarray:
    from animatronic.align.audio import load_audio, resampled
    x, rate = load_audio(path)
    return np.asarray(resampled(x, rate, 16000), dtype=np.float64)


def with_noise(x: np.ndarray, snr_db: float, seed: int) -> np.ndarray:
    """White noise at `snr_db` below the speech's power (its loud half of frames)."""
    frames = x[: len(x) // 160 * 160].reshape(-1, 160)
    power = (frames ** 2).mean(axis=1)
    speech = power[power >= np.median(power)].mean()
    noise = np.random.default_rng(seed).normal(0.0, np.sqrt(speech / 10 ** (snr_db / 10)), len(x))
    return np.clip(x + noise, -1.0, 1.0)


def sox(x: np.ndarray, tmp: Path, *effect: str) -> np.ndarray:
    import soundfile
    a, b = tmp / "sox-in.wav", tmp / "sox-out.wav"
    soundfile.write(a, x, 16000, subtype="FLOAT")
    subprocess.run(["sox", str(a), str(b), *effect], check=True)
    y, _ = soundfile.read(b, dtype="float64")
    return y


def espeak(text: str, voice: str, tmp: Path) -> np.ndarray:
    wav = tmp / "espeak.wav"
    subprocess.run(["espeak-ng", "-v", voice, "-w", str(wav), text], check=True)
    return _read16k(wav)


def festival(text: str, tmp: Path) -> np.ndarray:
    from animatronic.tts.festival import synthesize
    wav = tmp / "festival.wav"
    synthesize(text, lang="en", wav_path=wav)
    return _read16k(wav)


def wrong_texts(text: str, near: tuple[int, str] | None, rng: random.Random) -> list[tuple[str, str, str]]:
    """Single-word substitutions (unrelated words at SUBSTITUTIONS places; the near-homophone),
    a deletion and an insertion, each as (kind, text, the word changed)."""
    words = text.rstrip(".").split()
    end = text[len(text.rstrip(".")):]
    out = []
    places = [i for i, w in enumerate(words) if len(w) >= 3]
    for i in rng.sample(places, min(SUBSTITUTIONS, len(places))):
        new = rng.choice([p for p in POOL if p != words[i].lower()])
        out.append(("substitution", " ".join(words[:i] + [new] + words[i + 1:]) + end, new))
    if near is not None:
        i, new = near
        out.append(("near-homophone", " ".join(words[:i] + [new] + words[i + 1:]) + end, new))
    if len(words) > 2:
        i = rng.choice(places)
        out.append(("deletion", " ".join(words[:i] + words[i + 1:]) + end, words[i]))
    i = rng.randrange(1, len(words))
    new = rng.choice(POOL)
    out.append(("insertion", " ".join(words[:i] + [new] + words[i:]) + end, new))
    return out


#: Short words added at a text's edge (the hardest added word: the aligner can squeeze it in).
SHORT = "the a and so oh it now too then".split()
EDGE_KINDS = ("first deleted", "last deleted", "short word added first", "short word added last")


def edge_texts(text: str, rng: random.Random) -> list[tuple[str, str, str]]:
    """The text with its first word left out, its last left out, and a short word added before
    its first and after its last, each as (kind, text, the word changed)."""
    words = text.rstrip(".").split()
    end = text[len(text.rstrip(".")):]
    out = []
    if len(words) > 2:
        out.append(("first deleted", " ".join([words[1][0].upper() + words[1][1:]] + words[2:]) + end, words[0]))
        out.append(("last deleted", " ".join(words[:-1]) + end, words[-1]))
    first = rng.choice(SHORT)
    out.append(("short word added first", " ".join([first.capitalize(), words[0][0].lower() + words[0][1:]]
                                                   + words[1:]) + end, first))
    last = rng.choice(SHORT)
    out.append(("short word added last", " ".join(words + [last]) + end, last))
    return out


def english_cases(quick: bool) -> list[Case]:
    tmp = Path(tempfile.mkdtemp(prefix="bench-mismatch-"))
    rng = random.Random(1)
    cases: list[Case] = []
    real = {"mocha fsew0": [("substitution", "This was easy for them.", "them"),
                            ("substitution", "This was hard for us.", "hard"),
                            ("near-homophone", "This is easy for us.", "is"),
                            ("deletion", "This easy for us.", "was"),
                            ("insertion", "This was very easy for us.", "very"),
                            ("first deleted", "Was easy for us.", "this"),
                            ("last deleted", "This was easy for.", "us"),
                            ("short word added first", "So this was easy for us.", "so"),
                            ("short word added last", "This was easy for us too.", "too")],
            "xrmb jw11": [("substitution", None, "ma"), ("deletion", None, "sa"),
                          ("insertion", None, "sa"), ("short word added first", "the", "the"),
                          ("short word added last", "too", "too")]}
    for ref in bench_align.references():
        x = _read16k(ref.audio)
        if ref.name in real:
            wrong = []
            for kind, text, word in real[ref.name]:
                if kind.startswith("short word"):
                    text = f"{word} {ref.text}" if kind.endswith("first") else f"{ref.text} {word}"
                if text is None:            # the /sa/ series: one syllable changed, dropped, added
                    n = ref.text.split()
                    text = " ".join(n[:4] + ["ma"] + n[5:] if kind == "substitution" else
                                    n[1:] if kind == "deletion" else n + ["sa"])
                wrong.append((kind, text, word))
        else:
            near = next((n for t, n in SENTENCES if t.lower() == ref.text.lower()), None)
            wrong = wrong_texts(ref.text, near, rng) + edge_texts(ref.text, rng)
        conditions = [("", x), (", 20 dB SNR", with_noise(x, 20, 1))]
        if shutil.which("sox") and not quick:
            conditions += [(", tempo 0.8", sox(x, tmp, "tempo", "-s", "0.8")),
                           (", tempo 1.25", sox(x, tmp, "tempo", "-s", "1.25"))]
        for suffix, y in conditions:
            cases.append(Case(ref.name + suffix, "real", y, ref.text, wrong))
    sentences = SENTENCES[:2] + SENTENCES[TUNING:TUNING + 2] if quick else SENTENCES
    voices = ["festival"] + ([] if quick else ["festival +400 cents"]) + \
        (list(ESPEAK_VOICES[:2] if quick else ESPEAK_VOICES) if shutil.which("espeak-ng") else [])
    for k, (text, near) in enumerate(sentences):
        group = "tuning" if SENTENCES.index((text, near)) < TUNING else "held out"
        wrong = wrong_texts(text, near, rng) + edge_texts(text, rng)
        for voice in voices:
            if voice.startswith("festival"):
                x = festival(text, tmp)
                if voice.endswith("cents"):     # resampled: pitch and formants up, faster
                    x = sox(x, tmp, "speed", "400c")
            else:
                x = espeak(text, voice, tmp)
            conditions = [("", x), (", 15 dB SNR", with_noise(x, 15, k))]
            if shutil.which("sox") and not quick:
                t = "0.8" if k % 2 == 0 else "1.25"
                conditions.append((f", tempo {t}", sox(x, tmp, "tempo", "-s", t)))
            for suffix, y in conditions:
                cases.append(Case(f"{voice}: {text[:24]}...{suffix}", group, y, text, wrong))
    return cases


# ---- the measures ---------------------------------------------------------------------------------
@dataclass
class Result:
    refused: str | None            # which refusal fired: "words", "floors", "no path"; None: taken
    llrs: list[tuple[str, int, float, float]]   # (word, frames, ratio, forced score) per frame, every word placed
    named: list[str]               # the words the word check names
    older: bool = False            # refused by the older checks alone (no path, or english.py's floors)
    edges: list = field(default_factory=list)   # confidence.Edge of the first and last word
    poor_fit: bool = False         # the model fits the voice badly (the second opinion decides)
    second: bool | None = None     # the second opinion, when asked
    before: bool = False           # refused without the edge rules (unsaid_edges)
    case: str = ""                 # the recording's name


_PRONOUNCED: dict[str, list] = {}


def measure_english(x: np.ndarray, text: str, min_llr: float | None = None) -> Result:
    """Align `x` to `text` as `align` does, and every word's ratio (not only those screened)."""
    from animatronic.align import confidence, english, sphinx
    from animatronic.align.frontend import pronounce
    from animatronic.errors import TimingError
    min_llr = confidence.MIN_LLR if min_llr is None else min_llr
    if text not in _PRONOUNCED:
        _PRONOUNCED[text] = list(pronounce(text, "en").words)
    words = _PRONOUNCED[text]
    dec = sphinx.decoder()
    try:
        aligned = english.align_windows(x, words, "case", dec)
    except TimingError:
        return Result("no path", [], [], True, before=True)
    scores = confidence.word_llr(dec, x, aligned.words)
    llrs = []
    for w, s in zip(aligned.words, scores):
        f0, f1 = confidence.frames_of(w)
        llrs.append((words[w[2]].name, f1 - f0, s, w[3]))
    # the check as align makes it (only the words forced below their bound decoded again; on a
    # voice the model fits badly, the synthesis path's second opinion)
    named = [words[aligned.words[k][2]].name
             for k, _ in confidence.unsaid_words(dec, x, aligned.words, min_llr=min_llr)]
    edges = confidence.edge_evidence(dec, x, aligned, words)
    named_before = list(named)
    at_edges = confidence.unsaid_edges(edges)
    named += [words[aligned.words[e.k][2]].name for e, _ in at_edges]
    level = any(rule in confidence.LEVEL_RULES for _, rule in at_edges)
    second: list[bool] = []

    def matches() -> bool:
        if not second:
            second.append(english.matches_by_synthesis(x, words, text))
        return second[0]

    poor = confidence.fits_badly(aligned.words)
    if named and poor and not level and matches():
        named = []
    if named_before and poor and matches():
        named_before = []
    # the older checks as align makes them (english.py): the score floors, with the synthesis
    # path's second opinion when the low scores do not stand out from the recording's own
    refusal, singled_out = english.score_check(aligned, words, "case", x)
    floors = refusal is not None and (singled_out or not matches())
    return Result("words" if named else "floors" if floors else None, llrs, named, floors, edges, poor,
                  second[0] if second else None, bool(named_before) or floors)


def judged_min(r: Result) -> float:
    from animatronic.align.confidence import MIN_FRAMES
    vals = [s for _, n, s, _ in r.llrs if n >= MIN_FRAMES]
    return min(vals) if vals else float("inf")


def part_english(quick: bool, verbose: bool, kinds: set[str] | None = None) -> list[str]:
    from animatronic.align.confidence import MIN_LLR
    cases = english_cases(quick)
    right: dict[str, list[Result]] = {}
    wrong: dict[tuple[str, str], list[tuple[Result, str]]] = {}
    for c in cases:
        progress(f"{c.name}")
        if kinds is not None:
            c.wrong = [w for w in c.wrong if w[0] in kinds]
        r = measure_english(c.samples, c.text)
        r.case = c.name
        right.setdefault(c.group, []).append(r)
        if verbose:
            progress(f"    right: min {judged_min(r):6.1f} " + " ".join(f"{w}:{s:.0f}" for w, n, s, _ in r.llrs)
                     + " " + _edges_text(r))
        for kind, text, word in c.wrong:
            rw = measure_english(c.samples, text)
            rw.case = c.name
            wrong.setdefault((c.group, kind), []).append((rw, word))
            if verbose:
                progress(f"    {kind:14s} {text!r}: {rw.refused or 'TAKEN'} min {judged_min(rw):6.1f} "
                         f"named {rw.named} " + _edges_text(rw))
    rows = [f"Right texts (the bound: {MIN_LLR:g} per frame, words of {_min_frames()} frames or more):", "",
            "| recordings | cases | words judged | lowest word ratio | 1st percentile | refused by the older checks | by the word check | by any, without the edge rules | by any |",
            "|---|---|---|---|---|---|---|---|---|"]
    for group in ("tuning", "held out", "real"):
        rs = right.get(group, [])
        if not rs:
            continue
        judged = [s for r in rs for _, n, s, _ in r.llrs if n >= _min_frames()]
        rows.append(f"| {_group_name(group)} | {len(rs)} | {len(judged)} | "
                    f"{min(judged):.1f} | {np.percentile(judged, 1):.1f} | {sum(r.older for r in rs)} | "
                    f"{sum(bool(r.named) for r in rs)} | {sum(r.before for r in rs)} | {sum(r.refused is not None for r in rs)} |")
    rows += ["", "Wrong texts:", "",
             "| recordings | change | cases | refused by the older checks | by the word check | ... naming the changed word | by any, without the edge rules | by any | lowest word ratio, median |",
             "|---|---|---|---|---|---|---|---|---|"]
    for group in ("tuning", "held out", "real"):
        for kind in ("substitution", "near-homophone", "deletion", "insertion") + EDGE_KINDS:
            rs = wrong.get((group, kind), [])
            if not rs:
                continue
            older = sum(r.older for r, _ in rs)
            by_words = sum(bool(r.named) for r, _ in rs)
            naming = sum(any(n.lower() == w.lower() for n in r.named) for r, w in rs)
            anyc = sum(r.refused is not None for r, _ in rs)
            before = sum(r.before for r, _ in rs)
            mins = [judged_min(r) for r, _ in rs if r.llrs]
            rows.append(f"| {_group_name(group)} | {kind} | {len(rs)} | {older} ({older / len(rs):.0%}) | "
                        f"{by_words} ({by_words / len(rs):.0%}) | {naming} | {before} ({before / len(rs):.0%}) | {anyc} ({anyc / len(rs):.0%}) | "
                        f"{statistics.median(mins) if mins else float('nan'):.1f} |")
    if DUMP:
        import dataclasses
        import json
        dump = {"right": [[g, dataclasses.asdict(r)] for g, rs in right.items() for r in rs],
                "wrong": [[g, k, w, dataclasses.asdict(r)] for (g, k), v in wrong.items() for r, w in v]}
        Path(DUMP).write_text(json.dumps(dump, default=float))
    return rows + edge_rows(right, wrong)


DUMP: str | None = None


def _edges_text(r: Result) -> str:
    return " ".join(f"[{e.side}{' squeezed' if e.squeezed else ''} {e.llr:.0f} phone {e.phone_llr:.0f}/{e.phone_frames}f"
                    f" exp {e.phone_expected:.0f}f loud {e.loud_run}]"
                    for e in r.edges) + (" poor-fit" if r.poor_fit else "") + (f" second={r.second}" if r.second is not None else "")


def edge_rows(right: dict, wrong: dict) -> list[str]:
    """Each edge rule alone (before any second opinion): right texts it refuses and the edge
    changes it catches."""
    from animatronic.align.confidence import edge_rule
    rules = ("squeezed", "loud", "stretched")
    rows = ["", "Edge rules, each alone (before the second opinion):", "",
            "| rule | right texts refused (tuning / held out / real) | " + " | ".join(EDGE_KINDS) + " |",
            "|---|---|" + "---|" * len(EDGE_KINDS)]
    for rule in rules:
        def hit(r: Result) -> bool:
            return any(edge_rule(e) == rule for e in r.edges)
        cells = [" / ".join(str(sum(hit(r) for r in right.get(g, []))) for g in ("tuning", "held out", "real"))]
        for kind in EDGE_KINDS:
            rs = [r for (g, k), v in wrong.items() if k == kind for r, _ in v]
            cells.append(f"{sum(hit(r) for r in rs)} of {len(rs)}")
        rows.append(f"| {rule} | " + " | ".join(cells) + " |")
    return rows


def _min_frames() -> int:
    from animatronic.align.confidence import MIN_FRAMES
    return MIN_FRAMES


def _group_name(group: str) -> str:
    return {"tuning": "synthesised, tuning set (5 sentences)", "held out": "synthesised, held out (5 sentences)",
            "real": "real recordings"}[group]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lang", default="en,it")
    ap.add_argument("--quick", action="store_true", help="a few voices and sentences (development)")
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--edges", action="store_true", help="only the right texts and the edge changes")
    ap.add_argument("--dump", help="write every case's measures to this JSON file")
    args = ap.parse_args()
    global DUMP
    DUMP = args.dump
    langs = args.lang.split(",")
    if "en" in langs:
        print("\n".join(part_english(args.quick, args.verbose, set(EDGE_KINDS) if args.edges else None)) + "\n")
    if "it" in langs:
        import bench_align_mismatch_it
        bench_align_mismatch_it.DUMP = args.dump and args.dump.replace(".json", "-it.json")
        print("\n".join(bench_align_mismatch_it.part_italian(args.quick, args.verbose, edges_only=args.edges)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
