"""`say`'s shaping worker (shaping/worker.py): the motion it sends back is the one `shape` makes here,
exceptions come back as themselves, a dead worker is replaced by shaping here, and it never
outlives the command: closed, killed with it, or stopped by Ctrl-C, no process is left behind."""

from __future__ import annotations

import ctypes
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.paths import shipped
from animatronic.shaping import shape
from animatronic.shaping.worker import ShapingWorker
from animatronic.timings import read_timings
from animatronic.trajectory import Trajectory
from calib.robot import load_robot
from calib.transmission import Calibration

REPO = Path(__file__).resolve().parents[1]
PARAMS = load_default_params("it")
SEGMENTS = read_timings(str(REPO / "docs" / "papa.segs"))
PR_SET_CHILD_SUBREAPER = 36


@pytest.fixture
def utterance():
    robot = load_robot(shipped("robots", "maestro-head.yaml"), channels=PARAMS.channels)
    cal = Calibration(robot, channels=PARAMS.channels)
    return plan(SEGMENTS, PARAMS, rate=robot.rate_hz), SEGMENTS, PARAMS, robot, cal


def same_motion(a, b) -> None:
    assert np.array_equal(a.goals, b.goals) and np.array_equal(a.predicted, b.predicted)
    assert np.array_equal(a.planned, b.planned) and np.array_equal(a.times, b.times)
    assert a.warnings == b.warnings and a.servo_names == b.servo_names and a.shaped == b.shaped


def shaping_here_fails(monkeypatch) -> None:
    """From now on `shape` in this process raises: what a worker forked before returns is its own."""
    import animatronic.shaping.stage as stage

    def not_here(*args, **kwargs):
        raise RuntimeError("shaped in the command's process, not the worker's")
    monkeypatch.setattr(stage, "shape", not_here)


def test_the_worker_shapes_as_shape_does(utterance, monkeypatch):
    here, off_here = shape(*utterance), shape(*utterance, enabled=False)
    with ShapingWorker() as worker, ShapingWorker() as second:
        shaping_here_fails(monkeypatch)
        there = worker.shape(*utterance)
        off = second.shape(*utterance, enabled=False)
    same_motion(there, here)
    same_motion(off, off_here)


def test_an_error_in_the_worker_is_raised_here(utterance, monkeypatch):
    traj, segments, params, robot, cal = utterance
    broken = Trajectory(np.array([0.0, np.nan]), np.zeros((2, len(traj.channels))), traj.channels)
    with ShapingWorker() as worker:
        shaping_here_fails(monkeypatch)
        with pytest.raises(ValueError, match="trajectory times must be finite"):
            worker.shape(broken, segments, params, robot, cal)


def test_a_job_that_does_not_pickle_is_shaped_here(utterance):
    traj, segments, params, robot, cal = utterance

    class Phones(list):                 # a class local to the test: pickle cannot name it
        pass
    with ShapingWorker() as worker:
        same_motion(worker.shape(traj, Phones(segments), params, robot, cal), shape(*utterance))


def test_a_dead_worker_is_replaced_by_shaping_here(utterance):
    worker = ShapingWorker()
    worker._proc.kill()
    worker._proc.join(5)
    same_motion(worker.shape(*utterance), shape(*utterance))
    assert worker._proc is None                    # closed on the way


def test_closing_ends_the_worker_at_once():
    worker = ShapingWorker()
    proc = worker._proc
    started = time.monotonic()
    worker.close()
    assert not proc.is_alive() and time.monotonic() - started < 1.5
    worker.close()                                 # idempotent


def test_the_worker_runs_none_of_the_commands_signal_handlers():
    """With the CLI's handlers installed (SIGTERM raises in the command), a worker stopped at once,
    before or after it has its own, ends without a word; and one whose fork fails leaves shaping
    here, closed cleanly."""
    from animatronic import signals
    previous = signals.install()
    try:
        for delay in (0.0, 0.0, 0.002, 0.02, 0.2):
            worker = ShapingWorker()
            proc = worker._proc
            time.sleep(delay)
            started = time.monotonic()
            worker.close()
            assert proc.exitcode == -signal.SIGKILL or proc.exitcode == 0
            assert time.monotonic() - started < 1.5
    finally:
        signals.restore(previous)


def test_a_fork_that_fails_leaves_shaping_here(utterance, monkeypatch):
    def no_more_processes():
        raise OSError(11, "Resource temporarily unavailable")
    monkeypatch.setattr(os, "fork", no_more_processes)
    worker = ShapingWorker()
    assert worker._proc is None and worker._conn is None
    same_motion(worker.shape(*utterance), shape(*utterance))
    worker.close()


def orphans() -> set[int]:
    """Live processes reparented to this one (a subreaper) after their parent ended; the ones that
    ended too are reaped (they would stay zombies) and not counted."""
    mine = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/status") as f:
                    status = dict(line.split(":", 1) for line in f if ":" in line)
            except OSError:
                continue
            if int(status.get("PPid", "0").strip()) == os.getpid():
                mine.add(int(entry))
    return mine


def reap(pids: set[int]) -> set[int]:
    """Of `pids` (children of ours), the ones still running; the ended ones reaped."""
    running = set()
    for pid in pids:
        try:
            done, _ = os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            continue
        if done == 0:
            running.add(pid)
    return running


@pytest.fixture
def subreaper():
    """This process adopts the orphans of the commands it runs (Linux prctl), so that a worker
    left behind by `say` shows up as a child of ours."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
        pytest.skip("prctl(PR_SET_CHILD_SUBREAPER) refused")
    yield
    libc.prctl(PR_SET_CHILD_SUBREAPER, 0, 0, 0, 0)


@pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")
@pytest.mark.parametrize("how", ["done", "SIGINT", "SIGTERM"])
def test_say_leaves_no_worker_behind(subreaper, how):
    before = orphans()
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "say", "Ciao, come stai?", "--no-audio"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    if how != "done":
        time.sleep(0.3)                            # while the worker imports the solver
        # Ctrl-C reaches the whole process group; SIGTERM (kill, systemd) the command alone.
        if how == "SIGINT":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert "Traceback" not in err, err
    if how == "done":
        assert proc.returncode == 0, err
    else:
        assert proc.returncode in (0, 128 + getattr(signal, how)), err
    time.sleep(0.5)
    left = reap(orphans() - before - {proc.pid})
    for pid in left:                               # (ended, so that the next test starts clean)
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    assert not left, f"left behind: {left}"
