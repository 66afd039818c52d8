"""`animatronic calibrate` on the PCA9685 head, as on the other hobby boards: the servo reports
nothing, so its range is found by jogging it gently to each end; the simulated board generates
each jogged pulse (in whole counts of 4.88 µs) and the robot file is written back."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

from animatronic.calibrate.busio import open_robot_bus
from animatronic.calibrate.run import run_calibration
from animatronic.calibrate.terminal import PlainScreen, ScriptedKeys
from animatronic.paths import shipped
from calib.robot import load_robot


def test_pca9685_hobby_servo_jogged_to_its_ends_on_the_simulator(tmp_path: Path) -> None:
    path = tmp_path / "pca9685-head.yaml"
    shutil.copy(shipped("robots", "pca9685-head.yaml"), path)
    robot = load_robot(path)
    with open_robot_bus(robot) as bus:
        sim = bus.sim
        script = [*["down"] * 4, "enter",             # 1500 - 4 * 50 = 1300
                  *["up"] * 12, "enter",              # 1300 + 600 = 1900
                  "enter",                            # limits a margin inside
                  *["down"] * 7, "enter",             # rest: 1900 clamped to the limit, minus 350
                  *["up"] * 5, "9", "d", "enter"]     # 9 mm 250 µs on; dynamics: the model's values
        out = io.StringIO()
        outcome = run_calibration(path, bus, ["jaw"], ScriptedKeys(script, out), PlainScreen(out))
        rows = sim.trace_rows()
    r = outcome.results[0]
    assert r.recorded == (1300, 1900), out.getvalue()
    lo, hi = r.limits
    assert 1300 < lo < 1330 and 1870 < hi < 1900 and lo - 1300 == 1900 - hi
    assert r.points == [(0.0, hi - 350), (9.0, hi - 100)]
    # What the board generated: whole counts of 4.88 µs, never outside the jogged range.
    goals = [v for _, s, c, v in rows if s == 0 and c == "goal"]
    assert goals and all(1300 - 5 <= g <= 1900 + 5 for g in goals)
    assert min(goals) < 1305 and max(goals) > 1895
    assert load_robot(path).servos["jaw"].limits == (lo, hi)
