"""Write config/params/en.yaml: the English set fitted on real English articulography.

    python docs/fit/make_params_en.py [--data FOLDER] [-o config/params/en.yaml]

Fits the sentence fit (animatronic/fit/english.py, SENTENCE_FIT) of the three shared recordings
(Haskins F01 "The birch canoe slid on the smooth planks.", MOCHA-TIMIT fsew0_001 "This was easy
for us.", the X-ray microbeam jw11 /sa/ series) from docs/fit/en-mapped.yaml (the Italian-mapped
set it replaces), and writes the result in the shipped file's compact form, each phoneme's line
saying where its values come from: fitted (and on which recordings' frames), or, for a phone the
recordings do not have, kept from the mapped set with its Italian source. FOLDER as for
benchmarks/bench_lips.py. Progress on stderr.
"""

from __future__ import annotations

import argparse
import os
import re
import textwrap
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from animatronic.engine.params import COEFFICIENTS, IDX, load_params  # noqa: E402
from animatronic.fit.english import (CHANNELS, GAIN_NOTE, JAW_ALPHA, JAW_BOX, JAW_FOLLOWERS,  # noqa: E402
                                     LIP_RESISTANCE, SENTENCE_FIT, fit, informs_targets, jaw_followers,
                                     load_recording, local_lips, phone_class, plausible_start, target_classes)
from animatronic.fit.pipeline import stderr_progress  # noqa: E402

SEED = HERE / "en-mapped.yaml"
SHARED = ("haskins/F01_B01_S01_R01_N.mat", "mocha/fsew0_001.ema", "xrmb/jw11_tp005.txy")
SHORT = {"F01_B01_S01_R01_N": "Haskins F01", "fsew0_001": "MOCHA fsew0", "jw11_tp005": "XRMB jw11"}
DEFAULT_COEF = {"alpha": 1.0, "theta_bw": 15.0, "theta_fw": 15.0, "c_bw": 1.0, "c_fw": 1.0,
                "resistance": 0.97, "beta_bw": 0.0, "beta_fw": 0.0, "p_bw": 1.0, "p_fw": 1.0, "anchor": 0.5}


def seed_notes() -> dict[str, str]:
    """The mapped set's comment for each phoneme (its Italian source), from its own lines."""
    notes, section = {}, ""
    for line in SEED.read_text(encoding="utf-8").splitlines():
        head = re.match(r"^  # ---- (.*)$", line)
        if head:
            section = head.group(1).strip()
        m = re.match(r"^  ([a-z#]+):(.*)$", line)
        if m:
            c = re.search(r"#\s*(.*)$", m.group(2))
            notes[m.group(1)] = c.group(1).strip() if c else section
    return notes


def fmt(v: float) -> str:
    return f"{v:.4g}" if abs(v) >= 100 else f"{round(v, 3):g}"


def phoneme_line(ps, p: int) -> str:
    """`{coef: v, ..., ULO: t, ..., JO: {target: t, coef: v}}`: phoneme-level coefficients (each
    one's most common value over the channels, where not the default), then each channel's target
    (2 decimals: the recordings' precision), with the coefficients in which the channel differs
    (the lips' resistance, english.LIP_RESISTANCE; the jaw of english.JAW_FOLLOWERS)."""
    items = []
    common = {}
    for coef in COEFFICIENTS:
        if coef == "target":
            continue
        values, counts = np.unique(ps.table[IDX[coef], p, :], return_counts=True)
        common[coef] = values[np.argmax(counts)]
        if common[coef] != DEFAULT_COEF[coef]:
            items.append(f"{coef}: {fmt(float(common[coef]))}")
    for c, ch in enumerate(ps.channels):
        own = [f"{coef}: {fmt(float(ps.table[IDX[coef], p, c]))}" for coef in COEFFICIENTS
               if coef != "target" and ps.table[IDX[coef], p, c] != common[coef]]
        target = f"{ps.table[IDX['target'], p, c]:.2f}"
        items.append(f"{ch}: {{target: {target}, {', '.join(own)}}}" if own else f"{ch}: {target}")
    return "{" + ", ".join(items) + "}"


def coverage(outcome) -> dict[str, dict[str, int]]:
    """Phoneme -> recording -> fitted frames inside its segments."""
    out: dict[str, dict[str, int]] = {}
    ps = outcome.problem.params
    for t in outcome.fit_tokens:
        seg = np.clip(np.searchsorted(t.timeline.start, t.times, side="right") - 1, 0, len(t.timeline) - 1)
        for p, n in zip(*np.unique(t.timeline.phoneme[seg], return_counts=True)):
            out.setdefault(ps.phonemes[p], {})[t.name] = int(n)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path)
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "config" / "params" / "en.yaml")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT / "tests"))
    import articulatory
    root = args.data or articulatory.root()
    paths = [root / r for r in SHARED]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        print(f"error: recordings not found: {', '.join(missing)}", file=sys.stderr)
        return 2
    seed = load_params(SEED)
    start = plausible_start(local_lips(jaw_followers(seed)))
    classes = target_classes(seed)
    recordings = [load_recording(p) for p in paths]
    unused = [SHORT.get(r.name, r.name) for r in recordings if not informs_targets(r)]
    started = time.perf_counter()
    outcome = fit(recordings, seed, SENTENCE_FIT, progress=stderr_progress)
    sys.stderr.write(f"fitted in {time.perf_counter() - started:.1f} s\n")
    fitted = outcome.fitted
    notes = seed_notes()
    cover = coverage(outcome)
    o = SENTENCE_FIT
    fitted_names = {fitted.phonemes[p] for fp in outcome.problem.free for p in fp.phonemes
                    if sum(cover.get(fitted.phonemes[p], {}).values()) >= o.min_frames}
    norm = outcome.solution.normalisation
    if unused != ["XRMB jw11"]:
        raise SystemExit(f"the header says only the X-ray microbeam informs no target; here: {unused}")
    lines = [
        "# English parameter set for the Cosi et al. (2003) coarticulation model: Festival's English",
        "# \"radio\" phone set (voice kal_diphone), including the silence `pau`.",
        "#",
        "# Fitted on real English articulography (written by docs/fit/make_params_en.py; how it is judged:",
        "# docs/performance.md, \"Lips against real speakers\"; the guards: docs/fit.md, \"Plausible",
        "# targets\"): the Haskins IEEE rate-comparison speaker F01 (\"The birch canoe slid on the smooth",
        "# planks.\") and MOCHA-TIMIT fsew0_001 (\"This was easy for us.\"), planned from their reference",
        "# phone timings. The X-ray microbeam jw11 /sa/ series informs no target (two phones, which its",
        "# speaker's offset and gain alone would fit): it is only judged. Start: docs/fit/en-mapped.yaml",
        "# (the Italian measurements of config/params/it.yaml mapped to the nearest English phone, the set",
        "# this one replaces), each target clipped into its phone class's box. The fit:",
        f"#   animatronic fit CORPUS --params docs/fit/en-mapped.yaml --channels {','.join(CHANNELS)} --free target",
        f"#     --normalise --prior {o.prior:g} --lead {o.lead:g} --keep-closures --speech-only",
        f"#     {' '.join('--bound ' + b for b in o.bounds)} --max-evaluations {o.max_evaluations}",
        "#   with the guards of animatronic/fit/english.py (SENTENCE_FIT; not command-line options):",
        "#   jaw targets by class (mm): " + ", ".join(f"{k} {lo:g}-{hi:g}" for k, (lo, hi) in JAW_BOX.items()) + ";",
        "#   lips from contact to the mapped set's largest (1.5 times that for open and mid vowels, at",
        "#   least 1.5/3 mm); each speaker's gain " + f"{o.gain_range[0]:g}-{o.gain_range[1]:g}" + " and offset within "
        + f"{o.offset_margin:g} mm of its tightest",
        *[f"#   {line}" for line in textwrap.wrap("posture (" + GAIN_NOTE + ");", 94)],
        "#   targets tied through phonological classes (docs/fit.md, \"Classes\"): the lips by place and",
        "#   rounding (rounded, front, central vowels, coronal, dorsal consonants), the jaw by vowel height",
        "#   (open, mid, close) and consonant class (coronal; labial, velar, /h/, /r/): each class's targets",
        "#   share a shift under the prior, each phone deviates from it under the prior, and a phone with",
        f"#   fewer than {o.min_frames} frames inside its segments moves with its class only; a phone seen in n",
        f"#   frames has sqrt(1 + {o.thin_frames:g}/n) times the prior. On the jaw, " + " ".join(JAW_FOLLOWERS),
        f"#   have the ordinary dominance at alpha {JAW_ALPHA:g} (their jaw follows the vowels: Keating et al. 1994).",
        f"#   On the lips' heights every phone has resistance {LIP_RESISTANCE:g} (a phone's influence on the lip aperture",
        "#   ends at its neighbours' targets); the protrusion and mouth corners keep 0.97.",
        "#   The prior's weight, the lead, that alpha and that resistance were chosen by the",
        "#   leave-one-recording-out score of these recordings. Speakers' normalisation (offset mm, gain):",
    ]
    for s, sp in enumerate(norm.speakers):
        lines.append(f"#   {sp}: " + ", ".join(f"{ch} {norm.offset[s, c]:+.2f} x{norm.gain[s, c]:.2f}"
                                               for c, ch in enumerate(norm.channels)))
    lines += [
        "# Fitted: the targets of the phones the recordings speak often enough (each line names the",
        "# recordings and their frames inside the phone). Not fitted, kept from the mapped set (clipped into",
        "# the class's box where it lies outside, said on the line): LW (no recording measures the mouth",
        "# corners), ULP and LLP (the real protrusion spans many times the mapped one: a scale the",
        "# speakers' gains cannot tell from the targets), every dominance coefficient (theta, c: freeing",
        "# them, per phone or shared by all, scored lower held out), and every phone the recordings do not",
        "# have or have too little of (moved with its class where the class moved, said on the line).",
        "# Closures (/p b m f v/): lip dominance, resistance 1 and lip targets kept (Table 2 for /p b m/:",
        "# what closes the lips at any rate, and how far they press, which sensors cannot see; they pin",
        "# the lips' zero for the other phones); only their jaw is fitted. /hh hv/ keep alpha 0.3 on the lips.",
        "# Resistance (docs/model.md): a phone's resistance bounds its neighbours' influence; 1 on ULO/LLO.",
        "model: cosi",
        "shape: look-ahead",
        "silence: pau",
        "silence_max: 0.3",
        f"# The movement runs {o.lead * 1000:.0f} ms ahead of the phone timings (docs/model.md, \"Lead\"): real lips",
        "# lead the acoustic boundaries; the fitted targets carry most of it, and this lead scored best",
        "# held out of 0, 10 and 20 ms (docs/performance.md).",
        f"lead: {o.lead:g}",
        "channels: [ULO, LLO, ULP, LLP, LW, JO]",
        "defaults:",
        "  alpha: 1.0",
        "  theta_bw: 15.0",
        "  theta_fw: 15.0",
        "  c_bw: 1.0",
        "  c_fw: 1.0",
        "  resistance: 0.97",
        "aliases:",
        "  pau: [\"h#\", \"brth\", \"#\", \"sil\", \"_\", \"sp\", \"SIL\"]",
        "# Closures: the phones the shaping stage closes on the robot (the lips meet: bilabial) or",
        "# brings the lower lip to its target for (labiodental: lower lip at the upper teeth).",
        "closures:",
        "  bilabial: [p, b, m, em]",
        "  labiodental: [f, v]",
        "phonemes:",
    ]
    for p, ph in enumerate(fitted.phonemes):
        if ph == "pau":
            why = "rest: 0 mm (not fitted; pauses are the speaker's own posture)"
        elif ph in fitted_names:
            frames = ", ".join(f"{SHORT.get(k, k)} {n}" for k, n in cover.get(ph, {}).items())
            why = f"fitted ({frames} frames)"
        else:
            n = sum(cover.get(ph, {}).values())
            src = notes.get(ph, "see en-mapped.yaml")
            why = (f"too little evidence ({n} frames < {o.min_frames}): the mapped value ({src})" if n
                   else f"not in the recordings: the mapped value ({src})")
            moved = [ch for ch in CHANNELS if any(ch == cch and ph in g for cch, g in classes)
                     and abs(fitted.table[IDX["target"], p, fitted.channels.index(ch)]
                             - start.table[IDX["target"], start.phonemes.index(ph), start.channels.index(ch)]) > 0.005]
            if moved:
                why += f", moved with its class on {'/'.join(moved)}"
            p0 = seed.phonemes.index(ph)
            clipped = [ch for c, ch in enumerate(seed.channels) if ch in CHANNELS and abs(
                start.table[IDX["target"], p0, c] - seed.table[IDX["target"], p0, c]) > 1e-9]
            if clipped:
                why += f", {'/'.join(clipped)} clipped into the {phone_class(ph)} box"
        lines.append(f"  {ph}: {phoneme_line(fitted, p)}   # {why}")
    text = "\n".join(lines) + "\n"
    from animatronic.engine.params import parse_params
    import yaml
    check = parse_params(yaml.safe_load(text), str(args.output))
    worst = float(np.max(np.abs(check.table - fitted.table[:, [fitted.phonemes.index(x) for x in check.phonemes]])))
    if worst > 0.0051:
        raise SystemExit(f"the compact form differs from the fit by {worst} (more than the rounding)")
    from animatronic.fileio import atomic_write
    with atomic_write(args.output) as f:
        f.write(text)
    sys.stderr.write(f"wrote {args.output}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
