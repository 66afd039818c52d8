"""The head's alignment worker, the child side: `python -m animatronic.alignworker PARENT NICENESS`.

Started by `animatronic.head.aligner.Aligner` (see there: why a process of its own, what crosses
the boundary, how it ends), never by hand. It reads a (Request, wav path) pickle on stdin, resolves
it (`resolver.resolve`: the alignment) and writes the reply pickle on stdout, until stdin closes.
A module outside `animatronic.head` so that the worker imports the resolver and the aligner only,
not the head's drivers and streaming loop (~0.3 s of its first play).
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from animatronic.engine.params import ParamSet
    from animatronic.resolver import Request
    from animatronic.segments import Segment

#: How often the worker looks whether its parent is still there (s).
PARENT_POLL_S = 0.25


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
def serve_requests(parent: int, niceness: int) -> None:
    """The worker's loop: a (Request, wav path) pickle in on
    stdin, ("ok", Aligned, None) or ("error", exception, traceback text) out on stdout."""
    requests = sys.stdin.buffer
    replies = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())   # a library's print cannot corrupt a reply
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    if niceness:
        os.nice(niceness)
    threading.Thread(target=_watch_parent, args=(parent,), name="watch-parent", daemon=True).start()
    while True:
        try:
            request, audio_path = pickle.load(requests)
        except EOFError:
            return                       # the head closed the channel (or is gone)
        try:
            reply = ("ok", _resolve(request, audio_path), None)
        except BaseException as e:  # noqa: BLE001 - sent back to the parent, which raises it
            reply = ("error", _portable(e), traceback.format_exc())
        pickle.dump(reply, replies, protocol=pickle.HIGHEST_PROTOCOL)
        replies.flush()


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
    key = (request.params, request.lang, request.model)
    if key not in _params:
        _params[key] = load_params(request)
    got = resolve(request, params=_params[key], note=lambda line: None, audio_path=audio_path)
    return Aligned(got.kind, got.source, got.title, list(got.segments), got.audio, os.getpid())


def _portable(error: BaseException) -> BaseException:
    """`error` if it survives pickling as the same type and message, else a RuntimeError naming it."""
    try:
        back = pickle.loads(pickle.dumps(error))
        if type(back) is type(error) and str(back) == str(error):
            return error
    except Exception:  # noqa: BLE001 - whatever pickling raises, the fallback below
        pass
    return RuntimeError(f"{type(error).__name__}: {error}")


if __name__ == "__main__":
    # Run from the module imported by its name: what it pickles is then
    # animatronic.alignworker.Aligned, which the head can load, not __main__.Aligned.
    from animatronic.alignworker import serve_requests as serve
    serve(int(sys.argv[1]), int(sys.argv[2]))
