"""Real espeak-ng synthesis through the C library: timed phonemes, mapped onto the shipped sets."""

from __future__ import annotations


import pytest

from animatronic.errors import ConfigError, TTSError
from animatronic.tts import espeak
from animatronic.tts.wav import wav_info
from benchmark_modules import have_espeak


pytestmark = pytest.mark.skipif(not have_espeak(), reason="libespeak-ng.so.1 not installed")


def shipped_params(lang):
    from animatronic.engine.params import load_default_params

    return load_default_params(lang)


def check_timeline(segments, wav):
    assert segments[0].start == 0
    for a, b in zip(segments, segments[1:]):
        assert a.start < a.end and a.end == pytest.approx(b.start, abs=1e-12)
    info = wav_info(wav)
    assert info.rate == 22050 and info.channels == 1
    # The last phoneme ends with the audio, to the sample.
    assert segments[-1].end == pytest.approx(info.duration, abs=1.5 / info.rate)


@pytest.mark.parametrize("lang,text", [("it", "Il papà mangia una mela buona."),
                                       ("en", "Hello world. This is a test.")])
def test_segments_match_audio_and_map_into_the_shipped_set(tmp_path, lang, text):
    wav = tmp_path / "e.wav"
    segments = espeak.synthesize(text, lang=lang, wav_path=wav)
    check_timeline(segments, wav)
    params = shipped_params(lang)
    assert all(params.resolve_label(s.label) is not None for s in segments), [s.label for s in segments]
    assert len(segments) > 10


def test_italian_stress_reaches_the_festival_labels():
    raw = espeak.synthesize("Il papà mangia.", lang="it", raw=True)
    assert [s.label for s in raw][:9] == ["i", "l", "p", "a", "p", "'a", "m", "'a", "n"]
    mapped = espeak.synthesize("Il papà mangia.", lang="it")
    assert [s.label for s in mapped][:9] == ["i", "l", "p", "a", "p", "a1", "m", "a1", "n"]


def test_bilabials_come_out_as_p_b_m():
    labels = [s.label for s in espeak.synthesize("Mamma, babbo, papà.", lang="it")]
    assert labels.count("m") >= 2 and "b" in labels and labels.count("p") == 2


def test_multi_sentence_text_is_one_timeline(tmp_path):
    one = espeak.synthesize("Il papà mangia una mela.", lang="it")
    wav = tmp_path / "two.wav"
    two = espeak.synthesize("Il papà mangia una mela. Poi beve l’acqua fresca!", lang="it", wav_path=wav)
    check_timeline(two, wav)
    assert two[-1].end > one[-1].end + 0.8


def test_speed_shortens_the_speech():
    normal = espeak.synthesize("Il papà mangia una mela buona e beve l'acqua.", lang="it")
    fast = espeak.synthesize("Il papà mangia una mela buona e beve l'acqua.", lang="it", speed=1.5)
    assert [s.label for s in fast if s.label != "#"] == [s.label for s in normal if s.label != "#"]
    # espeak's rate is in words per minute, its pauses do not scale exactly: ~1/1.5, loosely.
    assert fast[-1].end / normal[-1].end == pytest.approx(1 / 1.5, rel=0.15)


def test_bad_options():
    with pytest.raises(ConfigError, match="--speed"):
        espeak.synthesize("Ciao.", speed=10)
    with pytest.raises(ConfigError, match="--lang"):
        espeak.synthesize("Ciao.", lang="xx")
    with pytest.raises(TTSError, match="no voice 'zz-nothing'"):
        espeak.synthesize("Ciao.", voice="zz-nothing")
    with pytest.raises(TTSError, match="empty"):
        espeak.synthesize("  ")


def test_text_festival_cannot_say_espeak_can(tmp_path):
    wav = tmp_path / "pl.wav"
    segments = espeak.synthesize("Łódź è bella.", lang="it", wav_path=wav)
    check_timeline(segments, wav)


def test_unwritable_wav_is_a_one_line_error(tmp_path):
    with pytest.raises(ConfigError, match=r"dir\.wav: cannot write"):  # names the file (fileio.py wording since 04a4c2b)
        espeak.synthesize("Ciao.", wav_path=tmp_path / "no" / "dir.wav")


@pytest.mark.parametrize("lang,text", [("it", "Suono il jazz e dico Привет."),
                                       ("en", "I said ciao and Привет, café in München.")])
def test_words_read_in_another_language_still_map(tmp_path, lang, text):
    """espeak switches language for such words (`(en)`...`(it)` events); all still maps."""
    raw = espeak.synthesize(text, lang=lang, raw=True)
    assert not any(s.label.startswith("(") for s in raw)
    wav = tmp_path / "x.wav"
    segments = espeak.synthesize(text, lang=lang, wav_path=wav)
    check_timeline(segments, wav)
    params = shipped_params(lang)
    assert all(params.resolve_label(s.label) is not None for s in segments)


def test_undecodable_argument_bytes_and_control_characters():
    # `say $'ciao\xff'`: Python hands the byte over as a lone surrogate (surrogateescape);
    # encoding it for the library raised UnicodeEncodeError (a traceback from the CLI).
    with pytest.raises(TTSError, match=r"TEXT: character 5 \(byte 0xff\) is not valid UTF-8"):
        espeak.synthesize(b"ciao\xff".decode("utf-8", "surrogateescape"), lang="it")
    # NUL ended the text at the C library ("a" alone was spoken); now it is a space.
    assert [s.label for s in espeak.synthesize("a\x00b", lang="it", raw=True)] == \
        [s.label for s in espeak.synthesize("a b", lang="it", raw=True)]
