"""Audio trimmed to its speech: no silence before the first phone or after the last (a TTS reply
cut to its speech, a take cut at its first word). The aligners take it as they take speech with a
pause around it: not refused, the first phone starting where the speech does, every bilabial
found (Italian: synth_edges.py cuts the template's edge pauses to the recording's; English:
pocketsphinx's path needs no silence at either end). Audio is made here with Festival;
docs/performance.md has the rates these cases are instances of (`--robustness` of
benchmarks/bench_align_italian.py, `--parts edges` of benchmarks/bench_align.py)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from benchmark_modules import load_benchmark

ROOT = Path(__file__).resolve().parents[1]

pytestmark = [
    pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed"),
    pytest.mark.skipif(shutil.which("sox") is None, reason="sox not installed (./dev installs it)"),
]


@pytest.fixture(scope="module")
def italian():
    return load_benchmark("bench_align_italian")


def speech_of(segments):
    return [s for s in segments if s.label not in ("#", "pau")]


@pytest.mark.parametrize("lead,tail", [(True, False), (True, True)], ids=["first-sample", "both-ends"])
def test_italian_speech_from_the_first_sample_is_aligned(italian, lead, tail) -> None:
    """lp_diphone (the template is pc_diphone), pitch-shifted, warped, 20 dB noise, then cut at its
    first phone (and its last): before the edge step this text was refused ("mattina" not found)."""
    from animatronic.align.synthesis import align_by_synthesis
    case = italian.make_case("Ogni mattina prendo il pane fresco dal fornaio vicino al mare.", seed=110,
                             pitch_cents=300)
    if lead:
        case = italian.without_lead(case)
    if tail:
        case = italian.without_tail(case)
    assert case.truth[0].label != "#" and (not tail or case.truth[-1].label != "#")
    phones, _words = align_by_synthesis(case.samples, case.rate, case.text, "it")
    duration = len(case.samples) / case.rate
    assert phones[0].start == 0.0 and phones[-1].end == pytest.approx(duration)
    first = speech_of(phones)[0]
    assert first.start <= 0.020                 # the truth's first phone starts at 0
    assert abs(first.end - case.truth[0].end) <= 0.020
    if tail:
        last = speech_of(phones)[-1]
        assert abs(last.start - case.truth[-1].start) <= 0.020
        # the final vowel's last 30 ms, fading in the 20 dB noise, are silence by the level: the
        # pause they get is the recording's own (synth_edges), never longer than that
        assert last.end >= duration - 0.040
    result = italian.score(case.truth, phones)
    assert (result["errors"] <= 0.020).mean() >= 0.85
    assert result["found"] == result["bilabials"]


def test_a_short_lead_in_gives_the_template_pause_that_length() -> None:
    """synth_edges on levels alone: the recording's 60 ms of silence before its sound, against
    the template's 300 ms pause and 40 ms of quiet /f/ after it, leaves a 20 ms pause (the two
    silent stretches the same length); before a stop all of it goes to the stop; a lead-in of
    EDGE_LEVEL or more is not touched."""
    from animatronic.align.synth_edges import EDGE_LEVEL, fit_edges
    from animatronic.align.synth_pauses import Speech
    from animatronic.align.synth_template import Template
    from animatronic.segments import Segment
    rate, hop = 16000, 0.005
    segs = [Segment("#", 0.0, 0.3), Segment("f", 0.3, 0.4), Segment("a", 0.4, 0.6), Segment("#", 0.6, 1.0)]
    template = Template(np.zeros(rate, dtype=np.float32), rate, segs, [("fa", 1, 2)], "pc", "it")

    def sound(start: float, end: float, n: int) -> Speech:      # frames loud between the two
        t = np.arange(n) * hop + 0.0125
        return Speech((t > start) & (t < end), hop)

    ours = sound(0.34, 0.6, 200)                 # the template's silence: pause + 40 ms of /f/
    theirs = sound(0.06, 0.5, 100)               # the recording's: 60 ms, then sound to 0.5 s
    cut = fit_edges(template, ours, theirs, 0.5, "#")
    assert cut.segments[0].label == "#" and cut.segments[0].end == pytest.approx(0.02, abs=0.006)
    assert cut.segments[-1].label == "a"          # the recording's sound runs to its last frame
    assert cut.words == [("fa", 1, 2)]
    assert len(cut.samples) / rate == pytest.approx(cut.segments[-1].end)
    stop = Template(template.samples, rate, [segs[0], Segment("p", 0.3, 0.4), *segs[2:]],
                    template.words, "pc", "it")
    assert fit_edges(stop, ours, theirs, 0.5, "#").segments[0].label == "p"
    long_lead = sound(EDGE_LEVEL + 0.01, 0.9, 200)
    assert fit_edges(template, ours, long_lead, 1.0, "#").segments[0].end == 0.3


def test_english_speech_trimmed_to_its_phones_is_aligned(tmp_path) -> None:
    """Festival (kal_diphone) cut at its first phone's start and its last phone's end."""
    pytest.importorskip("pocketsphinx")
    from animatronic.align import align_audio
    english = load_benchmark("bench_align")
    from animatronic.tts import festival
    text = "Maybe Bob may bump my blue map, but the puppy sleeps."
    truth = festival.synthesize(text, lang="en", wav_path=tmp_path / "f.wav")
    whole = english.score(truth, align_audio(tmp_path / "f.wav", text, "en").phones)
    for lead, tail in ((True, False), (True, True)):
        wav, cut = english.trimmed(tmp_path / "f.wav", truth, lead, tail, tmp_path / "cut.wav")
        assert cut[0].label != "pau" and (not tail or cut[-1].label != "pau")
        phones = align_audio(wav, text, "en").phones
        assert abs(speech_of(phones)[0].start - 0.0) <= 0.020
        if tail:
            assert abs(speech_of(phones)[-1].end - cut[-1].end) <= 0.020
        result = english.score(cut, phones)
        assert result["bilabials_found"] == result["bilabials"] == 16
        # the voice's labels and the acoustic model's agree no better with the pauses around
        # (54 % within 20 ms for this sentence, docs/performance.md): as well without them
        assert result["within20"] >= whole["within20"] - 0.05
