"""Alignment by synthesis (animatronic.align.synthesis) on recordings whose phone times are known.

Each recording is built as benchmarks/bench_align_italian.py builds its cases: Festival's
lp_diphone voice (the aligner's template is the other voice, pc_diphone) says the text, and the
audio is pitch-shifted, time-warped unevenly with sox `tempo`, and mixed with noise at 20 dB SNR;
the known phone times go through the same warps. The bounds are what the plain MFCC DTW it
replaces does not reach on the same recording (28-39 % within 20 ms, 3-7 of the bilabials).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from animatronic.errors import TimingError
from benchmark_modules import load_benchmark

pytestmark = [
    pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed"),
    pytest.mark.skipif(shutil.which("sox") is None, reason="sox not installed (./dev installs it)"),
]

TEXT = "Mamma, posso comprare un biglietto per il museo di Bologna?"


@pytest.fixture(scope="module")
def bench():
    return load_benchmark("bench_align_italian")


@pytest.fixture(scope="module")
def case(bench):
    return bench.make_case(TEXT, seed=7, pitch_cents=300)


@pytest.fixture(scope="module")
def aligned(case):
    from animatronic.align.synthesis import align_by_synthesis
    return align_by_synthesis(case.samples, case.rate, case.text, "it")


def test_boundaries_land_within_20_ms_of_the_known_times(bench, case, aligned) -> None:
    phones, _words = aligned
    errors = bench.score(case.truth, phones)["errors"]
    assert len(errors) == len(case.truth) - 1
    assert (errors <= 0.020).mean() >= 0.80          # measured 88 %
    assert np.median(errors) <= 0.010                # measured 6 ms
    assert errors.max() <= 0.060                     # measured 48 ms: no boundary lost


def test_every_bilabial_is_found(bench, case, aligned) -> None:
    phones, _words = aligned
    result = bench.score(case.truth, phones)
    assert result["bilabials"] == 10                 # m m p p b b m m b ... of the text
    assert result["found"] == result["bilabials"]


def test_phones_are_the_parameter_set_labels_and_tile_the_recording(case, aligned) -> None:
    from animatronic.engine.params import load_default_params
    phones, _words = aligned
    known = set(load_default_params("it").phonemes)
    assert {p.label for p in phones} <= known
    assert phones[0].start == 0.0
    assert phones[-1].end == pytest.approx(len(case.samples) / case.rate)
    for a, b in zip(phones, phones[1:]):
        assert a.end == b.start and a.end > a.start


def test_words_cover_their_phones_in_order(aligned) -> None:
    phones, words = aligned
    assert [w for _s, _e, w in words] == ["mamma", "posso", "comprare", "un", "biglietto", "per",
                                          "il", "museo", "di", "bologna"]
    ends = {p.end for p in phones}
    starts = {p.start for p in phones}
    for (s0, e0, _w), (s1, _e1, _w1) in zip(words, words[1:]):
        assert s0 < e0 <= s1
    assert all(s in starts and e in ends for s, e, _w in words)


def test_a_text_the_audio_does_not_say_is_refused(case) -> None:
    from animatronic.align.synthesis import align_by_synthesis
    with pytest.raises(TimingError, match="does not say the text"):
        align_by_synthesis(case.samples, case.rate,
                           "Il sindaco ha promesso di ampliare il parco comunale entro marzo.", "it")
    with pytest.raises(TimingError, match="does not say the text"):
        align_by_synthesis(case.samples, case.rate, "Mamma, posso comprare", "it")


def test_clean_audio_the_right_text_is_taken_another_refused(bench) -> None:
    """Without noise every distance is smaller (a wrong sentence's path as near as a right
    one's in noise): the score is against the template played backwards, not a fixed bound."""
    from animatronic.align.synthesis import align_by_synthesis
    clean = bench.make_case(TEXT, seed=7, pitch_cents=300, snr_db=100.0)
    phones, _words = align_by_synthesis(clean.samples, clean.rate, clean.text, "it")
    assert (bench.score(clean.truth, phones)["errors"] <= 0.020).mean() >= 0.80
    with pytest.raises(TimingError, match="does not say the text"):
        align_by_synthesis(clean.samples, clean.rate,
                           "Il bambino aspetta la mamma davanti alla porta della scuola.", "it")


def test_silent_audio_is_refused() -> None:
    from animatronic.align.synthesis import align_by_synthesis
    with pytest.raises(TimingError, match="silent"):
        align_by_synthesis(np.zeros(16000, dtype=np.float32), 16000, TEXT, "it")


def test_a_lead_in_silence_and_another_sample_rate(bench, case) -> None:
    """A second of noise before the speech (the template's lead-in is fitted to it), the whole
    at 22.05 kHz: the boundaries still land, shifted by the second."""
    import subprocess
    import tempfile

    import soundfile

    from animatronic.align.synthesis import align_by_synthesis
    rng = np.random.default_rng(1)
    noise_sd = float(np.std(case.samples[:int(0.1 * case.rate)]))
    lead = (rng.standard_normal(case.rate) * noise_sd).astype(np.float32)
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp, "a.wav"), Path(tmp, "b.wav")
        soundfile.write(str(src), np.concatenate([lead, case.samples]), case.rate, subtype="FLOAT")
        subprocess.run(["sox", str(src), "-r", "22050", str(dst)], check=True, capture_output=True)
        samples, rate = soundfile.read(str(dst), dtype="float32")
    phones, _words = align_by_synthesis(samples, rate, case.text, "it")
    truth = [type(s)(s.label, s.start + 1.0 if i else 0.0, s.end + 1.0) for i, s in enumerate(case.truth)]
    result = bench.score(truth, phones)
    assert (result["errors"] <= 0.020).mean() >= 0.75
    assert result["found"] == result["bilabials"]


def test_progress_is_reported_up_to_done(case) -> None:
    from animatronic.align.synthesis import align_by_synthesis
    seen: list[float] = []
    align_by_synthesis(case.samples, case.rate, case.text, "it", progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) >= 3


def test_a_long_recording_is_aligned_in_chunks_cut_at_pauses(bench) -> None:
    """About 30 s (eight sentences as one recording): the fine path runs in chunks of at most
    12 s. Cut inside speech, the path was forced 100-140 ms off around the cut; cut at pauses
    no boundary is 80 ms off."""
    from animatronic.align import synth_path, synthesis
    long_case = bench.make_case(" ".join(bench.TUNE_TEXTS), seed=500, pitch_cents=250)
    cuts = []
    real = synth_path.anchors

    def recorded(*args):
        cuts.extend(real(*args))
        return cuts

    import unittest.mock
    with unittest.mock.patch.object(synth_path, "anchors", recorded):
        phones, _words = synthesis.align_by_synthesis(long_case.samples, long_case.rate,
                                                      long_case.text, "it")
    assert len(cuts) >= 4                            # both ends and at least two cuts
    errors = bench.score(long_case.truth, phones)["errors"]
    assert (errors <= 0.020).mean() >= 0.80          # measured 89 %
    assert errors.max() <= 0.080                     # measured 71 ms


# ---- the bilabial floor (synth_refine.bilabial_floors): a /p b m/ is never refined too short ------
def test_bilabial_floors_are_two_thirds_of_the_template_duration_at_the_rate() -> None:
    from animatronic.align import synth_refine as R
    labels = ["#", "a", "m", "a", "p", "p", "a", "#"]
    template_edges = np.array([0.0, 0.2, 0.3, 0.36, 0.45, 0.48, 0.53, 0.6, 0.8])
    floors = R.bilabial_floors(labels, template_edges, rate=1.2, hop=0.005)
    # m: 2/3 * 60 ms * 1.2 = 48 ms, two states of 4.8 -> 5 frames; p: 24 ms -> 3; p: 40 ms -> 4
    assert floors.tolist() == [R.MIN_FRAMES, R.MIN_FRAMES, 5, R.MIN_FRAMES, 3, 4, R.MIN_FRAMES, R.MIN_FRAMES]


def test_the_viterbi_pass_keeps_a_phone_as_long_as_its_floor() -> None:
    """Frames that look like /m/ for 20 ms only: without a floor the refined /m/ is those 20 ms;
    with a floor of 5 frames per state it lasts 50 ms, taken from the neighbours the models
    find least unlike it."""
    from animatronic.align import synth_refine as R
    hop = 0.005
    feats = np.zeros((60, 1))
    feats[28:32] = 3.0                                     # the /m/-like frames
    duration = 60 * hop + 0.02
    t28 = 28 * hop + 0.0125 - hop / 2                      # where frame 28 starts
    edges = np.array([0.0, t28, t28 + 4 * hop, duration])   # the path's placement
    types = np.array([0, 1, 0])                             # a m a
    mean = np.array([[0.0], [0.0], [3.0], [3.0]])           # a: both halves 0; m: both 3
    var = np.full((4, 1), 0.5)
    plain = R.viterbi_edges(feats, hop, edges, types, mean, var, duration)
    assert plain[2] - plain[1] == pytest.approx(4 * hop)
    floored = R.viterbi_edges(feats, hop, edges, types, mean, var, duration, np.array([2, 5, 2]))
    assert floored[2] - floored[1] == pytest.approx(10 * hop)
    assert floored[1] <= plain[1] and floored[2] >= plain[2]  # it grew over the /m/-like frames


def test_the_m_of_pomeriggi_is_found(bench) -> None:
    """The benchmark's tuned-on case whose /m/ of "pomeriggi" (50 ms) the refinement made 35 ms,
    placed 29 ms late: its midpoint fell outside. With the floor every bilabial of the case is
    found (docs/performance.md, "Alignment, Italian")."""
    from animatronic.align.synthesis import align_by_synthesis
    case = bench.build([bench.TUNE_TEXTS[3]], 130)[1]      # the second case of that text, pitch down
    phones, _words = align_by_synthesis(case.samples, case.rate, case.text, "it")
    result = bench.score(case.truth, phones)
    assert result["bilabials"] == 8                  # p m, p, p m, p m, p
    assert result["found"] == result["bilabials"]
    assert (result["errors"] <= 0.020).mean() >= 0.80


# ---- a voiceless stop after a pause: released where the speech starts ---------------------------
def envelope_with_speech_from(start: float, end: float, step: float = 0.001):
    from animatronic.align import synth_refine as R
    level = np.full(int(1.0 / step), -60.0)                # noise floor
    level[int(start / step):int(end / step)] = -20.0       # speech
    return R.Envelope(level, step)


def test_the_speech_onset_is_found_forward_from_silence_and_back_within_speech() -> None:
    env = envelope_with_speech_from(0.365, 0.8)
    assert env.speech_onset(0.290, 0.0, 0.5) == pytest.approx(0.365)   # in the silence: ahead
    assert env.speech_onset(0.420, 0.2, 0.5) == pytest.approx(0.365)   # in the speech: back
    assert env.speech_onset(0.290, 0.0, 0.35) == 0.290                 # none before `latest`
    assert env.speech_onset(0.420, 0.4, 0.5) == 0.420                  # speech from `earliest` on


def test_a_p_after_a_pause_is_released_at_the_speech_onset() -> None:
    """The path left the release of an utterance-initial /p/ 75 ms early, in the silence (the
    models cannot tell pause from closure): it goes to where the speech starts, and the closure
    starts its template length before, at the recording's rate."""
    from animatronic.align import synth_refine as R
    labels = ["#", "p", "i1", "p", "o", "#"]
    edges = np.array([0.0, 0.20, 0.29, 0.43, 0.48, 0.57, 1.0])
    template_edges = np.array([0.0, 0.25, 0.33, 0.40, 0.46, 0.55, 0.9])
    env = envelope_with_speech_from(0.365, 0.8)
    moved = R.closures_after_pauses(edges, labels, template_edges, 1.25, "#", env)
    assert moved[2] == pytest.approx(0.365)
    assert moved[1] == pytest.approx(0.365 - 0.08 * 1.25)
    assert np.array_equal(moved[3:], edges[3:])           # the /p/ inside the word is left alone
    kept = R.closures_after_pauses(edges, labels, template_edges, 1.25, "#")
    assert kept[2] == 0.29                                 # no envelope: the release as it was


def test_the_level_envelope_places_an_onset_to_a_few_ms() -> None:
    """A 1 kHz tone from 0.300 s after faint noise: the envelope (zero-phase, 8 ms window, every
    1 ms) crosses into speech within 5 ms of the onset; a 100 Hz hum (below its 300 Hz) is not
    speech."""
    from animatronic.align import synth_features as F
    from animatronic.align import synth_refine as R
    rate = 16000
    t = np.arange(int(0.6 * rate)) / rate
    x = 1e-3 * np.random.default_rng(0).standard_normal(len(t)) + 0.3 * np.sin(2 * np.pi * 100 * t)
    x[int(0.3 * rate):] += 0.3 * np.sin(2 * np.pi * 1000 * t[int(0.3 * rate):])
    level = F.envelope(x, rate)
    assert len(level) == 600
    onset = R.Envelope(level, F.ENVELOPE_STEP).speech_onset(0.1, 0.0, 0.5)
    assert abs(onset - 0.300) <= 0.005


def test_a_release_moved_back_leaves_the_pause_and_the_closure_their_minimum() -> None:
    """The path's release lies inside speech that starts just after the pause's start: the
    release goes back to that onset only if the pause and the closure keep their shortest
    length before it (else it stays), so the closure never ends before it starts."""
    from animatronic.align import synth_refine as R
    labels = ["#", "p", "a", "#"]
    edges = np.array([0.0, 0.30, 0.36, 0.50, 1.0])
    template_edges = np.array([0.0, 0.25, 0.33, 0.45, 0.9])
    shortest = R.STATES * R.MIN_FRAMES * R.HOP
    for onset, release in ((0.005, 0.36), (0.05, 0.05)):
        moved = R.closures_after_pauses(edges, labels, template_edges, 1.0, "#",
                                        envelope_with_speech_from(onset, 0.6))
        assert moved[2] == pytest.approx(release)
        assert moved[1] == pytest.approx(max(release - 0.08, shortest))
        assert np.all(np.diff(moved) > 0)


# ---- a pause's end before a voiceless stop: the silent stretch, not the coarse path's split ----
def test_a_comma_pause_the_coarse_path_split_with_the_closure_keeps_its_length(bench) -> None:
    """The second bilabial-rich set's case whose comma pause ("fiume, poi", 0.29 s) the coarse
    path paired with 0.08 s of the recording (the rest with the /p/ closure after it): the
    template pause was cut to that and the /m e/ before it stretched into the silence, the /m/
    missed by 55 ms, the pause starting 105 ms late. Measured as the silent stretch up to the
    release, against the template's pause and closure, the pause keeps its length: the /m/ is
    found, the pause ends within 20 ms of the known time and starts within 40 ms (20 ms before
    it: the label's /e/ runs on 30 ms past the sound's end into the silence)."""
    from animatronic.align.synthesis import align_by_synthesis
    case = bench.build([bench.BILABIAL_TEXTS_2[4]], 640)[0]
    phones, _words = align_by_synthesis(case.samples, case.rate, case.text, "it")
    result = bench.score(case.truth, phones)
    assert result["found"] == result["bilabials"]
    comma = next(k for k, s in enumerate(case.truth) if s.label == "#" and 0 < k < len(case.truth) - 1)
    found = bench._match(case.truth, phones)[comma]
    assert abs(found.start - case.truth[comma].start) <= 0.040
    assert abs(found.end - case.truth[comma].end) <= 0.020


def test_a_pause_end_inside_the_silence_moves_to_its_release_less_the_template_closure() -> None:
    from animatronic.align import synth_pauses as S
    from animatronic.align.synth_path import Coarse
    from animatronic.segments import Segment
    hop = 0.005

    def speech(silent: tuple[float, float]) -> S.Speech:
        t = np.arange(400) * hop + 0.0125
        return S.Speech(~((t >= silent[0]) & (t < silent[1])), hop)

    template = speech((1.00, 1.38))           # the pause 1.00-1.30, the /p/ closure to 1.38
    recording = speech((0.90, 1.30))
    coarse = Coarse(np.arange(10), np.arange(10), 4, hop, hop)     # 20 ms coarse frames
    pause, stop = Segment("#", 1.00, 1.30), Segment("p", 1.30, 1.45)
    end = S._end_in_silence(0.98, pause, stop, (template, recording), coarse, 2.0)
    assert end == pytest.approx(1.30 - 0.08, abs=hop)
    # an end the coarse path put at the stretch's end (within a coarse frame) stays
    assert S._end_in_silence(1.29, pause, stop, (template, recording), coarse, 2.0) == 1.29
    # an end in speech stays
    assert S._end_in_silence(1.40, pause, stop, (template, recording), coarse, 2.0) == 1.40


@pytest.mark.parametrize("rate", [8000, 16000, 22050, 44100])
@pytest.mark.parametrize("n", [10, 401, 12345])
def test_mel_power_is_python_speech_features_fbank_to_the_bit(rate: int, n: int) -> None:
    # mel_power frames the signal with numpy's window view instead of fbank's index matrix (for
    # speed); the numbers must be fbank's own, or every alignment measured before would move
    from python_speech_features import fbank

    from animatronic.align import synth_features as F
    x = np.random.default_rng(n).normal(size=n) * 0.1
    for top in (rate / 2, 4000.0):
        nfft = 1 << int(np.ceil(np.log2(F.WINDOW * rate)))
        step = (max(1, round(F.HOP * rate)) + 0.25) / rate
        ref = fbank(x, rate, winlen=F.WINDOW, winstep=step, nfilt=F.BANDS, nfft=nfft, lowfreq=0,
                    highfreq=top)[0]
        assert np.array_equal(F.mel_power(x, rate, top), np.maximum(ref, F.FLOOR))


@pytest.mark.parametrize("n, m, width", [(1, 5, 2), (5, 1, 1), (7, 7, 0), (40, 97, 6), (311, 250, 12), (250, 311, 30)])
def test_the_band_window_is_the_librarys_slanted_band(n: int, m: int, width: int) -> None:
    # synth_path's window, row by row for speed, must keep exactly the library's cells, or the
    # paths (and every Italian alignment measured) would move
    from dtw.window import slantedBandWindow

    from animatronic.align.synth_path import band_window
    ix, jx = np.indices((n, m))
    want = slantedBandWindow(ix, jx, query_size=n, reference_size=m, window_size=width)
    assert np.array_equal(band_window(ix, jx, n, m, width), want)


@pytest.mark.parametrize("rate", [16000, 22050, 44100])
def test_the_level_envelope_is_scipys_filtfilt_butterworth(rate: int) -> None:
    # envelope() filters in the frequency domain instead of importing scipy.signal (0.5 s of CPU);
    # inside the recording its levels must be sosfiltfilt's, and within 0.5 dB at the ends
    from scipy.signal import butter, oaconvolve, sosfiltfilt

    from animatronic.align import synth_features as F
    rng = np.random.default_rng(rate)
    t = np.arange(int(1.2 * rate)) / rate
    x = (0.2 * np.sin(2 * np.pi * 140 * t) + 0.05 * rng.normal(size=len(t))) * (t > 0.3) + 0.001 * rng.normal(size=len(t))
    high = sosfiltfilt(butter(2, F.ENVELOPE_LOW_HZ, btype="highpass", fs=rate, output="sos"), x)
    window = np.hanning(max(3, int(round(F.ENVELOPE_WINDOW * rate))))
    power = oaconvolve(high ** 2, window / window.sum(), mode="same")
    picks = np.minimum(np.round(np.arange(int(len(power) / (F.ENVELOPE_STEP * rate))) * F.ENVELOPE_STEP * rate)
                       .astype(int), len(power) - 1)
    want = 10 * np.log10(np.maximum(power[picks], F.FLOOR))
    got = F.envelope(x, rate)
    assert got.shape == want.shape
    speech = want > 0.5 * (np.percentile(want, 5) + np.percentile(want, 95))   # what Envelope calls speech
    assert np.abs(got - want)[30:-30][speech[30:-30]].max() < 0.05   # its ends: < 0.5 dB
    assert np.abs(got - want)[speech].max() < 0.5
    assert np.abs(got - want)[60:-60].max() < 0.05        # the room noise, away from the ends
    assert np.array_equal(got[60:-60] > 0.5 * (np.percentile(got, 5) + np.percentile(got, 95)),
                          speech[60:-60])
