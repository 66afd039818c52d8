"""One Festival process kept open for many utterances: what a head that stays on synthesises with.

`festival -b` per utterance (animatronic.tts.festival) spends nearly all its time starting Festival
and loading the voice (about 0.2 s here), the synthesis itself about 10 ms for a short reply. A
`Head` (and `serve`) speaks one reply after another, so it keeps one `festival --pipe` process and
sends it each utterance's script: the same script, checks and results as the one-shot run, so
both give the same segments and the same WAV. Each request starts from a fresh process's state:
no utterance (in `--pipe` mode an error does not stop the script, and the saves that follow would
write the previous reply's utterance: with none they fail, and the request is the one-shot run's
error), and `Duration_Stretch` at Festival's default before the voice is selected (the script
divides the voice's own stretch by the speed; the shipped voices reset it themselves, another
voice might not).

Festival answers a request by printing a marker line (its stdout is block-buffered on a pipe:
`(fflush)` sends it); its errors go to a file read from where the request began. A process that
dies (a crash on odd text) is reported like a failed run and started again at the next request;
one that does not answer within the timeout is killed.
"""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import tempfile
import threading
import time
from pathlib import Path

from animatronic.errors import TTSError
from animatronic.segments import Segment
from animatronic.tts.festival import (build_script, checked_request, festival_binary, festival_command,
                                      read_result)

#: What a fresh Festival has: no utterance, and the default stretch (kal_diphone then sets 1.1).
FRESH_STATE = "(set! utt nil)\n(Parameter.set 'Duration_Stretch 1.0)\n"


class FestivalSession:
    """A `festival --pipe` process started at the first request; `synthesize` as
    `animatronic.tts.festival.synthesize`. One request at a time (a lock); `close()` ends it."""

    def __init__(self, festival: str = "festival") -> None:
        self.festival = festival
        self._proc: subprocess.Popen | None = None
        self._tmp = tempfile.mkdtemp(prefix="animatronic-festival-")
        self._err_path = Path(self._tmp, "festival.err")
        self._lock = threading.Lock()
        self._requests = 0
        self._closed = False

    def preload(self, lang: str = "it", voice: str | None = None, timeout: float = 30.0) -> None:
        """Start Festival and load the voice now, so the first utterance does not wait for it."""
        from animatronic.tts.festival import check_voice
        voice = check_voice(lang, voice)
        with self._lock:
            output, returncode = self._run(f"(voice_{voice})\n", voice, timeout)
        if returncode is None and "SIOD ERROR" not in output:
            return
        raise TTSError(f"Festival could not load voice {voice}: {output.strip() or 'it exited'}")

    def synthesize(self, text: str, lang: str = "it", voice: str | None = None, speed: float = 1.0,
                   wav_path: str | os.PathLike[str] | None = None,
                   timeout: float = 30.0) -> list[Segment]:
        """Speak `text`; write the WAV to `wav_path` (if given) and return the segments."""
        latin1, voice, speed = checked_request(text, lang, voice, speed)
        with self._lock:
            self._requests += 1
            segs = Path(self._tmp, f"u{self._requests}.segs")
            wav = Path(self._tmp, f"u{self._requests}.wav")
            try:
                output, returncode = self._run(FRESH_STATE + build_script(latin1, voice, speed, segs, wav),
                                               voice, timeout)
                return read_result(returncode, output, voice, segs, wav, wav_path)
            finally:
                for p in (segs, wav):
                    p.unlink(missing_ok=True)

    def close(self) -> None:
        """End Festival now, also while a request runs (that request fails), and remove the files."""
        self._closed = True
        proc = self._proc
        if proc is not None:
            proc.kill()          # not waiting for the lock: a hung request would hold it 30 s
        with self._lock:
            self._stop(kill=True)
            shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self) -> "FestivalSession":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- the process ---------------------------------------------------------------------
    def _start(self) -> subprocess.Popen:
        if self._closed:
            raise TTSError("Festival was closed with the head")
        binary = festival_binary(self.festival)
        err = open(self._err_path, "ab")
        try:
            # Its own session: a Ctrl-C in the terminal is the head's to handle (it closes this
            # process in turn); if the head dies, Festival reads the end of its stdin and exits.
            return subprocess.Popen(festival_command(binary, "--pipe"), cwd=self._tmp, stdin=subprocess.PIPE,
                                    stdout=subprocess.PIPE, stderr=err, start_new_session=True)
        except OSError as e:
            raise TTSError(f"Festival could not be started ({binary}): {e.strerror or e}") from None
        finally:
            err.close()

    def _stop(self, kill: bool = False) -> None:
        """End the process: politely (end of its input) unless `kill`, or if it does not exit."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        try:
            if kill:
                proc.kill()
            proc.stdin.close()
            proc.wait(timeout=2.0)
        except (OSError, subprocess.TimeoutExpired):
            proc.kill()
            proc.wait()
        proc.stdout.close()

    def _run(self, script: str, voice: str, timeout: float) -> tuple[str, int | None]:
        """Send `script`, wait for its marker: (what Festival printed, None), or, when the process
        ended, (what it printed, its exit status). TTSError on a timeout."""
        if self._err_path.exists():
            os.truncate(self._err_path, 0)  # Festival appends (O_APPEND): each request from 0
        if self._proc is None or self._proc.poll() is not None:
            self._stop()
            self._proc = self._start()      # what it says while starting belongs to this request
        proc = self._proc
        marker = f"animatronic-done-{self._requests}-{time.monotonic_ns()}"
        request = script + f'(format t "{marker}\\n")\n(fflush)\n'
        out = b""
        ended = False
        try:
            proc.stdin.write(request.encode("latin-1"))
            proc.stdin.flush()
        except (BrokenPipeError, OSError):
            ended = True
        deadline = time.monotonic() + timeout
        while not ended and marker.encode() not in out:
            left = deadline - time.monotonic()
            if left <= 0:
                self._stop(kill=True)
                raise TTSError(f"Festival did not finish within {timeout:g} s (voice {voice})")
            ready, _, _ = select.select([proc.stdout], [], [], left)
            if ready:
                chunk = os.read(proc.stdout.fileno(), 65536)
                if not chunk:
                    ended = True
                out += chunk
        returncode = None
        if ended:
            returncode = proc.wait()
            self._stop()
        err = self._err_path.read_bytes() if self._err_path.exists() else b""
        text = (out.replace(marker.encode() + b"\n", b"") + b"\n" + err).decode("latin-1", errors="replace")
        return text, returncode
