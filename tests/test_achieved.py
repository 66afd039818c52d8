"""The measurement harness (animatronic.shaping.achieved, commands.simrun): trace -> achieved mm on
the voice clock -> closure verdicts. Checked on rows made by hand and on the simulator itself."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from animatronic.engine.params import load_default_params
from animatronic.errors import ConfigError
from animatronic.segments import Segment
from animatronic.shaping.achieved import (CLOSED_MM, achieved_units, closure_report, planned_mm, rms_mm,
                                          units_to_mm, voice_start)
from animatronic.trajectory import Trajectory
from calib.robot import load_robot
from calib.transmission import Calibration

ROOT = Path(__file__).resolve().parents[1]
PARAMS = load_default_params("it")


def head(kind: str = "dynamixel"):
    robot = load_robot(ROOT / "config" / "robots" / f"{kind}-head.yaml", channels=PARAMS.channels)
    return robot, Calibration(robot, channels=PARAMS.channels)


def test_present_rows_go_on_the_voice_clock_on_the_first_servos_time_base():
    _, cal = head()
    a, b = cal.ids[0], cal.ids[1]
    rows = [(0.50, 0, "voice_start", 0)]
    for k in range(5):
        rows.append((0.40 + 0.1 * k, a, "present", 2000 + 10 * k))
        rows.append((0.42 + 0.1 * k, b, "present", 3000 + 10 * k))   # read 20 ms later
        rows.append((0.41 + 0.1 * k, a, "goal", 9))                  # not a position
    for i in cal.ids[2:]:
        rows += [(0.0, i, "present", 2048), (1.0, i, "present", 2048)]
    times, units = achieved_units(rows, cal)
    assert np.allclose(times, [-0.1, 0.0, 0.1, 0.2, 0.3])
    assert np.allclose(units[:, 0], [2000, 2010, 2020, 2030, 2040])
    # servo b at 0.40 s is before its first reading: unknown, not invented; then interpolated
    assert np.isnan(units[0, 1]) and np.allclose(units[1:, 1], [3008, 3018, 3028, 3038])


def test_a_trace_without_its_voice_mark_is_refused():
    with pytest.raises(ConfigError, match="voice_start"):
        voice_start([(0.0, 1, "present", 2048)])
    with pytest.raises(ConfigError, match="2 voice_start"):
        voice_start([(0.0, 0, "voice_start", 0), (1.0, 0, "voice_start", 0)])


def test_servo_units_map_back_to_the_channels_the_robot_moves():
    robot, cal = head()
    t = np.linspace(0, 1, 11)
    values = np.zeros((len(t), len(cal.channels)))
    ch = {c: j for j, c in enumerate(cal.channels)}
    values[:, ch["JO"]] = 8 * t
    values[:, ch["ULO"]] = 2 * t
    values[:, ch["LLO"]] = -1 + 5 * t
    values[:, ch["ULP"]] = values[:, ch["LLP"]] = 3 * t
    plan = Trajectory(t, values, cal.channels)
    back = planned_mm(plan, cal, t)
    # JO, ULO, LLO (through the jaw-riding lower-lip servo) and the protrusion come back to within
    # the rounding of one device unit (< 0.05 mm on these curves).
    for name in ("JO", "ULO", "LLO", "ULP", "LLP"):
        assert np.max(np.abs(back.channel(name) - plan.channel(name))) < 0.05, name
    assert rms_mm(plan, back, cal) < 0.05


def test_closure_verdicts_inside_the_acoustic_segment_only():
    t = np.arange(0, 1.0001, 0.01)
    values = np.zeros((len(t), len(PARAMS.channels)))
    ulo, llo = PARAMS.channels.index("ULO"), PARAMS.channels.index("LLO")
    values[:, ulo] = 5.0
    values[:, llo] = 5.0
    dip = lambda centre, depth: -(10.0 - depth) * np.maximum(0, 1 - np.abs(t - centre) / 0.05)  # noqa: E731
    values[:, llo] += dip(0.2, 0.3) + dip(0.5, 0.7) + dip(0.85, 0.0)
    traj = Trajectory(t, values, PARAMS.channels)
    segments = [Segment("p", 0.18, 0.22), Segment("m", 0.48, 0.52), Segment("b", 0.60, 0.70),
                Segment("a", 0.84, 0.86), Segment("f", 0.9, 1.0)]
    report = closure_report(segments, PARAMS, achieved=traj)
    assert [c.label for c in report.of("bilabial")] == ["p", "m", "b"]       # /a/ is no closure
    assert [c.made("achieved") for c in report.of("bilabial")] == [True, False, False]
    assert report.of("bilabial")[0].measure["achieved"] == pytest.approx(0.3, abs=1e-9)
    assert report.count("achieved") == (1, 3) and report.count("plan") == (0, 3)
    assert [c.label for c in report.missed("achieved")] == ["m", "b"]
    assert report.of("labiodental")[0].label == "f"
    assert "achieved 1/3" in report.summary() and "MISS" in report.table()
    assert CLOSED_MM == 0.5


def test_simulated_servos_hold_the_plan_in_mm_on_the_voice_clock():
    """A held jaw step on the simulator: the achieved JO settles where the plan holds it and starts
    moving where the stream's lead says, on the voice clock."""
    from animatronic.simrun import run_on_sim
    robot, cal = head()
    segments = [Segment("#", 0.0, 0.6), Segment("a", 0.6, 2.6), Segment("#", 2.6, 3.2)]
    run = run_on_sim(robot, PARAMS, segments, shaping=False)
    jo = run.achieved.channel("JO")
    planned = run.plan.sample(run.achieved.times)[:, PARAMS.channels.index("JO")]
    settled = (run.achieved.times > 1.4) & (run.achieved.times < 1.8)
    assert np.ptp(planned[settled]) < 0.05 and planned[settled][0] > 10
    assert np.max(np.abs(jo[settled] - planned[settled])) < 0.1
    # The jaw opens (0.5 mm) where the plan does, less the lead, plus the servo's lag (10-26 ms on
    # the simulator), within a sample: the voice clock lines up. Frames a loaded machine sent late
    # delay the servo by as much.
    t_plan = run.achieved.times[np.argmax(planned > 0.5)]
    t_moved = run.achieved.times[np.argmax(jo > 0.5)]
    slack = 0.04 + (0.0 if run.on_time else 0.05)
    assert -robot.lead_s - 0.02 < t_moved - t_plan < -robot.lead_s + slack, (t_moved, t_plan, run.late)
    assert units_to_mm(cal, np.zeros(1), cal.neutral[np.newaxis, :].astype(float)).values == pytest.approx(0)
