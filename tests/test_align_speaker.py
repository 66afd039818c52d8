"""The English alignment's refinement on models of the speaker (animatronic/align/speaker_refine.py):
its numpy features and search are the synthesis path's (the same numbers), it moves a boundary to
where the recording changes, and it leaves the timeline whole."""

from __future__ import annotations

import numpy as np
import pytest

from animatronic.align import speaker_refine as S


@pytest.mark.parametrize("rate", [16000, 22050, 44100])
def test_features_are_the_synthesis_paths(rate: int) -> None:
    from animatronic.align import synth_features as F
    rng = np.random.default_rng(rate)
    t = np.arange(int(1.3 * rate)) / rate
    x = 0.3 * np.sin(2 * np.pi * 220 * t) * (t < 0.6) + 0.05 * rng.normal(size=len(t))
    want = F.model_features(F.mel_power(x, rate, rate / 2))
    got = S.model_features(x, rate)
    assert got.shape == want.shape
    assert np.allclose(got, want, atol=1e-8)


def test_the_filterbank_is_python_speech_features_own() -> None:
    from python_speech_features import get_filterbanks
    for nfft, rate in ((512, 16000), (1024, 22050), (2048, 44100)):
        assert np.allclose(S.mel_filterbank(nfft, rate), get_filterbanks(S.BANDS, nfft, rate, 0, rate / 2),
                           atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_the_search_finds_the_synthesis_paths_edges(seed: int) -> None:
    from animatronic.align import synth_refine as R
    rng = np.random.default_rng(seed)
    n_frames, hop, n = 300, 0.005, 8
    edges = np.sort(rng.uniform(0.05, n_frames * hop - 0.05, n - 1))
    edges = np.concatenate([[0.0], edges, [n_frames * hop]])
    kinds = rng.integers(0, 4, n)
    feats = rng.normal(size=(n_frames, 6))
    mean, var = rng.normal(size=(4 * S.STATES, 6)), rng.uniform(0.5, 2.0, (4 * S.STATES, 6))
    want = R.viterbi_edges(feats, hop, edges, kinds, mean, var, float(edges[-1]))
    got = S.viterbi_edges(feats, hop, edges, kinds, mean, var)
    assert np.allclose(got, want[1:-1], atol=1e-9), (got, want)


@pytest.mark.parametrize("offset", [0.0, 0.015])
def test_a_boundary_is_moved_towards_where_the_recording_changes(offset: float) -> None:
    """Hiss and hum in turn, the labels `offset` off each change, early and late in turn (an
    aligner's errors, with no bias): each boundary comes at least 5 ms nearer the change, or
    within 5 ms of it (the frame grid); none moves away. The first and last edges are kept.
    (The models are learnt from the labels as they are, so a transition's frames stay with the
    phone they were given: one pass moves a boundary part of the way.)"""
    rate = 16000
    rng = np.random.default_rng(0)
    changes = np.arange(1, 12) * 0.15
    t = np.arange(int(1.8 * rate)) / rate
    which = np.searchsorted(changes, t, side="right") % 2
    x = np.where(which == 0, 0.05 * rng.normal(size=len(t)), 0.3 * np.sin(2 * np.pi * 150 * t))
    x = x + 0.002 * rng.normal(size=len(t))
    edges = np.concatenate([[0.0], changes + offset * (-1.0) ** np.arange(len(changes)), [1.8]])
    phones = [("s" if k % 2 == 0 else "aa", float(edges[k]), float(edges[k + 1]))
              for k in range(len(changes) + 1)]
    got, moved = S.refine_by_speaker(phones, x, rate, "pau")
    assert [p[0] for p in got] == [p[0] for p in phones]
    assert got[0][1] == 0.0 and got[-1][2] == 1.8
    assert all(a[2] == b[1] for a, b in zip(got, got[1:]))
    after = np.abs(np.array([p[1] for p in got[1:]]) - changes)
    assert after.max() <= max(0.005, offset - 0.005) + 1e-9, after
    assert moved[phones[3][1]] == got[3][1]


def test_a_long_recording_is_searched_a_stretch_at_a_time_cut_before_pauses() -> None:
    labels = (["pau"] + ["s", "aa"] * 20) * 5 + ["pau"]
    parts = S.chunks(labels, "pau")
    assert parts[0][0] == 0 and parts[-1][1] == len(labels) - 1
    assert all(b[0] == a[1] + 1 for a, b in zip(parts, parts[1:]))       # every phone, once
    assert all(last - first + 1 <= S.CHUNK for first, last in parts)
    assert all(labels[first] == "pau" for first, _ in parts)             # a cut ends before a pause


def test_phones_that_do_not_touch_are_left_as_they_are() -> None:
    phones = [("s", 0.0, 0.1), ("aa", 0.12, 0.3)]
    assert S.refine_by_speaker(phones, np.zeros(8000), 16000, "pau") == (phones, {})
