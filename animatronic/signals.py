"""Stop signals: SIGINT (Ctrl-C), SIGTERM (`kill`, `timeout`, systemd, Docker) and SIGHUP (the
terminal closed) all mean "stop safely now".

`install()` (called once by the CLI) makes all three raise `errors.Stopped`, a KeyboardInterrupt
subclass, so that every Ctrl-C path (neutral pose, torque as configured, trace written) runs for
SIGTERM and SIGHUP too. Ctrl-C raises it as well, not Python's plain KeyboardInterrupt: CPython
(3.8 and later) notes a plain KeyboardInterrupt leaving any code run from a string (`exec`/`eval`:
dataclasses and namedtuple build their methods so, at import) as "unhandled", even when the command
catches it further up, and at exit then kills itself with SIGINT instead of returning the command's
status; it checks the exact type, so a subclass is never noted. `deferred()` holds all three
while a shutdown or a bus transaction must not be cut short, and raises the first one afterwards.
`exit_status` is 128 + signal.

A handler that raises runs wherever the main thread is, and two places lose what it raised: a
weakref callback or `__del__` (Python prints "Exception ignored" and goes on, as if the signal
never came: `install` delivers it again, see `_redeliver`), and C code that replaces the pending
exception with its own (numpy's `PyCapsule_Import` reports an ImportError: see `interrupt_behind`).
"""

from __future__ import annotations

import _thread
import signal
import sys
import threading
from types import FrameType, TracebackType
from typing import Any

from animatronic.errors import Stopped

#: Every signal that means "stop safely now".
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: How long after a stop signal was lost in a callback it is sent again (s).
REDELIVER_S = 0.01
#: `install`'s key, in what it returns, for the `sys.unraisablehook` it replaced.
_HOOK = -1
#: The stop signal the installed handlers last raised for (None since `install`).
_raised: int | None = None


def _raise_stopped(signum: int, frame: FrameType | None) -> None:
    global _raised
    _raised = signum
    raise Stopped(signum)


def _redeliver(unraisable: Any) -> None:
    """`sys.unraisablehook`: a stop signal raised inside a weakref callback or `__del__` cannot
    leave it; rather than printed and forgotten (the command went on to the end, exit 0, after a
    Ctrl-C), it is sent again, and the handler raises it where the main thread is next."""
    error = unraisable.exc_value
    if isinstance(error, Stopped):
        # Sent from another thread a moment later: sent from here (raise_signal, interrupt_main),
        # the handler would run at this hook's next instruction, inside it, and be lost again.
        # By then the main thread is out of the callback; one that lands in another comes back.
        timer = threading.Timer(REDELIVER_S, _thread.interrupt_main, (error.signum,))
        timer.daemon = True
        try:
            timer.start()
            return
        except RuntimeError:             # no new threads at interpreter shutdown: printed, then
            pass
    _previous_hook(unraisable)


_previous_hook = sys.unraisablehook


def install() -> dict[int, object]:
    """Every stop signal raises `Stopped` in the main thread. A signal the parent set to be ignored
    (`nohup`; SIGINT for a job started with `&`) stays ignored. Returns the handlers replaced, for
    `restore`."""
    global _raised, _previous_hook
    previous: dict[int, object] = {}
    if threading.current_thread() is threading.main_thread():
        _raised = None
        for sig in STOP_SIGNALS:
            handler = signal.getsignal(sig)
            if handler is not signal.SIG_IGN and handler is not None:   # None: set outside Python
                previous[sig] = signal.signal(sig, _raise_stopped)
        if sys.unraisablehook is not _redeliver:
            previous[_HOOK] = _previous_hook = sys.unraisablehook
            sys.unraisablehook = _redeliver
    return previous


def restore(previous: dict[int, object]) -> None:
    for sig, handler in previous.items():
        if sig == _HOOK:
            sys.unraisablehook = handler  # type: ignore[assignment]
        else:
            signal.signal(sig, handler)  # type: ignore[arg-type]


def interrupt_for(signum: int) -> KeyboardInterrupt:
    """The exception a stop signal raises: `Stopped`, as the handlers `install` sets do."""
    return Stopped(signum)


def interrupt_behind(error: BaseException) -> KeyboardInterrupt | None:
    """The stop signal that caused `error`, if one did: one arriving while a class body is built
    comes out as a RuntimeError caused by the interrupt (dataclasses' `__set_name__`). One
    arriving while a C extension imports can come out as an ImportError with no trace of it:
    numpy's `PyCapsule_Import` clears it and raises its own ("could not import module
    datetime"); an ImportError after an installed handler raised is that interrupt."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    if isinstance(error, ImportError) and _raised is not None:
        return interrupt_for(_raised)
    return None


def exit_status(interrupt: KeyboardInterrupt) -> int:
    """130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP."""
    return getattr(interrupt, "exit_code", 128 + signal.SIGINT)


def describe(interrupt: KeyboardInterrupt) -> str:
    """The `error:` line's text: "interrupted" (Ctrl-C), "interrupted by SIGTERM"..."""
    signum = getattr(interrupt, "signum", signal.SIGINT)
    return "interrupted" if signum == signal.SIGINT else f"interrupted by {signal.Signals(signum).name}"


class deferred:
    """Hold every stop signal inside the block; on leaving it, raise the first that came.

    For what must not be cut short: bringing the servos to neutral, closing the port (which writes
    the trace), one bus transaction. When an exception already leaves the block, that one goes on
    (it is the reason we are stopping). Only the main thread receives signals: elsewhere a no-op.
    """

    def __enter__(self) -> "deferred":
        self.pending: int | None = None
        self.previous: dict[int, object] = {}
        if threading.current_thread() is threading.main_thread():
            for sig in STOP_SIGNALS:
                handler = signal.getsignal(sig)
                if handler is not signal.SIG_IGN and handler is not None:   # None: set outside Python
                    self.previous[sig] = signal.signal(sig, self._note)
        return self

    def _note(self, signum: int, frame: FrameType | None) -> None:
        if self.pending is None:
            self.pending = signum

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        restore(self.previous)
        if self.pending is not None and exc_type is None:
            raise interrupt_for(self.pending)
