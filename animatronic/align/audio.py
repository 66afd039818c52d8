"""Audio in: any recording the aligner is given, decoded to float32 mono samples and its rate.

soundfile (libsndfile) reads WAV of every PCM and float width, FLAC, OGG/Vorbis/Opus and MP3;
anything it refuses (AAC/M4A, WAV variants it does not know) goes through the ffmpeg the project
already installs for `preview --video`. Stereo (or more) is averaged to mono: the aligner listens
to one voice (`mono`). A constant offset alone is silence too. Audio that cannot be decoded, has no samples or holds only silence is one error
naming the file: aligning it would only make timings up.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterator

import numpy as np

from animatronic.errors import TimingError
from animatronic.inputs import PIPE_LIMIT, read_bytes

#: Speech in a pause: this long a stretch of loud frames (`loud`) inside one pause means the
#: text lacks words the recording says (both aligners' pause checks: English's pause scores miss
#: it at the start of a recording, pocketsphinx's first silence scored -2 per frame over 0.9 s of
#: Festival saying "The birch canoe" left out of the text; by synthesis, half the text left the
#: rest of the speech to the final pause at a path distance a match can have). Shorter, it may be
#: a breath or a click.
SPEECH_IN_PAUSE = 0.3
#: Below this peak (about -60 dBFS) a recording is silence or dither: there is no speech to align.
SILENT_PEAK = 1e-3
#: Shorter than this there is not one phone in it (10 ms is one analysis frame of the aligner).
MIN_SECONDS = 0.02
FFMPEG_TIMEOUT = 120.0


def load_audio(path: str | os.PathLike[str]) -> tuple[np.ndarray, int]:
    """The samples of the audio file at `path` (float32, mono, in [-1, 1]) and its sample rate.

    TimingError naming the file when it cannot be read or decoded, is empty, or is silent."""
    name = os.fspath(path)
    samples, rate = decode_audio(name)
    if samples.size < MIN_SECONDS * rate:
        raise TimingError(f"{name}: the audio holds no speech ({samples.size} sample"
                          f"{'' if samples.size == 1 else 's'} at {rate} Hz)")
    # A constant offset (a DC-coupled input) is no sound: audio that is only an offset is silent
    # (it was "the text could not be aligned"). The samples keep it: the aligners' own filters
    # take it out, and subtracting it here would hide the runs of exact zeros sphinx.py fills.
    peak = float(np.max(np.abs(samples - samples.mean())))
    if peak < SILENT_PEAK:
        raise TimingError(f"{name}: the audio is silent (peak {20 * np.log10(max(peak, 1e-12)):.0f} dBFS): "
                          "there is no speech to align")
    return samples, int(rate)


#: A channel this much louder (energy) than the channels' average is one the others cancel.
CANCELLED = 100.0


def mono(samples: np.ndarray) -> np.ndarray:
    """One voice from any number of channels: their average, unless they cancel in it (one
    channel wired with its polarity reversed: the average of a voice and its negative is
    silence), then the loudest channel alone."""
    if samples.ndim == 1:
        return samples
    mixed = samples.mean(axis=1)
    # every 8th frame tells the energies well enough, without float64 copies of an hour of audio
    few, few_mixed = np.asarray(samples[::8], dtype=np.float64), np.asarray(mixed[::8], dtype=np.float64)
    energy = np.mean(few ** 2, axis=0)
    if energy.max() > CANCELLED * float(np.mean(few_mixed ** 2)):
        return samples[:, int(np.argmax(energy))]
    return mixed


#: What libsndfile's MP3 decoder (libmpg123) prints on the process's stderr for a stream cut
#: short ("Warning: Xing stream size off by more than 1%"): its own line beside the one `error:`
#: line (docs/cli.md), and noise beside a good result. Capitalised: this project's own lines are
#: `note:`, `warning:`, `error:`.
_DECODER_CHATTER = re.compile(r"^(\[[^\]]*mpg123[^\]]*\] |(Note|Warning|Error): )")
_NATIVE_STDERR = threading.Lock()


@contextlib.contextmanager
def quiet_decoder() -> Iterator[None]:
    """Run a native decoder with file descriptor 2 caught: what it prints there is dropped when it
    is the decoder's chatter, the rest written out after (another thread's line is late, not lost)."""
    try:
        sys.stderr.flush()
    except (AttributeError, ValueError, OSError):
        pass
    with _NATIVE_STDERR, tempfile.TemporaryFile() as caught:
        try:
            saved = os.dup(2)
        except OSError:            # no stderr at all: nothing to keep clean
            yield
            return
        os.dup2(caught.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            caught.seek(0)
            kept = [line for line in caught.read().decode("utf-8", errors="replace").splitlines(True)
                    if not _DECODER_CHATTER.search(line)]
            if kept:
                os.write(2, "".join(kept).encode("utf-8", errors="replace"))


def decode_audio(path: str | os.PathLike[str]) -> tuple[np.ndarray, int]:
    """The samples (float32, mono) and rate of the audio file at `path`, as `load_audio` reads
    them but without asking for speech in them: audio only to be played (`--wav`)."""
    name = os.fspath(path)
    data = read_bytes(name, PIPE_LIMIT)
    if not data:
        raise TimingError(f"{name}: empty audio file")
    if len(data) > PIPE_LIMIT:
        # read_bytes stops there: decoding what came would align the first part as if it were all
        raise TimingError(f"{name}: larger than {PIPE_LIMIT // 2**20} MB: cut it into parts (or give a "
                          "compressed copy)")
    samples, rate = _decode(name, data)
    if not np.all(np.isfinite(samples)):
        raise TimingError(f"{name}: the audio holds samples that are not numbers (NaN or infinity)")
    return np.ascontiguousarray(mono(samples), dtype=np.float32), int(rate)


def _decode(name: str, data: bytes) -> tuple[np.ndarray, int]:
    import soundfile
    try:
        with quiet_decoder():
            samples, rate = soundfile.read(io.BytesIO(data), dtype="float32", always_2d=False)
        return samples, int(rate)
    except (soundfile.LibsndfileError, RuntimeError, TypeError, ValueError) as e:
        why = str(e)
    decoded = _ffmpeg(name, data)
    if decoded is None:
        raise TimingError(f"{name}: not a readable audio file ({_short(why)})")
    return decoded


def _ffmpeg(name: str, data: bytes) -> tuple[np.ndarray, int] | None:
    """Decode through ffmpeg into a float WAV (whose header soundfile then reads); None if it fails."""
    import soundfile
    exe = shutil.which("ffmpeg")
    if exe is None:
        return None
    with tempfile.TemporaryDirectory(prefix="animatronic-audio-") as tmp:
        out = os.path.join(tmp, "decoded.wav")
        try:
            done = subprocess.run([exe, "-nostdin", "-v", "error", "-i", "pipe:0", "-vn", "-acodec", "pcm_f32le",
                                   "-f", "wav", out], input=data, capture_output=True, timeout=FFMPEG_TIMEOUT)
        except (OSError, subprocess.TimeoutExpired):
            return None
        if done.returncode != 0 or not os.path.exists(out):
            return None
        try:
            samples, rate = soundfile.read(out, dtype="float32", always_2d=False)
        except (soundfile.LibsndfileError, RuntimeError):
            return None
    return samples, int(rate)


def _short(why: str) -> str:
    # libsndfile's messages start with "Error opening <_io.BytesIO object at 0x...>: "
    why = why.split(": ", 1)[-1] if why.startswith("Error opening") else why
    if "does not exist" in why:
        # libsndfile's words for bytes it cannot place (a stream cut short): they are in memory
        return "cut short or damaged"
    return why.strip().rstrip(".") or "unknown format"


def frame_levels(x: np.ndarray, hop: int, floor_db: float = -100.0) -> np.ndarray:
    """The level (dB, at least `floor_db`) of each run of `hop` samples of `x`, the last partial
    run left out."""
    frames = np.asarray(x[:len(x) // hop * hop], dtype=np.float64).reshape(-1, hop)
    return 10 * np.log10(np.maximum((frames ** 2).mean(axis=1), 10 ** (floor_db / 10)))


def loud_frames(x: np.ndarray, hop: int) -> np.ndarray:
    """Each run of `hop` samples of `x`: is it speech (`loud` of its `frame_levels`)?"""
    level = frame_levels(x, hop)
    return loud(level) if len(level) else np.zeros(0, dtype=bool)


def loud(level_db: np.ndarray) -> np.ndarray:
    """Which frames of a recording, given their levels in dB, are speech: louder than half-way
    from its noise floor (5th percentile) to its loud frames (95th)."""
    floor, top = np.percentile(level_db, [5, 95])
    return level_db > 0.5 * (floor + top)


def resampled(samples: np.ndarray, rate: int, target: int) -> np.ndarray:
    """`samples` at `target` Hz (anti-aliased), float32: through ffmpeg's resampler when it is
    installed (importing scipy.signal alone takes 0.4-1 s, longer than aligning 10 s of speech),
    else scipy's polyphase filter."""
    if rate == target:
        return samples
    exe = shutil.which("ffmpeg")
    if exe is not None:
        try:
            done = subprocess.run([exe, "-nostdin", "-v", "error", "-f", "f32le", "-ar", str(int(rate)), "-ac", "1",
                                   "-i", "pipe:0", "-ar", str(int(target)), "-f", "f32le", "pipe:1"],
                                  input=np.ascontiguousarray(samples, dtype="<f4").tobytes(),
                                  capture_output=True, timeout=FFMPEG_TIMEOUT)
            if done.returncode == 0 and done.stdout:
                return np.frombuffer(done.stdout, dtype="<f4").astype(np.float32)
        except (OSError, subprocess.TimeoutExpired):
            pass
    from math import gcd

    from scipy.signal import resample_poly
    g = gcd(int(rate), int(target))
    return resample_poly(samples, target // g, rate // g).astype(np.float32)


#: How audio files begin: RIFF/RF64 WAVE, FLAC, Ogg, MP3 (an ID3 tag or a frame sync), AIFF,
#: MP4/M4A (`ftyp` at byte 4), WebM/Matroska. Enough to tell a recording from a timing file.
def is_wav_container(path: str | os.PathLike[str]) -> bool:
    """Whether the file at `path` begins as a RIFF/RF64 WAVE file (it may still be broken)."""
    try:
        head = read_bytes(os.fspath(path), 64)[:12]
    except TimingError:
        return False
    return head[:4] in (b"RIFF", b"RF64") and head[8:12] == b"WAVE"


#: Suffixes that name a file audio: one that does not decode is a broken recording (empty, cut
#: short, renamed), and says so, rather than being read as some other kind of file.
AUDIO_SUFFIXES = (".wav", ".flac", ".ogg", ".oga", ".opus", ".mp3", ".m4a")


def named_audio(path: str | os.PathLike[str]) -> bool:
    return os.path.splitext(os.fspath(path))[1].lower() in AUDIO_SUFFIXES


def looks_like_audio(path: str | os.PathLike[str]) -> bool:
    """Whether the file at `path` begins as an audio file does (it may still fail to decode)."""
    try:
        head = read_bytes(os.fspath(path), 64)[:64]
    except TimingError:
        return False
    if is_wav_container(path):
        return True
    from animatronic.align.wordfiles import utf16
    if utf16(head):
        # UTF-16's byte-order mark FF FE reads as an MPEG frame sync (Layer I, which no TTS sends):
        # a text file (a word file PowerShell wrote), not audio
        return False
    if head[:4] in (b"fLaC", b"OggS", b"FORM", b"\x1aE\xdf\xa3") or head[:3] == b"ID3":
        return True
    if head[4:8] == b"ftyp":
        return True
    return len(head) >= 2 and head[0] == 0xFF and (head[1] & 0xE0) == 0xE0   # MPEG audio frame sync


def playable_wav(path: str | os.PathLike[str], samples: np.ndarray, rate: int, out: str | os.PathLike[str]) -> str:
    """A WAV the player plays (integer PCM, what `aplay` takes) of the audio at `path`: the file
    itself when it is one, else `samples` written as 16-bit PCM to `out`."""
    from animatronic.errors import ConfigError
    from animatronic.tts.wav import wav_info, write_pcm16
    name = os.fspath(path)
    try:
        info = wav_info(name)
        if info.sample_width in (1, 2, 3, 4) and info.channels in (1, 2):
            return name
    except ConfigError:
        pass
    pcm = (np.clip(samples, -1.0, 1.0) * 32767.0).astype("<i2").tobytes()
    write_pcm16(out, pcm, int(rate))
    return os.fspath(out)
