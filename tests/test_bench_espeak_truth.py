"""The Italian alignment benchmark's second test voice (benchmarks/espeak_truth.py): espeak-ng's
phone times, the closure convention checked against its waveform, and the pairing of its phones
with the aligner's (docs/align.md, "Bilabials the aligner misses")."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from animatronic.segments import Segment
from benchmark_modules import have_espeak, load_benchmark


pytestmark = pytest.mark.skipif(not have_espeak(), reason="libespeak-ng.so.1 not installed")

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
TEXT = "Mamma, posso comprare un biglietto per il museo di Bologna?"


@pytest.fixture(scope="module")
def truth_module():
    return load_benchmark("espeak_truth")


@pytest.fixture(scope="module")
def said(truth_module, tmp_path_factory):
    import soundfile
    wav = tmp_path_factory.mktemp("espeak") / "said.wav"
    segments, scored = truth_module.synthesize(TEXT, wav)
    pcm, rate = soundfile.read(str(wav), dtype="int16")
    return segments, scored, pcm, rate


def test_the_truth_tiles_the_recording_in_the_parameter_sets_phones(said) -> None:
    from animatronic.engine.params import load_default_params
    segments, scored, pcm, rate = said
    assert {s.label for s in segments} <= set(load_default_params("it").phonemes)
    assert segments[0].start == 0.0 and segments[0].label == "#"
    assert segments[-1].end == pytest.approx(len(pcm) / rate)
    for a, b in zip(segments, segments[1:]):
        assert a.end == b.start and a.end > a.start
    assert len(scored) == len(segments)
    # the lead pause Festival's voices open with: silence, then espeak's first phone
    assert segments[1].start == pytest.approx(0.3, abs=1 / rate)
    assert not np.any(np.abs(pcm[:int(0.3 * rate)]) > 1)


def test_a_stop_after_a_vowel_starts_where_its_closure_silence_starts(said) -> None:
    """espeak writes a stop's closure as silence before the stop's event; the truth gives it
    back to the stop: the phone before ends on sound, the stop's first 30 ms are silence."""
    segments, _scored, pcm, rate = said
    stops = [b for a, b in zip(segments, segments[1:]) if b.label in ("p", "t", "k") and a.label != "#"]
    assert len(stops) >= 4                            # comprare, biglietto, ...
    for stop in stops:
        k = int(round(stop.start * rate))
        assert abs(int(pcm[k - 1])) > 1
        assert not np.any(np.abs(pcm[k:k + int(0.030 * rate)]) > 1)


def test_a_vowel_after_a_nasal_or_liquid_is_not_a_scored_boundary(said) -> None:
    segments, scored, _pcm, _rate = said
    pairs = list(zip(segments, segments[1:], scored))
    # "Mamma": m-a1 (espeak sends the vowel's event after its onset) is not scored, a1-m is
    m_a = [ok for a, b, ok in pairs if a.label == "m" and b.label.startswith("a")]
    a_m = [ok for a, b, ok in pairs if a.label.startswith("a") and b.label == "m"]
    assert m_a and not any(m_a)
    assert a_m and all(a_m)


def test_the_phones_are_paired_by_edit_distance(truth_module) -> None:
    """A geminate is one phone (espeak: one long /p/; Festival: two), stress and open or
    close vowels compare equal, a pause only the aligner has is skipped, a phone only one side
    has leaves its boundaries out."""
    seg = lambda spec: [Segment(lab, a, b) for lab, a, b in spec]
    truth = seg([("#", 0, 1), ("a", 1, 2), ("p", 2, 3), ("E1", 3, 4), ("j", 4, 5), ("o", 5, 6), ("#", 6, 7)])
    found = seg([("#", 0, 1.1), ("a1", 1.1, 1.9), ("p", 1.9, 2.5), ("p", 2.5, 3.2), ("#", 3.2, 3.3),
                 ("e", 3.3, 4.6), ("o", 4.6, 6.1), ("#", 6.1, 7)])
    pairs = truth_module.matched_ends(truth, [True] * len(truth), found)
    # #|a, a|p, p|E1 (the pause the aligner added skipped: p ends where it starts), o|#;
    # E1|j and j|o are left out (no /j/ in the alignment)
    assert pairs == [(1, 1.1), (2, 1.9), (3, 3.2), (6, 6.1)]
    unscored = [True, True, False, True, True, True, True]
    assert truth_module.matched_ends(truth, unscored, found) == [(1, 1.1), (2, 1.9), (6, 6.1)]


@pytest.mark.skipif(shutil.which("sox") is None or shutil.which("festival") is None,
                    reason="sox and festival needed (./dev installs them)")
def test_the_aligner_on_espeaks_voice() -> None:
    """A second voice the aligner was not made with: the benchmark's recipe on espeak-ng."""
    from animatronic.align.synthesis import align_by_synthesis
    bench = load_benchmark("bench_align_italian")
    case = bench.make_case(TEXT, seed=7, pitch_cents=300, voice=bench.ESPEAK)
    phones, _words = align_by_synthesis(case.samples, case.rate, case.text, "it")
    result = bench.score(case.truth, phones, case.scored)
    assert len(result["errors"]) >= 30               # 37 of the truth's 47 are scored
    assert (result["errors"] <= 0.020).mean() >= 0.80  # measured 84 %
    assert np.median(result["errors"]) <= 0.010       # measured 9 ms
    # espeak's /m a1 m m a/ (two /m/ in "Mamma"), p, m p, b, p, m, b
    assert result["found"] == result["bilabials"] == 10
