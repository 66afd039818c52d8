"""One reader of a WAV's length (`animatronic.tts.wav.wav_info`) for `stream`, `preview` and the
stream's player: the same WAVs accepted, the same error line for one that is not a WAV."""

from __future__ import annotations

import re
import struct
import wave

import numpy as np
import pytest

from animatronic.errors import ConfigError
from animatronic.stream.audio import wav_duration
from animatronic.tts.wav import wav_info, wav_samples
from preview_support import PAPA, cli, error_line

ROBOT = PAPA.parent.parent / "config" / "robots" / "dynamixel-head.yaml"


def riff(tag: int, rate: int = 16000, channels: int = 1, bits: int = 16, extra: bytes = b"") -> bytes:
    """A RIFF/WAVE file with format tag `tag` and four bytes of samples."""
    fmt = struct.pack("<HHIIHH", tag, channels, rate, rate * channels * bits // 8, channels * bits // 8, bits)
    fmt += extra
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", 4) + bytes(4)
    return b"RIFF" + struct.pack("<I", len(body)) + body


NOT_WAVS = {
    "text.wav": (b"RIFF? no", "not a WAVE file"),
    "empty.wav": (b"", "ends inside its header"),
    "float.wav": (riff(3, bits=32), "sample format 3 (only integer PCM, format 1, is read)"),
    "extensible.wav": (riff(0xFFFE, extra=struct.pack("<HHI", 22, 16, 0) + bytes(16)), "sample format 65534"),
    "rate0.wav": (riff(1, rate=0), "sample rate 0 Hz"),
}


@pytest.fixture
def not_wavs(tmp_path):
    for name, (data, _) in NOT_WAVS.items():
        (tmp_path / name).write_bytes(data)
    (tmp_path / "folder.wav").mkdir()
    return tmp_path


def test_the_length_of_a_pcm_wav_in_any_sample_width(tmp_path):
    for width in (1, 2, 3, 4):
        path = tmp_path / f"w{width}.wav"
        with wave.open(str(path), "wb") as w:
            w.setnchannels(2)
            w.setsampwidth(width)
            w.setframerate(22050)
            w.writeframes(bytes(2 * width * 11025))
        info = wav_info(path)
        assert (info.rate, info.channels, info.sample_width, info.frames) == (22050, 2, width, 11025)
        assert info.duration == wav_duration(path) == 0.5
        assert wav_samples(path) == (info, bytes(2 * width * 11025))


def test_a_file_that_is_not_a_wav_is_a_config_error_naming_the_option_and_path(not_wavs):
    for name, (_, why) in NOT_WAVS.items():
        path = not_wavs / name
        with pytest.raises(ConfigError) as caught:
            wav_info(path, "--wav")
        assert str(caught.value).startswith(f"--wav {path}: not a readable wav file: ")
        assert why in str(caught.value)
        with pytest.raises(ConfigError, match=re.escape(why)):
            wav_duration(path)
    folder = not_wavs / "folder.wav"
    with pytest.raises(ConfigError, match=f"^{folder}: cannot read: Is a directory$"):
        wav_info(folder)


def test_stream_and_preview_refuse_a_non_wav_with_the_same_error_line(not_wavs):
    """Before: preview said "not a WAV file (...)", stream "not a readable wav file: ...", and the
    TTS helper raised another class: three readers, three messages."""
    page = not_wavs / "p.html"
    for name in ("text.wav", "extensible.wav", "folder.wav"):
        wav = str(not_wavs / name)
        lines = []
        for args in (("stream", str(PAPA), "--robot", str(ROBOT), "--wav", wav, "--no-audio"),
                     ("preview", str(PAPA), "--wav", wav, "-o", str(page))):
            proc = cli(*args)
            assert proc.returncode == 2, (args, proc.stderr)
            lines.append(error_line(proc))
        assert lines[0] == lines[1], lines
        assert lines[0].startswith(f"error: --wav {wav}: "), lines
        assert not page.exists()


def stream_wav_paragraph() -> str:
    """docs/cli.md's sentences on what `stream --wav` plays."""
    text = (PAPA.parent / "cli.md").read_text()
    section = text[text.index("\n## stream\n"):text.index("\n## preview\n")]
    return " ".join(section[section.index("`--wav` is played"):section.index("`--robot`\n")].split())


def test_stream_wav_plays_flac_ogg_and_a_float_wav_as_its_doc_says(tmp_path):
    """The doc said "float ... files are refused" and nothing of other audio, while a FLAC or OGG
    --wav (float samples in it or not) is decoded and played. A float WAV was then refused alone,
    though the same file given as a recording to align is decoded: it is decoded and played too."""
    import soundfile
    tone = 0.3 * np.sin(2 * np.pi * 220 * np.arange(16000) / 16000)
    soundfile.write(tmp_path / "speech.flac", tone, 16000)
    soundfile.write(tmp_path / "speech.ogg", tone.astype(np.float32), 16000)
    soundfile.write(tmp_path / "float.wav", tone.astype(np.float32), 16000, subtype="FLOAT")
    for name in ("speech.flac", "speech.ogg", "float.wav"):
        played = cli("stream", str(PAPA), "--robot", str(ROBOT), "--port", "sim", "--wav", str(tmp_path / name),
                     "--no-audio", "--shaping", "off")
        assert played.returncode == 0, played.stderr
    (tmp_path / "nan.wav").write_bytes(riff(3, bits=32)[:-4] + np.float32([np.nan]).tobytes())
    refused = cli("stream", str(PAPA), "--robot", str(ROBOT), "--port", "sim", "--wav", str(tmp_path / "nan.wav"),
                  "--no-audio")
    assert refused.returncode == 2 and error_line(refused) == (
        f"error: --wav {tmp_path / 'nan.wav'}: the audio holds samples that are not numbers (NaN or infinity)")
    doc = stream_wav_paragraph()
    assert "any other WAV (float, WAVE_FORMAT_EXTENSIBLE, more channels), FLAC, OGG or MP3 decoded into a " \
           "16-bit mono WAV first" in doc, doc
    assert "Audio that cannot be read is refused before anything moves" in doc, doc
