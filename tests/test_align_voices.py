"""Right texts on espeak-ng's voices are taken, wrong ones beside them still refused.

espeak-ng's formant voices are far from both references the checks compare a recording with
(the acoustic model's speakers, Festival's diphone voices), start speaking at their first sample
and pause in exact zeros: each of the cases here was refused with its right text before
(docs/align.md, "Right texts on synthetic voices"; benchmarks/bench_align_voices.py measures
them at scale). Audio made here with espeak-ng."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from animatronic.cli import main

pytest.importorskip("pocketsphinx")
soundfile = pytest.importorskip("soundfile")
pytestmark = pytest.mark.skipif(shutil.which("espeak-ng") is None or shutil.which("festival") is None,
                                reason="espeak-ng and festival needed")

RICE = "Rice is often served in round bowls. The juice of lemons makes fine punch."
PAPA = "Il papà mangia una mela buona."


def espeak(tmp_path, voice: str, text: str):
    wav = tmp_path / f"{voice}.wav"
    subprocess.run(["espeak-ng", "-v", voice, "-w", str(wav), text], check=True)
    return wav


def align(capsys, wav, text: str, lang: str, out) -> tuple[int, str]:
    code = main(["align", str(wav), "--text", text, "--lang", lang, "-o", str(out)])
    return code, capsys.readouterr().err


def test_two_english_sentences_taken_and_another_second_sentence_refused(tmp_path, capsys):
    """espeak-ng's British voice, two sentences with its pause between them: the acoustic model
    fits the voice badly ("punch" scored low), and the synthesis path's second opinion refused
    "served" when Festival said the words without the full stop, so with no pause where the
    recording has one. Now Festival says the text as written."""
    wav = espeak(tmp_path, "en", RICE)
    code, err = align(capsys, wav, RICE, "en", tmp_path / "o.csv")
    assert code == 0, err
    words = [line.split(",")[2] for line in (tmp_path / "o.csv").read_text().splitlines()[1:]]
    assert "pau" in words                    # the pause between the sentences is in the timings
    wrong = "Rice is often served in round bowls. The box was thrown beside the parked truck."
    code, err = align(capsys, wav, wrong, "en", tmp_path / "w.csv")
    assert code == 2 and err.startswith("error: ") and not (tmp_path / "w.csv").exists()


def test_italian_voice_that_starts_at_its_first_sample(tmp_path, capsys):
    """espeak-ng's Italian voice has no lead-in: speech from its first sample. The template's
    0.3 s lead-in pause took the first 0.2 s of the speech (the coarse path pairs both first
    frames), and the text fitted hardly better than the same sounds backwards (0.04 nearer:
    refused). Now the lead-in is dropped: the first phone starts at 0 and is speech."""
    wav = espeak(tmp_path, "it", PAPA)
    x, rate = soundfile.read(wav)
    assert np.abs(x[: int(0.01 * rate)]).max() > 0.01      # speech from the start: what this is about
    out = tmp_path / "o.csv"
    code, err = align(capsys, wav, PAPA, "it", out)
    assert code == 0, err
    first = out.read_text().splitlines()[1].split(",")
    assert float(first[0]) == 0.0 and first[2] != "#"


def test_italian_lead_in_kept_when_the_recording_has_one(tmp_path, capsys):
    """The same recording with half a second of silence before it keeps the template's lead-in:
    only a recording with sound in its first frames loses it."""
    wav = espeak(tmp_path, "it", PAPA)
    x, rate = soundfile.read(wav)
    padded = tmp_path / "padded.wav"
    soundfile.write(padded, np.concatenate([np.zeros(rate // 2), x]), rate)
    out = tmp_path / "o.csv"
    code, err = align(capsys, padded, PAPA, "it", out)
    assert code == 0, err
    first = out.read_text().splitlines()[1].split(",")
    assert first[2] == "#" and 0.4 < float(first[1]) < 0.6


def test_english_template_pauses_at_the_full_stop():
    """Festival's English voice, left to its probabilistic phrasing, paused after "Glue"; the
    template pauses where the text's punctuation is."""
    from animatronic.align.synth_template import synthesize_template
    t = synthesize_template("The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background.",
                            "en")
    labels = [s.label for s in t.segments]
    planks = next(w for w in t.words if w[0] == "planks")
    glue = next(w for w in t.words if w[0] == "Glue")
    assert labels[planks[2] + 1] == "pau" and glue[1] == planks[2] + 2
    assert "pau" not in labels[glue[1]:glue[2] + 2]


def test_digital_silence_left_out_of_a_words_ratio():
    """synth_confidence.word_scores with the recording's levels: a word's ratio is its forced
    over free mean distance over its frames less than SILENT_DB below the loud frames. Here the
    recording's second word holds a stretch of silence the path pairs with the template's
    speech, and the free path with the template's pause: counted, it makes the word look unsaid."""
    from animatronic.align import synth_confidence as C
    rng = np.random.default_rng(0)
    hop = 0.005
    template = rng.normal(size=(200, 4))
    template[:20] = -3.0                     # the template's pause (its first phone)
    target = template + 0.1 * rng.normal(size=template.shape)
    target[110:150] = -3.0                   # silence inside the recording's second word
    level = np.full(200, -20.0)
    level[:20] = level[110:150] = -120.0
    edges = np.array([0.0, 0.1, 0.5, 1.0])
    words = [("a", 1, 1), ("b", 2, 2)]
    d: dict = {}
    plain = C.word_scores(template, hop, target, hop, np.arange(200.0), edges, edges, words, distances_out=d)
    quiet = C.word_scores(template, hop, target, hop, np.arange(200.0), edges, edges, words, level_db=level)
    f0 = int(np.ceil((0.5 - 0.0125) / hop))
    f1 = int(np.floor((1.0 - C.PAUSE_TRIM - 0.0125) / hop)) + 1
    sound = np.r_[f0:110, 150:f1]
    assert quiet[0] == pytest.approx(plain[0])
    assert quiet[1] == pytest.approx(d["forced"][sound].mean() / d["free"][sound].mean())
    assert plain[1] > C.MAX_RATIO > quiet[1]
