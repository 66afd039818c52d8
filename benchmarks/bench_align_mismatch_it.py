"""The Italian half of bench_align_mismatch.py: alignment by synthesis, word by word.

Cases as bench_align_italian.py builds them (Festival's lp_diphone voice, the template being
pc_diphone; pitch-shifted 200-400 cents, time-warped per stretch, white noise), at 100 (clean), 30, 20
and 10 dB SNR, for the tuned-on texts and the held-out ones. Each recording is aligned to its own
text (false alarms) and to texts with one word replaced (several places and words), one word
deleted and one inserted. Every word's scores (synth_confidence.py: forced over free distance;
mapped_confidence.py: the English model's forced score on the mapped phones) are recorded with
both bounds lifted, so the distributions are seen whole, and each refusal says which check made
it. `--speed`: the time the mapped check adds (about 10 s of speech, with and without it, run
alternately).
"""

from __future__ import annotations

import dataclasses
import random
import statistics
import sys
from pathlib import Path
from unittest import mock

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_align_italian as I  # noqa: E402

POOL = ("cioccolato finestra montagna telefono giardino bicicletta ospedale cucina lavagna "
        "formaggio tartaruga quaderno orologio ombrello autunno").split()
SUBSTITUTIONS = 3
NEAR = {  # a near-homophone per text: one sound changed
    "mela": "mele", "pane": "cane", "museo": "musei", "sole": "suole", "parco": "porco",
    "mare": "mari", "acqua": "acque", "sera": "seta", "porta": "porte", "zuppa": "zappa",
    "treno": "freno", "storie": "storia",
}


def progress(text: str) -> None:
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def wrong_texts(text: str, rng: random.Random) -> list[tuple[str, str, str]]:
    words = text.split()
    places = [i for i, w in enumerate(words) if len(w.strip(",.?!'")) >= 4]
    out = []
    for i in rng.sample(places, min(SUBSTITUTIONS, len(places))):
        new = rng.choice(POOL)
        tail = words[i][len(words[i].rstrip(",.?!")):]
        out.append(("substitution", " ".join(words[:i] + [new + tail] + words[i + 1:]), new))
    for i, w in enumerate(words):
        bare = w.strip(",.?!")
        if bare.lower() in NEAR:
            tail = w[len(w.rstrip(",.?!")):]
            out.append(("near-homophone", " ".join(words[:i] + [NEAR[bare.lower()] + tail] + words[i + 1:]),
                        NEAR[bare.lower()]))
            break
    i = rng.choice(places)
    out.append(("deletion", " ".join(words[:i] + words[i + 1:]), words[i]))
    i = rng.randrange(1, len(words))
    new = rng.choice(POOL)
    out.append(("insertion", " ".join(words[:i] + [new] + words[i:]), new))
    return out


#: Short words added at a text's edge ("Ciao," before it; after it, a word the sentence could end on).
SHORT_FIRST = ("Ciao,", "Sì,", "Allora", "E")
SHORT_LAST = ("poi", "qui", "già", "no")
EDGE_KINDS = ("first deleted", "last deleted", "short word added first", "short word added last")


def edge_texts(text: str, rng: random.Random) -> list[tuple[str, str, str]]:
    """The text with its first word left out, its last left out, a short word added before its
    first and after its last: (kind, text, the word changed)."""
    words = text.split()
    last = words[-1]
    punct = last[len(last.rstrip(",.?!")):]
    second = words[1]
    first_word = rng.choice(SHORT_FIRST)
    last_word = rng.choice(SHORT_LAST)
    return [("first deleted", " ".join([second[0].upper() + second[1:]] + words[2:]), words[0].strip(",.?!")),
            ("last deleted", " ".join(words[:-2] + [words[-2].rstrip(",.?!") + punct]), last.strip(",.?!")),
            ("short word added first", " ".join([first_word, words[0][0].lower() + words[0][1:]] + words[1:]),
             first_word.strip(",")),
            ("short word added last", " ".join(words[:-1] + [last.rstrip(",.?!"), last_word + punct]), last_word)]


def measure(case, text: str) -> tuple:
    """(which refusal fired or None, every word's score, the words the word checks name, whether
    the older checks alone refuse, the edge words' lengths over their template's, whether any
    check but the edge rules refuses, the edge evidence, every word's mapped score). The older
    checks are recorded, not let to stop the run, so every alignment's word scores are seen."""
    from animatronic.align import mapped_confidence, synth_confidence, synth_path, synthesis
    from animatronic.errors import TimingError
    seen: list[list[float | None]] = []
    mapped_seen: list[list[float | None]] = []
    real_mapped = mapped_confidence.word_scores

    def mapped(*args, **kwargs):
        mapped_seen.append(real_mapped(*args, **kwargs))
        return mapped_seen[-1]

    gains: list[float] = []
    paused: list[bool] = []
    real_scores, real_fine, real_pauses = synth_confidence.word_scores, synth_path.fine_path, synthesis._check_pauses

    seen_args: list[tuple] = []
    evidence: list[list] = []
    real_edges = synth_confidence.edge_evidence

    def edge_evidence(*args):
        evidence.append(real_edges(*args))
        return evidence[-1]

    def scores(*args, **kw):
        seen.append(real_scores(*args, **kw))
        seen_args.append(args)
        return seen[-1]

    def fine(*args):
        f = real_fine(*args)
        gains.append(f.gain)
        return f

    def pauses(*args):
        try:
            real_pauses(*args)
        except TimingError:
            paused.append(True)

    min_gain = synthesis.MIN_GAIN
    words: list[str] = []
    older = False
    with mock.patch.object(synth_confidence, "word_scores", scores), \
            mock.patch.object(synth_confidence, "edge_evidence", edge_evidence), \
            mock.patch.object(synth_confidence, "unsaid_edges", lambda ev, **kw: []), \
            mock.patch.object(synth_confidence, "MAX_RATIO", np.inf), \
            mock.patch.object(mapped_confidence, "word_scores", mapped), \
            mock.patch.object(mapped_confidence, "MAX_DROP", np.inf), \
            mock.patch.object(synth_path, "fine_path", fine), \
            mock.patch.object(synthesis, "_check_pauses", pauses), \
            mock.patch.object(synthesis, "MIN_GAIN", -np.inf):
        try:
            _phones, spans = synthesis.align_by_synthesis(case.samples, case.rate, text, "it")
            words = [w for _, _, w in spans]
        except TimingError:
            older = True          # the rate limits, or no path at all
    older = older or bool(paused) or (bool(gains) and gains[-1] < min_gain)
    if not seen:
        return ("other checks", [], [], older, [], older, [], [])
    a = seen_args[-1]
    durations = synth_confidence.duration_ratios(a[1], a[3], a[5], a[6], a[7])
    ok = len(words) == len(seen[-1])
    named_before = [words[k] for k in synth_confidence.unsaid(seen[-1])] if ok else []
    edges = [dataclasses.asdict(e) for e in evidence[-1]] if evidence else []
    at_edges = synth_confidence.unsaid_edges(evidence[-1]) if evidence else []
    named = sorted(set(named_before) | {words[e.k] for e, _ in at_edges}) if ok else []
    scores = mapped_seen[-1] if mapped_seen else []
    by_mapped = [words[k] for k in mapped_confidence.unsaid(scores)] if len(words) == len(scores) else []
    # as align_by_synthesis checks: the synthesis path's word check (and its edge rules) first,
    # then the mapped one
    refused = "words" if named else "mapped" if by_mapped else "other checks" if older else None
    return (refused, seen[-1], named or by_mapped, older, durations, bool(named_before or by_mapped) or older,
            edges, scores)


def _edges_text(r) -> str:
    return " ".join(f"[{e['side']} {e['duration_ratio']:.2f} loud {e['loud_share']:.2f} beyond {e['loud_run']:.3f} "
                    f"ratio {e['ratio']:.2f} level {e['level']:.2f}]"
                    for e in r[6])


def part_italian(quick: bool, verbose: bool, edges_only: bool = False) -> list[str]:
    from animatronic.align.mapped_confidence import MAX_DROP
    from animatronic.align.synth_confidence import MAX_RATIO
    rng = random.Random(2)
    sets = [("tuning", I.TUNE_TEXTS[:3] if quick else I.TUNE_TEXTS, 100),
            ("held out", I.HELD_OUT_TEXTS[:2] if quick else I.HELD_OUT_TEXTS, 200)]
    snrs = (20.0,) if quick else (100.0, 30.0, 20.0, 10.0)
    right: dict[str, list] = {}
    wrong: dict[tuple[str, str], list] = {}
    for group, texts, seed0 in sets:
        for i, text in enumerate(texts):
            bad = wrong_texts(text, rng) + edge_texts(text, rng)
            if edges_only:
                bad = [b for b in bad if b[0] in EDGE_KINDS]
            for k, snr in enumerate(snrs):
                seed = seed0 + 10 * i + k
                cents = (1 if k % 2 == 0 else -1) * float(np.random.default_rng(seed).uniform(200, 400))
                case = I.make_case(text, seed, pitch_cents=cents, snr_db=snr)
                progress(f"{group}: {text[:30]}... {snr:g} dB")
                r = measure(case, text)
                right.setdefault((group, snr), []).append(r)
                if verbose:
                    progress("    right: " + " ".join(f"{s:.2f}" if s else "-" for s in r[1])
                             + " durations " + " ".join(f"{d:.2f}" for d in r[4]) + " " + _edges_text(r))
                for kind, t, w in bad:
                    rw = measure(case, t)
                    wrong.setdefault((group, snr, kind), []).append((rw, w))
                    if verbose:
                        progress(f"    {kind:14s} {t!r}: {rw[0] or 'TAKEN'} max "
                                 f"{max([s for s in rw[1] if s] or [0]):.2f} named {rw[2]} durations "
                                 + " ".join(f"{d:.2f}" for d in rw[4]) + " " + _edges_text(rw))
    rows = [f"Right texts (the bounds: forced over free distance {MAX_RATIO:g}; mapped: {MAX_DROP:g} below the median word):", "",
            "| texts | SNR | cases | words judged | highest word ratio | 99th percentile | refused by the older checks | by the word check | by the mapped check | by any, before the edge rules | by any | shortest edge word (of its template length) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for group, snr in sorted(right, key=lambda k: (k[0] != "tuning", -k[1])):
        rs = right[(group, snr)]
        judged = [s for r in rs for s in r[1] if s is not None]
        if not judged:
            continue
        rows.append(f"| {group} | {snr:g} dB | {len(rs)} | {len(judged)} | {max(judged):.2f} | "
                    f"{np.percentile(judged, 99):.2f} | {sum(r[3] for r in rs)} | {sum(r[0] == 'words' for r in rs)} | "
                    f"{sum(r[0] == 'mapped' for r in rs)} | {sum(r[5] for r in rs)} | {sum(r[0] is not None for r in rs)} | "
                    f"{min([min(r[4][0], r[4][-1]) for r in rs if r[4]] or [np.nan]):.2f} |")
    rows += ["", "| texts | SNR | change | cases | refused by the older checks | by the word check | by the mapped check | ... naming the changed word | by any, before the edge rules | by any | highest word ratio, median |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for group, snr in sorted(right, key=lambda k: (k[0] != "tuning", -k[1])):
        for kind in ("substitution", "near-homophone", "deletion", "insertion") + EDGE_KINDS:
            rs = wrong.get((group, snr, kind), [])
            if not rs:
                continue
            by_words = sum(r[0] == "words" for r, _ in rs)
            by_mapped = sum(r[0] == "mapped" for r, _ in rs)
            naming = sum(r[0] in ("words", "mapped") and any(w.lower() in n.lower() for n in r[2]) for r, w in rs)
            anyc = sum(r[0] is not None for r, _ in rs)
            tops = [max([s for s in r[1] if s is not None] or [np.nan]) for r, _ in rs if r[1]]
            older = sum(r[3] for r, _ in rs)
            before = sum(r[5] for r, _ in rs)
            rows.append(f"| {group} | {snr:g} dB | {kind} | {len(rs)} | {older} ({older / len(rs):.0%}) | "
                        f"{by_words} ({by_words / len(rs):.0%}) | {by_mapped} ({by_mapped / len(rs):.0%}) | {naming} | "
                        f"{before} ({before / len(rs):.0%}) | "
                        f"{anyc} ({anyc / len(rs):.0%}) | {statistics.median(tops) if tops else float('nan'):.2f} |")
    # the bound swept: right texts refused and texts one word off refused, by the word check alone
    from animatronic.align.synth_confidence import unsaid
    rows += ["", "| bound | right texts refused by the word check | substitutions | deletions | insertions |",
             "|---|---|---|---|---|"]
    for bound in SWEEP:
        cells = [f"{sum(bool(unsaid(r[1], bound)) for rs in right.values() for r in rs)} of "
                 f"{sum(len(rs) for rs in right.values())}"]
        for kind in ("substitution", "deletion", "insertion"):
            rs = [r for key, v in wrong.items() if key[2] == kind for r, _ in v]
            if not rs:
                cells.append("–")
                continue
            cells.append(f"{sum(bool(unsaid(r[1], bound)) for r in rs)} of {len(rs)}")
        rows.append(f"| {bound:g} | " + " | ".join(cells) + " |")
    # each edge rule alone: right texts it refuses and the edge changes it catches
    from animatronic.align.synth_confidence import Edge, edge_rule
    rows += ["", "| edge rule, alone | right texts refused by it | " + " | ".join(EDGE_KINDS) + " |",
             "|---|---|" + "---|" * len(EDGE_KINDS)]
    for rule in ("ratio", "squeezed", "loud"):
        def hit(r) -> bool:
            return any(edge_rule(Edge(**e)) == rule for e in r[6])
        cells = [f"{sum(hit(r) for rs in right.values() for r in rs)} of {sum(len(rs) for rs in right.values())}"]
        for kind in EDGE_KINDS:
            rs = [r for key, v in wrong.items() if key[2] == kind for r, _ in v]
            cells.append(f"{sum(hit(r) for r in rs)} of {len(rs)}")
        rows.append(f"| {rule} | " + " | ".join(cells) + " |")
    rows += _mapped_sweep(right, wrong, MAX_RATIO)
    if DUMP:
        import json
        Path(DUMP).write_text(json.dumps({"right": [[list(k), r] for k, rs in right.items() for r in rs],
                                          "wrong": [[list(k), w, r] for k, v in wrong.items() for r, w in v]},
                                         default=float))
    return rows


DUMP: str | None = None


def _mapped_sweep(right: dict, wrong: dict, max_ratio: float) -> list[str]:
    """The mapped check's bound swept, alone and with the word check at its bound."""
    from animatronic.align.synth_confidence import unsaid
    rows: list[str] = []
    # the mapped check's bound swept, alone and with the word check at its bound (either refuses)
    from animatronic.align import mapped_confidence
    for title, with_words in (("alone", False), (f"or the word check at {max_ratio:g}", True)):
        rows += ["", f"The mapped check's bound swept ({title}), tuning set / held out:", "",
                 "| bound | right texts refused | substitutions | deletions | insertions |", "|---|---|---|---|---|"]
        for bound in MAPPED_SWEEP:
            def hit(r) -> bool:
                return bool(mapped_confidence.unsaid(r[7], bound)) or (with_words and bool(unsaid(r[1])))
            cells = []
            for kind in ("right", "substitution", "deletion", "insertion"):
                per = []
                for group in ("tuning", "held out"):
                    if kind == "right":
                        rs = [r for key, v in right.items() if key[0] == group for r in v]
                    else:
                        rs = [r for key, v in wrong.items() if key[0] == group and key[2] == kind for r, _ in v]
                    per.append(f"{sum(hit(r) for r in rs)} of {len(rs)}")
                cells.append(" / ".join(per))
            rows.append(f"| {bound:g} | " + " | ".join(cells) + " |")
    return rows


def speed(runs: int = 5) -> str:
    """The time the mapped check adds: bench_align_italian.py's 10 s case aligned with and without
    it, alternately (the median of `runs` each, after one warm-up of each)."""
    import time

    from animatronic.align import synthesis
    case = I.make_case(" ".join(I.TUNE_TEXTS[4:6]), 300, pitch_cents=-250)
    spent: dict[bool, list[float]] = {True: [], False: []}
    inside: list[float] = []
    real = synthesis._check_mapped

    def timed(*args):
        t = time.perf_counter()
        try:
            real(*args)
        finally:
            inside.append(time.perf_counter() - t)

    for k in range(runs + 1):
        for on in (True, False):
            with mock.patch.object(synthesis, "_check_mapped", timed if on else (lambda *a: None)):
                t0 = time.perf_counter()
                synthesis.align_by_synthesis(case.samples, case.rate, case.text, "it")
                if k:
                    spent[on].append(time.perf_counter() - t0)
    audio = len(case.samples) / case.rate
    on, off = (float(np.median(spent[b])) for b in (True, False))
    return (f"{audio:.1f} s of speech: {off:.2f} s without the mapped check ({audio / off:.1f}x real time), "
            f"{on:.2f} s with it ({audio / on:.1f}x); the check itself {float(np.median(inside[1:])):.2f} s "
            f"(the first, the model loaded, {inside[0]:.2f} s)")


SWEEP = (1.55, 1.7, 1.9, 2.0, 2.2, 2.3, 2.5)
MAPPED_SWEEP = (30, 35, 40, 45, 50)


if __name__ == "__main__":
    if "--dump" in sys.argv:
        DUMP = sys.argv[sys.argv.index("--dump") + 1]
    if "--speed" in sys.argv:
        print(speed())
        sys.exit(0)
    print("\n".join(part_italian("--quick" in sys.argv, "--verbose" in sys.argv, "--edges" in sys.argv)))
