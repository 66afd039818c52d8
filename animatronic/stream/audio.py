"""Audio in step: the wav on the sound device through `aplay`, and the stream's time zero.

`aplay` (alsa-utils) is started early with the wav header already written, so it has opened and
configured the device before the stream begins; at time zero the samples are written to its pipe.
With a short buffer (`--buffer-time`) playback starts as soon as the buffer is full, i.e. a few
milliseconds after the write: the stream's time zero is taken as that moment, the audio's first
sample. Without a sound device (or with `--no-audio`) the stream runs on the same clock, silently,
and says so.
"""

from __future__ import annotations

import queue
import shutil
import subprocess
import threading
import time
from pathlib import Path

from animatronic.tts.wav import WavInfo, wav_info, wav_samples

#: aplay's ring buffer: playback starts once it is full, so this bounds the start latency.
BUFFER_US = 40_000
#: Time aplay needs from spawn to an open, configured device (exec + ALSA open); `start()` waits
#: out whatever is left of it, so the samples do not sit in the pipe while the clock runs.
WARMUP_S = 0.05


def sound_device() -> tuple[bool, str]:
    """(available, reason): aplay on PATH and at least one ALSA card."""
    if shutil.which("aplay") is None:
        return False, "aplay (alsa-utils) is not installed"
    try:
        cards = Path("/proc/asound/cards").read_text()
    except OSError:
        return False, "no ALSA sound system"
    if not cards.strip() or "no soundcards" in cards:
        return False, "no sound card"
    return True, "aplay"


def wav_duration(path: str | Path) -> float:
    """The WAV's length (s); ConfigError for a file that is not a playable WAV."""
    return wav_info(path).duration


def aplay_argv(info: WavInfo) -> list[str]:
    """aplay reading raw samples of `info`'s format from its stdin, with the short buffer."""
    fmt = {1: "U8", 2: "S16_LE", 3: "S24_3LE", 4: "S32_LE"}[info.sample_width]
    return ["aplay", "-q", "-t", "raw", "-f", fmt, "-r", str(info.rate),
            "-c", str(info.channels), f"--buffer-time={BUFFER_US}", "-"]


class _PipedPlayer:
    """What `AudioPlayer` and `ChainedPlayer` share: a player process fed through its stdin by a
    feeder thread, started ahead and warmed up, ended on `stop`."""

    proc: "subprocess.Popen[bytes] | None"
    _feeder: threading.Thread | None
    _spawned: float
    message: str

    @property
    def playing(self) -> bool:
        return self.proc is not None

    def _spawn(self, argv: list[str]) -> bool:
        """Start the player now (it opens the device meanwhile); False, and says so, if it cannot."""
        try:
            self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL)
            self._spawned = time.monotonic()
        except OSError as e:
            self.proc = None
            self.message = f"no audio (aplay failed: {e}): streaming on the same clock without it"
            return False
        return True

    def _warm_up(self) -> float:
        """Wait out what is left of WARMUP_S since the spawn; returns the time playback begins."""
        remaining = self._spawned + WARMUP_S - time.monotonic()
        if remaining > 0:
            time.sleep(remaining)
        return time.monotonic()

    def _feed(self, feed) -> None:
        self._feeder = threading.Thread(target=feed, name="audio-feed", daemon=True)
        self._feeder.start()

    def _end_process(self) -> None:
        """Terminate the player if it still runs (kill it if it will not go) and reap it."""
        assert self.proc is not None
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            self.proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()

    def _join_feeder(self) -> None:
        if self._feeder is not None:
            self._feeder.join(timeout=1.0)
            self._feeder = None

    def stop(self) -> None:
        raise NotImplementedError

    def wait(self, timeout: float = 5.0) -> None:
        """Let the audio finish after the last frame."""
        if self.proc is not None:
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                pass
        self.stop()


class AudioPlayer(_PipedPlayer):
    """Plays one wav in step with the stream. `start()` returns the stream's time zero."""

    def __init__(self, wav: str | Path | None, enabled: bool = True, log=None) -> None:
        self.wav = Path(wav) if wav is not None else None
        self.proc: subprocess.Popen[bytes] | None = None
        self._feeder: threading.Thread | None = None
        self._frames = b""
        self._spawned = 0.0
        self.message = ""
        if self.wav is None:
            self.message = "no audio: streaming on the clock alone"
            return
        wav_duration(self.wav)     # refuse a broken wav before anything moves
        ok, why = sound_device()
        if not enabled:
            self.message = "no audio (--no-audio): streaming on the same clock without it"
        elif not ok:
            self.message = f"no audio ({why}): streaming on the same clock without it"
        else:
            self._prepare()

    def _prepare(self) -> None:
        assert self.wav is not None
        info, self._frames = wav_samples(self.wav)
        if self._spawn(aplay_argv(info)):
            self.message = f"audio: {self.wav.name} through aplay"

    def start(self) -> float:
        """Begin playback now; returns the monotonic time of the audio's first sample."""
        if self.proc is None or self.proc.stdin is None:
            return time.monotonic()
        t0 = self._warm_up()
        stdin = self.proc.stdin

        def feed() -> None:
            try:
                stdin.write(self._frames)
                stdin.close()
            except (BrokenPipeError, OSError, ValueError):
                pass

        self._feed(feed)
        # Playback begins once aplay's buffer is full: the buffer's worth of samples arrives
        # through the pipe in well under a millisecond, so the start is t0 plus the device latency.
        return t0

    def stop(self) -> None:
        """Stop playing (Ctrl-C, fault) or reap the finished player. Idempotent."""
        if self.proc is not None:
            self._end_process()
            self.proc = None
        self._join_feeder()


class ChainedPlayer(_PipedPlayer):
    """One `aplay` for audio that arrives in pieces (a long reply's parts, head/chain.py), played
    back to back from one pipe: no gap and no click at a join as long as each piece is appended
    before the one before it has played out (a part is prepared in a fraction of the time the
    one before it takes to speak). The same interface as `AudioPlayer` (`start`, `stop`, `wait`),
    plus `append(samples)` and `finish()`. Every piece must be in `info`'s format."""

    def __init__(self, info: WavInfo | None, enabled: bool = True, name: str = "reply",
                 command: list[str] | None = None) -> None:
        self.info = info
        self.proc: subprocess.Popen[bytes] | None = None
        self._pieces: queue.Queue[bytes | None] = queue.Queue()
        self._feeder: threading.Thread | None = None
        self._spawned = 0.0
        self._finished = False
        self.wav = name if info is not None else None
        if info is None:
            self.message = "no audio: streaming on the clock alone"
            return
        ok, why = sound_device() if command is None else (True, "")
        if not enabled:
            self.message = "no audio (--no-audio): streaming on the same clock without it"
            return
        if not ok:
            self.message = f"no audio ({why}): streaming on the same clock without it"
            return
        default = aplay_argv(info)       # also where a sample width aplay has no format is refused
        if self._spawn(command or default):
            self.message = f"audio: {name} through aplay, part by part"

    def append(self, samples: bytes) -> None:
        """The next piece, played right after the ones before it (queued until `start`)."""
        if self.proc is not None and not self._finished:
            self._pieces.put(samples)

    def finish(self) -> None:
        """No more pieces: aplay's input ends after the last one (it then plays out and exits)."""
        if not self._finished:
            self._finished = True
            self._pieces.put(None)

    def start(self) -> float:
        """Begin playback now; returns the monotonic time of the audio's first sample."""
        if self.proc is None or self.proc.stdin is None:
            return time.monotonic()
        t0 = self._warm_up()
        stdin, pieces = self.proc.stdin, self._pieces

        def feed() -> None:
            try:
                while (piece := pieces.get()) is not None:
                    stdin.write(piece)
                    stdin.flush()
                stdin.close()
            except (BrokenPipeError, OSError, ValueError):
                pass

        self._feed(feed)
        return t0

    def stop(self) -> None:
        """Stop playing (a cut, a fault) or reap the finished player. Idempotent."""
        self._finished = True
        self._pieces.put(None)             # the feeder's last piece, if it still waits for one
        if self.proc is not None:
            self._end_process()
            if self.proc.stdin is not None:
                try:
                    self.proc.stdin.close()
                except (BrokenPipeError, OSError, ValueError):
                    pass
            self.proc = None
        self._join_feeder()
