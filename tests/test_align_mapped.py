"""The second word check of alignment by synthesis (mapped_confidence.py): each word the synthesis
path placed, scored by pocketsphinx's English model on the Italian phones mapped to its own,
against the recording's other words. The audio is made here with Festival (the test voice is
lp_diphone, the aligner's template pc_diphone, as in benchmarks/bench_align_italian.py)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from animatronic.align import mapped_confidence as M
from animatronic.errors import TimingError
from benchmark_modules import load_benchmark

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("pocketsphinx")
needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")
needs_sox = pytest.mark.skipif(shutil.which("sox") is None, reason="sox not installed (./dev installs it)")

TEXT = "Il bambino aspetta la mamma davanti alla porta della scuola."
WRONG = TEXT.replace("alla", "orologio")     # one word replaced: word 7 of 10


def test_every_italian_phone_is_mapped_to_the_models_phones():
    import yaml

    from animatronic.align.sphinx import ARPABET
    params = yaml.safe_load((ROOT / "config" / "params" / "it.yaml").read_text(encoding="utf-8"))
    phones = set(params["phonemes"]) - {params["silence"]}
    assert phones == set(M.ARPABET)
    assert all(p in ARPABET for mapped in M.ARPABET.values() for p in mapped)


def test_geminates_of_two_phone_mappings_keep_one_glide():
    # "bisogna": b i z o J J a; "pizza": p i ts ts a
    assert M.pronunciation("b i z o J J a".split()) == "B IY Z OW N N Y AA".split()
    assert M.pronunciation("p i1 ts ts a".split()) == "P IY T T S AA".split()
    assert M.variants(["T", "R", "EY"]) == [["T", "D", "EY"]]


def test_the_bound_is_relative_to_the_recordings_own_words():
    scores = [-50.0, None, -60.0, -55.0, -101.0, -52.0]
    assert M.unsaid(scores) == [4]                      # 46 below the median (-55)
    assert M.unsaid([s + 30 if s else s for s in scores]) == [4]
    assert M.unsaid([-50.0, -np.inf, -52.0, -51.0]) == [1]   # no path: never there
    assert M.unsaid([-50.0, -200.0]) == []              # too few words for a median


@pytest.fixture(scope="module")
def held_out_case():
    """The benchmark's held-out case of TEXT at 20 dB SNR (seed 202, pitch up), where the
    synthesis path's own word check cannot tell one wrong word (docs/performance.md)."""
    if shutil.which("festival") is None or shutil.which("sox") is None:
        pytest.skip("festival or sox not installed")
    bench = load_benchmark("bench_align_italian")
    cents = float(np.random.default_rng(202).uniform(200, 400))
    return bench.make_case(TEXT, 202, pitch_cents=cents, snr_db=20.0)


@needs_festival
@needs_sox
def test_one_replaced_italian_word_is_refused_naming_it(held_out_case, monkeypatch):
    from animatronic.align.core import align_samples
    case = held_out_case
    assert align_samples(case.samples, case.rate, TEXT, "it", "rec.wav").phones
    with pytest.raises(TimingError, match=r'^rec\.wav: the audio does not seem to say "orologio" '
                                          r'\(word 7 of 10\): the text does not match the audio$'):
        align_samples(case.samples, case.rate, WRONG, "it", "rec.wav")
    # --no-check (check=False) takes it; so does the synthesis path's check alone: the refusal
    # above is the mapped check's
    assert align_samples(case.samples, case.rate, WRONG, "it", "rec.wav", check=False).phones
    monkeypatch.setattr(M, "MAX_DROP", np.inf)
    assert align_samples(case.samples, case.rate, WRONG, "it", "rec.wav").phones
