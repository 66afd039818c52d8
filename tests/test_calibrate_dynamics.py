"""Step 3 of `animatronic calibrate`: servo dynamics measured from step responses (Dynamixel,
Feetech) or taken from the model / typed (hobby servos), and written into the robot file's
`dynamics:` block.

The measurement must recover the simulator's own physics (firmware_sim's per-model motor speed,
acceleration and deadband: firmware_sim/control_tables.py, firmware_sim/feetech/tables.py; which
the planner's datasheet tables in calib/models.py and animatronic/families/feetech.py do not share):
speed within 5 %, acceleration within 15 %, lag under 5 ms (the simulator has no response lag
beyond the wire), deadband within one unit (the horn may rest a fraction of a unit off its
reading, and a busy machine delays it)."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np
import pytest

from animatronic.calibrate.busio import open_robot_bus
from animatronic.calibrate.dynamics import DynamicsMeter, parse_assignments
from animatronic.calibrate.run import run_calibration
from animatronic.calibrate.stepfit import StepRecord, deadband_from_probes, fit_steps, trapezoid
from animatronic.calibrate.terminal import PlainScreen, ScriptedKeys
from animatronic.paths import shipped
from calib.robot import load_robot
from firmware_sim.control_tables import MODELS as DYNAMIXEL_SIM_MODELS
from firmware_sim.feetech.tables import MODELS as FEETECH_SIM_MODELS


def synthetic_step(start: float, goal: float, speed: float, accel: float, lag: float,
                   rng: np.random.Generator, period: float = 0.0015) -> StepRecord:
    times = np.cumsum(rng.uniform(0.5, 1.5, size=400) * period)
    d = goal - start
    exact = start + np.sign(d) * trapezoid(times - lag, abs(d), speed, accel)
    return StepRecord(start, goal, 0.0, times, np.rint(exact + rng.normal(0, 0.5, size=times.size)))


def test_trapezoid_profile_by_hand() -> None:
    # 1000 units at 5000 units/s, 50 000 units/s^2: 0.1 s to full speed (250 units), 500 units of
    # cruise (0.1 s), 0.1 s of braking: 0.3 s in all.
    t = np.array([-0.01, 0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4])
    assert trapezoid(t, 1000, 5000, 50_000).tolist() == pytest.approx([0, 0, 62.5, 250, 500, 750, 937.5, 1000, 1000])
    # 100 units never reach full speed: triangular, sqrt(100 / 50 000) = 44.7 ms each half
    assert trapezoid(np.array([np.sqrt(0.002), 1.0]), 100, 5000, 50_000).tolist() == pytest.approx([50, 100])


@pytest.mark.parametrize("speed,accel,lag", [(7031, 150_000, 0.0), (3000, 40_000, 0.015), (1208, 30_000, 0.008)])
def test_fit_recovers_speed_acceleration_and_lag_from_noisy_integer_samples(speed, accel, lag) -> None:
    rng = np.random.default_rng(7)
    steps = [synthetic_step(a, b, speed, accel, lag, rng) for a, b in
             ((2000, 2090), (2090, 2000), (2000, 2240), (2240, 2000), (2000, 2480), (2480, 2000))]
    fit = fit_steps(steps, guess_speed=speed * 0.7, guess_accel=accel * 0.5)
    assert fit.speed == pytest.approx(speed, rel=0.03)
    assert fit.accel == pytest.approx(accel, rel=0.08)
    assert fit.lag_s == pytest.approx(lag, abs=0.002)
    assert fit.rms < 1.0


def test_deadband_is_the_largest_change_that_did_not_move_it() -> None:
    assert deadband_from_probes([(1, True)]) == 0
    assert deadband_from_probes([(1, False), (2, True)]) == 1
    assert deadband_from_probes([(1, False), (2, False), (3, False), (4, True)]) == 3
    assert deadband_from_probes([(k, False) for k in range(1, 9)]) == 8


#: The simulator's own physics per family (firmware_sim's tables), by model name.
SIM_MODELS = {"dynamixel": DYNAMIXEL_SIM_MODELS, "feetech": FEETECH_SIM_MODELS}


def one_servo_robot(tmp_path: Path, kind: str, model: str, protocol: int | str, limits: tuple[int, int],
                    neutral: int) -> Path:
    p = tmp_path / "r.yaml"
    p.write_text(f"bus: {{kind: {kind}, baud: 1000000, protocol: {protocol}}}\nservos:\n  jaw:\n    id: 1\n"
                 f"    model: {model}\n    drive: {{JO: 1.0}}\n"
                 f"    calibration: [[0, {neutral}], [10, {limits[1] - 10}]]\n"
                 f"    limits: [{limits[0]}, {limits[1]}]\n    neutral: {neutral}\n")
    return p


@pytest.mark.parametrize("kind,model,protocol,limits,neutral", [
    ("dynamixel", "XL430-W250-T", 2, (1900, 2700), 2048),
    ("dynamixel", "XM430-W210-T", 2, (1500, 2600), 2048),
    ("dynamixel", "AX-12A", 1, (300, 700), 512),
    ("feetech", "STS3215", "sts", (1500, 2700), 2048),
    ("feetech", "SCS0009", "scs", (300, 700), 512),
])
def test_measurement_recovers_the_simulated_servos_physics(tmp_path: Path, kind, model, protocol, limits,
                                                           neutral) -> None:
    robot = load_robot(one_servo_robot(tmp_path, kind, model, protocol, limits, neutral))
    info = SIM_MODELS[kind][model]
    true_speed = info.no_load_rpm * info.ticks_per_rev / 60.0
    with open_robot_bus(robot) as bus:
        bus.set_torque([1], True)
        measured = DynamicsMeter(bus, robot, robot.servos["jaw"], PlainScreen(io.StringIO())).measure(limits)
        rows = bus.sim.trace_rows()
    d = measured.dynamics
    assert d.speed == pytest.approx(true_speed, rel=0.05), measured.fit
    assert d.accel == pytest.approx(info.max_accel_ticks_s2, rel=0.15), measured.fit
    assert 0.0 <= d.lag_s < 0.005 and abs(d.deadband - info.deadband) <= 1
    # It measures the servo, not the table it would otherwise plan with.
    table = robot.servos["jaw"].dynamics
    assert abs(table.speed - d.speed) / d.speed > 0.1 or abs(table.accel - d.accel) / d.accel > 0.2
    goals = [int(v) for _, s, c, v in rows if s == 1 and c == "goal"]
    assert goals and min(goals) >= limits[0] and max(goals) <= limits[1]     # never outside the limits


STS3215 = FEETECH_SIM_MODELS["STS3215"]


@pytest.mark.parametrize("robot_file, speed, deadband", [
    ("dynamixel-head.yaml", 7031, 1),
    ("feetech-head.yaml", STS3215.no_load_rpm * 4096 / 60, STS3215.deadband),
])
def test_measured_dynamics_are_written_into_the_robot_file(tmp_path: Path, robot_file, speed, deadband) -> None:
    path = tmp_path / "head.yaml"
    shutil.copy(shipped("robots", robot_file), path)
    robot = load_robot(path)
    with open_robot_bus(robot) as bus:
        out = io.StringIO()
        script = ["k", "enter", *["up"] * 5, "8", "d", "enter", "enter"]
        outcome = run_calibration(path, bus, ["jaw"], ScriptedKeys(script, out), PlainScreen(out))
    assert outcome.results and outcome.results[0].measured is not None, out.getvalue()
    text = path.read_text()
    block = text.split("  jaw:")[1].split("  upper_lip:")[0]
    assert "    dynamics:\n      speed: " in block and "      lag_s: " in block and "      deadband: " in block
    jaw = load_robot(path).servos["jaw"]
    assert jaw.dynamics.speed == pytest.approx(speed, rel=0.05) and abs(jaw.dynamics.deadband - deadband) <= 1
    assert load_robot(path).servos["upper_lip"].dynamics == robot.servos["upper_lip"].dynamics


def hobby_session(tmp_path: Path, dynamics_keys: list[str]) -> tuple[Path, str]:
    path = tmp_path / "m.yaml"
    shutil.copy(shipped("robots", "maestro-head.yaml"), path)
    robot = load_robot(path)
    with open_robot_bus(robot) as bus:
        out = io.StringIO()
        script = ["k", "enter", *["up"] * 5, "9", "d", *dynamics_keys]
        run_calibration(path, bus, ["jaw"], ScriptedKeys(script, out), PlainScreen(out))
    return path, out.getvalue()


def test_a_hobby_servo_keeps_its_models_values_on_enter(tmp_path: Path) -> None:
    path, log = hobby_session(tmp_path, ["enter"])
    assert "dynamics (the hobby datasheet values): speed 18889 quarter-µs/s" in log   # 0.85 x 2000 µs per 0.36 s, x4
    assert "dynamics" not in path.read_text().split("  jaw:")[1].split("  upper_lip:")[0]
    jaw = load_robot(path).servos["jaw"]
    assert jaw.dynamics == jaw.spec.dynamics


def test_a_hobby_servo_takes_typed_values(tmp_path: Path) -> None:
    path, log = hobby_session(tmp_path, ["speed=-3", "speed=15000", "lag_s=0.02", "enter"])
    assert "refused: 'speed=-3': speed must be > 0" in log
    jaw = load_robot(path).servos["jaw"]
    assert (jaw.dynamics.speed, jaw.dynamics.lag_s) == (15000, 0.02)
    assert (jaw.dynamics.accel, jaw.dynamics.deadband) == (jaw.spec.dynamics.accel, jaw.spec.dynamics.deadband)


def test_typed_values_are_checked() -> None:
    assert parse_assignments("speed=1500 lag_s=0.02", "µs") == ({"speed": 1500.0, "lag_s": 0.02}, None)
    assert parse_assignments("speed=1500,deadband=0", "µs") == ({"speed": 1500.0, "deadband": 0.0}, None)
    for bad, why in (("lag=0.1", "key one of speed, accel, lag_s, deadband"), ("speed=fast", "not a number"),
                     ("lag_s=2", "at most 0.5"), ("accel=nan", "accel must be > 0")):
        values, problem = parse_assignments(bad, "µs")
        assert values == {} and problem is not None and why in problem, (bad, problem)


def test_cli_over_a_pipe_measures_saves_and_plots_the_step_responses(tmp_path: Path) -> None:
    import subprocess
    import sys
    path = tmp_path / "head.yaml"
    shutil.copy(shipped("robots", "dynamixel-head.yaml"), path)
    png = tmp_path / "jaw.png"
    keys = "k\n\n++ ++ ++ ++ ++\n8\nd\n\n\n"       # keep limits, rest, an opening, done, measure, save
    proc = subprocess.run([sys.executable, "-m", "animatronic", "calibrate", "--robot", str(path), "--port", "sim",
                           "--servo", "jaw", "--plot", str(png)], input=keys, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "dynamics (measured): speed " in proc.stdout and f"plot: {png}" in proc.stdout
    assert load_robot(path).servos["jaw"].dynamics.speed == pytest.approx(7031, rel=0.05)
    # Two panels side by side (the curve, the step responses): wider than tall.
    import matplotlib.image as mpimg
    height, width = mpimg.imread(png).shape[:2]
    assert width > 1.8 * height


def test_a_typed_deadband_wider_than_the_limits_is_refused_at_the_prompt(tmp_path: Path) -> None:
    """The robot file refuses a deadband of the limits' span or more; accepted at the prompt, it
    made the save fail with an error at the very end and the servo's whole calibration was lost."""
    path, log = hobby_session(tmp_path, ["deadband=100000", "deadband=30", "enter"])
    assert "refused: 'deadband=100000': deadband must be >= 0 and below the limits' span (2000)" in log, log
    jaw = load_robot(path).servos["jaw"]
    assert jaw.dynamics.deadband == 30 and jaw.limits == (5800, 7800)
