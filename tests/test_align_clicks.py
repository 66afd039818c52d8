"""Clicks taken out before alignment by synthesis (animatronic.align.clicks).

A click louder than the vowels, at a closure's start or inside a pause, is brought down to the
level around it; a stop's burst released into a vowel and a voice's own pulses are left as
they are. On Festival's voice (as benchmarks/bench_align_italian.py builds its cases) a click
in the silence before a /p/ no longer moves the /p/'s release, and the /b/ of "di banco", which
the test voice's own click left 32 ms outside, is found (docs/align.md, "The steps" 2).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from animatronic.align import clicks
from animatronic.align import synth_features as F
from benchmark_modules import load_benchmark

RATE = 16000
needs_festival = pytest.mark.skipif(shutil.which("festival") is None or shutil.which("sox") is None,
                                    reason="festival or sox not installed (./dev installs them)")


def vowel(seconds: float, f0: float = 120.0, amplitude: float = 0.3) -> np.ndarray:
    """A vowel-like sound: harmonics of `f0` up to 3 kHz, falling 6 dB an octave."""
    t = np.arange(int(seconds * RATE)) / RATE
    return amplitude * sum(np.sin(2 * np.pi * f0 * h * t) / h for h in range(1, int(3000 / f0)))


def noise(seconds: float, sd: float, seed: int = 0) -> np.ndarray:
    return sd * np.random.default_rng(seed).standard_normal(int(seconds * RATE))


def level(x: np.ndarray, at: float, span: float) -> float:
    """The highest 8 ms envelope value (dB, above 300 Hz) from `at` over `span` seconds."""
    env = F.envelope(x, RATE)
    return float(env[int(at / F.ENVELOPE_STEP):int((at + span) / F.ENVELOPE_STEP)].max())


def test_a_click_at_a_closures_start_comes_down_to_the_vowel_before_it() -> None:
    """vowel | closure (faint noise) with 4 ms of loud broadband noise at its start | vowel: the
    click stands 10 dB and more over the vowel; after it is taken out, it is at the vowel's
    level and the closure's, and every sample away from it is as it was."""
    x = np.concatenate([vowel(0.3), noise(0.06, 1e-3), vowel(0.3)])
    x[int(0.302 * RATE):int(0.306 * RATE)] += noise(0.004, 1.5, seed=1)
    vowel_level = level(x, 0.1, 0.1)
    assert level(x, 0.295, 0.02) > vowel_level + 10
    y = clicks.declick(x, RATE)
    assert level(y, 0.295, 0.02) < vowel_level + 2
    assert level(y, 0.325, 0.02) < vowel_level - 30          # the closure is silence again
    far = np.ones(len(x), dtype=bool)
    far[int(0.28 * RATE):int(0.33 * RATE)] = False
    assert np.array_equal(y[far], x[far])


def test_a_click_keeps_the_sound_below_300_hz() -> None:
    """Only the part above the envelope's 300 Hz is scaled: a 100 Hz voice bar under the click
    goes through (what is taken out has no energy below 300 Hz to speak of)."""
    t = np.arange(int(0.6 * RATE)) / RATE
    bar = 0.05 * np.sin(2 * np.pi * 100 * t)
    x = np.concatenate([vowel(0.3), noise(0.06, 1e-3), vowel(0.24)]) + bar
    x[int(0.302 * RATE):int(0.306 * RATE)] += noise(0.004, 1.5, seed=1)
    removed = x - clicks.declick(x, RATE)
    spectrum = np.abs(np.fft.rfft(removed)) ** 2
    freqs = np.fft.rfftfreq(len(removed), 1 / RATE)
    assert spectrum[freqs < 150].sum() < 1e-3 * spectrum.sum()


def test_a_burst_released_into_a_vowel_is_left_alone() -> None:
    """closure | 4 ms burst 4 dB louder than the vowel | the vowel: a release, not a click (the
    sound after it is less than 10 dB below it): not one sample changes."""
    x = np.concatenate([vowel(0.3), noise(0.06, 1e-3), vowel(0.3)])
    x[int(0.360 * RATE):int(0.364 * RATE)] += noise(0.004, 0.3, seed=2)
    assert level(x, 0.355, 0.012) > level(x, 0.45, 0.1) + 3    # louder than the vowel
    assert np.array_equal(clicks.declick(x, RATE), x)


def test_a_low_voices_pulses_are_not_clicks() -> None:
    """A 90 Hz voice of sharp pulses (each a decaying 1 kHz ring) between pauses: each pulse
    stands far above the troughs a few ms away, but the level's window spans a period, so the
    voice is left as it is."""
    period = int(RATE / 90)
    pulse = np.exp(-np.arange(period) / (0.0015 * RATE)) * np.sin(2 * np.pi * 1000 * np.arange(period) / RATE)
    voice = np.tile(pulse, int(0.4 * RATE / period))
    x = np.concatenate([noise(0.2, 1e-3), 0.5 * voice, noise(0.2, 1e-3, seed=3)])
    assert np.array_equal(clicks.declick(x, RATE), x)


def test_a_short_vowel_swelling_between_closures_is_not_a_click(monkeypatch) -> None:
    """closure | 40 ms vowel swelling to three times the other vowels' level | closure: its
    loud end stands 10 dB over the typical level of both sides, but its own rise lies within
    6 dB of it on one side (a click rises and falls within a few ms), so not one sample changes;
    without that test it would have been cut down."""
    swell = vowel(0.04) * np.linspace(0.1, 3.0, int(0.04 * RATE))
    x = np.concatenate([vowel(0.3), noise(0.06, 1e-3), swell, noise(0.06, 1e-3, seed=4), vowel(0.3)])
    assert np.array_equal(clicks.declick(x, RATE), x)
    monkeypatch.setattr(clicks, "PEAK_RISE", -np.inf)
    assert not np.array_equal(clicks.declick(x, RATE), x)


def test_gains_are_zero_but_on_a_short_spike_over_both_sides_and_the_loud_level() -> None:
    level_db = np.full(1200, -60.0)               # every 1 ms
    level_db[100:1000] = -20.0                    # speech, the recording's loud level
    level_db[150:158] = -5.0                      # 8 ms, 15 dB over both sides: a click
    level_db[400:440] = -5.0                      # 40 ms: a sound, not a click
    level_db[1100:1105] = -35.0                   # 25 dB over both sides, but not loud: kept
    gains = clicks.click_gains(level_db)
    assert np.allclose(gains[150:158], -15.0)
    assert not gains[:150].any() and not gains[158:].any()


# ---- on Festival's voice ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def bench():
    return load_benchmark("bench_align_italian")


def bilabial_margin(bench, case, phones, k: int) -> float:
    """How far (s) the midpoint of the case's true phone k lies inside a produced bilabial
    (negative: outside every one), as the benchmark scores it."""
    bilabials = [i for i, s in enumerate(case.truth) if s.label in bench.BILABIALS]
    return float(bench.score(case.truth, phones)["margins"][bilabials.index(k)])


def without_declick(monkeypatch) -> None:
    monkeypatch.setattr(clicks, "declick", lambda samples, rate: np.asarray(samples, dtype=np.float64))


@needs_festival
def test_a_click_before_a_p_after_a_pause_does_not_move_its_release(bench, monkeypatch) -> None:
    """"Mamma, posso...": 6 ms of broadband noise, a third of the recording's peak, 3 ms into
    the silence before the /p/ after the comma. Taken out, the /p/ is found as without the click;
    left in, the release step takes it for the speech after the pause and the /p/ is missed."""
    from animatronic.align.synthesis import align_by_synthesis
    case = bench.make_case("Mamma, posso comprare un biglietto per il museo di Bologna?", seed=7,
                           pitch_cents=300)
    k = [s.label for s in case.truth].index("p")
    x = case.samples.astype(np.float64)
    at = int((case.truth[k].start + 0.003) * case.rate)
    x[at:at + int(0.006 * case.rate)] += noise(0.006, np.abs(x).max() / 3, seed=1)[:int(0.006 * case.rate)]
    phones, _ = align_by_synthesis(x, case.rate, case.text, "it")
    assert bilabial_margin(bench, case, phones, k) > 0.020                 # measured 38 ms
    release = phones[k].end - case.truth[k].end
    assert abs(release) <= 0.020
    without_declick(monkeypatch)
    phones, _ = align_by_synthesis(x, case.rate, case.text, "it")
    assert bilabial_margin(bench, case, phones, k) < 0                     # measured -34 ms


@needs_festival
def test_the_b_of_di_banco_is_found(bench, monkeypatch) -> None:
    """The bilabial-rich benchmark case whose /b/ of "banco" the test voice's join click (louder
    than the vowels, at the closure's start) left 32 ms outside, in the vowel before it."""
    from animatronic.align.synthesis import align_by_synthesis
    case = bench.build([bench.BILABIAL_TEXTS[4]], 440)[0]     # the set's ninth case
    labels = [s.label for s in case.truth]
    k = next(i for i in range(2, len(labels)) if labels[i - 2:i + 2] == ["d", "i1", "b", "a1"])
    phones, _ = align_by_synthesis(case.samples, case.rate, case.text, "it")
    assert bilabial_margin(bench, case, phones, k) > 0.005                 # measured 12 ms
    assert (bench.score(case.truth, phones)["errors"] <= 0.020).mean() >= 0.80
    without_declick(monkeypatch)
    phones, _ = align_by_synthesis(case.samples, case.rate, case.text, "it")
    assert bilabial_margin(bench, case, phones, k) < 0                     # measured -32 ms
