"""Right texts on espeak-ng's voices: accepted? And the wrong texts beside them: refused?

    python3 benchmarks/bench_align_voices.py [--voices en,en-us,it] [--sentences 1,2,4,6,8] [--offsets 0,4] [--it22]

espeak-ng's formant voices are far from the acoustic model's speakers and from Festival's
diphone voices, the two references `align`'s checks compare a recording with
(docs/align.md), so they are where right texts get refused. Each recording is `espeak-ng -v
VOICE -w` (its default rate) saying N sentences of a list as one text (from the list's first,
and from the one at each of --offsets, the list taken round), with the
full stops between them or with none (one run-on sentence, which espeak-ng says without the
pauses), for N in --sentences. Each recording is aligned as `align` does (core.align_samples,
every check on) to

- its own text (a refusal is a right text refused);
- the text with its last sentence replaced by another one of the list (N=1: another sentence);
- the text with one word of its last sentence replaced by an unrelated word.

English: ten Harvard sentences (list 1, as bench_align_mismatch.py); Italian: eight short
sentences written for this benchmark (none of bench_align_italian.py's, on which the
Italian path was tuned). `--it22`: also `espeak-ng -v it` saying each of bench_align_italian.py's
22 texts alone, its own text only. Markdown tables on stdout, each refusal's first words on
stderr.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import soundfile

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from animatronic.align.core import align_samples  # noqa: E402
from animatronic.errors import TimingError  # noqa: E402

ENGLISH = [
    "The birch canoe slid on the smooth planks.", "Glue the sheet to the dark blue background.",
    "It's easy to tell the depth of a well.", "These days a chicken leg is a rare dish.",
    "Rice is often served in round bowls.", "The juice of lemons makes fine punch.",
    "The box was thrown beside the parked truck.", "The hogs were fed chopped corn and garbage.",
    "Four hours of steady work faced us.", "A large size in stockings is hard to sell.",
]
ITALIAN = [
    "Il papà mangia una mela buona.", "Bruno ha imparato a ballare il mambo.",
    "La mamma compra il pane e il burro.", "Abbiamo mangiato un panino al bar.",
    "Domani partiamo presto per Roma.", "Mio fratello beve molto latte.",
    "Il bambino gioca nel parco.", "Le montagne sono bianche di neve.",
    "Oggi piove sulla città.", "La nonna prepara una torta di mele.",
]
#: An unrelated word put in place of one word of the last sentence.
STRANGER = {"en": "yellow", "it": "cioccolato"}


def espeak(text: str, voice: str) -> tuple:
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "espeak.wav"
        subprocess.run(["espeak-ng", "-v", voice, "-w", str(wav), text], check=True)
        samples, rate = soundfile.read(str(wav), dtype="float32")
    return samples, rate


def joined(sentences: list[str], punctuated: bool) -> str:
    """The sentences as one text: as written, or as one run-on sentence (no full stops between)."""
    if punctuated:
        return " ".join(sentences)
    return " ".join(s.rstrip(".") for s in sentences) + "."


def texts(sentences: list[str], pool: list[str], lang: str, punctuated: bool) -> dict[str, str]:
    """The right text and the two wrong ones of a recording of `sentences`."""
    n = len(sentences)
    other = pool[n % len(pool)] if n < len(pool) else pool[0]
    last = sentences[-1].rstrip(".").split()
    k = len(last) // 2
    replaced = " ".join(last[:k] + [STRANGER[lang]] + last[k + 1:]) + "."
    return {"right": joined(sentences, punctuated),
            "sentence replaced": joined(sentences[:-1] + [other], punctuated),
            "word replaced": joined(sentences[:-1] + [replaced], punctuated)}


def refused(samples, rate: int, text: str, lang: str) -> str | None:
    """The refusal's message, or None when the text is taken."""
    try:
        align_samples(samples, rate, text, lang, "case")
    except TimingError as e:
        return str(e)
    return None


def part_voice(voice: str, counts: list[int], offsets: list[int]) -> list[str]:
    lang = "it" if voice.startswith("it") else "en"
    pool = ITALIAN if lang == "it" else ENGLISH
    rows = [f"\n**espeak-ng -v {voice}** (refused: right texts / sentence replaced / word replaced)\n",
            "| sentences | from | seconds | full stops | right text | sentence replaced | word replaced |",
            "|---|---|---|---|---|---|---|"]
    totals = {"right": [0, 0], "sentence replaced": [0, 0], "word replaced": [0, 0]}
    for n, offset, punctuated in ((n, o, p) for n in counts for o in offsets for p in (True, False)):
        ring = pool[offset:] + pool[:offset]
        said = texts(ring[:n], ring, lang, punctuated)
        samples, rate = espeak(said["right"], voice)
        cells = []
        for kind, text in said.items():
            why = refused(samples, rate, text, lang)
            totals[kind][0] += why is not None
            totals[kind][1] += 1
            cells.append("refused" if why else "taken")
            if why and kind == "right":
                sys.stderr.write(f"{voice} {n}@{offset} {'.' if punctuated else '-'} right refused: {why[:160]}\n")
        rows.append(f"| {n} | {offset + 1} | {len(samples) / rate:.1f} | {'yes' if punctuated else 'no'} | "
                    + " | ".join(cells) + " |")
        sys.stderr.write(f"{voice} {n}@{offset} {'.' if punctuated else '-'}: {cells}\n")
    rows.append("| all | | | | " + " | ".join(f"{a} of {b}" for a, b in totals.values()) + " |")
    return rows


def part_it22() -> list[str]:
    import bench_align_italian as I
    all_texts = I.TUNE_TEXTS + I.HELD_OUT_TEXTS + I.BILABIAL_TEXTS + I.BILABIAL_TEXTS_2
    bad = []
    for text in all_texts:
        samples, rate = espeak(text, "it")
        why = refused(samples, rate, text, "it")
        if why:
            bad.append(f"{text[:40]}...: {why[:120]}")
            sys.stderr.write(f"it22 refused: {text[:40]}: {why[:160]}\n")
    return [f"\n**espeak-ng -v it, bench_align_italian.py's {len(all_texts)} texts alone**: "
            f"{len(bad)} of {len(all_texts)} right texts refused\n"] + [f"- {b}" for b in bad]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--voices", default="en,en-us,it")
    ap.add_argument("--sentences", default="1,2,4,6,8")
    ap.add_argument("--offsets", default="0,4", help="where in the list the recordings' sentences start")
    ap.add_argument("--it22", action="store_true")
    args = ap.parse_args()
    counts = [int(n) for n in args.sentences.split(",")]
    out = []
    for voice in args.voices.split(","):
        if voice:
            out += part_voice(voice, counts, [int(o) for o in args.offsets.split(",")])
    if args.it22:
        out += part_it22()
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
