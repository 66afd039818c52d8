"""Lips and jaw against real speakers: r per recording, fitted on the others (leave one recording out).

    python benchmarks/bench_lips.py [--data FOLDER] [--recordings F.mat F.ema F.txy ...]
                                    [--held-back F.mat ...] [--priors 1e-3] [--leads 0.02]
                                    [--jaw-alphas 0.1] [--lip-resistances 1] [--no-classes]

For each recording (default: the three shared ones, Haskins F01, MOCHA-TIMIT fsew0_001, X-ray
microbeam jw11 /sa/ series, under FOLDER: $ANIMATRONIC_ARTICULATORY, else ../shared/data/articulatory
beside the repository) prints Pearson r at zero lag over the speech, of the plan from the
recording's reference phone timings against the speaker's own sensors (animatronic/fit/english.py):
lips = ULO + LLO against the distance between the lip sensors, jaw = JO against the jaw sensor's
distance from the upper incisor. Three parameter sets:

- `before`: the Italian-mapped English set the fit starts from (docs/fit/en-mapped.yaml);
- `held out`: the sentence fit (english.SENTENCE_FIT, with its plausibility guards) of all the
  *other* recordings, from `before` (a recording of fewer than english.MIN_PHONES phones, as the
  /sa/ series, informs no target: docs/fit.md, "Plausible targets");
- `shipped`: config/params/en.yaml (fitted on the shared recordings that inform targets: in-sample
  for them).

`--held-back` recordings (any format, never fitted on) are scored with the fit of all the others.
With several `--priors`, `--leads` or `--jaw-alphas` (the jaw dominance weight of the consonants
whose jaw follows the vowels, english.JAW_ALPHA; 1 is the ordinary weight) or `--lip-resistances`
(every non-closure phone's resistance on the lips' heights, english.LIP_RESISTANCE; 0.97 is the
paper's starting value, the set's default), every combination is
run and its mean held-out r printed: the measurement that chose them, and that shows whether a
global articulatory lead (the plan shifted earlier by L) would help held out. `--no-classes` fits
every target on its own (no class shifts: english.target_classes), the fit before them. Progress on stderr, the table on stdout.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")   # as `animatronic fit`: vector-sized linear algebra

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SHARED = ("haskins/F01_B01_S01_R01_N.mat", "mocha/fsew0_001.ema", "xrmb/jw11_tp005.txy")


def data_root() -> Path:
    env = os.environ.get("ANIMATRONIC_ARTICULATORY")
    if env:
        return Path(env)
    sys.path.insert(0, str(ROOT / "tests"))
    import articulatory  # the tests' own lookup (worktrees find the main checkout's neighbour)
    return articulatory.root()


def progress(text: str) -> None:
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path)
    ap.add_argument("--recordings", nargs="+", type=Path)
    ap.add_argument("--held-back", nargs="+", type=Path, default=[])
    ap.add_argument("--priors", nargs="+", type=float)
    ap.add_argument("--leads", nargs="+", type=float)
    ap.add_argument("--jaw-alphas", nargs="+", type=float)
    ap.add_argument("--lip-resistances", nargs="+", type=float)
    ap.add_argument("--no-classes", action="store_true")
    args = ap.parse_args()

    from animatronic.engine.params import load_default_params, load_params
    from animatronic.fit.english import (JAW_ALPHA, LIP_RESISTANCE, SENTENCE_FIT, fit as fit_english, judged,
                                         load_recording)

    root = args.data or data_root()
    paths = args.recordings or [root / r for r in SHARED]
    missing = [str(p) for p in [*paths, *args.held_back] if not Path(p).is_file()]
    if missing:
        print(f"error: recordings not found: {', '.join(missing)} (set --data or $ANIMATRONIC_ARTICULATORY; "
              f"see docs/cli.md, 'Getting the recordings')", file=sys.stderr)
        return 2
    recordings = [load_recording(p) for p in paths]
    held_back = [load_recording(p) for p in args.held_back]
    before = load_params(ROOT / "docs" / "fit" / "en-mapped.yaml")
    shipped = load_default_params("en")
    priors = args.priors or [SENTENCE_FIT.prior]
    leads = args.leads or [SENTENCE_FIT.lead]
    alphas = args.jaw_alphas or [JAW_ALPHA]
    resistances = args.lip_resistances or [LIP_RESISTANCE]

    def fit(recs, init, options, jaw_alpha, lip_resistance):
        return fit_english(recs, init, options, jaw_alpha=jaw_alpha, lip_resistance=lip_resistance,
                           classes=not args.no_classes)

    results = {}
    for prior, lead, alpha, res in itertools.product(priors, leads, alphas, resistances):
        options = replace(SENTENCE_FIT, prior=prior, lead=lead)
        tag = f"prior {prior:g}, lead {lead * 1000:.0f} ms, jaw alpha {alpha:g}, lip resistance {res:g}"
        rows = []
        for rec in recordings:
            others = [r for r in recordings if r is not rec]
            t0, c0 = time.perf_counter(), time.process_time()
            o = fit(others, before, options, alpha, res)
            progress(f"{tag}: without {rec.name}: {o.solution.iterations} iterations, "
                     f"{time.perf_counter() - t0:.1f} s ({time.process_time() - c0:.1f} s CPU)")
            rows.append(judged(rec, o.fitted))
        results[prior, lead, alpha, res] = rows
        lips = sum(r[0] for r in rows) / len(rows)
        jaw = sum(r[1] for r in rows) / len(rows)
        progress(f"{tag}: mean held-out r lips {lips:.3f}, jaw {jaw:.3f}")

    default = (SENTENCE_FIT.prior, SENTENCE_FIT.lead, JAW_ALPHA, LIP_RESISTANCE)
    chosen = default if default in results else next(iter(results))
    print(f"Pearson r at zero lag over the speech, plan from the reference timings "
          f"(held out: fitted on the other {len(recordings) - 1} recordings, prior {chosen[0]:g}, "
          f"lead {chosen[1] * 1000:.0f} ms, jaw alpha {chosen[2]:g}, lip resistance {chosen[3]:g}"
          f"{', no classes' if args.no_classes else ''})\n")
    print("| recording | lips before | lips held out | lips shipped | jaw before | jaw held out | jaw shipped |")
    print("|---|---|---|---|---|---|---|")
    for rec, held in zip(recordings, results[chosen]):
        b, s = judged(rec, before), judged(rec, shipped)
        print(f"| {rec.name} | {b[0]:.2f} | {held[0]:.2f} | {s[0]:.2f} | {b[1]:.2f} | {held[1]:.2f} | {s[1]:.2f} |")
    if held_back:
        t0 = time.perf_counter()
        o = fit(recordings, before, replace(SENTENCE_FIT, prior=chosen[0], lead=chosen[1]), chosen[2], chosen[3])
        progress(f"fit of all {len(recordings)} recordings: {time.perf_counter() - t0:.1f} s")
        for rec in held_back:
            b, s, h = judged(rec, before), judged(rec, shipped), judged(rec, o.fitted)
            print(f"| {rec.name} (held back) | {b[0]:.2f} | {h[0]:.2f} | {s[0]:.2f} | {b[1]:.2f} | {h[1]:.2f} | {s[1]:.2f} |")
    if len(results) > 1:
        names = " | ".join(r.name for r in recordings)
        print(f"\nHeld-out r (lips / jaw) per prior weight, lead, jaw alpha and lip resistance:\n\n| prior | lead (ms) "
              f"| jaw alpha | lip resistance | mean lips | mean jaw | {names} |\n|---|---|---|---|---|---|"
              + "---|" * len(recordings))
        for (prior, lead, alpha, res), rows in results.items():
            print(f"| {prior:g} | {lead * 1000:.0f} | {alpha:g} | {res:g} | {sum(r[0] for r in rows) / len(rows):.3f} | "
                  f"{sum(r[1] for r in rows) / len(rows):.3f} | "
                  + " | ".join(f"{a:.2f} / {b:.2f}" for a, b in rows) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
