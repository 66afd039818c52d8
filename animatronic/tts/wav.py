"""WAV helpers: write 16-bit mono PCM atomically, and read a file's header, length and samples.

The one reader of WAV files (`stream`, `head`, `preview`): a file that is not a WAV this project
can play is the same error line whichever command meets it.
"""

from __future__ import annotations

import os
import wave
from dataclasses import dataclass

from animatronic.errors import ConfigError
from animatronic.fileio import atomic_write


@dataclass(frozen=True)
class WavInfo:
    rate: int
    channels: int
    sample_width: int      # bytes per sample
    frames: int

    @property
    def duration(self) -> float:
        return self.frames / self.rate


def wav_info(path: str | os.PathLike[str], option: str | None = None) -> WavInfo:
    """The header of the WAV at `path`: every reader of a WAV's length goes through here.

    Integer PCM only (format 1, what `wave` reads and `aplay -f U8/S16_LE/...` plays); float or
    WAVE_FORMAT_EXTENSIBLE files, a damaged header or an unreadable path are a ConfigError naming
    `option` (e.g. "--wav") and the path.
    """
    return _read(path, option, samples=False)[0]


def wav_samples(path: str | os.PathLike[str], option: str | None = None) -> tuple[WavInfo, bytes]:
    """The header and the sample bytes of the WAV at `path`, checked as `wav_info` does."""
    return _read(path, option, samples=True)


def _read(path: str | os.PathLike[str], option: str | None, samples: bool) -> tuple[WavInfo, bytes]:
    where = f"{option} {os.fspath(path)}" if option else os.fspath(path)
    try:
        with wave.open(os.fspath(path), "rb") as w:
            info = WavInfo(w.getframerate(), w.getnchannels(), w.getsampwidth(), w.getnframes())
            block = max(1, info.channels * info.sample_width)
            # A WAV written to a pipe (ffmpeg -f wav -, a TTS API's streamed reply) cannot go back
            # to fill in its sizes: they say 0xFFFFFFFF bytes (37 hours at 16 kHz, a page and a
            # video that long). More frames than the file holds: its frames are what it holds.
            bogus = (not samples and os.path.isfile(path)
                     and info.frames * block > os.path.getsize(path))
            data = w.readframes(info.frames) if samples or bogus else b""
            if samples or bogus:
                info = WavInfo(info.rate, info.channels, info.sample_width, len(data) // block)
                data = data if samples else b""
    except OSError as e:
        raise ConfigError(f"{where}: cannot read: {e.strerror or e}") from None
    except EOFError:
        raise ConfigError(f"{where}: not a readable wav file: it ends inside its header") from None
    except wave.Error as e:
        why = str(e)
        if why.startswith("unknown format: "):   # wave reads only WAVE_FORMAT_PCM (1)
            why = f"sample format {why.split(': ', 1)[1]} (only integer PCM, format 1, is read)"
        raise ConfigError(f"{where}: not a readable wav file: {why}") from None
    if info.rate <= 0:   # a header that says 0 Hz would divide by zero: not playable either
        raise ConfigError(f"{where}: not a readable wav file: sample rate {info.rate} Hz")
    return info, data


def write_pcm16(path: str | os.PathLike[str], pcm: bytes, rate: int) -> None:
    """16-bit little-endian mono samples `pcm` as a WAV file at `path`, written atomically."""
    try:
        with atomic_write(path, "wb") as f:
            with wave.open(f, "wb") as w:
                w.setnchannels(1)
                w.setsampwidth(2)
                w.setframerate(rate)
                w.writeframes(pcm)
    except OSError as e:
        raise _cannot_write(path, e) from None


def copy_atomic(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> None:
    """Copy a finished file into place so that `target` is whole or absent."""
    try:
        with open(source, "rb") as src, atomic_write(target, "wb") as dst:
            while chunk := src.read(1 << 20):
                dst.write(chunk)
    except OSError as e:
        raise _cannot_write(target, e) from None


def _cannot_write(path: str | os.PathLike[str], e: OSError) -> ConfigError:
    return ConfigError(f"{os.fspath(path)}: cannot write the audio: {e.strerror or e}")
