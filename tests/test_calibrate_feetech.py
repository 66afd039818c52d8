"""`animatronic calibrate` on Feetech servos: step 3 measures each servo's speed, acceleration, lag
and deadband from step responses, as on Dynamixel, and writes them into the robot file. That the
measurement recovers the simulated servo's own physics (firmware_sim/feetech/tables.py), which the
planner's datasheet table (animatronic/families/feetech.py) does not share, is checked for both
families by tests/test_calibrate_dynamics.py."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest

from animatronic.calibrate.busio import open_robot_bus
from animatronic.calibrate.run import run_calibration
from animatronic.calibrate.terminal import PlainScreen, ScriptedKeys
from animatronic.paths import shipped
from calib.robot import load_robot
from firmware_sim.feetech.tables import MODELS as SIM_MODELS


def test_calibrating_the_feetech_head_writes_the_measured_dynamics(tmp_path: Path) -> None:
    path = tmp_path / "head.yaml"
    shutil.copy(shipped("robots", "feetech-head.yaml"), path)
    robot = load_robot(path)
    with open_robot_bus(robot) as bus:
        out = io.StringIO()
        script = ["k", "enter", *["up"] * 5, "8", "d", "enter", "enter"]
        outcome = run_calibration(path, bus, ["jaw"], ScriptedKeys(script, out), PlainScreen(out))
    assert outcome.results and outcome.results[0].measured is not None, out.getvalue()
    block = path.read_text().split("  jaw:")[1].split("  upper_lip:")[0]
    assert "    dynamics:\n      speed: " in block and "      lag_s: " in block
    info = SIM_MODELS["STS3215"]
    jaw = load_robot(path).servos["jaw"]
    assert jaw.dynamics.speed == pytest.approx(info.no_load_rpm * 4096 / 60, rel=0.05)
