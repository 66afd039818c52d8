"""Stop signals: SIGINT (Ctrl-C), SIGTERM (`kill`, `timeout`, systemd, Docker) and SIGHUP (the
terminal closed) all mean "stop safely now".

`install()` (called once by the CLI) makes all three raise `errors.Stopped`, a KeyboardInterrupt
subclass, so that every Ctrl-C path (neutral pose, torque as configured, trace written) runs for
SIGTERM and SIGHUP too. Ctrl-C raises it as well, not Python's plain KeyboardInterrupt: CPython
(3.8 and later) notes a plain KeyboardInterrupt leaving any code run from a string (`exec`/`eval`:
dataclasses and namedtuple build their methods so, at import) as "unhandled", even when the command
catches it further up, and at exit then kills itself with SIGINT instead of returning the command's
status; it checks the exact type, so a subclass is never noted. `deferred()` holds all three while a shutdown or a bus transaction
must not be cut short, and raises the first one afterwards. `exit_status` is 128 + signal.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType

from animatronic.errors import Stopped

#: Every signal that means "stop safely now".
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _raise_stopped(signum: int, frame: FrameType | None) -> None:
    raise Stopped(signum)


def install() -> dict[int, object]:
    """Every stop signal raises `Stopped` in the main thread. A signal the parent set to be ignored
    (`nohup`; SIGINT for a job started with `&`) stays ignored. Returns the handlers replaced, for
    `restore`."""
    previous: dict[int, object] = {}
    if threading.current_thread() is threading.main_thread():
        for sig in STOP_SIGNALS:
            handler = signal.getsignal(sig)
            if handler is not signal.SIG_IGN and handler is not None:   # None: set outside Python
                previous[sig] = signal.signal(sig, _raise_stopped)
    return previous


def restore(previous: dict[int, object]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)  # type: ignore[arg-type]


def interrupt_for(signum: int) -> KeyboardInterrupt:
    """The exception a stop signal raises: `Stopped`, as the handlers `install` sets do."""
    return Stopped(signum)


def interrupt_behind(error: BaseException) -> KeyboardInterrupt | None:
    """The stop signal that caused `error`, if one did: a signal arriving while a C extension
    imports (numpy's `PyCapsule_Import`) comes out as an ImportError caused by the interrupt."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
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
