"""Italian alignment by synthesis, measured on audio with known phone timings it did not make.

    python benchmarks/bench_align_italian.py [--quick] [--cases tune|held-out|all|bilabial|bilabial-2] [--no-baseline] [--snr DB] [--voice lp|espeak] [--misses]
    python benchmarks/bench_align_italian.py --steps [--cases ...] | --robustness | --mismatch

No labelled Italian recordings are public, so each case is built here: Festival's `lp_diphone`
voice (the aligner's template is the other voice, `pc_diphone`, so the two never share a
recording) speaks a text and says where each phone is; the audio is then
  * pitch-shifted by resampling (sox `speed`: pitch and formants move, durations scale exactly),
  * time-warped unevenly: cut into stretches of 0.3-0.9 s, each through sox `tempo -s` with its own
    factor (0.8-1.25), so the rate changes every few phones,
  * and mixed with white noise at 20 dB SNR (speech RMS over the voiced frames),
and the known phone times are carried through the same resampling and piecewise-linear warps.
The aligner gets the audio and the text, never the truth. `--voice espeak` makes the same cases
from espeak-ng's Italian instead (same texts, seeds, shifts, warps and noise), a voice unlike both
Festival voices whose phone times are exact by construction; how its labels are read and paired
with the aligner's phones: benchmarks/espeak_truth.py.

Printed per case set: phone boundaries within 20 ms of the truth (and 40 ms), the median error,
bilabials found (the reference /p b m/ midpoint inside a produced /p b m/) with the closest call
(the smallest distance of a reference midpoint inside its produced bilabial from that one's
nearer edge; negative: a miss), and the speed as a
multiple of real time (audio seconds / seconds aligning, template synthesis included), beside the
same numbers for the plain MFCC DTW baseline (13 MFCCs, mean-normalised, 10 ms frames,
symmetric DTW, no refinement). The texts are split into those the method was tuned on and those held out; each
text gives two cases, pitch shifted up (200-400 cents) in one and down in the other. Last, the
time to align about 10 s of speech (two texts as one recording).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from animatronic.segments import Segment

sys.path.insert(0, str(Path(__file__).resolve().parent))
import espeak_truth  # noqa: E402  (the second test voice, beside this file)

#: The texts the method's choices were measured on.
TUNE_TEXTS = [
    "Il papà mangia una mela rossa, mentre la bambina beve il latte.",
    "Ogni mattina prendo il pane fresco dal fornaio vicino al mare.",
    "Mamma, posso comprare un biglietto per il museo di Bologna?",
    "La primavera porta profumi di fiori e pomeriggi pieni di sole.",
    "Il sindaco ha promesso di ampliare il parco comunale entro il prossimo marzo.",
    "Abbiamo passato tre settimane a Palermo, tra mercati, musei e bagni in mare.",
    "Bisogna bere molta acqua quando fa caldo, soprattutto in montagna.",
    "Mio fratello suona il pianoforte ogni sera dopo cena, per un'ora.",
]
#: Texts never looked at while choosing: the held-out measurement.
HELD_OUT_TEXTS = [
    "Il bambino aspetta la mamma davanti alla porta della scuola.",
    "Per cena abbiamo preparato una zuppa di pomodoro e basilico.",
    "Il treno per Milano parte dal binario nove alle sette precise.",
    "Mia nonna mi racconta sempre storie bellissime sul passato.",
]
#: Texts rich in bilabials (initial, intervocalic, after consonants, the clusters mb mp mbr mpr,
#: the geminates pp bb mm), written after the bilabial floor was fixed. Measured once with it,
#: they showed the /p/ after a pause as the weak point (the release step came after), so they
#: are held out for the floor only; BILABIAL_TEXTS_2 were written after both steps.
BILABIAL_TEXTS = [
    "Il babbo ha comprato un ombrello blu per la bimba, perché a febbraio piove sempre.",
    "Pippo e Beppe hanno appena preso un cappello bianco e un impermeabile marrone.",
    "Mamma mia, il tempo cambia in fretta: stamattina sembrava estate, adesso piove a dirotto.",
    "Abbiamo mangiato un panino col prosciutto e bevuto una birra ambrata sul prato.",
    "Il mio compagno di banco ama i numeri primi e risolve problemi complicati senza sbagliare.",
]
#: Bilabial-rich again, with /p b/ after pauses (initial, after commas): written after the method
#: was fixed, measured once.
BILABIAL_TEXTS_2 = [
    "Papà, passami il burro e la marmellata, per piacere.",
    "Bruno ha imparato a ballare il mambo in un bel locale sopra il porto.",
    "Prima di partire, Bianca compra sempre pomodori, pesche e un pezzo di pecorino.",
    "Il campanile del paese batte le ore, mentre i bambini giocano a palla nel prato.",
    "Ogni mattina Paolo porta il cane a spasso lungo il fiume, poi beve un cappuccino.",
]
TEST_VOICE = "lp_diphone"
#: `--voice espeak`: espeak-ng's Italian as the test voice, its phone times exact by construction
ESPEAK = "espeak"
VOICES = {"lp": TEST_VOICE, "espeak": ESPEAK}
BILABIALS = frozenset({"p", "b", "m"})
SILENCE = "#"


@dataclass
class Case:
    text: str
    samples: np.ndarray     # float32 mono
    rate: int
    truth: list[Segment]    # the warped segments of the test voice
    scored: list[bool] | None = None    # espeak-ng's voice: which truth ends are scored (espeak_truth)


def _sox(args: list[str]) -> None:
    run = subprocess.run(["sox", *args], capture_output=True)
    if run.returncode:
        raise RuntimeError(f"sox {' '.join(args)}: {run.stderr.decode(errors='replace')}")


def _read(path: Path) -> tuple[np.ndarray, int]:
    import soundfile
    x, rate = soundfile.read(str(path), dtype="float32", always_2d=True)
    return x.mean(axis=1), rate


def _write(path: Path, x: np.ndarray, rate: int) -> None:
    import soundfile
    soundfile.write(str(path), x, rate, subtype="FLOAT")


def make_case(text: str, seed: int, *, pitch_cents: float | None = None, snr_db: float = 20.0,
              tempo_range: tuple[float, float] = (0.8, 1.25), voice: str = TEST_VOICE) -> Case:
    """One test recording: `voice` saying `text`, pitch-shifted, warped per stretch, noisy.
    `voice` is a Festival voice or "espeak" (espeak-ng's Italian, benchmarks/espeak_truth.py)."""
    from animatronic.tts.festival import synthesize

    rng = np.random.default_rng(seed)
    if pitch_cents is None:
        pitch_cents = float(rng.choice([-1, 1]) * rng.uniform(200, 400))
    with tempfile.TemporaryDirectory(prefix="bench-align-it-") as tmp:
        src, shifted = Path(tmp, "src.wav"), Path(tmp, "shifted.wav")
        scored = None
        if voice == ESPEAK:
            segs, scored = espeak_truth.synthesize(text, src)
        else:
            segs = synthesize(text, lang="it", voice=voice, wav_path=src)
        # sox `speed K` resamples: every time is divided by K exactly, pitch moves by K.
        k = 2.0 ** (pitch_cents / 1200.0)
        _sox([str(src), "-e", "floating-point", "-b", "32", str(shifted), "speed", f"{k:.6f}",
              "rate", "-v", "16000"])
        x, rate = _read(shifted)
        cuts = _cuts(len(x) / rate, rng)
        pieces, warp = [], []          # warp: (input start, input end, output start, output end)
        out_t = 0.0
        for i, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
            factor = float(rng.uniform(*tempo_range))
            piece_in, piece_out = Path(tmp, f"p{i}.wav"), Path(tmp, f"q{i}.wav")
            _write(piece_in, x[int(round(a * rate)):int(round(b * rate))], rate)
            _sox([str(piece_in), str(piece_out), "tempo", "-s", f"{factor:.4f}"])
            y, _ = _read(piece_out)
            pieces.append(y)
            dur = len(y) / rate
            warp.append((a, b, out_t, out_t + dur))
            out_t += dur
        y = np.concatenate(pieces).astype(np.float64)
    truth = [Segment(s.label, _warp(s.start / k, warp), _warp(s.end / k, warp)) for s in segs]
    y = _add_noise(y, rate, snr_db, rng)
    return Case(text, y.astype(np.float32), rate, truth, scored)


def _cuts(duration: float, rng: np.random.Generator) -> list[float]:
    cuts = [0.0]
    while duration - cuts[-1] > 1.0:
        cuts.append(cuts[-1] + float(rng.uniform(0.3, 0.9)))
    cuts.append(duration)
    return cuts


def _warp(t: float, warp: list[tuple[float, float, float, float]]) -> float:
    for a, b, c, d in warp:
        if t <= b:
            return c + (min(max(t, a), b) - a) * (d - c) / (b - a)
    return warp[-1][3]


def _add_noise(y: np.ndarray, rate: int, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    frame = int(0.02 * rate)
    n = len(y) // frame
    energy = (y[:n * frame].reshape(n, frame) ** 2).mean(axis=1)
    speech = energy[energy > 0.01 * energy.max()]
    signal_power = float(speech.mean()) if len(speech) else float(energy.mean())
    noise = rng.standard_normal(len(y)) * np.sqrt(signal_power / 10 ** (snr_db / 10))
    return y + noise


# ---- scoring -------------------------------------------------------------------------------
def boundaries(segments: list[Segment]) -> np.ndarray:
    """The times between consecutive segments (the first start and the last end excluded)."""
    return np.array([s.end for s in segments[:-1]])


def score(truth: list[Segment], found: list[Segment], scored: list[bool] | None = None
          ) -> dict[str, float]:
    """Boundary errors (each truth phone's end against its found phone's end) and bilabials
    found. The found phones are the truth's, but for any pause the aligner put in where the
    truth has none: those are skipped (the phone before it ends where the pause starts).
    With `scored` (espeak-ng's voice, whose phones are not Festival's), the two sequences are
    paired by espeak_truth.matched_ends and only its scored boundaries count."""
    if scored is None:
        matched = _match(truth, found)
        err = np.abs(np.array([t.end - f.end for t, f in zip(truth[:-1], matched[:-1])]))
    else:
        err = np.abs(np.array([t - f for t, f in espeak_truth.matched_ends(truth, scored, found)]))
    bilabial = [s for s in truth if s.label in BILABIALS]
    produced = [f for f in found if f.label in BILABIALS]
    found_b, margins = 0, []
    for s in bilabial:
        mid = 0.5 * (s.start + s.end)
        found_b += any(f.start <= mid < f.end for f in produced)
        # how far inside a produced bilabial the midpoint is (negative: outside every one)
        margins.append(max((min(mid - f.start, f.end - mid) for f in produced), default=-np.inf))
    return {"errors": err, "bilabials": len(bilabial), "found": found_b, "margins": np.array(margins)}


def missed(case: Case, found: list[Segment]) -> list[str]:
    """One line per true bilabial that `found` misses: its phones around, its span and the
    nearest produced bilabial's (ms), for the per-miss analysis of docs/align.md."""
    produced = [f for f in found if f.label in BILABIALS]
    lines = []
    for i, s in enumerate(case.truth):
        mid = 0.5 * (s.start + s.end)
        if s.label not in BILABIALS or any(f.start <= mid < f.end for f in produced):
            continue
        near = max(produced, key=lambda f: min(mid - f.start, f.end - mid))
        around = " ".join(t.label for t in case.truth[max(i - 3, 0):i]) + f" [{s.label}] " + \
            " ".join(t.label for t in case.truth[i + 1:i + 4])
        lines.append(f"{case.text[:32]}...: {around}: true {1000 * s.start:.0f}-{1000 * s.end:.0f} "
                     f"(midpoint {1000 * mid:.0f}), produced {near.label} "
                     f"{1000 * near.start:.0f}-{1000 * near.end:.0f}")
    return lines


def _match(truth: list[Segment], found: list[Segment]) -> list[Segment]:
    kept = list(found)
    # a recording with a few ms of silence at an edge may get no pause there (docs/align.md,
    # "The steps" 3): the truth's edge pause is then scored as one of no length at that edge
    if truth[0].label == SILENCE and kept[0].label != SILENCE:
        kept.insert(0, Segment(SILENCE, 0.0, 0.0))
    if truth[-1].label == SILENCE and kept[-1].label != SILENCE:
        kept.append(Segment(SILENCE, kept[-1].end, kept[-1].end))
    while [s.label for s in kept] != [s.label for s in truth]:
        extra = next((k for k, (t, f) in enumerate(zip(truth, kept)) if t.label != f.label), len(truth))
        if extra >= len(kept) or kept[extra].label != SILENCE:
            raise ValueError("the aligner's phones differ from the truth's: "
                             f"{[s.label for s in truth]} vs {[s.label for s in found]}")
        del kept[extra]
    return kept


def plain_mfcc_dtw(samples: np.ndarray, rate: int, text: str, lang: str = "it"
                   ) -> tuple[list[Segment], list]:
    """The baseline: 13 MFCCs at 10 ms (mean-normalised per utterance), symmetric DTW against
    pc_diphone, its boundaries carried over the path."""
    from dtw import dtw
    from python_speech_features import mfcc
    from scipy.spatial.distance import cdist

    from animatronic.tts.festival import synthesize

    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp, "t.wav")
        segs = synthesize(text, lang=lang, wav_path=wav)
        tx, trate = _read(wav)
    a = mfcc(tx, trate, winstep=0.01)
    b = mfcc(samples, rate, winstep=0.01)
    a, b = a - a.mean(axis=0), b - b.mean(axis=0)
    path = dtw(cdist(a, b), keep_internals=False)
    mapped = np.zeros(len(a))
    for i in range(len(a)):
        mapped[i] = path.index2[path.index1 == i].mean()
    times = [np.interp(s.end / 0.01, np.arange(len(a)), mapped) * 0.01 for s in segs[:-1]]
    edges = [0.0, *times, len(samples) / rate]
    return [Segment(s.label, edges[i], edges[i + 1]) for i, s in enumerate(segs)], []


def run(cases: list[Case], aligner, misses: list[str] | None = None) -> dict[str, float]:
    """The scores of `aligner` over `cases` (each missed bilabial described into `misses`)."""
    from animatronic.errors import TimingError

    errors, margins, bil, found, audio, spent, refused = [], [], 0, 0, 0.0, 0.0, []
    for c in cases:
        t0 = time.perf_counter()
        try:
            segs, _words = aligner(c.samples, c.rate, c.text, "it")
        except TimingError as e:      # a right text refused (in heavy noise): counted, said why
            refused.append(f"{c.text[:40]}...: {e}")
            continue
        spent += time.perf_counter() - t0
        audio += len(c.samples) / c.rate
        s = score(c.truth, segs, c.scored)
        if misses is not None:
            misses += missed(c, segs)
        errors.append(s["errors"])
        margins.append(s["margins"])
        bil += s["bilabials"]
        found += s["found"]
    if not errors:
        raise TimingError(refused[0])     # every case refused: the variant is, as a whole
    e = np.concatenate(errors)
    return {"within20": float((e <= 0.020).mean()), "within40": float((e <= 0.040).mean()),
            "median_ms": float(np.median(e) * 1000), "bilabials": bil, "found": found,
            "speed": audio / spent, "boundaries": len(e),
            "closest_ms": float(np.concatenate(margins).min() * 1000), "refused": refused}


def build(texts: list[str], first_seed: int, per_text: int = 2, snr_db: float = 20.0,
          voice: str = TEST_VOICE) -> list[Case]:
    """`per_text` cases of each text, pitch shifted up in one and down in the next."""
    cases = []
    for i, text in enumerate(texts):
        for k in range(per_text):
            seed = first_seed + 10 * i + k
            cents = (1 if k % 2 == 0 else -1) * float(np.random.default_rng(seed).uniform(200, 400))
            cases.append(make_case(text, seed, pitch_cents=cents, snr_db=snr_db, voice=voice))
    return cases


def _line(name: str, r: dict[str, float]) -> str:
    return (f"  {name:22s} {100 * r['within20']:5.1f} % within 20 ms ({100 * r['within40']:5.1f} % "
            f"within 40 ms), median {r['median_ms']:4.1f} ms, bilabials {r['found']}/{r['bilabials']} "
            f"(closest {r['closest_ms']:5.1f} ms), {r['speed']:5.1f}x real time  [{r['boundaries']} boundaries]"
            + "".join(f"\n    refused: {why}" for why in r.get("refused", [])))


def speed_10s(runs: int = 3) -> dict[str, float]:
    """Seconds to align about 10 s of speech (two texts as one recording), template synthesis
    included, the median of `runs` after one warm-up (imports, Festival's files in the cache)."""
    from animatronic.align.synthesis import align_by_synthesis

    case = make_case(" ".join(TUNE_TEXTS[4:6]), 300, pitch_cents=-250)
    align_by_synthesis(case.samples, case.rate, case.text, "it")
    spent = []
    for _ in range(runs):
        t0 = time.perf_counter()
        align_by_synthesis(case.samples, case.rate, case.text, "it")
        spent.append(time.perf_counter() - t0)
    audio = len(case.samples) / case.rate
    return {"audio": audio, "seconds": float(np.median(spent)), "ratio": audio / float(np.median(spent))}


def steps(cases: list[Case]) -> None:
    """What each step gives: the aligner with one step taken out at a time (module attributes
    patched for the run, then restored)."""
    from contextlib import ExitStack
    from unittest import mock

    import dtw

    from animatronic.align import clicks, synth_features, synth_path, synth_pauses, synth_refine, synthesis
    from animatronic.align.synthesis import align_by_synthesis

    def cepstra(power):
        return synth_features.model_features(power)

    def unnormalised(power):
        f = np.log(power)
        return np.hstack([f, synth_features.delta(f)])

    variants = [
        ("all steps", []),
        ("no click step (the recording's clicks left in)",
         [(clicks, "declick", lambda samples, rate: np.asarray(samples, dtype=np.float64))]),
        ("path on normalised cepstra (13, deltas, delta-deltas)",
         [(synth_features, "path_features", cepstra), (synth_path, "path_features", cepstra)]),
        ("path on log-mel bands not normalised",
         [(synth_features, "path_features", unnormalised), (synth_path, "path_features", unnormalised)]),
        ("no refinement (the path's boundaries)",
         [(synth_refine, "refine", lambda edges, *a, **k: edges)]),
        ("refinement without the closure step",
         [(synth_refine, "closures_after_pauses", lambda edges, *a, **k: edges)]),
        ("refinement without the geminate split",
         [(synth_refine, "split_geminates", lambda edges, *a, **k: edges)]),
        ("refinement without the release at the speech onset",
         [(synth_refine.Envelope, "speech_onset", lambda self, near, *a: near)]),
        ("refinement without the bilabial floor",
         [(synth_refine, "bilabial_floors",
           lambda labels, *a, **k: np.full(len(labels), synth_refine.MIN_FRAMES))]),
        ("pause ends before a voiceless stop from the coarse path alone",
         [(synth_pauses, "_end_in_silence", lambda end, *a, **k: end)]),
        ("no slope constraint (symmetric2 steps)", [(synth_path, "symmetricP2", dtw.symmetric2)]),
        ("slope constraint P=1 (local rate 1/2-2)", [(synth_path, "symmetricP2", dtw.symmetricP1)]),
    ]
    for name, patches in variants:
        with ExitStack() as stack:
            # the mismatch score's threshold holds for the shipped features only
            stack.enter_context(mock.patch.object(synthesis, "MIN_GAIN", -np.inf))
            for module, attr, value in patches:
                stack.enter_context(mock.patch.object(module, attr, value))
            try:
                print(_line(name, run(cases, align_by_synthesis)))
            except Exception as e:     # a variant may fail outright: say so
                print(f"  {name:22s} failed: {e}")
        sys.stdout.flush()


def with_pause(case: Case, after: int, pause: float, lead: float = 0.0) -> Case:
    """`case` with `lead` s of its own noise before the speech and `pause` s after phone `after`."""
    rng = np.random.default_rng(0)
    rate = case.rate
    noise_sd = float(np.std(case.samples[:int(0.1 * rate)]))
    k = int(round(case.truth[after].end * rate))
    noise = lambda seconds: (rng.standard_normal(int(round(seconds * rate))) * noise_sd).astype(np.float32)
    samples = np.concatenate([noise(lead), case.samples[:k], noise(pause), case.samples[k:]])
    lead, pause = int(round(lead * rate)) / rate, int(round(pause * rate)) / rate
    truth = []
    for i, s in enumerate(case.truth):
        start = 0.0 if i == 0 else s.start + lead + (pause if i > after else 0.0)
        end = s.end + lead + (pause if i > after else 0.0)
        truth.append(Segment(s.label, start, end))
    # the phone before the pause ends where it began; the pause goes to the next phone's start
    return Case(case.text, samples, rate, truth)


def without_lead(case: Case, kept: float = 0.0) -> Case:
    """`case` cut to start `kept` s before its speech does (its first phone after the opening
    pause), as audio trimmed to the speech is."""
    if case.truth[0].label != SILENCE:
        return case
    k = int(round(max(case.truth[1].start - kept, 0.0) * case.rate))
    cut = k / case.rate
    first = 0 if kept > 0 else 1       # the opening pause, if any of it is left
    truth = [Segment(s.label, max(s.start - cut, 0.0), s.end - cut) for s in case.truth[first:]]
    return Case(case.text, case.samples[k:], case.rate, truth,
                None if case.scored is None else case.scored[first:])


def without_tail(case: Case, kept: float = 0.0) -> Case:
    """`case` cut to end `kept` s after its speech does (its last phone before the closing
    pause), as audio trimmed to the speech is."""
    if case.truth[-1].label != SILENCE:
        return case
    k = int(round(min(case.truth[-1].start + kept, len(case.samples) / case.rate) * case.rate))
    cut = k / case.rate
    last = len(case.truth) if kept > 0 else len(case.truth) - 1    # the closing pause, if any is left
    truth = [Segment(s.label, s.start, min(s.end, cut)) for s in case.truth[:last]]
    return Case(case.text, case.samples[:k], case.rate, truth,
                None if case.scored is None else case.scored[:last])


def resampled(case: Case, rate: int) -> Case:
    """`case` at another sample rate (sox `rate`), its times unchanged."""
    with tempfile.TemporaryDirectory(prefix="bench-align-it-") as tmp:
        src, dst = Path(tmp, "a.wav"), Path(tmp, "b.wav")
        _write(src, case.samples, case.rate)
        _sox([str(src), "-b", "32", "-e", "floating-point", str(dst), "rate", "-v", str(rate)])
        samples, new_rate = _read(dst)
    return Case(case.text, samples.astype(np.float32), new_rate, case.truth)


def robustness(cases: list[Case], long: bool = True, only: str | None = None) -> None:
    """Pauses the template lacks or has shorter, and other sample rates (with `long`, the 30 s
    recordings too; `only`: the variants whose name holds it)."""
    from animatronic.align.synth_template import synthesize_template
    from animatronic.align.synthesis import align_by_synthesis

    # the pause goes after the third word (its last phone, from the template's word spans)
    after = [synthesize_template(c.text, "it").words[2][2] for c in cases]

    def with_comma(c: Case) -> Case:
        words = c.text.split()
        words[2] = words[2].rstrip(",") + ","
        return Case(" ".join(words), c.samples, c.rate, c.truth)

    variants = [
        ("as built", lambda c, a: c),
        ("1 s of noise before the speech", lambda c, a: with_pause(c, a, 0.0, 1.0)),
        ("speech from the first sample (no lead-in)", lambda c, a: without_lead(c)),
        ("... 20 ms of lead-in", lambda c, a: without_lead(c, 0.020)),
        ("speech to the last sample (no tail)", lambda c, a: without_tail(c)),
        ("... 20 ms of tail", lambda c, a: without_tail(c, 0.020)),
        ("speech from the first to the last sample", lambda c, a: without_tail(without_lead(c))),
        ("1 s pause after word 3", lambda c, a: with_pause(c, a, 1.0)),
        ("... and a comma there in the text", lambda c, a: with_comma(with_pause(c, a, 1.0))),
        ("22.05 kHz", lambda c, a: resampled(c, 22050)),
        ("44.1 kHz", lambda c, a: resampled(c, 44100)),
    ]
    from unittest import mock

    from animatronic.align import synth_pauses
    unfitted = mock.patch.object(synth_pauses, "fit_pauses", lambda template, *a: (template, lambda t: t))
    variants.insert(2, ("... with the pauses not fitted", lambda c, a: with_pause(c, a, 0.0, 1.0)))
    for name, make in variants:
        if only is not None and only not in name:
            continue
        try:
            if "not fitted" in name:
                with unfitted:
                    result = run([make(c, a) for c, a in zip(cases, after)], align_by_synthesis)
            else:
                result = run([make(c, a) for c, a in zip(cases, after)], align_by_synthesis)
            print(_line(name, result))
        except Exception as e:     # a variant may be refused outright: say so
            print(f"  {name:22s} refused: {e}")
        sys.stdout.flush()
    if not long or (only is not None and only not in "eight texts as one"):
        return
    # long recordings: the eight texts as one (about 30 s), aligned in chunks cut at pauses
    long_cases = [make_case(" ".join(TUNE_TEXTS), 500 + k, pitch_cents=250 * (-1) ** k) for k in (0, 1)]
    print(_line("eight texts as one (~30 s)", run(long_cases, align_by_synthesis)))


def mismatch(cases: list[Case]) -> None:
    """The match score (how much nearer the text's path is than the backwards template's; the
    aligner refuses below MIN_GAIN) for the right text, another sentence, and the right text
    with its middle word replaced."""
    from unittest import mock

    from animatronic.align import synth_path, synthesis

    scores: list[float] = []
    real = synth_path.fine_path
    min_gain = synthesis.MIN_GAIN      # the real bound (the run below lifts it, to see every score)

    def recording(*args):
        fine = real(*args)
        scores.append(fine.gain)
        return fine

    def wrong_word(text: str) -> str:
        words = text.split()
        words[len(words) // 2] = "cioccolato"
        return " ".join(words)

    others = [c.text for c in cases[1:]] + [c.text for c in cases[:1]]
    with mock.patch.object(synth_path, "fine_path", recording), \
            mock.patch.object(synthesis, "MIN_GAIN", -np.inf):
        for name, texts in [("the right text", [c.text for c in cases]), ("another sentence", others),
                            ("one word replaced", [wrong_word(c.text) for c in cases])]:
            final: list[float] = []     # each alignment's last fine pass
            refused = 0
            for c, text in zip(cases, texts):
                scores.clear()
                try:
                    synthesis.align_by_synthesis(c.samples, c.rate, text, "it")
                except Exception:
                    refused += 1      # by another of its checks (rate, speech in a pause)
                final += scores[-1:]
            print(f"  {name:22s} gain {min(final):+.3f} to {max(final):+.3f}, refused "
                  f"{sum(g < min_gain for g in final) + refused} of {len(cases)} "
                  f"({refused} by another check)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", choices=["tune", "held-out", "all", "bilabial", "bilabial-2"],
                   default="all", help="all: the tuned-on and held-out texts; bilabial, bilabial-2: "
                   "the bilabial-rich held-out sets")
    p.add_argument("--voice", choices=sorted(VOICES), default="lp",
                   help="the test voice: Festival's lp_diphone (default) or espeak-ng's Italian, whose "
                   "phone times are exact by construction (benchmarks/espeak_truth.py); for the "
                   "case sets and --steps (--robustness and --mismatch: lp_diphone)")
    p.add_argument("--snr", type=float, default=20.0, help="the noise's SNR in dB (default 20; --robustness too)")
    p.add_argument("--quick", action="store_true", help="one text per set")
    p.add_argument("--no-baseline", action="store_true")
    p.add_argument("--misses", action="store_true", help="describe each bilabial the aligner misses")
    p.add_argument("--steps", action="store_true",
                   help="what each step gives, on the tuned-on texts (or those --cases names)")
    p.add_argument("--robustness", action="store_true",
                   help="lead-in, pauses and sample rates, on the tuned-on texts (one case each)")
    p.add_argument("--only", metavar="WORDS", help="--robustness: only the rows whose name holds WORDS")
    p.add_argument("--mismatch", action="store_true",
                   help="the match score for right and wrong texts, on the tuned-on texts at 100, 20 and 10 dB SNR")
    args = p.parse_args(argv)
    if args.mismatch:
        for texts, name, seed in ((TUNE_TEXTS, "tuned-on", 100), (HELD_OUT_TEXTS, "held-out", 200)):
            for snr in (100.0, 30.0, 20.0, 10.0):
                print(f"{name} texts, {snr:g} dB SNR ({len(texts)} cases):")
                mismatch(build(texts, seed, per_text=1, snr_db=snr))
        return 0
    if args.steps:
        texts, seed = {"held-out": (HELD_OUT_TEXTS, 200), "bilabial": (BILABIAL_TEXTS, 400),
                       "bilabial-2": (BILABIAL_TEXTS_2, 600)}.get(args.cases, (TUNE_TEXTS, 100))
        steps(build(texts, seed, snr_db=args.snr, voice=VOICES[args.voice]))
        return 0
    if args.robustness:
        robustness(build(TUNE_TEXTS[:1] if args.quick else TUNE_TEXTS, 100, per_text=1, snr_db=args.snr),
                   long=not args.quick, only=args.only)
        return 0
    from animatronic.align.synthesis import align_by_synthesis

    sets = []
    if args.cases in ("tune", "all"):
        sets.append(("tuned-on texts", TUNE_TEXTS, 100))
    if args.cases in ("held-out", "all"):
        sets.append(("held-out texts", HELD_OUT_TEXTS, 200))
    if args.cases == "bilabial":
        sets.append(("bilabial-rich held-out texts", BILABIAL_TEXTS, 400))
    if args.cases == "bilabial-2":
        sets.append(("bilabial-rich held-out texts, second set", BILABIAL_TEXTS_2, 600))
    for name, texts, seed in sets:
        cases = build(texts[:1] if args.quick else texts, seed, snr_db=args.snr, voice=VOICES[args.voice])
        print(f"{name} ({len(cases)} cases, voice {VOICES[args.voice]}, pitch-shifted, warped, {args.snr:g} dB SNR):")
        misses: list[str] = []
        print(_line("align_by_synthesis", run(cases, align_by_synthesis, misses)))
        if args.misses:
            print("".join(f"    missed: {line}\n" for line in misses), end="")
        if not args.no_baseline:
            print(_line("plain MFCC DTW", run(cases, plain_mfcc_dtw)))
        sys.stdout.flush()
    if not args.quick and args.voice == "lp":     # the speed is the aligner's, measured once
        r = speed_10s()
        print(f"speed: {r['audio']:.1f} s of speech aligned in {r['seconds']:.2f} s "
              f"({r['ratio']:.1f}x real time, template synthesis included; "
              f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
