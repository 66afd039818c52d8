"""One utterance through the simulated servo bus, measured: the harness of the closure tests and of
`benchmarks/bench_closure.py`.

    run = run_on_sim(robot, params, segments, shaping=True)
    run.report.count("achieved")        # (bilabials the servos closed, bilabials)

Plans the segments, shapes the plan (`--shaping on|off`), streams it in real time through
`--port sim` (the same session, driver and simulator code as `say`; no audio, same clock), and
reads back what the simulated servos did from the simulator's trace (`animatronic.shaping.achieved`).
It sits beside the commands (not in a stage) because it starts the simulator.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from animatronic.engine.params import ParamSet
from animatronic.segments import Segment
from animatronic.shaping import ShapedMotion, shape
from animatronic.shaping.achieved import (ClosureReport, TraceRow, achieved_motion, closure_report,
                                          planned_mm, rms_mm)
from animatronic.trajectory import Trajectory
from calib.robot import Robot
from calib.transmission import Calibration

#: The closure benchmark's Italian paragraph, dense in /p b m/ (29 bilabials in Festival's Italian timing).
ITALIAN_TEXT = ("Mamma mia, il babbo porta pane e burro. Bevo una bibita fresca prima di partire. "
                "Mi piace molto il pomodoro maturo. Ho comprato un ombrello blu per Paola.")
#: An English text for the same targets, as dense in /p b m/ (Festival's English timing).
ENGLISH_TEXT = ("Bob may bring the map to the pub. My mum bought plums, pears and apples by the "
                "pound. A bumpy bus ride made Pam humble, but maybe the problem passed.")
TEXTS = {"it": ITALIAN_TEXT, "en": ENGLISH_TEXT}


@dataclass(frozen=True)
class SimRun:
    segments: Sequence[Segment]
    plan: Trajectory                 # the engine's plan, mm
    motion: ShapedMotion             # what was streamed (goals, prediction)
    predicted: Trajectory            # the shaper's predicted motion, mm
    achieved: Trajectory             # the simulated servos' present positions, mm, voice clock
    rows: list[TraceRow]
    report: ClosureReport
    tracking_rmse_mm: float          # achieved vs the calibrated plan, over the utterance
    fidelity_rmse_mm: float          # predicted vs achieved, over the utterance
    shape_s: float                   # wall time of the shaping stage (s)
    late: int = 0                    # frames sent late / skipped by the stream (a loaded machine)
    skipped: int = 0

    @property
    def on_time(self) -> bool:
        """Every frame went out on its deadline: the run measured the motion, not the machine."""
        return self.late == 0 and self.skipped == 0

    @property
    def duration_s(self) -> float:
        return float(self.plan.times[-1] - self.plan.times[0])


def run_on_sim(robot: Robot, params: ParamSet, segments: Sequence[Segment], *, shaping: bool = True,
               log: Callable[[str], object] = lambda _: None) -> SimRun:
    """Plan, shape (or not), stream through the simulator, measure. Takes the utterance's length."""
    from animatronic.simbus import open_robot_bus
    from animatronic.engine.model import plan as make_plan
    from animatronic.stream.session import RobotSession

    robot = dataclasses.replace(robot, bus=dataclasses.replace(robot.bus, port="sim"))
    cal = Calibration(robot, channels=params.channels)
    plan = make_plan(list(segments), params, rate=robot.rate_hz)
    started = time.perf_counter()
    motion = shape(plan, segments, params, robot, cal, enabled=shaping)
    shape_s = time.perf_counter() - started
    with RobotSession(robot, cal, opener=open_robot_bus, port="sim", log=log) as session:
        sim = session.sim
        result = session.stream(motion, audio=False, status=False)
    rows = sim.trace_rows()
    achieved = achieved_motion(rows, cal)
    predicted = motion.predicted_mm()
    start, end = float(plan.times[0]), float(plan.times[-1])
    inside = (achieved.times >= start) & (achieved.times <= end)
    on_plan = planned_mm(plan, cal, achieved.times[inside])
    tracking = rms_mm(on_plan, achieved, cal)
    fidelity = rms_mm(predicted, achieved, cal, start, end)
    report = closure_report(segments, params, plan=plan, predicted=predicted, achieved=achieved)
    return SimRun(segments=segments, plan=plan, predicted=predicted, achieved=achieved, rows=rows,
                  report=report, tracking_rmse_mm=tracking, fidelity_rmse_mm=fidelity, shape_s=shape_s,
                  motion=motion, late=result.stats.late, skipped=result.stats.skipped)


def best_delay_fidelity(run: SimRun, robot: Robot, max_s: float = 0.02,
                        step_s: float = 0.0025, window_s: float = 2.0) -> tuple[float, float]:
    """(predicted vs achieved, mm RMS; the median delay, s) with the achieved motion shifted, in
    each `window_s` stretch, by the delay (within +/- `max_s`, in steps of `step_s`) that fits the
    prediction best: what the model gets right apart from a delay it cannot know. A PCA9685 takes
    a frame's pulses at the start of its next PWM period, whose phase against the frames no one
    knows and which drifts during a run (at 50 Hz its period is 122 x 4096 / 25 MHz = 19.988 ms
    against the frames' 20: 0.6 ms a second), so the delay is fitted per stretch, not once."""
    cal = Calibration(robot, channels=run.plan.channels)
    start, end = float(run.plan.times[0]) + max_s, float(run.plan.times[-1]) - max_s
    a = run.achieved
    n = int(round(max_s / step_s))
    edges = np.linspace(start, end, max(1, int(round((end - start) / window_s))) + 1)
    squares, delays = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        rms, delay = min((rms_mm(run.predicted, Trajectory(a.times - k * step_s, a.values, a.channels),
                                 cal, lo, hi), k * step_s) for k in range(-n, n + 1))
        squares.append(rms ** 2 * (hi - lo))
        delays.append(delay)
    return float(np.sqrt(sum(squares) / (end - start))), float(np.median(delays))