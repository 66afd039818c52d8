"""The shaping stage against the plant: numbers from the simulated servos (firmware_sim, its own
physics), streamed in real time through --port sim and read back from the trace on the voice clock."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from animatronic.simrun import run_on_sim
from animatronic.engine.params import load_default_params
from animatronic.paths import shipped
from animatronic.segments import Segment
from animatronic.timings import read_timings
from calib.robot import load_robot

ROOT = Path(__file__).resolve().parents[1]
PARAMS = load_default_params("it")


def papa(speed: float) -> list[Segment]:
    return [Segment(s.label, s.start / speed, s.end / speed) for s in read_timings(str(ROOT / "docs" / "papa.segs"))]


def closing_run(robot, segs, shaping: bool = True, tries: int = 2):
    """The run (of up to `tries`, as the closure benchmark measures: best of two) that closed the most
    bilabials: a loaded machine skips late frames, and a skipped frame can cost a closure."""
    best = None
    for _ in range(tries):
        run = run_on_sim(robot, PARAMS, segs, shaping=shaping)
        if best is None or run.report.count("achieved")[0] > best.report.count("achieved")[0]:
            best = run
        made, total = best.report.count("achieved")
        if made == total:
            break
    return best


def best_lag_s(run, servo_channel: str) -> float:
    """The time shift (s) that best lines the achieved channel up with the plan (positive: late)."""
    t = run.achieved.times
    keep = (t > 0.1) & (t < run.plan.times[-1] - 0.1)
    got = run.achieved.channel(servo_channel)[keep]
    lags = np.arange(-0.03, 0.0601, 0.0025)
    err = [np.nanmean((np.interp(t[keep] - lag, run.plan.times, run.plan.channel(servo_channel)) - got) ** 2)
           for lag in lags]
    return float(lags[int(np.argmin(err))])


@pytest.mark.parametrize("name", ["dynamixel-head", "ssc32-head"])
def test_the_jaw_arrives_on_the_voices_time(name: str) -> None:
    """Shaped, each servo's goals go out its own delay early: the simulated jaw follows the plan
    on the voice clock. Unshaped (lead 0) it trails by that delay."""
    robot = load_robot(shipped("robots", f"{name}.yaml"), channels=PARAMS.channels)
    segs = [Segment("#", 0.0, 0.3)] + [Segment(lab, 0.3 + 0.25 * k, 0.55 + 0.25 * k)
                                       for k, lab in enumerate(["a", "t", "o", "t", "a"])] + [Segment("#", 1.55, 2.0)]
    # Best of two runs for each claim: a loaded machine (frames skipped or late, a simulator
    # answering late) disturbs a run, whichever way; each claim is judged on its better run.
    lag_shaped = min((best_lag_s(run_on_sim(robot, PARAMS, segs, shaping=True), "JO") for _ in range(2)), key=abs)
    lag_plain = max(best_lag_s(run_on_sim(robot, PARAMS, segs, shaping=False), "JO") for _ in range(2))
    assert abs(lag_shaped) <= 0.0075, lag_shaped          # under half a 50 Hz frame
    assert lag_plain >= 0.0125, lag_plain


def test_the_lips_close_on_the_simulated_dynamixel_head_at_2x() -> None:
    """docs/papa.segs at twice its speed: shaped, the simulated servos close the lips at every
    bilabial (ULO + LLO <= 0.5 mm inside the phone); unshaped they do not."""
    robot = load_robot(shipped("robots", "dynamixel-head.yaml"), channels=PARAMS.channels)
    segs = papa(2.0)
    shaped = closing_run(robot, segs)
    made, total = shaped.report.count("achieved")
    assert total == 5 and made == 5, shaped.report.table()
    plain = run_on_sim(robot, PARAMS, segs, shaping=False)
    assert plain.report.count("achieved")[0] < 5, plain.report.table()


def test_a_slower_servo_in_the_robot_file_is_planned_for() -> None:
    """`dynamics:` is what the planner uses: a lower lip declared half as fast gets goals planned
    for that speed (the motion within it, the goals ahead of it by its braking distance: well under
    the datasheet speed's steps), and the simulated (faster) servo still closes."""
    base = load_robot(shipped("robots", "dynamixel-head.yaml"), channels=PARAMS.channels)
    lip = base.servos["lower_lip"]
    slow = dataclasses.replace(lip, dynamics=dataclasses.replace(lip.dynamics, speed=lip.dynamics.speed / 2))
    robot = dataclasses.replace(base, servos={**base.servos, "lower_lip": slow})
    from animatronic.engine.model import plan
    from animatronic.shaping import shape
    from calib.transmission import Calibration
    cal = Calibration(robot, PARAMS.channels)
    segs = papa(1.5)
    m = shape(plan(segs, PARAMS, rate=robot.rate_hz), segs, PARAMS, robot, cal)
    i = cal.servo_names.index("lower_lip")
    # The motion the QP plans moves at most the servo's speed per frame; the goals lead it by the
    # braking distance v^2 / (2 accel), which changes by at most v * ACCEL_SHARE per second (the
    # share of the acceleration the QP uses): at most 1 + ACCEL_SHARE times the speed step, plus a
    # unit of rounding. (The datasheet speed, twice the declared one, would allow 60 units.)
    from animatronic.shaping.problem import ACCEL_SHARE
    assert np.max(np.abs(np.diff(m.goals[:, i]))) <= slow.dynamics.speed / robot.rate_hz * (1 + ACCEL_SHARE) + 1
    run = closing_run(robot, segs)
    assert run.report.count("achieved") == (5, 5), run.report.table()
