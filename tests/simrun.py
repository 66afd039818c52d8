"""Running a command on `--port sim` from a test, on a machine other work may load; streaming a
shipped head on the simulator in-process."""

from __future__ import annotations

import csv
import subprocess
import sys
import threading

import numpy as np

from animatronic.engine.params import load_default_params
from animatronic.errors import FaultError
from animatronic.paths import shipped
from animatronic.simbus import open_robot_bus
from animatronic.stream.session import RobotSession, unshaped
from animatronic.trajectory import Trajectory
from calib.robot import load_robot
from calib.transmission import Calibration

#: What a simulator starved of CPU says when it missed a reply (a bus fault, exit 1).
STARVED = ("no reply", "stopped answering")


def cli_on_sim(*args: str, attempts: int = 3, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """`python -m animatronic ARGS`, run again (up to `attempts` times) when it ended with a bus
    fault from the simulator missing a reply: such a run says nothing about what the test checks."""
    for _ in range(attempts):
        proc = subprocess.run([sys.executable, "-m", "animatronic", *args], capture_output=True,
                              text=True, timeout=timeout)
        if not (proc.returncode == 1 and any(s in proc.stderr for s in STARVED)):
            break
    return proc


def stream_head_on_sim(robot_file: str, tmp_path, faults: str | None = None, *, seconds: float = 1.2,
                       log=lambda s: None, sim_start: int | None = None,
                       no_thread_outlives: bool = False):
    """Stream `seconds` of jaw (JO) and lip (LW) motion to a shipped robot file's head on port
    "sim" with `faults`, every servo starting at `sim_start` (None: its neutral). Returns
    (session, robot, cal, trace rows (t, servo, command, value), the FaultError or None). With
    `no_thread_outlives`, asserts that the session left no thread of its own running."""
    params = load_default_params("it")
    robot = load_robot(shipped("robots", robot_file), channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    t = np.arange(0, seconds, 1 / robot.rate_hz)
    values = np.zeros((len(t), len(params.channels)))
    values[:, params.channels.index("JO")] = 6 * (1 - np.cos(2 * np.pi * 3 * t))
    values[:, params.channels.index("LW")] = -3 * np.sin(2 * np.pi * 2 * t)
    trace = tmp_path / "trace.csv"
    before = {th for th in threading.enumerate() if th.is_alive()}
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", trace_path=str(trace),
                           sim_faults=faults, log=log,
                           sim_start=None if sim_start is None else {i: sim_start for i in cal.ids})
    error = None
    try:
        with session:
            session.stream(unshaped(Trajectory(t, values, params.channels), cal, robot), status=False)
    except FaultError as e:
        error = e
    if no_thread_outlives:
        assert {th for th in threading.enumerate() if th.is_alive()} <= before, "a thread outlived the session"
    with open(trace, newline="") as f:
        rows = [(float(a), int(b), c, float(d)) for a, b, c, d in list(csv.reader(f))[1:]]
    return session, robot, cal, rows, error
