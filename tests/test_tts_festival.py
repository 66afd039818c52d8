"""Real Festival synthesis: segments on one timeline that match the audio, in the shipped phone sets."""

from __future__ import annotations

import shutil

import pytest

from animatronic.errors import ConfigError, TTSError
from animatronic.tts import festival
from animatronic.tts.wav import wav_info

needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")

# docs/tts.md: the phone sets of the Festival voices, which are the shipped parameter sets' labels.
ITALIAN = set("# a a1 e e1 E E1 i i1 o o1 O O1 u u1 j w p t k b d g f s S v z Z ts tS dz dZ "
              "m n J ng nf l L r".split())
ENGLISH = set("aa ae ah ao aw ax axr ay b ch d dh dx eh el em en er ey f g hh hv ih iy jh k l "
              "m n nx ng ow oy p r s sh t th uh uw v w y z zh pau h# brth".split())


def check_timeline(segments, wav):
    assert segments[0].start == 0
    assert all(a.end == b.start and a.start < a.end for a, b in zip(segments, segments[1:]))
    info = wav_info(wav)
    assert info.rate == 16000 and info.channels == 1
    # docs/tts.md: the wave runs ~25 ms past the last segment end.
    assert 0.005 < info.duration - segments[-1].end < 0.05


@needs_festival
@pytest.mark.parametrize("voice", [None, "pc_diphone", "voice_lp_diphone"])
def test_italian_voices(tmp_path, voice):
    wav = tmp_path / "it.wav"
    segments = festival.synthesize("Il papà mangia una mela buona.", lang="it", voice=voice, wav_path=wav)
    check_timeline(segments, wav)
    labels = [s.label for s in segments]
    assert set(labels) <= ITALIAN
    assert labels[0] == "#" and labels[-1] == "#"
    assert "a1" in labels and labels.count("p") == 2  # pa-PÀ: the accented letter survived Latin-1


@needs_festival
def test_english_voice(tmp_path):
    wav = tmp_path / "en.wav"
    segments = festival.synthesize("Hello world. This is a test.", lang="en", wav_path=wav)
    check_timeline(segments, wav)
    assert {s.label for s in segments} <= ENGLISH
    assert [s.label for s in segments[:5]] == ["pau", "hh", "ax", "l", "ow"]


@needs_festival
def test_multi_sentence_text_is_one_timeline(tmp_path):
    one = festival.synthesize("Il papà mangia una mela buona.", lang="it")
    wav = tmp_path / "two.wav"
    two = festival.synthesize("Il papà mangia una mela buona. Poi beve l’acqua, “fresca”!",
                              lang="it", wav_path=wav)
    check_timeline(two, wav)
    assert two[-1].end > one[-1].end + 1.0  # the second sentence follows, not restarting at 0
    assert [s.label for s in two[:len(one) - 1]] == [s.label for s in one[:-1]]


@needs_festival
@pytest.mark.parametrize("lang,text", [("it", "Il papà mangia una mela buona."),
                                       ("en", "Hello world. This is a test.")])
def test_speed_scales_durations(lang, text):
    normal = festival.synthesize(text, lang=lang)
    fast = festival.synthesize(text, lang=lang, speed=1.5)
    assert [s.label for s in fast] == [s.label for s in normal]
    assert fast[-1].end / normal[-1].end == pytest.approx(1 / 1.5, rel=0.03)


@needs_festival
def test_quotes_and_backslashes_are_spoken_not_parsed(tmp_path):
    segments = festival.synthesize('Dice "ciao" \\ e va.', lang="it", wav_path=tmp_path / "q.wav")
    assert "tS" in [s.label for s in segments]


@needs_festival
def test_missing_voice_names_a_package():
    with pytest.raises(TTSError, match="voice nosuch_diphone is not installed: install the festvox"):
        festival.synthesize("Ciao.", lang="it", voice="nosuch_diphone")


def test_known_voice_packages_are_named():
    assert festival.KNOWN_VOICES["pc_diphone"] == ("it", "festvox-itapc16k")
    err = festival._raise_on_failure
    with pytest.raises(TTSError, match="apt-get install festvox-italp16k"):
        err(255, "SIOD ERROR: unbound variable : voice_lp_diphone", "lp_diphone", None, None)


def test_missing_festival_names_the_package(tmp_path):
    with pytest.raises(TTSError, match="apt-get install festival"):
        festival.synthesize("Ciao.", festival="festival-not-here", wav_path=tmp_path / "x.wav")
    assert list(tmp_path.iterdir()) == []


@needs_festival
def test_timeout_is_a_tts_error_and_writes_nothing(tmp_path):
    wav = tmp_path / "t.wav"
    with pytest.raises(TTSError, match="did not finish"):
        festival.synthesize("Il papà mangia una mela buona. " * 20, timeout=0.01, wav_path=wav)
    assert list(tmp_path.iterdir()) == []


def test_text_outside_latin1_is_refused_or_transliterated():
    to = festival.to_latin1
    assert to("l’acqua “fresca” – 5 € …") == "l'acqua \"fresca\" - 5  euro  ..."
    assert to("Dvořák è già qui") == "Dvorák è già qui"      # Italian keeps its own accents
    assert to("Dvořák è già qui", "en") == "Dvorak e gia qui"  # the English voice gets ASCII
    assert to("Łódź, Straße, smørrebrød") == "Lódz, Strasse, smorrebrod"
    assert to("ciao © 😀") == "ciao    "                      # unspoken symbols: spaces
    with pytest.raises(TTSError, match="U\\+041F"):
        to("Привет")


LATIN1_LETTERS = "".join(chr(c) for c in range(0xA0, 0x100) if chr(c).isalpha())


@needs_festival
@pytest.mark.parametrize("lang", ["it", "en"])
def test_every_latin1_letter_is_speakable(lang):
    """Raw, many of these make the voices fail (Italian LTS) or crash (kal); prepared, none does."""
    text = "Prova " + " ".join(f"a{c}o" for c in LATIN1_LETTERS) + "."
    segments = festival.synthesize(text, lang=lang)
    assert segments[-1].end > 5


def test_bad_options():
    with pytest.raises(ConfigError, match="--speed"):
        festival.synthesize("Ciao.", speed=0)
    with pytest.raises(ConfigError, match="--speed"):
        festival.synthesize("Ciao.", speed=float("nan"))
    with pytest.raises(ConfigError, match="--voice"):
        festival.synthesize("Ciao.", lang="en", voice="pc_diphone")
    with pytest.raises(ConfigError, match="--lang"):
        festival.synthesize("Ciao.", lang="fr")
    with pytest.raises(TTSError, match="nothing to say"):
        festival.synthesize("   ")
    with pytest.raises(TTSError, match="nothing to say"):  # punctuation alone crashes kal_diphone
        festival.synthesize(" ?! ...", lang="en")


@needs_festival
def test_festival_own_failure_is_one_tts_error_with_its_reason():
    # Festival 2.5's Italian tokeniser fails on this (SIOD "wrong type of argument").
    with pytest.raises(TTSError, match="Festival failed .*get_c_val.*--tts espeak"):
        festival.synthesize("7 DssE?", lang="it")


@needs_festival
@pytest.mark.parametrize("lang", ["it", "en"])
def test_digits_glued_to_symbols_are_spoken(lang):
    # Raw, "100%", "+39", "(3" and "!a3" make the Italian tokeniser fail.
    segments = festival.synthesize("Il 100% di +39 06-123 (3) costa 3,50 € alle 12:30, !a3 x=1+2*3.",
                                   lang=lang)
    assert segments[-1].end > 3


def test_script_escapes():
    assert festival.scheme_string('a "b" \\c') == '"a \\"b\\" \\\\c"'


@needs_festival
def test_unwritable_wav_is_a_one_line_error(tmp_path):
    with pytest.raises(ConfigError, match=r"dir\.wav: cannot write"):  # names the file (fileio.py wording since 04a4c2b)
        festival.synthesize("Ciao.", wav_path=tmp_path / "no" / "such" / "dir.wav")


def test_long_symbol_runs_are_prepared_in_one_pass():
    # The symbol-run pattern used to backtrack through each run from every position (quadratic:
    # 41 s for 30 000 "!"); a run touching a digit is padded, one touching none is left alone.
    run = "!" * 20000
    assert festival.to_latin1(run + "3") == f" {run} 3"
    assert festival.to_latin1("a" + run + "a") == "a" + run + "a"


def _fake_festival(tmp_path, body: str):
    """An executable standing in for `festival`; `body` is its shell script."""
    fake = tmp_path / "festival"
    fake.write_text("#!/bin/sh\n" + body)
    fake.chmod(0o755)
    return str(fake)


def test_timeout_kills_festival_and_removes_its_files(tmp_path):
    import os
    import tempfile

    pid_file = tmp_path / "pid"
    # Records its pid and the script's directory, then hangs like a stuck synthesis.
    fake = _fake_festival(tmp_path, f'echo $$ > {pid_file}\necho "$PWD" >> {pid_file}\nexec sleep 60\n')
    wav = tmp_path / "out" / "t.wav"
    wav.parent.mkdir()
    with pytest.raises(TTSError, match="did not finish within 0.5 s"):
        festival.synthesize("Ciao.", timeout=0.5, wav_path=wav, festival=fake)
    pid, workdir = pid_file.read_text().split()
    with pytest.raises(ProcessLookupError):  # killed and reaped, not left running
        os.kill(int(pid), 0)
    assert os.path.dirname(workdir) == tempfile.gettempdir() and not os.path.exists(workdir)
    assert list(wav.parent.iterdir()) == []


def test_festival_dying_leaves_nothing_behind(tmp_path):
    import os

    pid_file = tmp_path / "pid"
    fake = _fake_festival(tmp_path, f'echo "$PWD" > {pid_file}\nkill -SEGV $$\n')
    with pytest.raises(TTSError, match="Festival failed .*exit -11"):
        festival.synthesize("Ciao.", wav_path=tmp_path / "x.wav", festival=fake)
    assert not os.path.exists(pid_file.read_text().strip())
    assert not (tmp_path / "x.wav").exists()


@needs_festival
@pytest.mark.parametrize("voice,lang,package", [("lp_diphone", "it", "festvox-italp16k"),
                                                ("kal_diphone", "en", "festvox-kallpc16k"),
                                                (None, "en", "festvox-kallpc16k")])
def test_uninstalled_voice_names_its_debian_package(tmp_path, voice, lang, package):
    """The real Festival, made to see only pc_diphone (its voice path, set in the
    ~/.festivalvarsrc it reads before scanning for voices), as on a machine with only
    festvox-itapc16k installed."""
    import os

    home = tmp_path / "home"
    voices = home / "voices" / "italian"
    voices.mkdir(parents=True)
    installed = "/usr/share/festival/voices/italian/pc_diphone"
    if not os.path.isdir(installed):
        pytest.skip("festvox-itapc16k not installed")
    (voices / "pc_diphone").symlink_to(installed)
    (home / ".festivalvarsrc").write_text(f'(defvar voice-path (list "{home}/voices/"))\n')
    fake = _fake_festival(tmp_path, f'HOME={home} exec {shutil.which("festival")} "$@"\n')
    assert festival.synthesize("Ciao.", festival=fake)[0].label == "#"  # the one it has
    with pytest.raises(TTSError, match=f"voice {voice or 'kal_diphone'} is not installed: "
                                       f"apt-get install {package}$"):
        festival.synthesize("Ciao.", lang=lang, voice=voice, festival=fake)


def test_undecodable_argument_bytes_are_refused_not_skipped():
    with pytest.raises(TTSError, match=r"TEXT: character 2 \(byte 0xe9\) is not valid UTF-8"):
        festival.synthesize(b"c\xe9 ciao".decode("utf-8", "surrogateescape"))
    with pytest.raises(TTSError, match="TEXT: character 1 is not valid UTF-8"):
        festival.synthesize("\ud800 ciao")
    from animatronic.tts.text import checked_text
    assert checked_text("a\x00b\x7fc\td\ne") == "a b c d e"


@needs_festival
def test_a_long_text_fits_festivals_heap(tmp_path):
    """Festival runs with a heap of HEAP_CELLS (its default is ten times that, cleared at every
    start): a minute and a half of speech in one utterance still fits (more than 60 s), with the
    phones of the paragraph ten times over; a heap too small says so."""
    once = festival.synthesize(PARAGRAPH, lang="it", wav_path=tmp_path / "once.wav")
    wav = tmp_path / "ten.wav"
    ten = festival.synthesize(" ".join([PARAGRAPH] * 10), lang="it", wav_path=wav)
    check_timeline(ten, wav)
    assert ten[-1].end > 60.0
    phones = [s.label for s in once if s.label != "#"]
    assert [s.label for s in ten if s.label != "#"] == phones * 10


@needs_festival
def test_a_text_beyond_festivals_heap_is_one_clear_error(monkeypatch):
    monkeypatch.setattr(festival, "HEAP_CELLS", 110_000)     # enough for the voice, not the text
    with pytest.raises(TTSError, match="ran out of memory .* say it in shorter parts"):
        festival.synthesize(" ".join([PARAGRAPH] * 10), lang="it")


PARAGRAPH = ("Mamma mia, il babbo porta pane e burro. Bevo una bibita fresca prima di partire. "
             "Mi piace molto il pomodoro maturo. Ho comprato un ombrello blu per Paola.")
