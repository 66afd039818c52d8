"""Speech sent inside a request: `play`'s `audio_base64` (a WAV, FLAC, OGG or MP3 file's bytes)
and `timings_text` (a timing file's text, word timings included), for a client on another machine
that has no path on the head to name.

Each is written into a private directory of its own (mode 0700) under a fixed name, so that the
head reads it exactly as it reads a file a local client names; the directory lives until the
utterance has ended (the player may read the WAV while it speaks).
"""

from __future__ import annotations

import base64
import binascii
import os
import shutil
import tempfile

from animatronic.errors import ConfigError

#: What the first bytes of each container say, and the extension it is written under.
MAGIC = ((b"RIFF", ".wav"), (b"RF64", ".wav"), (b"fLaC", ".flac"), (b"OggS", ".ogg"), (b"ID3", ".mp3"))


def audio_suffix(data: bytes) -> str:
    """The extension of the audio whose bytes are `data`, or ConfigError naming the field."""
    for magic, suffix in MAGIC:
        if data.startswith(magic) and (suffix != ".wav" or data[8:12] == b"WAVE"):
            return suffix
    if len(data) >= 2 and data[0] == 0xFF and data[1] & 0xE0 == 0xE0:   # an MPEG frame, no ID3 tag
        return ".mp3"
    raise ConfigError("audio_base64: not WAV, FLAC, OGG or MP3 audio")


def decode_audio(text: str, max_bytes: int) -> bytes:
    """The bytes of `audio_base64`; refused when larger than `max_bytes` (checked before decoding,
    so a huge field costs no memory beyond the line already read) or not base64."""
    if len(text) * 3 // 4 > max_bytes + 3:
        raise ConfigError(f"max_audio: play: audio_base64 holds about {len(text) * 3 // 4} bytes, "
                          f"more than {max_bytes} (--max-audio)")
    try:
        data = base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError):
        raise ConfigError("audio_base64: not base64") from None
    if not data:
        raise ConfigError("audio_base64: empty")
    if len(data) > max_bytes:
        raise ConfigError(f"max_audio: play: audio_base64 holds {len(data)} bytes, more than "
                          f"{max_bytes} (--max-audio)")
    return data


class InlineFiles:
    """A private directory holding one request's inline audio and timings."""

    def __init__(self) -> None:
        self.dir = tempfile.mkdtemp(prefix="animatronic-serve-")   # mode 0700

    def audio(self, text: str, max_bytes: int) -> str:
        data = decode_audio(text, max_bytes)
        return self._write("audio" + audio_suffix(data), data)

    def timings(self, text: str) -> str:
        # The format is told from the content; the extension only helps the formats that want one.
        head = text.lstrip()[:20]
        suffix = ".json" if head[:1] in "{[" else ".TextGrid" if head.startswith("File type") else ".txt"
        return self._write("timings" + suffix, text.encode("utf-8"))

    def _write(self, name: str, data: bytes) -> str:
        path = os.path.join(self.dir, name)
        with open(path, "wb") as f:
            f.write(data)
        return path

    def remove(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)
