"""The trace marks the voice (docs/cli.md, Trace CSV): one row `time_s,0,voice_start,0` at the audio's first
sample, in the simulator's trace (`--port sim` and a separate `animatronic sim` process) and in the
driver's own trace on real hardware (here: a driver talking to a simulator through its pty path)."""

from __future__ import annotations

import select
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from animatronic.tracefile import TraceRow, read_trace_csv
from firmware_sim.trace import first_stream_frame, with_voice_mark

ROOT = Path(__file__).resolve().parents[1]
SEGS = ROOT / "docs" / "papa.segs"
HEADS = ("dynamixel", "maestro", "ssc32")


def robot_file(kind: str) -> str:
    return str(ROOT / "config" / "robots" / f"{kind}-head.yaml")


def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "animatronic", *args], capture_output=True, text=True,
                          timeout=timeout)


def voice_time(rows: list[TraceRow]) -> float:
    marks = [(t, s, v) for t, s, c, v in rows if c == "voice_start"]
    assert len(marks) == 1, marks
    t, servo, value = marks[0]
    assert (servo, value) == (0, 0)
    return t


def goal_times_after(rows: list[TraceRow], t: float, servo: int) -> np.ndarray:
    return np.array([r[0] for r in rows if r[2] == "goal" and r[1] == servo and r[0] >= t])


def first_servo(kind: str) -> int:
    from calib.robot import load_robot
    return min(s.id for s in load_robot(robot_file(kind)).servos.values())


@pytest.mark.parametrize("kind", HEADS)
def test_port_sim_trace_marks_the_voice_at_frame_zero(tmp_path, kind):
    # The simulator records a goal when it reads it: a simulator thread starved of CPU reads the
    # frames late (seen once in CI: every frame 1-5 ms late). A wrong mark puts every run off the
    # grid; a starved run is measured again once.
    for attempt in range(2):
        residual = streamed_off_grid(tmp_path / f"trace{attempt}.csv", kind)
        if np.median(residual) < 0.1:
            return
    assert np.median(residual) < 0.1, residual


def streamed_off_grid(trace, kind: str) -> np.ndarray:
    """Stream on --port sim; each goal of the first 2 s: how far (in frames) off the frame grid
    on the voice clock the simulator received it."""
    from simrun import cli_on_sim
    done = cli_on_sim("stream", str(SEGS), "--robot", robot_file(kind), "--port", "sim", "--no-audio",
                      "--trace", str(trace))
    assert done.returncode == 0, done.stderr
    rows = read_trace_csv(trace)
    voice = voice_time(rows)
    times = [r[0] for r in rows]
    assert times == sorted(times)                        # the mark sits in time order
    goals = goal_times_after(rows, voice, first_servo(kind))
    # Frame 0 goes out at the voice's first sample, frame k one period per frame later: on the
    # voice clock the goals fall on the frame grid (frames a loaded machine skips drop out).
    from calib.robot import load_robot
    rate = float(load_robot(robot_file(kind)).rate_hz)
    first = (goals[: int(2.0 * rate)] - voice) * rate
    assert first[0] < 0.5, f"first streamed goal {first[0] / rate * 1000:.1f} ms after the voice mark"
    return np.abs(first - np.round(first))


def test_driver_trace_on_hardware_marks_the_voice(tmp_path):
    """A real port (not "sim"): the driver writes the trace, and marks the voice itself."""
    from animatronic.bus import open_bus
    from animatronic.engine.model import plan
    from animatronic.engine.params import load_default_params
    from animatronic.stream.session import RobotSession, unshaped
    from animatronic.timings import read_timings
    from calib.robot import load_robot
    from calib.transmission import Calibration
    from firmware_sim import SimServoSpec, start_sim

    params = load_default_params("it")
    robot = load_robot(robot_file("dynamixel"), channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    traj = plan(read_timings(str(SEGS), "auto"), params, rate=robot.rate_hz)
    specs = [SimServoSpec(id=s.id, model=s.model, position=s.neutral) for s in robot.servos.values()]
    trace = tmp_path / "driver.csv"
    with start_sim("dynamixel", specs, baud=robot.bus.baud) as sim:
        with RobotSession(robot, cal, port=sim.port, trace_path=str(trace), opener=open_bus,
                          log=lambda _: None) as session:
            session.stream(unshaped(traj, cal, robot), audio=False, status=False)
        assert not [r for r in sim.trace_rows() if r[2] == "voice_start"]   # nobody told it
    rows = read_trace_csv(trace)
    voice = voice_time(rows)
    goals = goal_times_after(rows, voice, first_servo("dynamixel"))
    assert 0 <= goals[0] - voice < 0.5 / robot.rate_hz


@pytest.mark.parametrize("kind", HEADS)
def test_separate_sim_process_marks_the_voice_where_the_client_does(tmp_path, kind):
    """`animatronic sim` cannot hear the voice: it marks the stream's first frame. The client's own
    driver trace (exact) and the simulator's (inferred) must put every streamed goal at the same
    voice-clock time."""
    sim_trace, client_trace = tmp_path / "sim.csv", tmp_path / "client.csv"
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", "--robot", robot_file(kind),
                             "--trace", str(sim_trace)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 30)
        assert ready, "no port line"
        port = proc.stdout.readline().split("port: ", 1)[1].strip()
        done = cli("stream", str(SEGS), "--robot", robot_file(kind), "--port", port, "--no-audio",
                   "--trace", str(client_trace))
        assert done.returncode == 0, done.stderr
    finally:
        proc.terminate()
        proc.communicate(timeout=30)
    assert proc.returncode == 0
    servo = first_servo(kind)
    on_clock = []
    for path in (sim_trace, client_trace):
        rows = read_trace_csv(path)
        voice = voice_time(rows)
        on_clock.append(goal_times_after(rows, voice, servo) - voice)
    n = min(len(on_clock[0]), len(on_clock[1]))
    assert n > 50
    gap_ms = np.abs(on_clock[0][:n] - on_clock[1][:n]) * 1000
    assert np.median(gap_ms) < 3.0 and gap_ms[0] < 5.0, gap_ms[:10]


def test_first_stream_frame_follows_the_session_pattern():
    approach = [(0.0, 1, "velocity", 26), (0.01, 1, "goal", 2000), (0.02, 1, "goal", 2048)]
    lifted = [(0.5, 1, "velocity", 0), (0.5, 1, "bus_watchdog", 5)]
    frames = [(0.8, 1, "goal", 2050), (0.81, 1, "goal", 2060)]
    assert first_stream_frame(approach + lifted + frames) == 0.8
    assert first_stream_frame(approach) is None
    ssc32 = [(0.1, 0, "velocity", 500), (0.1, 0, "goal", 1500), (0.7, 0, "goal", 1510), (0.7, 0, "time_ms", 20)]
    assert first_stream_frame(ssc32) == 0.7
    marked = with_voice_mark(approach + lifted + frames)
    assert marked[len(approach) + len(lifted)] == (0.8, 0, "voice_start", 0)
    told = [(0.79, 0, "voice_start", 0)] + frames
    assert with_voice_mark(told) == told                 # a mark the client gave is kept as it is
