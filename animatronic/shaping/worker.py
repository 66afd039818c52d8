"""`ShapingWorker`: `shape()` in a process of its own, forked at the start of a one-shot command.

Importing the QP solver costs more than anything else before `say`'s first frame: OSQP imports
scipy.sparse, which clones numpy's namespace (numpy.testing, numpy.f2py and numpy.ma included), about
0.3-0.5 s of CPU that no thread can overlap with the rest (one interpreter lock). A process forked
before that work imports them on the other core while this one reads the robot, opens the bus and
waits for the speech; `shape` then sends it the plan and gets the motion back (pickled, a few ms).

The worker never touches the hardware and prints nothing (its output goes to /dev/null, so nothing
reading the command's output waits for it). It ignores SIGINT (a Ctrl-C reaches the whole process
group: the command stops the run and ends the worker), dies of SIGTERM and SIGHUP as a plain process
does (not the command's handlers, inherited through the fork: the stop signals stay blocked until
it has its own), and ends when the command closes its end of the pipe, kills it, or exits. If it is
gone, the fork fails, or the job or its answer cannot be pickled, `shape` runs here instead: the
same function either way.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    from animatronic.shaping.motion import ShapedMotion

#: How long `close` waits for the killed worker to end (s).
CLOSE_TIMEOUT_S = 2.0
#: Blocked across the fork (see `ShapingWorker`).
STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


class ShapingWorker:
    def __init__(self) -> None:
        self._conn: "Connection | None" = None
        self._proc: multiprocessing.Process | None = None
        child = None
        # The stop signals stay blocked from the fork until the worker has its own handlers (a
        # signal in between would run the command's, inherited: a traceback, or a worker that
        # goes on); one that arrives meanwhile is delivered to the command when they unblock.
        # The mask is read first, changing nothing: pthread_sigmask runs the handlers of pending
        # signals once it has set a mask, so a Ctrl-C already on its way would raise from the
        # blocking call itself, leaving the signals blocked with nothing to restore them.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, ())
        try:
            signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
            ctx = multiprocessing.get_context("fork")
            self._conn, child = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(child, self._conn, blocked), name="shaping", daemon=True)
            proc.start()
            self._proc = proc
        except (OSError, ValueError):       # no fork here, or no more processes: shape in-process
            self.close()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            if child is not None:
                child.close()

    def shape(self, *args: Any, **kwargs: Any) -> "ShapedMotion":
        """`animatronic.shaping.shape(*args, **kwargs)`, in the worker if it is there."""
        if self._conn is not None:
            try:
                self._conn.send((args, kwargs))
                ok, value = self._conn.recv()
            except Exception:                # noqa: BLE001 (the worker died, or the job or its
                self.close()                 # answer does not pickle: here, then)
            else:
                self.close()                 # one utterance per worker
                if ok:
                    return value
                raise value
        from animatronic.shaping import shape
        return shape(*args, **kwargs)

    def close(self) -> None:
        """End the worker (idempotent; at once: it holds nothing that needs cleaning up, and
        whatever it was doing is no longer wanted)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.kill()
            self._proc.join(CLOSE_TIMEOUT_S)
            self._proc = None

    def __enter__(self) -> "ShapingWorker":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _serve(conn: "Connection", commands_end: "Connection", mask: set) -> None:
    """The worker: import the solver, then shape one utterance and send back the motion (or the
    exception it raised, which the command raises as its own)."""
    commands_end.close()        # (a copy, through the fork: kept open, the pipe would never close)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)     # (blocked by the command for the fork)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    os.close(devnull)
    try:
        from animatronic.shaping import shape
        from animatronic.shaping.qp import preload
        preload()
        import calib.robot, calib.transmission  # noqa: F401,E401 (the job's robot and calibration unpickle at once)
        args, kwargs = conn.recv()
    except (EOFError, OSError, ImportError):   # closed before it was asked; or no solver: the
        return                                 # command shapes itself, and says why
    try:
        result = (True, shape(*args, **kwargs))
    except Exception as e:                     # noqa: BLE001 (re-raised by the command)
        result = (False, e)
    try:
        conn.send(result)
    except Exception:                          # noqa: BLE001 (an exception that does not pickle,
        pass                                   # or the command gone: it shapes itself, or needs none)
