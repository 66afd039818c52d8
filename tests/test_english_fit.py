"""The English sentence fit on the shared recordings (animatronic/fit/english.py, the fit behind
config/params/en.yaml and benchmarks/bench_lips.py), judged as docs/performance.md does: r of the
plan against the speakers' own sensors, each recording held out of the fit that plans it.

Research data, never copied here: found as tests/articulatory.py says; skipped without it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import articulatory
from animatronic.engine.params import IDX, load_default_params, load_params
from animatronic.fit.english import (JAW_ALPHA, JAW_BOX, JAW_FOLLOWERS, LIP_RESISTANCE, SENTENCE_FIT, fit,
                                     informs_targets, jaw_followers, judged, load_recording, local_lips,
                                     phone_class, plausible_start, target_boxes)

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
def test_haskins_held_out(recordings, held_out):
    """F01 planned by the fit of MOCHA alone (the X-ray microbeam informs no target): measured
    lips 0.79, jaw 0.69 (docs/performance.md); both far above the Italian-mapped start (0.61, 0.23)."""
    before = judged(recordings["haskins"], load_params(BEFORE))
    lips, jaw = held_out["haskins"]
    assert lips >= 0.77 and lips > before[0] + 0.15
    assert jaw >= 0.67 and jaw > before[1] + 0.4


#: Held-out r (lips, jaw) as docs/performance.md measures them, less 0.02.
HELD_OUT_FLOOR = {"haskins": (0.77, 0.67), "mocha": (0.73, 0.76), "xrmb": (0.93, 0.95)}


@needs_all
def test_every_recording_held_out_as_measured(held_out):
    for name, (lips, jaw) in HELD_OUT_FLOOR.items():
        assert held_out[name][0] >= lips and held_out[name][1] >= jaw, (name, held_out[name])


@needs_all
def test_no_recording_loses_r_held_out(recordings, held_out):
    """Held out, every recording's lips and jaw follow at least as well as with the mapped set, and
    the mean is what docs/performance.md reports (lips 0.833, jaw 0.816)."""
    before = load_params(BEFORE)
    for name, rec in recordings.items():
        b = judged(rec, before)
        assert held_out[name][0] >= b[0] and held_out[name][1] >= b[1], (name, b, held_out[name])
    assert np.mean([h[0] for h in held_out.values()]) >= 0.82
    assert np.mean([h[1] for h in held_out.values()]) >= 0.80


@needs_all
def test_normalisation_stays_physical(recordings):
    """Each speaker's gain inside 0.5-2 and offset within 2 mm of its tightest posture: the fit of
    all three (the shipped file's) on every channel."""
    out = fit(list(recordings.values()), load_params(BEFORE))
    norm = out.solution.normalisation
    assert set(norm.speakers) == {"F01", "fsew0"}       # the /sa/ series informs nothing
    lo, hi = SENTENCE_FIT.gain_range
    assert np.all(norm.gain >= lo - 1e-9) and np.all(norm.gain <= hi + 1e-9)
    for s, sp in enumerate(norm.speakers):
        y = np.concatenate([t.y for t in out.fit_tokens if t.name.startswith(sp)])
        tight = np.percentile(y, 2, axis=0)
        assert np.all(np.abs(norm.offset[s] - tight) <= SENTENCE_FIT.offset_margin + 1e-9), sp


@needs_all
def test_two_phone_series_informs_no_target(recordings):
    before = load_params(BEFORE)
    assert not informs_targets(recordings["xrmb"])
    assert informs_targets(recordings["haskins"]) and informs_targets(recordings["mocha"])
    with_sa = fit(list(recordings.values()), before).fitted
    without = fit([recordings["haskins"], recordings["mocha"]], before).fitted
    assert np.array_equal(with_sa.table, without.table)


@needs_all
def test_shipped_file_is_the_fit(recordings):
    """config/params/en.yaml is the fit of the three (to its two decimals, every coefficient), and
    phones the recordings lack move with their class: the rounded vowels /uh ao oy/ (none in
    either sentence) all by the same shift of the upper lip's target, and the phones outside every
    class (the silence) not at all."""
    before = load_params(BEFORE)
    fitted, shipped = fit(list(recordings.values()), before).fitted, load_default_params("en")
    rows = [fitted.phonemes.index(ph) for ph in shipped.phonemes]
    cols = [fitted.channels.index(ch) for ch in shipped.channels]
    assert np.max(np.abs(shipped.table - fitted.table[:, rows][:, :, cols])) <= 0.0051
    start = plausible_start(local_lips(jaw_followers(before)))
    t, ulo = IDX["target"], shipped.channels.index("ULO")
    shift = [shipped.table[t, shipped.phonemes.index(ph), ulo] - start.table[t, start.phonemes.index(ph), ulo]
             for ph in ("uh", "ao", "oy")]
    assert abs(shift[0]) > 0.5 and max(shift) - min(shift) < 0.1, shift
    pau = shipped.phonemes.index("pau")
    assert np.array_equal(shipped.table[t, pau], start.table[t, start.phonemes.index("pau")])


def test_jaw_followers_have_the_plain_dominance():
    """On the jaw, the labials, velars, /h/ and /r/ of the shipped file have the ordinary dominance
    at JAW_ALPHA (their jaw follows the vowels); on the lips the closures keep Table 2's."""
    ps = load_default_params("en")
    jo, llo = ps.channels.index("JO"), ps.channels.index("LLO")
    for ph in JAW_FOLLOWERS:
        p = ps.phonemes.index(ph)
        assert ps.table[IDX["alpha"], p, jo] == JAW_ALPHA
        assert ps.table[IDX["theta_bw"], p, jo] == 15.0 and ps.table[IDX["resistance"], p, jo] == 0.97
    assert ps.table[IDX["theta_bw"], ps.phonemes.index("p"), llo] == pytest.approx(8.907)
    assert ps.table[IDX["resistance"], ps.phonemes.index("m"), llo] == 1.0


def test_every_phone_resists_on_the_lips_heights():
    """The shipped file's resistance: LIP_RESISTANCE on ULO and LLO for every phone but the silence
    (a phone's influence on the aperture ends at its neighbours' targets), the paper's 0.97 on the
    protrusion and the mouth corners but for the closures (1)."""
    ps = load_default_params("en")
    res = IDX["resistance"]
    for p, ph in enumerate(ps.phonemes):
        if ph == ps.silence:
            continue
        for ch in ("ULO", "LLO"):
            assert ps.table[res, p, ps.channels.index(ch)] == LIP_RESISTANCE, (ph, ch)
        for ch in ("ULP", "LLP", "LW"):
            assert ps.table[res, p, ps.channels.index(ch)] == (1.0 if ph in ps.closures else 0.97), (ph, ch)


def test_shipped_targets_are_plausible():
    """Without data: every target of the shipped file in its class's box; every open vowel's jaw
    above every mid vowel's, close vowel's and consonant's but the mid vowels at the boxes' shared
    14 mm; mid vowels' jaw on average above close vowels' and consonants'."""
    ps = load_default_params("en")
    t = IDX["target"]
    for ph, ch, lo, hi in target_boxes(ps):
        if ch != "JO" and ph in ps.closures:
            continue
        v = ps.table[t, ps.phonemes.index(ph), ps.channels.index(ch)]
        assert lo - 0.0051 <= v <= hi + 0.0051, (ph, ch, v)
    jo = ps.channels.index("JO")
    by_class: dict[str, list[float]] = {}
    for p, ph in enumerate(ps.phonemes):
        if ph != ps.silence:
            by_class.setdefault(phone_class(ph), []).append(float(ps.table[t, p, jo]))
    assert min(by_class["open"]) > max(by_class["close"] + by_class["consonant"]) + 1.0
    assert min(by_class["open"]) >= max(by_class["mid"])
    assert np.mean(by_class["mid"]) > np.mean(by_class["close"]) + 2.0
    assert np.mean(by_class["mid"]) > np.mean(by_class["consonant"]) + 2.0
    assert JAW_BOX["open"][0] >= JAW_BOX["consonant"][1]


@needs_all
def test_shipped_set_follows_its_recordings(recordings):
    """config/params/en.yaml, fitted on F01 and MOCHA: in-sample, every recording's lips and jaw
    follow better than with the mapped set (the /sa/ series too, which it was not fitted on)."""
    before, shipped = load_params(BEFORE), load_default_params("en")
    for name, rec in recordings.items():
        b, s = judged(rec, before), judged(rec, shipped)
        assert s[0] > b[0] and s[1] > b[1], (name, b, s)
