"""The head's alignment worker: recordings and word timing files resolved in a child process.

Why a process, not a thread: aligning a recording holds the GIL for long stretches (pocketsphinx's
`process_raw` does not release it: 0.4-0.8 s at a time on a 20 s recording; the Italian path's
numpy/scipy and DTW steps hold it in shorter runs). In the head's own process that starved the
streaming thread, which must send a frame every 1/rate s: an utterance speaking while a queued
recording was aligned skipped most of its frames (docs/performance.md). In a child process the
alignment shares the cores, never the interpreter, so the streaming thread keeps its clock.

Design (docs/head.md):
- One persistent worker, started by the first recording and reused, so Python's imports (numpy,
  scipy, pocketsphinx, dtw) are paid once per head, not per play. One, because alignments are
  CPU-bound and the machine's other core belongs to the streaming thread and the engine; two plays
  arriving together are aligned one after the other. It runs at a lower priority (`NICENESS`):
  on a loaded machine the streaming thread and the next `say`'s synthesis win a contended core.
- A fresh interpreter (`python -m animatronic.alignworker`, the child side), never a fork: forking a process
  that runs threads (the head's two, serve's event loop) copies locks another thread held at that
  instant, and the child may hang on them. Not multiprocessing's 'spawn' or 'forkserver' either
  (ProcessPoolExecutor): both re-run the parent's main script in the child, and a user's script
  whose top level opens a Head (docs/head.md's example does) would open the robot's bus a second
  time there. The channel is the child's stdin and stdout, one pickle each way per request
  (pickle frames delimit themselves); the child's own prints go to stderr.
- What crosses the boundary is plain data: the checked `Request` (a frozen dataclass of strings,
  numbers and flags) and the wav path in; out, `Aligned` (the kind, the phone `Segment`s, the wav
  to play, the worker's pid). The parameter set is loaded in the worker from the same request (the
  file or the shipped set the head loaded) and kept there; the parent plans with its own.
- Errors: an exception raised in the worker (the project's family, animatronic/errors.py, or an
  OSError) is pickled back and raised in the parent as the same type with the same message, so
  Head and serve report it exactly as when it ran in-process (anything else keeps the worker's
  traceback as its cause). One that does not pickle comes back as a RuntimeError naming it
  (serve's "internal error: ...").
- Ends: `close()` (Head.close, so every way the head ends: done, Ctrl-C, SIGTERM; a servo fault
  leaves the head open for reset, and the worker with it) kills the worker, mid-alignment or idle, and waits until it is gone; a play waiting for it raises "the
  head is closed" and its result is dropped. A request interrupted in the parent (Ctrl-C in the
  thread that waits) kills the worker too: the channel is mid-message, the next play starts a new
  one. The worker ignores SIGINT and SIGHUP (Ctrl-C and a closed terminal reach the whole process
  group: the parent alone decides, and closing the head ends the worker), ends when its stdin
  closes, and watches its parent: a parent killed outright (SIGKILL, a crash) leaves no worker
  aligning on (`alignworker._watch_parent`).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
from typing import TYPE_CHECKING

from animatronic.alignworker import Aligned
from animatronic.errors import AnimatronicError, ConfigError, TimingError

if TYPE_CHECKING:
    from animatronic.resolver import Request

#: The input kinds resolved in the worker: those animatronic.align reads (a recording with its
#: text; a word timing file, with or without its recording). Timing, FAP and trajectory files are
#: read in a few milliseconds and stay in the head's process.
WORKER_KINDS = ("audio", "words")
#: How much nicer than the head the worker runs (os.nice; Festival, which the Italian path starts,
#: inherits it). Measured on a loaded 2-core machine (benchmarks/bench_serve.py --align): against a
#: worker at the head's priority, English frames skipped alike, Italian fewer (12 against 35 over
#: two runs of three), while each alignment took about a third longer. The frame clock is the
#: head's invariant; an alignment is work done ahead, so it yields.
NICENESS = 10
#: How long `close` waits for a killed worker to be gone before SIGKILL (s).
KILL_WAIT_S = 2.0


class RemoteTraceback(Exception):
    """The worker's traceback, as the cause of an unexpected error it sent back."""

    def __str__(self) -> str:
        return "\n" + str(self.args[0])


# ---- in the head --------------------------------------------------------------------------
class Aligner:
    """The head's worker process, started by the first `resolve` and kept until `close`."""

    def __init__(self, niceness: int = NICENESS) -> None:
        self.niceness = niceness
        self._lock = threading.Lock()     # guards _proc and _closed (never held while waiting)
        self._busy = threading.Lock()     # one request on the channel at a time
        self._proc: subprocess.Popen | None = None
        self._closed = False

    def pids(self) -> list[int]:
        """The worker's process id (none before the first recording or after `close`)."""
        with self._lock:
            proc = self._proc
        return [proc.pid] if proc is not None and proc.poll() is None else []

    def resolve(self, request: "Request", audio_path: str) -> Aligned:
        """`resolver.resolve(request)` in the worker; raises what it raised there."""
        with self._busy:
            with self._lock:
                if self._closed:
                    raise ConfigError("the head is closed")
                if self._proc is None or self._proc.poll() is not None:
                    self._proc = self._start()
                proc = self._proc
            try:
                assert proc.stdin is not None and proc.stdout is not None
                pickle.dump((request, audio_path), proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
                proc.stdin.flush()
                status, value, remote = pickle.load(proc.stdout)
            except (OSError, EOFError, ValueError, pickle.UnpicklingError):
                self._drop(proc)
                if self._closed:
                    raise ConfigError("the head is closed") from None
                raise TimingError(f"{request.source}: the alignment process ended before it was "
                                  "aligned") from None
            except BaseException:
                self._drop(proc)             # interrupted mid-message: the channel is unusable
                raise
        if status == "ok":
            return value
        if not isinstance(value, (AnimatronicError, OSError)):
            value.__cause__ = RemoteTraceback(remote)
        raise value

    def _start(self) -> subprocess.Popen:
        # The same animatronic as the head's, wherever it was imported from (this file is
        # animatronic/head/aligner.py under that folder).
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            p for p in (root, os.environ.get("PYTHONPATH")) if p)}
        return subprocess.Popen(
            [sys.executable, "-m", "animatronic.alignworker", str(os.getpid()), str(self.niceness)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)

    def _drop(self, proc: subprocess.Popen) -> None:
        """The worker of a request that failed on the channel: ended, its pipes closed."""
        with self._lock:
            if self._proc is proc:
                self._proc = None
        _end(proc, pipes=True)

    def close(self) -> None:
        """Kill the worker (idle or aligning) and wait until it is gone. Idempotent."""
        with self._lock:
            self._closed = True
            proc, self._proc = self._proc, None
        if proc is None:
            return
        # The pipes are closed by whoever holds the channel: a `resolve` waiting on it reads
        # end-of-file once the worker is gone, and closes them (closed under it, the read fails
        # with whatever the buffer's state gives: ValueError, not a clean end-of-file).
        idle = self._busy.acquire(blocking=False)
        try:
            _end(proc, pipes=idle)
        finally:
            if idle:
                self._busy.release()


def _end(proc: subprocess.Popen, pipes: bool) -> None:
    """SIGTERM (the worker keeps its default action: it ends at once), then SIGKILL if it must;
    with `pipes`, its pipes closed."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(KILL_WAIT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    for pipe in (proc.stdin, proc.stdout) if pipes else ():
        try:
            if pipe is not None:
                pipe.close()
        except OSError:
            pass
