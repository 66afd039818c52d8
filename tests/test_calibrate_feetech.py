"""`animatronic calibrate` on Feetech servos: step 3 measures each servo's speed, acceleration, lag
and deadband from step responses, as on Dynamixel, and recovers the simulated servo's own physics
(firmware_sim/feetech/tables.py: motor speed, inertia-limited acceleration, deadband), which the
planner's datasheet table (animatronic/families/feetech.py) does not share."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest

from animatronic.calibrate.busio import open_robot_bus
from animatronic.calibrate.dynamics import DynamicsMeter
from animatronic.calibrate.run import run_calibration
from animatronic.calibrate.terminal import PlainScreen, ScriptedKeys
from animatronic.paths import shipped
from calib.robot import load_robot
from firmware_sim.feetech.tables import MODELS as SIM_MODELS


def one_servo_robot(tmp_path: Path, model: str, protocol: str, limits: tuple[int, int], neutral: int) -> Path:
    p = tmp_path / "r.yaml"
    p.write_text(f"bus: {{kind: feetech, baud: 1000000, protocol: {protocol}}}\nservos:\n  jaw:\n    id: 1\n"
                 f"    model: {model}\n    drive: {{JO: 1.0}}\n"
                 f"    calibration: [[0, {neutral}], [10, {limits[1] - 10}]]\n"
                 f"    limits: [{limits[0]}, {limits[1]}]\n    neutral: {neutral}\n")
    return p


@pytest.mark.parametrize("model,protocol,limits,neutral", [
    ("STS3215", "sts", (1500, 2700), 2048),
    ("SCS0009", "scs", (300, 700), 512),
])
def test_measurement_recovers_the_simulated_servos_physics(tmp_path: Path, model, protocol, limits, neutral) -> None:
    robot = load_robot(one_servo_robot(tmp_path, model, protocol, limits, neutral))
    info = SIM_MODELS[model]
    true_speed = info.no_load_rpm * info.ticks_per_rev / 60.0
    with open_robot_bus(robot) as bus:
        bus.set_torque([1], True)
        measured = DynamicsMeter(bus, robot, robot.servos["jaw"], PlainScreen(io.StringIO())).measure(limits)
        rows = bus.sim.trace_rows()
    d = measured.dynamics
    assert d.speed == pytest.approx(true_speed, rel=0.05), measured.fit
    assert d.accel == pytest.approx(info.max_accel_ticks_s2, rel=0.15), measured.fit
    assert 0.0 <= d.lag_s < 0.005 and abs(d.deadband - info.deadband) <= 1
    table = robot.servos["jaw"].dynamics
    assert abs(table.speed - d.speed) / d.speed > 0.1 or abs(table.accel - d.accel) / d.accel > 0.2
    goals = [int(v) for _, s, c, v in rows if s == 1 and c == "goal"]
    assert goals and min(goals) >= limits[0] and max(goals) <= limits[1]     # never outside the limits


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
