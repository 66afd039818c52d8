"""The English sentence fit on the shared recordings (animatronic/fit/english.py, the fit behind
config/params/en.yaml and benchmarks/bench_lips.py), judged as docs/performance.md does: r of the
plan against the speakers' own sensors, each recording held out of the fit that plans it.

Research data, never copied here: found as tests/articulatory.py says; skipped without it."""

from __future__ import annotations

from pathlib import Path

import pytest

import articulatory
from animatronic.engine.params import load_default_params, load_params
from animatronic.fit.english import SENTENCE_FIT, fit, judged, load_recording

SHARED = ("haskins/F01_B01_S01_R01_N.mat", "mocha/fsew0_001.ema", "xrmb/jw11_tp005.txy")
BEFORE = Path(__file__).resolve().parents[1] / "docs" / "fit" / "en-mapped.yaml"

needs_all = articulatory.needs(*SHARED)


@pytest.fixture(scope="module")
def recordings():
    return {r.split("/")[0]: load_recording(articulatory.sample(r)) for r in SHARED}


@pytest.fixture(scope="module")
def held_out(recordings):
    before = load_params(BEFORE)
    out = {}
    for name, rec in recordings.items():
        others = [r for k, r in recordings.items() if k != name]
        out[name] = judged(rec, fit(others, before, SENTENCE_FIT).fitted)
    return out


@needs_all
def test_sensor_distances_are_millimetres(recordings):
    for rec in recordings.values():
        assert len(rec.lips_mm) == len(rec.token.recording.times)
        # Sensors sit on the lips' outer surfaces (the X-ray microbeam's pellets furthest out).
        assert 3 < rec.lips_mm.min() and rec.lips_mm.max() < 70
        assert 1 < rec.jaw_mm.min() and rec.jaw_mm.max() < 70     # X-ray microbeam: incisor tips near touch
        assert 2 < rec.lips_mm.max() - rec.lips_mm.min() < 40


@needs_all
def test_haskins_lips_held_out(recordings, held_out):
    """F01 planned by the fit of MOCHA and the X-ray microbeam only: the lips reach r >= 0.75, and
    both lips and jaw follow the speaker better than the Italian-mapped start."""
    before = judged(recordings["haskins"], load_params(BEFORE))
    lips, jaw = held_out["haskins"]
    assert lips >= 0.75 and lips > before[0] + 0.1
    assert jaw > before[1] + 0.05


@needs_all
def test_no_recording_loses_lip_r_held_out(recordings, held_out):
    before = load_params(BEFORE)
    for name, rec in recordings.items():
        assert held_out[name][0] >= judged(rec, before)[0] - 0.02, name


@needs_all
def test_shipped_set_follows_its_recordings(recordings):
    """config/params/en.yaml, fitted on all three: in-sample, every recording's lips and jaw
    follow better than with the mapped set."""
    before, shipped = load_params(BEFORE), load_default_params("en")
    for name, rec in recordings.items():
        b, s = judged(rec, before), judged(rec, shipped)
        assert s[0] > b[0] and s[1] > b[1], (name, b, s)
