"""A text that does not match its recording by one word: refused, naming the word (English:
confidence.py's forced-against-free-phone-loop ratio; Italian: synth_confidence.py's forced
against free template path), never timings made up; `--no-check` takes it anyway. Audio is made
here with Festival and espeak-ng, or read from the real recordings beside the repository
(skipped when absent). docs/performance.md ("A text the recording does not say") has the
measured rates these cases are instances of."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from animatronic.errors import TimingError

import articulatory

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import bench_align  # noqa: E402
from benchmark_modules import load_benchmark
from cli_support import run_cli

pytest.importorskip("pocketsphinx")
soundfile = pytest.importorskip("soundfile")
needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")
needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed")
needs_sox = pytest.mark.skipif(shutil.which("sox") is None, reason="sox not installed (./dev installs it)")

BIRCH = "The birch canoe slid on the smooth planks."
ROUGH = "The birch canoe slid on the rough planks."


@pytest.fixture(scope="module")
def birch(tmp_path_factory):
    if shutil.which("festival") is None:
        pytest.skip("festival not installed")
    from animatronic.tts.festival import synthesize
    wav = tmp_path_factory.mktemp("mismatch") / "birch.wav"
    synthesize(BIRCH, lang="en", wav_path=wav)
    return wav


# ---- English -------------------------------------------------------------------------------------
@needs_festival
def test_one_word_replaced_is_one_error_naming_it(birch, tmp_path, capsys):
    out = tmp_path / "out.csv"
    code, _, err = run_cli(capsys, "align", str(birch), "--text", BIRCH, "--lang", "en", "-o", str(out))
    assert code == 0 and err == "" and out.is_file()
    out.unlink()
    code, stdout, err = run_cli(capsys, "align", str(birch), "--text", ROUGH, "--lang", "en", "-o", str(out))
    assert code == 2 and stdout == "" and not out.exists()
    assert err.count("\n") == 1 and err.startswith(f"error: {birch}: the audio does not seem to say ")
    assert '"rough" (word 7 of 8)' in err and err.rstrip().endswith("the text does not match the audio")


@needs_festival
def test_no_check_takes_the_text_anyway(birch, tmp_path, capsys):
    out = tmp_path / "out.csv"
    code, _, err = run_cli(capsys, "align", str(birch), "--text", ROUGH, "--lang", "en", "--no-check",
                           "-o", str(out))
    assert code == 0 and err == ""
    rows = out.read_text().splitlines()[1:]
    assert len(rows) > 20 and float(rows[-1].split(",")[1]) == pytest.approx(soundfile.info(birch).duration, abs=0.011)
    # an alignment that cannot be made at all is still refused: far more words than the audio holds
    code, _, err = run_cli(capsys, "align", str(birch), "--text", " ".join([BIRCH] * 12), "--lang", "en",
                           "--no-check", "-o", str(out))
    assert code == 2 and err.startswith(f"error: {birch}: ")


@needs_festival
def test_word_ratios_separate_right_words_from_the_replaced_one(birch):
    """The measure itself: every right word's forced-minus-free score per frame is above the
    bound; the replaced word's below it, and below every right word's."""
    from animatronic.align import confidence, sphinx
    from animatronic.align.audio import load_audio
    from animatronic.align.english import align_windows
    from animatronic.align.frontend import pronounce
    x, _ = load_audio(birch)
    ratios = {}
    for text in (BIRCH, ROUGH):
        words = list(pronounce(text, "en").words)
        dec = sphinx.decoder()
        aligned = align_windows(x, words, "birch", dec)
        ratios[text] = dict(zip((words[w[2]].name for w in aligned.words),
                                confidence.word_llr(dec, x, aligned.words)))
    right = ratios[BIRCH]
    assert min(right.values()) > confidence.MIN_LLR, right
    assert ratios[ROUGH]["rough"] < confidence.MIN_LLR < min(right.values())


@needs_espeak
def test_espeak_voice_right_text_taken(tmp_path, capsys):
    """espeak-ng's clean audio has runs of exact zeros (digital silence, filled before the model
    hears it: sphinx.fill_digital_silence). The acoustic model fits this voice badly (its median word scores below confidence.POOR_FIT), so
    a word check refusal there takes the synthesis path's second opinion, as english.py's floors
    do: one replaced word is not refused on such a voice (docs/align.md)."""
    text = "The juice of lemons makes fine punch."
    wav = tmp_path / "espeak.wav"
    subprocess.run(["espeak-ng", "-v", "en-us", "-w", str(wav), text], check=True)
    x, _ = soundfile.read(wav)
    assert np.mean(x == 0) > 0.05           # the digital silence this is about
    code, _, err = run_cli(capsys, "align", str(wav), "--text", text, "--lang", "en", "-o", str(tmp_path / "o.csv"))
    assert code == 0, err


@articulatory.needs("haskins/F01_B01_S01_R01_N.mat")
def test_a_real_speaker_one_word_replaced():
    """The Haskins speaker says the birch sentence: right text taken, "rough" for "smooth" refused."""
    from animatronic.align import align_audio
    ref = next(r for r in bench_align.references(articulatory.root()) if r.name.startswith("haskins"))
    assert ref.text == BIRCH
    align_audio(ref.audio, ref.text, "en")
    with pytest.raises(TimingError, match=r'does not seem to say .*"rough" \(word 7 of 8\)'):
        align_audio(ref.audio, ROUGH, "en")
    assert align_audio(ref.audio, ROUGH, "en", check=False).phones


# ---- Italian (alignment by synthesis) -------------------------------------------------------------
@needs_festival
@needs_sox
def test_italian_one_word_replaced_is_refused_naming_it():
    bench = load_benchmark("bench_align_italian")
    from animatronic.align.core import align_samples
    text = "Il papà mangia una mela rossa, mentre la bambina beve il latte."
    case = bench.make_case(text, 100, pitch_cents=300, snr_db=100)    # clean: where the check can tell
    assert align_samples(case.samples, case.rate, text, "it", "rec.wav").phones
    wrong = text.replace("papà", "bicicletta")
    with pytest.raises(TimingError, match=r'^rec\.wav: the audio does not seem to say "bicicletta" '
                                          r'\(word 2 of 12\): the text does not match the audio$'):
        align_samples(case.samples, case.rate, wrong, "it", "rec.wav")
    assert align_samples(case.samples, case.rate, wrong, "it", "rec.wav", check=False).phones


@needs_festival
def test_head_play_refuses_and_no_check_takes_it(birch):
    """`head.play(wav=..., text=...)` refuses a text its recording does not say, as `align` does,
    and `no_check=True` (serve's `"no_check": true`) takes it: the utterance is read and planned
    at once, so the refusal is raised by play itself."""
    from animatronic import Head
    with Head.open(port="sim", audio=False, log=lambda s: None, lang="en") as head:
        with pytest.raises(TimingError, match="rough"):
            head.play(wav=str(birch), text=ROUGH, wait=False)
        done = head.play(wav=str(birch), text=ROUGH, no_check=True)
        assert done.result.state == "finished"


def test_serve_play_takes_no_check_as_a_boolean():
    from animatronic.serve.protocol import ProtocolError, parse
    req = parse('{"id": 1, "op": "play", "wav": "a.wav", "text": "x", "no_check": true}')
    assert req.fields["no_check"] is True
    with pytest.raises(ProtocolError, match="no_check"):
        parse('{"id": 1, "op": "play", "wav": "a.wav", "text": "x", "no_check": "yes"}')


@needs_festival
def test_second_opinion_is_asked_once(birch, monkeypatch):
    """The synthesis path's second opinion (an alignment by synthesis of its own, 0.3-0.9 s) is
    asked once per alignment, though both the word check and the score floors may need it: a
    voice the model fits badly, whose words are refused by both."""
    from animatronic.align import confidence, english
    from animatronic.align.audio import load_audio, resampled
    from animatronic.align.frontend import pronounce
    from animatronic.align.sphinx import RATE
    calls = []
    monkeypatch.setattr(english, "matches_by_synthesis", lambda x, words, text=None: calls.append(text) or True)
    monkeypatch.setattr(confidence, "POOR_FIT", 0.0)        # every voice "fits badly" here
    monkeypatch.setattr(english, "WORD_SCORE_FLOOR", 0.0)   # every word "scores low" ...
    monkeypatch.setattr(english, "WORD_BELOW_TYPICAL", 1e9)  # ... without standing out
    x, rate = load_audio(birch)
    words = list(pronounce(ROUGH, "en").words)
    phones, spans = english.align_english_words(resampled(x, rate, RATE), words, "birch.wav", text=ROUGH)
    assert [w for *_, w in spans] == [w.name for w in words]
    assert calls == [ROUGH]          # once, and given the text as written (its punctuation)


@needs_festival
def test_words_left_out_before_the_first_are_refused(birch, tmp_path, capsys):
    """Speech the text leaves out before its first word lies in the leading pause, which
    pocketsphinx scores like silence (-2 per frame over "The birch canoe"); its level is speech's.
    Refused, nothing written; --no-check takes it."""
    out = tmp_path / "out.csv"
    code, stdout, err = run_cli(capsys, "align", str(birch), "--text", "slid on the smooth planks.",
                                "--lang", "en", "-o", str(out))
    assert code == 2 and stdout == "" and not out.exists()
    assert err.startswith(f"error: {birch}: the text does not match the audio: it has speech the text "
                          "does not say (0.00-0.8"), err
    code, _, err = run_cli(capsys, "align", str(birch), "--text", "slid on the smooth planks.",
                           "--lang", "en", "--no-check", "-o", str(out))
    assert code == 0 and out.is_file(), err


@pytest.mark.parametrize("command", ["align", "plan"])
def test_no_check_without_a_text_is_refused(birch, tmp_path, capsys, command):
    """Phones recognised from a recording with no text have nothing for --no-check to take: the
    option is refused (one line, exit 2, nothing written), not silently ignored."""
    out = tmp_path / "out.csv"
    code, stdout, err = run_cli(capsys, command, str(birch), "--lang", "en", "--no-check", "-o", str(out))
    assert code == 2 and stdout == "" and not out.exists()
    assert err == "error: --no-check: only with --text or --text-file (recognised phones have no text to check)\n"


@pytest.mark.parametrize("command", ["align", "plan"])
def test_no_check_on_words_without_their_recording_is_refused(tmp_path, capsys, command):
    """A word timing file with no recording is spread over its spans, no scores made: --no-check
    there is refused, as with recognised phones, naming the option that gives the recording."""
    words = tmp_path / "words.csv"
    words.write_text("start,end,word\n0.1,0.4,hello\n0.45,0.9,world\n")
    out = tmp_path / "out.csv"
    code, stdout, err = run_cli(capsys, command, str(words), "--lang", "en", "--no-check", "-o", str(out))
    assert code == 2 and stdout == "" and not out.exists()
    assert err == (f"error: --no-check: only with a recording ({words}'s words are spread over their spans, "
                   "with no scores to check): give it with --audio\n")
    code, _, err = run_cli(capsys, command, str(words), "--lang", "en", "-o", str(out))
    assert code == 0 and out.is_file(), err
