"""A text one word off at its edge: a word the recording does not say added before the text's
first word or after its last, or a word it says left out there. Refused with one `error:` line
naming the word, nothing written (English: confidence.py's edge rules; Italian:
synth_confidence.py's last word judged and its squeeze rule), and the right texts of the same
recordings taken. Audio is made here with Festival; docs/performance.md ("A text the recording
does not say", the edge rows) has the rates these cases are instances of."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from animatronic.errors import TimingError
from benchmark_modules import load_benchmark
from cli_support import run_cli

ROOT = Path(__file__).resolve().parents[1]

pytest.importorskip("pocketsphinx")
pytest.importorskip("soundfile")
needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")
needs_sox = pytest.mark.skipif(shutil.which("sox") is None, reason="sox not installed (./dev installs it)")

BIRCH = "The birch canoe slid on the smooth planks."


@pytest.fixture(scope="module")
def festival_wav(tmp_path_factory):
    """Festival saying a text, as a WAV file (one per text, made once)."""
    if shutil.which("festival") is None:
        pytest.skip("festival not installed")
    from animatronic.tts.festival import synthesize
    folder = tmp_path_factory.mktemp("edges")
    made: dict[str, Path] = {}

    def make(text: str) -> Path:
        if text not in made:
            made[text] = folder / f"said{len(made)}.wav"
            synthesize(text, lang="en", wav_path=made[text])
        return made[text]
    return make


def refused(capsys, tmp_path, wav: Path, text: str) -> str:
    """The one error line `align` gives for `text` against `wav` (asserting exit 2, nothing on
    stdout and no output file)."""
    out = tmp_path / "out.csv"
    code, stdout, err = run_cli(capsys, "align", str(wav), "--text", text, "--lang", "en", "-o", str(out))
    assert code == 2 and stdout == "" and not out.exists(), err
    assert err.count("\n") == 1 and err.startswith(f"error: {wav}: "), err
    assert err.rstrip().endswith("the text does not match the audio") or "does not match the audio" in err
    return err


def taken(capsys, tmp_path, wav: Path, text: str) -> None:
    out = tmp_path / "right.csv"
    code, _, err = run_cli(capsys, "align", str(wav), "--text", text, "--lang", "en", "-o", str(out))
    assert code == 0 and err == "" and out.is_file(), err


# ---- English -------------------------------------------------------------------------------------
@needs_festival
def test_the_added_before_a_recording_that_lacks_it_is_refused(festival_wav, tmp_path, capsys):
    """The recording says "Birch canoe ...", the text "The birch canoe ...": the aligner can only
    squeeze "The" into 60 ms (its two phones at the model's 3-frame minimum) at the start, where
    the audio says something else."""
    wav = festival_wav("Birch canoe slid on the smooth planks.")
    taken(capsys, tmp_path, wav, "Birch canoe slid on the smooth planks.")
    err = refused(capsys, tmp_path, wav, BIRCH)
    assert 'does not seem to say "The" (word 1 of 8)' in err


@needs_festival
def test_a_short_word_added_after_the_last_is_refused(festival_wav, tmp_path, capsys):
    wav = festival_wav(BIRCH)
    taken(capsys, tmp_path, wav, BIRCH)
    err = refused(capsys, tmp_path, wav, "The birch canoe slid on the smooth planks it.")
    assert 'does not seem to say "it" (word 9 of 9)' in err


@needs_festival
def test_the_last_word_left_out_is_refused(festival_wav, tmp_path, capsys):
    """The recording says "... of a well.", the text ends at "a": the aligner stretches the
    text's last phone over "well" (almost half a second, far from what the front end expects of
    it), where the free phone loop finds other sounds."""
    text = "It's easy to tell the depth of a well."
    wav = festival_wav(text)
    taken(capsys, tmp_path, wav, text)
    err = refused(capsys, tmp_path, wav, "It's easy to tell the depth of a.")
    assert 'seems to say more after "a" (word 8 of 8) than the text does (its last phone stretched' in err


@needs_festival
def test_the_first_word_left_out_is_refused(festival_wav, tmp_path, capsys):
    """The recording says "Glue the sheet ...", the text starts at "The sheet": "Glue" is
    taken into the first phone of "The", stretched over it."""
    wav = festival_wav("Glue the sheet to the dark blue background.")
    err = refused(capsys, tmp_path, wav, "The sheet to the dark blue background.")
    assert 'seems to say more before "The" (word 1 of 7) than the text does' in err


@needs_festival
def test_edge_evidence_of_a_right_text_and_a_squeezed_word(festival_wav):
    """The measure itself: a right text's edge words are neither squeezed nor far below the
    loop; the added "it" is squeezed to 3 frames a phone and below SQUEEZED_MIN_LLR."""
    from animatronic.align import confidence, sphinx
    from animatronic.align.audio import load_audio
    from animatronic.align.english import align_windows
    from animatronic.align.frontend import pronounce
    x, _ = load_audio(festival_wav(BIRCH))
    evidence = {}
    for text in (BIRCH, "The birch canoe slid on the smooth planks it."):
        words = list(pronounce(text, "en").words)
        dec = sphinx.decoder()
        evidence[text] = confidence.edge_evidence(dec, x, align_windows(x, words, "birch", dec), words)
    right = evidence[BIRCH]
    assert [e.side for e in right] == ["first", "last"]
    assert confidence.unsaid_edges(right) == []
    last = evidence["The birch canoe slid on the smooth planks it."][-1]
    assert last.squeezed and last.phone_frames == confidence.MIN_PHONE_FRAMES
    assert last.llr < confidence.SQUEEZED_MIN_LLR


# ---- Italian (alignment by synthesis) -------------------------------------------------------------
@pytest.fixture(scope="module")
def italian_bench():
    return load_benchmark("bench_align_italian")


def italian_case(bench, text: str, seed: int, snr_db: float):
    """A case as benchmarks/bench_align_mismatch_it.py makes it (Festival's other voice,
    pitch-shifted by the seed's 200-400 cents, time-warped per stretch, with noise)."""
    import numpy as np
    cents = float(np.random.default_rng(seed).uniform(200, 400))
    return bench.make_case(text, seed, pitch_cents=cents, snr_db=snr_db)


@needs_festival
@needs_sox
def test_italian_short_word_added_before_the_first_is_refused(italian_bench):
    """"Sì," the recording does not say: the path puts it in a sliver of the leading pause and
    the first word's onset (under half its template length), nearer other sounds of the template."""
    from animatronic.align.core import align_samples
    text = "Mamma, posso comprare un biglietto per il museo di Bologna?"
    case = italian_case(italian_bench, text, 122, 20.0)
    assert align_samples(case.samples, case.rate, text, "it", "rec.wav").phones
    with pytest.raises(TimingError, match=r'^rec\.wav: the audio does not seem to say "s[^"]{0,3}" \(word 1 of 11\) '
                                          r'\(.*, at the start\): the text does not match the audio$'):
        align_samples(case.samples, case.rate, "Sì, mamma, posso comprare un biglietto per il museo di Bologna?",
                      "it", "rec.wav")


@needs_festival
@needs_sox
def test_italian_short_word_added_after_the_last_is_refused(italian_bench):
    """The text's last word is judged like any other, and over its whole span however short."""
    from animatronic.align.core import align_samples
    text = "Bisogna bere molta acqua quando fa caldo, soprattutto in montagna."
    case = italian_case(italian_bench, text, 162, 20.0)
    assert align_samples(case.samples, case.rate, text, "it", "rec.wav").phones
    with pytest.raises(TimingError, match=r'^rec\.wav: the audio does not seem to say "gi[^"]{1,3}" \(word 11 of 11\) '
                                          r'\(.*, at the end\): the text does not match the audio$'):
        align_samples(case.samples, case.rate, text[:-1] + " già.", "it", "rec.wav")
    assert align_samples(case.samples, case.rate, text[:-1] + " già.", "it", "rec.wav", check=False).phones
