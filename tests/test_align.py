"""`animatronic align` and the align stage: audio in any format, word timing files, English forced
alignment against known phone timings, bad input as one error line, and the outputs planning as
they are. Audio is made here with Festival (its phone timings are known) or read from the real
recordings beside the repository (skipped when absent, tests/articulatory.py)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from animatronic.errors import ConfigError, TimingError
import articulatory
from articulatory import needs

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import bench_align  # noqa: E402  (the benchmark's scoring: the same measure as docs/performance.md)
from cli_support import run_cli

pytest.importorskip("pocketsphinx")
soundfile = pytest.importorskip("soundfile")
needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")
needs_ffmpeg = pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg not installed")

TEXT = "Maybe Bob may bump my blue map, but the puppy sleeps."
BILABIALS = {"p", "b", "m", "em"}


@pytest.fixture(scope="module")
def spoken(tmp_path_factory):
    """A Festival English utterance: its WAV, its phone segments (the truth) and its words."""
    if shutil.which("festival") is None:
        pytest.skip("festival not installed")
    tmp = tmp_path_factory.mktemp("align")
    wav, segments, words = bench_align._festival_words(TEXT, tmp)
    return wav, segments, words


# ---- audio in ---------------------------------------------------------------------------------
def test_load_audio_reads_every_width_rate_and_container(spoken, tmp_path):
    from animatronic.align.audio import load_audio
    wav = spoken[0]
    ref, rate = load_audio(wav)
    assert ref.dtype == np.float32 and ref.ndim == 1 and rate == 16000
    stereo = np.stack([ref, ref], axis=1)
    cases = {"f32-44k-stereo.wav": (stereo, 16000, "FLOAT"), "s24.wav": (ref, 16000, "PCM_24"),
             "u8.wav": (ref, 16000, "PCM_U8"), "a.flac": (ref, 16000, "PCM_16"),
             "a.ogg": (ref, 16000, "VORBIS"), "a.mp3": (ref, 16000, "MPEG_LAYER_III")}
    for name, (data, r, subtype) in cases.items():
        soundfile.write(tmp_path / name, data, r, subtype=subtype)
        got, got_rate = load_audio(tmp_path / name)
        assert got_rate == r and got.ndim == 1
        n = min(len(got), len(ref))
        # lossy codecs shift and colour the signal: compare energy envelopes, not samples
        env = lambda x: np.sqrt(np.convolve(x[:n] ** 2, np.ones(400) / 400, "same"))  # noqa: E731
        assert np.corrcoef(env(got), env(ref))[0, 1] > 0.9, name


@needs_ffmpeg
def test_load_audio_falls_back_to_ffmpeg(spoken, tmp_path):
    from animatronic.align.audio import load_audio
    m4a = tmp_path / "a.m4a"
    subprocess.run(["ffmpeg", "-v", "error", "-y", "-i", str(spoken[0]), str(m4a)], check=True)
    got, rate = load_audio(m4a)
    assert rate == 16000 and len(got) > 0.9 * soundfile.info(spoken[0]).frames


@pytest.mark.parametrize("content, why", [
    (b"", "empty audio file"),
    (b"RIFF\x00\x00\x00\x00WAVEfmt garbage", "not a readable audio file"),
    (b"\xff\xfb" + bytes(300), "not a readable audio file"),
])
def test_bad_audio_is_one_error_naming_the_file(tmp_path, content, why):
    from animatronic.align.audio import load_audio
    path = tmp_path / "bad.wav"
    path.write_bytes(content)
    with pytest.raises(TimingError, match=rf"^{path}: .*{why}"):
        load_audio(path)


@pytest.mark.parametrize("command", [["align"], ["stream", "--port", "sim", "--no-audio"]])
@pytest.mark.parametrize("name, content, why", [
    ("empty.wav", b"", "empty audio file"),
    ("cut.mp3", b"not audio at all, only text", "not a readable audio file"),
])
def test_a_broken_recording_is_said_to_be_one_not_a_timing_file(tmp_path, capsys, command, name, content, why):
    """An empty or undecodable file named as audio is a broken recording: the error says so
    (before, `align x.wav --text ...` on an empty file said "not a word timing file", `stream`
    "unknown timing format")."""
    path = tmp_path / name
    path.write_bytes(content)
    code, out, err = run_cli(capsys, command[0], str(path), "--text", "ciao", *command[1:])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"error: {path}: {why}"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_silent_audio_is_refused(tmp_path, capsys):
    path = tmp_path / "silence.wav"
    soundfile.write(path, np.zeros(16000, np.float32), 16000)
    code, out, err = run_cli(capsys, "align", str(path), "--text", "hello there", "--lang", "en")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"error: {path}: the audio is silent")


# ---- English forced alignment ------------------------------------------------------------------
@needs_festival
def test_english_alignment_matches_known_phone_timings(spoken):
    """Festival's own segment timings are the truth; the aligner never saw them."""
    from animatronic.align import align_audio
    wav, truth, _ = spoken
    got = align_audio(wav, TEXT, "en")
    r = bench_align.score(truth, got.phones)
    assert r["within40"] >= 0.85, r
    assert r["median"] <= 0.025, r
    assert r["bilabials_found"] == r["bilabials"] > 10
    # one timeline from 0 to the end of the audio, the parameter set's labels
    from animatronic.engine.params import load_default_params
    params = load_default_params("en")
    assert got.phones[0].start == 0.0
    assert all(a.end == b.start for a, b in zip(got.phones, got.phones[1:]))
    assert got.phones[-1].end == pytest.approx(soundfile.info(wav).duration, abs=0.011)
    assert all(params.resolve_label(s.label) is not None for s in got.phones)
    assert [w for _, _, w in got.words][:3] == ["Maybe", "Bob", "may"]


@needs("mocha/fsew0_001.wav", "mocha/fsew0_001.lab")
def test_real_recording_boundaries_within_20_ms():
    """MOCHA-TIMIT fsew0_001 against its hand labels (docs/performance.md has all recordings)."""
    ref = next(r for r in bench_align.references(articulatory.root()) if r.name == "mocha fsew0")
    r = bench_align.score(ref.phones, bench_align.align_reference(ref))
    assert r["within20"] >= 0.85 and r["median"] <= 0.010, r


@needs("mocha/fsew0_001.wav", "xrmb/jw11_tp005.wav", "haskins/F01_B01_S01_R01_N.mat")
def test_real_recordings_pooled_meet_the_target():
    """All three real recordings' boundaries together: at least 85 % within 20 ms, median <= 10 ms."""
    errors = []
    for ref in bench_align.references(articulatory.root()):
        errors += bench_align.score(ref.phones, bench_align.align_reference(ref))["errors"]
    absolute = sorted(abs(g - t) if g is not None else float("inf") for _, t, g in errors)
    assert len(absolute) == 61
    assert sum(a <= 0.020 + 1e-9 for a in absolute) / len(absolute) >= 0.85
    assert absolute[len(absolute) // 2] <= 0.010


@needs("mocha/fsew0_001.wav", "xrmb/jw11_tp005.wav", "haskins/F01_B01_S01_R01_N.mat")
def test_each_real_recording_meets_the_target_alone():
    """Each real recording by itself: at least 85 % within 20 ms, median <= 10 ms."""
    for ref in bench_align.references(articulatory.root()):
        r = bench_align.score(ref.phones, bench_align.align_reference(ref))
        assert r["within20"] >= 0.85 and r["median"] <= 0.010, (ref.name, r)


@needs("haskins/F01_B01_S01_R01_N.mat")
def test_a_dh_said_as_a_stop_keeps_the_lips_open_until_they_close():
    """"smooth planks": /ð/ said as a dental stop (silence with the lips 5 mm apart, the tongue
    tip's release, then the lips' own closure, in the recording's articulography). The /p/
    starts where the lips meet, not at the tongue's closure (docs/align.md, "A consonant said as
    a stop"): its edges within 20 ms of the reference's."""
    ref = next(r for r in bench_align.references(articulatory.root()) if r.name.startswith("haskins"))
    errors = {(a, round(t, 3)): g - t for (a, t, g) in bench_align.score(
        ref.phones, bench_align.align_reference(ref))["errors"] if g is not None}
    assert abs(errors[("dh|p", 1.916)]) <= 0.020, errors
    assert abs(errors[("uw|dh", 1.876)]) <= 0.020, errors


@needs("haskins/F01_B01_S01_R01_N.mat")
def test_real_recording_bilabials_found():
    ref = next(r for r in bench_align.references(articulatory.root()) if r.name.startswith("haskins"))
    r = bench_align.score(ref.phones, bench_align.align_reference(ref))
    assert r["bilabials"] == 3 and r["bilabials_found"] == 3, r


@needs_festival
def test_a_text_the_audio_does_not_say_is_an_error(spoken, capsys):
    wav = spoken[0]
    for text in ("Good morning everybody, how are you today?",
                 "Maybe Bob may bump my elephant, but the puppy sleeps.",
                 "Maybe Bob may bump my blue map."):        # the rest of the audio unsaid
        code, out, err = run_cli(capsys, "align", str(wav), "--text", text, "--lang", "en")
        assert code == 2 and out == "", text
        assert err.startswith(f"error: {wav}: ") and "does not match the audio" in err and err.count("\n") == 1


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed")
def test_espeak_ng_audio_is_aligned_not_refused(tmp_path, capsys):
    """The README's example on espeak-ng's own audio (its command line's default voice, British
    English): refused before as "'may' is not in it" (the acoustic model fits the formant voice
    badly, so spoken words score as low as words that are not there) or "no path survives"
    (its pauses are exact zeros). Aligned now, every bilabial of the text in order; another
    sentence on the same audio is still refused."""
    text = "Bob may bring the map."
    wav = tmp_path / "espeak.wav"
    subprocess.run(["espeak-ng", "-w", str(wav), text], check=True)
    code, out, err = run_cli(capsys, "align", str(wav), "--text", text, "--lang", "en")
    assert code == 0, err
    labels = [line.split(",")[2] for line in out.splitlines()[1:]]
    assert [x for x in labels if x in BILABIALS] == ["b", "b", "m", "b", "m", "p"], labels
    code, out, err = run_cli(capsys, "align", str(wav), "--text", "Good morning everybody, how are you today?",
                             "--lang", "en")
    assert code == 2 and "does not match the audio" in err


def test_espeak_ng_phone_timings_against_its_own(tmp_path):
    """espeak-ng (the project's second TTS, American voice) knows where its phones are: the
    aligner, which never saw them, finds the bilabials and most boundaries."""
    from animatronic.align import align_audio
    from animatronic.tts import espeak
    try:
        truth = espeak.synthesize(TEXT, lang="en", wav_path=tmp_path / "e.wav")
    except Exception as e:        # noqa: BLE001  (no libespeak-ng here)
        pytest.skip(f"espeak-ng library unavailable: {e}")
    r = bench_align.score(truth, align_audio(tmp_path / "e.wav", TEXT, "en").phones)
    assert r["within40"] >= 0.7 and r["median"] <= 0.015, r
    assert r["bilabials"] >= 14 and r["bilabials_found"] >= r["bilabials"] - 2, r


def test_digital_silence_gets_a_noise_floor_and_recordings_do_not():
    """Runs of exact zeros (synthesised pauses) get noise 60 dB below the speech, deterministic;
    single zero samples (a recording's zero crossings) and everything else stay as they were."""
    from animatronic.align.sphinx import ZERO_RUN, fill_digital_silence
    rng = np.random.default_rng(1)
    speech = np.round(rng.normal(0, 3000, 8000)).astype(np.int16)
    speech[speech == 0] = 1
    speech[100] = 0                                       # a zero crossing
    pcm = np.concatenate([np.zeros(4000, np.int16), speech, np.zeros(ZERO_RUN - 1, np.int16), speech])
    out = fill_digital_silence(pcm)
    assert np.array_equal(out[4000:], pcm[4000:])          # the short run and the speech untouched
    floor = out[:4000].astype(float)
    assert np.count_nonzero(floor) > 3000
    assert 20 * np.log10(np.sqrt(np.mean(floor ** 2)) / 3000) == pytest.approx(-60, abs=1.5)
    assert np.array_equal(out, fill_digital_silence(pcm))  # the same audio aligns the same way


@needs_festival
def test_numbers_and_words_outside_the_dictionary(tmp_path):
    """'23' and 'Dr.' are expanded as the TTS front end expands them; 'Zorblax' is not in the
    CMU dictionary and gets the front end's pronunciation."""
    from animatronic.align import align_audio
    from animatronic.tts.festival import synthesize
    text = "Dr. Zorblax paid 23 pounds."
    truth = synthesize(text, lang="en", wav_path=tmp_path / "n.wav")
    got = align_audio(tmp_path / "n.wav", text, "en")
    words = [w for _, _, w in got.words]
    assert words[:2] == ["doctor", "Zorblax"] and "twenty" in words and "three" in words
    r = bench_align.score(truth, got.phones)
    assert r["within40"] >= 0.8 and r["bilabials_found"] == r["bilabials"], r


@needs_festival
def test_no_text_english_phones_recognised_other_languages_refused(spoken, capsys):
    from animatronic.align import recognize_audio
    got = recognize_audio(spoken[0], "en")
    speech = [s for s in got.phones if s.label != "pau"]
    assert len(speech) >= 15
    with pytest.raises(ConfigError, match="--text"):
        recognize_audio(spoken[0], "it")
    code, _, err = run_cli(capsys, "align", str(spoken[0]), "--lang", "it")
    assert code == 2 and "--text" in err
    # English with no text is taken, with a note that says how rough it is and what to give
    code, out, err = run_cli(capsys, "align", str(spoken[0]), "--lang", "en")
    assert code == 0 and out.startswith("start,end,label\n")
    assert err.startswith(f"note: {spoken[0]}: no words given") and "(--text)" in err and err.count("\n") == 1


# ---- word timing files --------------------------------------------------------------------------
@needs_festival
def test_every_word_format_finds_every_bilabial_without_audio(spoken, tmp_path):
    from animatronic.align import align_word_file
    _, truth, words = spoken
    files = bench_align.word_files(words, tmp_path)
    assert set(files) == {"ElevenLabs REST", "ElevenLabs WebSocket", "Whisper JSON", "CSV"}
    for kind, path in files.items():
        got = align_word_file(path, "en")
        r = bench_align.score(truth, got.phones)
        assert r["bilabials_found"] == r["bilabials"], (kind, r)
        assert [w for _, _, w in got.words][:2] == ["Maybe", "Bob"], kind


@needs_festival
def test_word_file_with_audio_is_aligned_as_its_text_is(spoken, tmp_path):
    """A short recording is aligned whole with the file's words as its text: the very phones
    `align REC --text` gives (a crop around the words moved boundaries, spans.py says why)."""
    from animatronic.align import align_audio, align_word_file
    wav, truth, words = spoken
    path = bench_align.word_files(words, tmp_path)["CSV"]
    got = align_word_file(path, "en", audio=wav)
    assert got.phones == align_audio(wav, TEXT, "en").phones
    r = bench_align.score(truth, got.phones)
    assert r["within40"] >= 0.8 and r["bilabials_found"] == r["bilabials"], r
    # the words by the file's spelling, each placed near the span the file gave it
    assert [w for *_, w in got.words] == [w for *_, w in words]
    for (s, e, w), (gs, ge, _) in zip(words, got.words):
        assert s - 0.25 <= gs and ge <= e + 0.25, (w, s, e, gs, ge)


@needs_festival
def test_word_file_with_a_word_the_audio_does_not_say_is_refused(spoken, tmp_path, capsys):
    """One word of the file replaced: refused as the same text would be, one error line, nothing
    written; --no-check takes it."""
    wav, _, words = spoken
    wrong = [(s, e, "elephant" if k == 5 else w) for k, (s, e, w) in enumerate(words)]
    path = tmp_path / "wrong.csv"
    bench_align.write_word_csv(path, wrong)
    out = tmp_path / "out.csv"
    code, stdout, err = run_cli(capsys, "align", str(path), "--audio", str(wav), "--lang", "en", "-o", str(out))
    assert code == 2 and stdout == "" and not out.exists(), err
    assert err.startswith("error: ") and "does not match the audio" in err and len(err.splitlines()) == 1, err
    code, _, err = run_cli(capsys, "align", str(path), "--audio", str(wav), "--lang", "en", "--no-check",
                           "-o", str(out))
    assert code == 0 and out.is_file(), err


@needs_festival
def test_word_file_whose_times_are_not_the_recordings_is_refused(spoken, tmp_path, capsys):
    """The recording starts a second later than the file's timeline (a lead-in the file does not
    know of): every word is found, a second from where the file puts it: refused, naming it."""
    wav, _, words = spoken
    x, rate = soundfile.read(wav, dtype="float32")
    late = tmp_path / "late.wav"
    soundfile.write(late, np.concatenate([np.zeros(rate, dtype=np.float32), x]), rate)
    path = bench_align.word_files(words, tmp_path)["CSV"]
    code, stdout, err = run_cli(capsys, "align", str(path), "--audio", str(late), "--lang", "en")
    assert code == 2 and stdout == "", err
    assert err.startswith(f"error: {path}: its times are not those of {late}: 'Maybe' at "
                          f"{words[0][0]:.2f}-{words[0][1]:.2f} s in the file, 1.2"), err
    # the same file with its own recording: taken
    code, _, err = run_cli(capsys, "align", str(path), "--audio", str(wav), "--lang", "en")
    assert code == 0, err


@needs_festival
def test_long_word_file_with_audio_is_aligned_a_window_at_a_time(spoken, tmp_path):
    """50 s of speech (the utterance 14 times) with its words: two windows, cut at a pause of the
    file's, as exact as the utterance alone."""
    from animatronic.align import align_word_file
    from animatronic.segments import Segment
    wav, truth, words = spoken
    x, rate = soundfile.read(wav, dtype="float32")
    n, length = 14, len(x) / rate
    soundfile.write(tmp_path / "long.wav", np.tile(x, n), rate)
    tiled = [Segment(s.label, s.start + k * length, s.end + k * length) for k in range(n) for s in truth]
    path = tmp_path / "long.csv"
    bench_align.write_word_csv(path, [(s + k * length, e + k * length, w) for k in range(n) for s, e, w in words])
    fractions = []
    got = align_word_file(path, "en", audio=tmp_path / "long.wav", progress=fractions.append)
    assert fractions == [0.0, 0.5, 0.5, 1.0]                     # as each window starts and ends
    r = bench_align.score(tiled, got.phones)
    assert r["bilabials_found"] == r["bilabials"] == 16 * n
    # the utterance alone: 89 % within 40 ms, median 19 ms (the text's path on these 50 s: 85 %)
    assert r["within40"] >= 0.8 and r["median"] <= 0.025, r
    assert len(got.words) == len(words) * n


def test_long_word_files_are_windowed_at_their_widest_pauses():
    """Windows of at most spans.WINDOW seconds of words, each cut in the middle of the widest pause
    in its second half; a recording up to 1.5 windows is one; audio far from every word in none."""
    from animatronic.align import spans
    # a word every 0.5 s (0.4 s long), with a 0.6 s pause after the words ending at 21.4 and 50.4 s
    words, t = [], 0.0
    while t < 80.0:
        words.append((t, t + 0.4, "la"))
        t += 1.0 if round(t + 0.4, 1) in (21.4, 50.4) else 0.5
    keep = list(range(len(words)))
    parts = spans.windows(words, keep, 81.0)
    assert [(round(a, 2), round(b, 2)) for a, b, _ in parts] == [(0.0, 21.7), (21.7, 50.7), (50.7, 81.0)]
    assert [i for *_, group in parts for i in group] == keep
    for a, b, group in parts:
        assert all(a <= words[i][0] and words[i][1] <= b for i in group)
    assert spans.windows(words[:80], keep[:80], 45.0) == [(0.0, 45.0, keep[:80])]
    # five minutes with words only from 200 s on, for 10 s: one window, 15 s either side of them
    late = [(200.0 + s, 200.0 + e, w) for s, e, w in words[:20]]
    assert spans.windows(late, keep[:20], 300.0) == [(185.0, late[-1][1] + 15.0, keep[:20])]


@needs("haskins/F01_B01_S01_R01_N.mat")
def test_real_word_labels_with_audio_beat_spreading(tmp_path):
    from animatronic.align import align_word_file
    ref = next(r for r in bench_align.references(articulatory.root()) if r.name.startswith("haskins"))
    path = tmp_path / "words.csv"
    path.write_text("start,end,word\n" + "".join(f"{s:.3f},{e:.3f},{w}\n" for s, e, w in ref.words))
    spread = bench_align.score(ref.phones, align_word_file(path, "en").phones)
    aligned = bench_align.score(ref.phones, align_word_file(path, "en", audio=ref.audio).phones)
    assert spread["bilabials_found"] == aligned["bilabials_found"] == 3
    assert aligned["within20"] > spread["within20"], (aligned, spread)


@needs_festival
def test_an_elevenlabs_reply_with_its_audio_is_aligned_to_it_and_played(spoken, tmp_path):
    """The REST response carries its MP3 (`audio_base64`): aligned inside the words, and the audio
    that plays in step is that MP3, decoded."""
    import base64

    from animatronic.resolver import Request, resolve
    wav, truth, words = spoken
    x, rate = soundfile.read(wav, dtype="float32")
    soundfile.write(tmp_path / "reply.mp3", x, rate, subtype="MPEG_LAYER_III")
    reply = json.loads(bench_align.word_files(words, tmp_path)["ElevenLabs REST"].read_text())
    reply["audio_base64"] = base64.b64encode((tmp_path / "reply.mp3").read_bytes()).decode()
    (tmp_path / "reply.json").write_text(json.dumps(reply))
    from animatronic.align import align_word_file
    with_audio = align_word_file(tmp_path / "words.csv", "en", audio=tmp_path / "reply.mp3")
    got = resolve(Request(str(tmp_path / "reply.json"), kinds=("words", "timings"), lang="en"))
    assert got.kind == "words" and [s.label for s in got.segments] == [s.label for s in with_audio.phones]
    assert [s.start for s in got.segments] == [s.start for s in with_audio.phones]
    assert soundfile.info(got.audio).format == "WAV"
    assert abs(soundfile.info(got.audio).duration - len(x) / rate) < 0.1
    # without its audio the same words are spread, not aligned
    spread = resolve(Request(str(bench_align.word_files(words, tmp_path)["ElevenLabs REST"]),
                             kinds=("words",), lang="en"))
    assert spread.audio is None and [s.start for s in spread.segments] != [s.start for s in got.segments]


@needs_festival
def test_each_resolved_recording_keeps_its_own_audio(spoken, tmp_path):
    """One process resolving several recordings (no `audio_path`: the CLI's and a program's use)
    gets a WAV of each to play, each still its own after the next is resolved: an MP3 decoded,
    and an ElevenLabs reply's own audio (here a WAV, played as it is)."""
    import base64

    from animatronic.resolver import Request, resolve
    wav, _, words = spoken
    x, rate = soundfile.read(wav, dtype="float32")
    takes = [x, np.concatenate([x, np.zeros(int(0.4 * rate), np.float32)])]    # 0.4 s longer
    reply = json.loads(bench_align.word_files(words, tmp_path)["ElevenLabs REST"].read_text())
    mp3s, wav_replies = [], []
    for k, take in enumerate(takes):
        soundfile.write(tmp_path / f"take{k}.mp3", take, rate, subtype="MPEG_LAYER_III")
        mp3s.append(Request(str(tmp_path / f"take{k}.mp3"), kinds=("audio",), lang="en", transcript=TEXT))
        soundfile.write(tmp_path / f"take{k}.wav", take, rate, subtype="PCM_16")
        reply["audio_base64"] = base64.b64encode((tmp_path / f"take{k}.wav").read_bytes()).decode()
        (tmp_path / f"reply{k}.json").write_text(json.dumps(reply))
        wav_replies.append(Request(str(tmp_path / f"reply{k}.json"), kinds=("words",), lang="en"))
    for requests in (mp3s, wav_replies):
        got = [resolve(r) for r in requests]
        assert got[0].audio != got[1].audio
        lengths = [soundfile.info(g.audio).duration for g in got]
        assert lengths == pytest.approx([len(take) / rate for take in takes], abs=0.06), requests[0].source


def test_word_formats_parse(tmp_path):
    from animatronic.align.wordfiles import read_words
    rest = {"audio_base64": "", "alignment": {"characters": list("Hi  yo!"),
            "character_start_times_seconds": [0.0, 0.1, 0.2, 0.25, 0.3, 0.4, 0.5],
            "character_end_times_seconds": [0.1, 0.2, 0.25, 0.3, 0.4, 0.5, 0.55]},
            "normalized_alignment": None}
    (tmp_path / "r.json").write_text(json.dumps(rest))
    assert read_words(tmp_path / "r.json") == [(0.0, 0.2, "Hi"), (0.3, 0.55, "yo!")]
    # WebSocket: times relative to each chunk, which starts where the previous one ended
    msgs = [{"audio": None, "alignment": {"chars": list("Hi "), "charStartTimesMs": [0, 100, 200],
                                          "charDurationsMs": [100, 100, 50]}},
            {"audio": None, "normalizedAlignment": {"chars": list("yo"), "charStartTimesMs": [50, 150],
                                                    "charsDurationsMs": [100, 100]}}]
    (tmp_path / "w.jsonl").write_text("\n".join(json.dumps(m) for m in msgs))
    assert read_words(tmp_path / "w.jsonl") == [(0.0, 0.2, "Hi"), (0.3, 0.5, "yo")]
    (tmp_path / "w.json").write_text(json.dumps(msgs))
    assert read_words(tmp_path / "w.json") == read_words(tmp_path / "w.jsonl")
    whisper = {"segments": [{"words": [{"word": " Hello", "start": 0.1, "end": 0.4},
                                       {"word": " world.", "start": 0.45, "end": 0.9}]}]}
    (tmp_path / "x.json").write_text(json.dumps(whisper))
    assert read_words(tmp_path / "x.json") == [(0.1, 0.4, "Hello"), (0.45, 0.9, "world.")]
    whisperx = {"segments": [], "word_segments": [{"word": "I", "start": 0.0, "end": 0.1},
                                                  {"word": "paid"}, {"word": "23", "start": 0.5, "end": 0.9}]}
    (tmp_path / "wx.json").write_text(json.dumps(whisperx))
    # an untimed word takes the gap its timed neighbours leave (tests/test_align_bad_input.py)
    assert read_words(tmp_path / "wx.json") == [(0.0, 0.1, "I"), (0.1, 0.5, "paid"), (0.5, 0.9, "23")]
    (tmp_path / "w.csv").write_text("start,end,word\n0.0,0.3,hello\n0.3,0.7,there\n")
    assert read_words(tmp_path / "w.csv") == [(0.0, 0.3, "hello"), (0.3, 0.7, "there")]


@pytest.mark.parametrize("content, why", [
    ('{"mouthCues": []}', "none of the word timing formats"),
    ('{"segments": [{"text": "hi", "start": 0, "end": 1}]}', "without word timestamps"),
    ('{"alignment": {"characters": ["a"], "character_start_times_seconds": [0, 1], '
     '"character_end_times_seconds": [1]}}', "same length"),
    ('[{"word": "a", "start": "x", "end": 1}]', "not a number"),
    ("start,end,word\n0.5,0.2,backwards\n", "ends"),
    # the WebSocket's times are milliseconds: the error says so, not "seconds"
    ('{"alignment": {"chars": ["a"], "charStartTimesMs": [-30], "charDurationsMs": [50]}}',
     "charStartTimesMs: -30 is not a time in ms"),
])
def test_bad_word_files_are_one_error(tmp_path, capsys, content, why):
    path = tmp_path / "bad.json"
    path.write_text(content)
    code, out, err = run_cli(capsys, "align", str(path), "--lang", "en")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(f"error: {path}") and why in err


# ---- outputs --------------------------------------------------------------------------------------
@needs_festival
def test_outputs_by_extension_plan_with_no_phoneset(spoken, tmp_path, capsys):
    from animatronic.timings import read_timings
    wav = spoken[0]
    code, out, _ = run_cli(capsys, "align", str(wav), "--text", TEXT, "--lang", "en")
    assert code == 0 and out.startswith("start,end,label\n0.0,")
    csv_rows = out.strip().splitlines()[1:]
    for ext in ("TextGrid", "lab", "csv"):
        path = tmp_path / f"out.{ext}"
        assert run_cli(capsys, "align", str(wav), "--text", TEXT, "--lang", "en", "-o", str(path))[0] == 0
        segs = read_timings(path)
        assert len(segs) == len(csv_rows), ext
        code, out, err = run_cli(capsys, "plan", str(path), "--lang", "en")
        assert code == 0 and out.startswith("time_s,") and "note:" not in err, ext
    text = (tmp_path / "out.TextGrid").read_text()
    assert 'name = "phones"' in text and 'name = "words"' in text and 'text = "Maybe"' in text
    code, _, err = run_cli(capsys, "align", str(wav), "--text", TEXT, "-o", str(tmp_path / "x.json"))
    assert code == 2 and ".TextGrid, .lab or .csv" in err and not (tmp_path / "x.json").exists()


@needs_festival
def test_long_audio_reports_progress(spoken, tmp_path, capsys):
    x, rate = soundfile.read(spoken[0], dtype="float32")
    soundfile.write(tmp_path / "long.wav", np.tile(x, 5), rate)
    code, out, err = run_cli(capsys, "align", str(tmp_path / "long.wav"), "--text", " ".join([TEXT] * 5),
                             "--lang", "en")
    assert code == 0
    lines = [ln for ln in err.splitlines() if ln.startswith("align: ")]
    # a line as each of the aligner's two passes starts and ends (each pass in one call: fed in
    # pieces, pocketsphinx aligns worse, sphinx._decode); windows, past 45 s, report each
    assert [ln.rsplit(" ", 2)[-2] for ln in lines] == ["0", "50", "100"], lines


@needs_festival
def test_long_recording_is_aligned_a_window_at_a_time(spoken, tmp_path):
    """80 s of speech (the utterance 20 times): windows of about 30 s, as exact as one pass."""
    from animatronic.align import align_audio
    from animatronic.segments import Segment
    wav, truth, _ = spoken
    x, rate = soundfile.read(wav, dtype="float32")
    n, length = 20, len(x) / rate
    soundfile.write(tmp_path / "long.wav", np.tile(x, n), rate)
    tiled = [Segment(s.label, s.start + k * length, s.end + k * length) for k in range(n) for s in truth]
    fractions = []
    got = align_audio(tmp_path / "long.wav", " ".join([TEXT] * n), "en", progress=fractions.append)
    assert len(fractions) >= 3 and fractions[-1] == 1.0           # one report per window
    r = bench_align.score(tiled, got.phones)
    assert r["bilabials_found"] == r["bilabials"] == 16 * n
    assert r["within40"] >= 0.85 and r["median"] <= 0.025, r
    assert len(got.words) == 11 * n


# ---- the same inputs everywhere -------------------------------------------------------------------
@needs_festival
def test_plan_takes_a_recording_with_its_text_and_a_word_file(spoken, tmp_path, capsys):
    wav, _, words = spoken
    mp3 = tmp_path / "reply.mp3"
    soundfile.write(mp3, soundfile.read(wav, dtype="float32")[0], 16000, subtype="MPEG_LAYER_III")
    code, out, err = run_cli(capsys, "plan", str(mp3), "--text", TEXT, "--lang", "en")
    assert code == 0 and out.startswith("time_s,"), err
    path = bench_align.word_files(words, tmp_path)["ElevenLabs REST"]
    code, out2, err = run_cli(capsys, "plan", str(path), "--lang", "en")
    assert code == 0 and out2.startswith("time_s,"), err
    code, _, err = run_cli(capsys, "plan", str(ROOT / "docs" / "papa.segs"), "--text", "x")
    assert code == 2 and err.startswith("error: --text: only with AUDIO")


def _aligned_rows(csv_text: str) -> list[tuple[str, float]]:
    """(label, start) of each row of `align`'s CSV."""
    return [(row.split(",")[2], float(row.split(",")[0])) for row in csv_text.strip().splitlines()[1:]]


@needs_festival
def test_preview_takes_a_recording_with_its_text_and_a_word_file_with_its_audio(spoken, tmp_path, capsys):
    """docs/cli.md's `preview AUDIO --text` and `preview WORDS.json --audio AUDIO`: the page's
    timeline is the alignment `align` makes, and the voice in it is the recording."""
    import base64
    wav, _, words = spoken
    whisper = bench_align.word_files(words, tmp_path)["Whisper JSON"]
    for argv in ([str(wav), "--text", TEXT], [str(whisper), "--audio", str(wav)]):
        code, out, err = run_cli(capsys, "align", *argv, "--lang", "en")
        assert code == 0, err
        page = tmp_path / "page.html"
        code, _, err = run_cli(capsys, "preview", *argv, "--lang", "en", "-o", str(page))
        assert code == 0, err
        html = page.read_text(encoding="utf-8")
        data, _ = json.JSONDecoder().raw_decode(html, html.index('{"title":'))
        on_page = [(s["label"], s["start"]) for s in data["segments"]]
        want = _aligned_rows(out)
        assert [label for label, _ in on_page] == [label for label, _ in want], argv[0]
        assert [start for _, start in on_page] == pytest.approx([start for _, start in want], abs=1e-6)
        assert base64.b64encode(wav.read_bytes()).decode() in html


@needs_festival
def test_align_reads_a_recording_or_a_word_file_from_stdin(spoken, tmp_path, capsys):
    """`align -`: a recording or a word file through a pipe (read once) is told apart by its
    content and aligned as the same file is."""
    wav, _, words = spoken
    whisper = bench_align.word_files(words, tmp_path)["Whisper JSON"]
    for source, extra in ((wav, ["--text", TEXT]), (whisper, [])):
        code, want, err = run_cli(capsys, "align", str(source), *extra, "--lang", "en")
        assert code == 0, err
        got = subprocess.run([sys.executable, "-m", "animatronic", "align", "-", *extra, "--lang", "en"],
                             input=Path(source).read_bytes(), capture_output=True, cwd=ROOT, timeout=300)
        assert got.returncode == 0, got.stderr.decode()
        assert got.stdout.decode() == want, source


# ---- Italian: alignment against the project's own synthesis (animatronic/align/synthesis.py) ------
@needs_festival
def test_italian_recording_through_the_command(tmp_path, capsys):
    pytest.importorskip("animatronic.align.synthesis")
    from animatronic.tts.festival import synthesize
    text = "Il papà mangia una mela buona, e la mamma beve."
    truth = synthesize(text, lang="it", voice="lp_diphone", wav_path=tmp_path / "it.wav")
    out = tmp_path / "it.lab"
    code, _, err = run_cli(capsys, "align", str(tmp_path / "it.wav"), "--text", text, "--lang", "it", "-o", str(out))
    assert code == 0, err
    from animatronic.timings import read_timings
    got = read_timings(out)
    bil = [s for s in truth if s.label in ("p", "b", "m")]
    found = sum(1 for s in bil if bench_align._label_at(got, (s.start + s.end) / 2) in ("p", "b", "m"))
    assert found == len(bil) > 5
    code, out, err = run_cli(capsys, "plan", str(out))
    assert code == 0 and "note:" not in err


@needs_festival
def test_italian_word_file_with_audio_is_aligned_as_its_text_is(tmp_path):
    """The synthesis path takes a word file's words as its text: the same phones as the recording
    aligned with the text, every bilabial of the voice's own timing found."""
    pytest.importorskip("animatronic.align.synthesis")
    from animatronic.align import align_audio, align_word_file
    from animatronic.tts.festival import synthesize
    text = "Il papà mangia una mela buona, e la mamma beve."
    truth = synthesize(text, lang="it", voice="lp_diphone", wav_path=tmp_path / "it.wav")
    by_text = align_audio(tmp_path / "it.wav", text, "it")
    path = tmp_path / "it.csv"
    written = text.split()
    assert len(by_text.words) == len(written)
    bench_align.write_word_csv(path, [(s, e, w) for (s, e, _), w in zip(by_text.words, written)])
    got = align_word_file(path, "it", audio=tmp_path / "it.wav")
    assert got.phones == by_text.phones
    assert [w for *_, w in got.words] == written              # the file's spelling
    bil = [s for s in truth if s.label in ("p", "b", "m")]
    found = sum(1 for s in bil if bench_align._label_at(got.phones, (s.start + s.end) / 2) in ("p", "b", "m"))
    assert found == len(bil) > 5
