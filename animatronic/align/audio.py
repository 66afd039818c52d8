"""Audio in: any recording the aligner is given, decoded to float32 mono samples and its rate.

soundfile (libsndfile) reads WAV of every PCM and float width, FLAC, OGG/Vorbis/Opus and MP3;
anything it refuses (AAC/M4A, WAV variants it does not know) goes through the ffmpeg the project
already installs for `preview --video`. Stereo (or more) is averaged to mono: the aligner listens
to one voice. Audio that cannot be decoded, has no samples or holds only silence is one error
naming the file: aligning it would only make timings up.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import tempfile

import numpy as np

from animatronic.errors import TimingError
from animatronic.inputs import PIPE_LIMIT, read_bytes

#: Below this peak (about -60 dBFS) a recording is silence or dither: there is no speech to align.
SILENT_PEAK = 1e-3
#: Shorter than this there is not one phone in it (10 ms is one analysis frame of the aligner).
MIN_SECONDS = 0.02
FFMPEG_TIMEOUT = 120.0


def load_audio(path: str | os.PathLike[str]) -> tuple[np.ndarray, int]:
    """The samples of the audio file at `path` (float32, mono, in [-1, 1]) and its sample rate.

    TimingError naming the file when it cannot be read or decoded, is empty, or is silent."""
    name = os.fspath(path)
    data = read_bytes(name, PIPE_LIMIT)
    if not data:
        raise TimingError(f"{name}: empty audio file")
    samples, rate = _decode(name, data)
    if samples.ndim > 1:
        samples = samples.mean(axis=1)
    samples = np.ascontiguousarray(samples, dtype=np.float32)
    if samples.size < MIN_SECONDS * rate:
        raise TimingError(f"{name}: the audio holds no speech ({samples.size} samples at {rate} Hz)")
    if not np.all(np.isfinite(samples)):
        raise TimingError(f"{name}: the audio holds samples that are not numbers (NaN or infinity)")
    peak = float(np.max(np.abs(samples)))
    if peak < SILENT_PEAK:
        raise TimingError(f"{name}: the audio is silent (peak {20 * np.log10(max(peak, 1e-12)):.0f} dBFS): "
                          "there is no speech to align")
    return samples, int(rate)


def _decode(name: str, data: bytes) -> tuple[np.ndarray, int]:
    import soundfile
    try:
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
    return why.strip().rstrip(".") or "unknown format"


def resampled(samples: np.ndarray, rate: int, target: int) -> np.ndarray:
    """`samples` at `target` Hz (polyphase, anti-aliased), float32."""
    if rate == target:
        return samples
    from math import gcd

    from scipy.signal import resample_poly
    g = gcd(int(rate), int(target))
    return resample_poly(samples, target // g, rate // g).astype(np.float32)
