"""British English against the American dictionary: each word also gets the pronunciation
espeak-ng's British voice gives it where the two accents differ (animatronic/align/accents.py),
so a British recording aligns where the dictionary's General American forms refused it ("of"
said /ɒv/, TRAP [a], non-rhotic vowels), and a text the recording does not say is still refused.
The audio is made here by espeak-ng's command line at its default voice (British English)."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from animatronic.cli import main

pytest.importorskip("pocketsphinx")
pytest.importorskip("soundfile")
needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed")
needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")

SENTENCE = "Bob did not get a lot of hot dogs."


def _british():
    from animatronic.align import accents
    from animatronic.errors import TTSError
    from animatronic.tts import espeak
    try:
        espeak.phonemes(["of"], accents.VOICE)
    except (TTSError, OSError) as e:
        pytest.skip(f"espeak-ng library unavailable: {e}")
    return accents.british


def test_british_variants_where_the_accents_differ():
    """The variant is espeak-ng's British spelling in ARPAbet, given only where its American
    voice says the word otherwise: LOT in "of" (the dictionary's AH V), TRAP [a] as open as AA,
    START and NURSE without r; none for "elephant" or "hot" (alike in both, and "hot" is HH AA T
    in the dictionary already); the linking r kept before a vowel ("for us")."""
    british = _british()
    words = ["of", "map", "car", "her", "elephant", "hot", "for", "us", "for", "me"]
    before_vowel = [False, False, False, False, False, False, True, False, False, False]
    got = british(words, before_vowel)
    assert got[0] == ("AA", "V")
    assert got[1] == ("M", "AA", "P")
    assert got[2] == ("K", "AA")
    assert got[3] == ("HH", "UH")
    assert got[4] is None and got[5] is None
    assert got[6] is None            # "for us": F AO R, the American word
    assert got[8] == ("F", "AO")     # "for me": the r not said


def test_variant_is_the_occurrences_own_dictionary_word():
    """A variant makes a word of that place in the text (`of__3`, with the dictionary's
    pronunciations and the variant), once; the dictionary's own word is left as it came, and a
    variant it has already adds nothing."""
    from animatronic.align.sphinx import add_variant, decoder, pronunciations
    dec = decoder()
    assert pronunciations(dec, "of") == ["AH V"]
    assert add_variant(dec, "of", ("AA", "V"), 3) == "of__3"
    assert add_variant(dec, "of", ("AA", "V"), 3) == "of__3"
    assert pronunciations(dec, "of__3") == ["AH V", "AA V"]
    assert pronunciations(dec, "of") == ["AH V"]
    assert add_variant(dec, "was", ("W", "AA", "Z"), 1) == "was"      # W AA Z is in CMUdict
    dec.add_word("zorp__2", "Z AO R P", update=True)                   # a front-end word
    assert add_variant(dec, "zorp__2", ("Z", "AO", "P"), 2) == "zorp__2"
    assert pronunciations(dec, "zorp__2") == ["Z AO R P", "Z AO P"]


@needs_espeak
@needs_festival
def test_british_espeak_ng_recording_aligns_and_a_wrong_text_is_refused(tmp_path, capsys):
    """`espeak-ng -w` (British English) saying "of" /ɒv/: refused before ("'of', 'hot' are not
    in it": AH V scored far below the recording's other words); aligned now, "of" as aa v. A
    text with a word the audio does not say, and one that leaves half the audio unsaid, are
    still refused."""
    _british()
    wav = tmp_path / "gb.wav"
    subprocess.run(["espeak-ng", "-w", str(wav), SENTENCE], check=True)
    code = main(["align", str(wav), "--text", SENTENCE, "--lang", "en"])
    out, err = capsys.readouterr()
    assert code == 0, err
    labels = [line.split(",")[2] for line in out.splitlines()[1:]]
    spoken = " ".join(x for x in labels if x != "pau")
    assert "ah l aa t aa v hh aa t" in spoken, spoken       # a lot of hot
    assert [x for x in labels if x in ("p", "b", "m")] == ["b", "b"], labels
    for wrong in ("Bob did not get a lot of elephant dogs.", "Bob did not get a lot."):
        code = main(["align", str(wav), "--text", wrong, "--lang", "en"])
        out, err = capsys.readouterr()
        assert code == 2 and out == "", wrong
        assert err.startswith(f"error: {wav}: ") and "does not match the audio" in err, err


@needs_espeak
@needs_festival
def test_without_the_variants_the_british_recording_is_refused(tmp_path, monkeypatch):
    """The same recording with the variants off is refused: what the test above accepts is the
    variants' doing, not a looser check."""
    from animatronic.align import align_audio, sphinx
    from animatronic.errors import TimingError
    _british()
    wav = tmp_path / "gb.wav"
    subprocess.run(["espeak-ng", "-w", str(wav), SENTENCE], check=True)
    monkeypatch.setattr(sphinx, "ACCENTS", False)
    with pytest.raises(TimingError, match="does not match the audio"):
        align_audio(wav, SENTENCE, "en")
