"""The head's alignment worker: recordings and word timing files resolved in a child process.

Why a process, not a thread: aligning a recording holds the GIL for long stretches (pocketsphinx's
`process_raw` does not release it: 0.4-0.7 s at a time on a 20 s recording; the Italian path's
numpy/scipy and DTW steps hold it in shorter runs). In the head's own process that starved the
streaming thread, which must send a frame every 1/rate s: an utterance speaking while a queued
recording was aligned skipped most of its frames (docs/performance.md). In a child process the
alignment shares the cores, never the interpreter, so the streaming thread keeps its clock.

Design (docs/head.md):
- One persistent worker (`ProcessPoolExecutor(max_workers=1)`), started by the first recording and
  reused, so Python's imports (numpy, scipy, pocketsphinx, dtw) are paid once per head, not per
  play. One worker, because alignments are CPU-bound and the machine's other core belongs to the
  streaming thread and the engine; two plays arriving together are aligned one after the other.
  It runs at a lower priority (`NICENESS`): on a loaded machine the streaming thread wins the core.
- The 'spawn' start method: a fresh interpreter. Forking a process that runs threads (the head's
  two, serve's event loop) copies locks some other thread held at that instant, and the child may
  hang on them. (A script that opens a Head must therefore keep its top level under
  `if __name__ == "__main__":`, as any program whose library uses spawn must: `Head.open` refuses
  to run while a spawned child re-imports it.)
- What crosses the boundary is plain data: the checked `Request` (a frozen dataclass of strings,
  numbers and flags) and the folder's wav path in; out, `Aligned` (the kind, the phone `Segment`s,
  the wav to play, the worker's pid). The parameter set is loaded in the worker from the same
  request (the file or the shipped set the head loaded) and kept there; the parent attaches its own.
- Errors: an exception raised in the worker (the project's family, animatronic/errors.py, or an
  OSError) is pickled back and raised in the parent as the same type with the same message, so
  Head and serve report it exactly as when it ran in-process. One that does not pickle comes back
  as a RuntimeError naming it (serve's "internal error: ...").
- Ends: `close()` (Head.close, so every way the head ends: done, fault, Ctrl-C, SIGTERM) kills the
  worker, mid-alignment or idle; a play waiting for it raises "the head is closed" and its result is
  dropped. The worker ignores SIGINT and SIGHUP (Ctrl-C and a closed terminal reach the whole
  process group: the parent alone decides, and closing the head ends the worker) and watches its
  parent: a parent killed outright (SIGKILL, a crash) leaves no worker behind (`_watch_parent`).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import pickle
import signal
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import TYPE_CHECKING

from animatronic.errors import ConfigError, TimingError

if TYPE_CHECKING:
    from animatronic.engine.params import ParamSet
    from animatronic.resolver import Request
    from animatronic.segments import Segment

#: The input kinds resolved in the worker: those animatronic.align reads (a recording with its
#: text; a word timing file, with or without its recording). Timing, FAP and trajectory files are
#: read in a few milliseconds and stay in the head's process.
WORKER_KINDS = ("audio", "words")
#: How often the worker looks whether its parent is still there (s).
PARENT_POLL_S = 0.25
#: How much nicer than the head the worker runs (os.nice): on a busy machine the core goes to the
#: streaming thread first; the alignment is work ahead of time and may take a little longer.
NICENESS = 10
#: How long `close` waits for a killed worker to be gone before SIGKILL (s).
KILL_WAIT_S = 2.0


@dataclass(frozen=True)
class Aligned:
    """What the worker sends back: plain data (every field pickles)."""

    kind: str
    source: str
    title: str
    segments: "list[Segment]"
    audio: str | None
    pid: int                  # the process that aligned it


# ---- in the worker ------------------------------------------------------------------------
def _init_worker(parent: int, niceness: int) -> None:
    """The worker's start: the stop signals left to the parent, its parent watched, a lower
    priority than the head's. (Its imports are the first alignment's: the worker starts with it.)"""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    if niceness:
        os.nice(niceness)
    threading.Thread(target=_watch_parent, args=(parent,), name="watch-parent", daemon=True).start()


def _watch_parent(parent: int) -> None:
    """End this process when its parent is gone (then getppid() names another process): an
    alignment must not go on, holding a core, for a head that no longer exists. (Not
    PR_SET_PDEATHSIG: it fires when the parent's *thread* that started the worker ends.)"""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


_params: dict[tuple, "ParamSet"] = {}


def _resolve(request: "Request", audio_path: str) -> Aligned:
    """Resolve `request` here (in the worker): the parameter set loaded once per file/language."""
    from animatronic.resolver import load_params, resolve
    try:
        key = (request.params, request.lang, request.model)
        if key not in _params:
            _params[key] = load_params(request)
        got = resolve(request, params=_params[key], note=lambda line: None, audio_path=audio_path)
        return Aligned(got.kind, got.source, got.title, list(got.segments), got.audio, os.getpid())
    except BaseException as e:  # noqa: BLE001 - sent back to the parent, which raises it
        raise _portable(e) from None


def _portable(error: BaseException) -> BaseException:
    """`error` if it survives pickling as the same type and message, else a RuntimeError naming it."""
    try:
        back = pickle.loads(pickle.dumps(error))
        if type(back) is type(error) and str(back) == str(error):
            return error
    except Exception:  # noqa: BLE001 - whatever pickling raises, the fallback below
        pass
    return RuntimeError(f"{type(error).__name__}: {error}")


# ---- in the head --------------------------------------------------------------------------
class Aligner:
    """The head's worker process, started by the first `resolve` and kept until `close`."""

    def __init__(self, niceness: int = NICENESS) -> None:
        self.niceness = niceness
        self._lock = threading.Lock()
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None
        self._closed = False

    @property
    def running(self) -> bool:
        return self._pool is not None

    def pids(self) -> list[int]:
        """The worker's process id (none before the first recording or after `close`)."""
        with self._lock:
            return [p.pid for p in self._processes(self._pool) if p.pid is not None]

    def resolve(self, request: "Request", audio_path: str) -> Aligned:
        """`resolver.resolve(request)` in the worker; raises what it raised there."""
        with self._lock:
            if self._closed:
                raise ConfigError("the head is closed")
            if self._pool is None:
                # 'spawn': never fork a threaded process (see the module docstring).
                self._pool = concurrent.futures.ProcessPoolExecutor(
                    max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                    initializer=_init_worker, initargs=(os.getpid(), self.niceness))
            pool = self._pool
            future = pool.submit(_resolve, request, audio_path)
        try:
            return future.result()
        except (BrokenProcessPool, concurrent.futures.CancelledError):
            with self._lock:
                if self._pool is pool:
                    self._pool = None        # a worker that died: the next recording starts one
                closed = self._closed
            if closed:
                raise ConfigError("the head is closed") from None
            raise TimingError(f"{request.source}: the alignment process ended before it was "
                              "aligned") from None

    def close(self) -> None:
        """Kill the worker (idle or aligning) and wait until it is gone. Idempotent."""
        with self._lock:
            self._closed = True
            pool, self._pool = self._pool, None
        if pool is None:
            return
        processes = self._processes(pool)
        for process in processes:
            process.terminate()          # SIGTERM: the worker keeps its default action, it ends
        pool.shutdown(wait=True, cancel_futures=True)   # a waiting `resolve` gets BrokenProcessPool
        for process in processes:
            process.join(KILL_WAIT_S)
            if process.is_alive():
                process.kill()
                process.join(KILL_WAIT_S)

    @staticmethod
    def _processes(pool: concurrent.futures.ProcessPoolExecutor | None) -> list:
        # The executor exposes no list of its workers before Python 3.14 (terminate_workers):
        # `_processes` is where every version since 3.2 keeps them.
        if pool is None:
            return []
        return list((getattr(pool, "_processes", None) or {}).values())


def spawned_child_importing() -> bool:
    """Whether this process is a multiprocessing child still importing its parent's main module
    (a script's top level, re-run by 'spawn' when it is not under `if __name__ == "__main__":`)."""
    return bool(getattr(multiprocessing.current_process(), "_inheriting", False))
