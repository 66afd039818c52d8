"""The PCA9685 head streamed through `--port sim` (the register-level board in-process, the same
driver as on /dev/i2c-N): within limits and back at neutral; homing from a board that powered up
with its outputs off; and the faults, which end in the safe pose: the board vanishing
mid-utterance (nothing can be driven any more: the run ends naming the bus, the servos limp,
nothing left running) and a brown-out (the board set up again, every servo brought to neutral)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from animatronic.bus.base import BusFault
from animatronic.engine.params import load_default_params
from animatronic.paths import shipped
from animatronic.stream.session import RobotSession, unshaped
from animatronic.trajectory import Trajectory
from calib.robot import load_robot
from calib.transmission import Calibration
from simrun import stream_head_on_sim


def pca_run(tmp_path, faults: str | None = None, start: int | None = None, seconds: float = 1.2):
    notes: list[str] = []
    session, robot, cal, rows, error = stream_head_on_sim(
        "pca9685-head.yaml", tmp_path, faults, seconds=seconds, log=notes.append, sim_start=start,
        no_thread_outlives=True)
    assert session.bus is None
    return session, robot, cal, rows, error, "".join(notes)


def test_the_head_streams_within_limits_and_ends_at_neutral(tmp_path):
    session, robot, cal, rows, error, _ = pca_run(tmp_path)
    assert error is None
    for j, i in enumerate(cal.ids):
        goals = [v for _, s, c, v in rows if s == i and c == "goal"]
        assert len(goals) > 50
        # The trace's goals are the pulses the board generates: whole counts of 4.88 µs.
        assert all(cal.lo[j] - 5 <= g <= cal.hi[j] + 5 for g in goals)
        assert abs(goals[-1] - cal.neutral[j]) <= 3
        assert abs(session.sim.servo(i).present_position - cal.neutral[j]) <= 25
        assert session.sim.servo(i).torque_enabled           # on_exit: hold


def test_a_board_powered_up_with_outputs_off_says_so_and_each_servo_goes_at_its_own_speed(tmp_path):
    session, robot, cal, rows, error, notes = pca_run(tmp_path, start=1800, seconds=0.2)
    assert error is None
    assert "does not know where the servos are" in notes
    voice = next(t for t, _, c, _ in rows if c == "voice_start")
    for j, i in enumerate(cal.ids):
        present = [(t, v) for t, s, c, v in rows if s == i and c == "present" and t <= voice]
        first_goal, pulse = next((t, v) for t, s, c, v in rows if s == i and c == "goal")
        # Limp where it was until the first pulse (neutral: nothing else is sent while the board
        # does not know where the servo is), then at neutral before the voice starts.
        assert abs(pulse - cal.neutral[j]) <= 3
        assert all(abs(v - 1800) <= 1 for t, v in present if t < first_goal)
        assert abs(present[-1][1] - cal.neutral[j]) <= robot.servos[cal.servo_names[j]].dynamics.deadband + 5


def test_the_board_vanishing_mid_utterance_ends_the_run_naming_the_bus_and_the_servos_go_limp(tmp_path):
    session, robot, cal, rows, error, notes = pca_run(tmp_path, faults="unplug=64@0.8")
    assert isinstance(error, BusFault)
    assert str(error).startswith("bus sim (PCA9685 at 0x40): input/output failed: Remote I/O error")
    assert error.servo_id is None and not error.answering
    assert any(c == "unplug" and s == -1 for _, s, c, _ in rows)
    assert "does not answer: left where it is" in notes
    assert not any(session.sim.servo(i).torque_enabled for i in cal.ids)


def test_a_brownout_mid_utterance_ends_the_run_with_every_servo_brought_to_neutral(tmp_path):
    session, robot, cal, rows, error, notes = pca_run(tmp_path, faults="brownout=0.8")
    assert isinstance(error, BusFault) and error.kind == "reset"
    assert "the board restarted (MODE1 0x11: asleep" in str(error)
    reset = next(t for t, _, c, _ in rows if c == "brownout")
    for j, i in enumerate(cal.ids):
        # Set up again after the reset: pulses again, and the last of them neutral.
        goals = [v for t, s, c, v in rows if s == i and c == "goal" and t > reset]
        assert goals and abs(goals[-1] - cal.neutral[j]) <= 3
        assert abs(session.sim.servo(i).present_position - cal.neutral[j]) <= 25
        assert session.sim.servo(i).torque_enabled


def test_a_noisy_bus_is_ridden_out(tmp_path):
    session, robot, cal, rows, error, _ = pca_run(tmp_path, faults="seed=3,drop=0.05")
    assert error is None and session.sim.failed_transfers > 0
    for j, i in enumerate(cal.ids):
        assert abs(session.sim.servo(i).present_position - cal.neutral[j]) <= 25


@pytest.mark.parametrize("spec, words", [("overload=0@1", "report no hardware errors"),
                                         ("corrupt=0.1", "no replies to corrupt or delay"),
                                         ("unplug=5@1", "no servo 5 on the bus, nor the board's address 64")])
def test_faults_a_pca9685_cannot_have_are_refused(tmp_path, spec, words):
    from animatronic.errors import ConfigError
    with pytest.raises(ConfigError, match=words) as err:
        pca_run(tmp_path, faults=spec)
    assert str(err.value).startswith("--sim-faults: ")


def test_a_board_left_holding_a_pose_is_read_back_and_the_servos_go_to_neutral_gently(tmp_path):
    """A second run on a board the first left holding (`on_exit: hold`) does not set it up again
    (its pulses keep coming) and starts from the pulses it reads back: no jump, the approach to
    neutral at the neutral speed."""
    import animatronic.families as families
    from animatronic.bus.pca9685 import Pca9685Bus
    from firmware_sim import SimServoSpec
    from firmware_sim.pca9685_bus import start_pca9685_sim

    params = load_default_params("it")
    robot = load_robot(shipped("robots", "pca9685-head.yaml"), channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    with start_pca9685_sim([SimServoSpec(id=i, model=robot.servos[n].model, position=1500)
                            for n, i in zip(cal.servo_names, cal.ids)], stream_rate_hz=robot.rate_hz) as sim:
        held = Pca9685Bus.on_transport(sim.transport, robot.bus, {}, "sim")
        pose = {i: (1800 if n == "jaw" else 1600) for n, i in zip(cal.servo_names, cal.ids)}
        held.write_goals(pose)                       # what an earlier run left the head holding
        time.sleep(0.3)
        awake_since = sim.chip.awake_at

        def opener(bus_config, servos, *args, **kwargs):
            bus = families.get("pca9685").driver_class().on_transport(sim.transport, bus_config, {}, "sim")
            bus.add_voice_listener(sim.mark_voice_start)
            return bus

        notes: list[str] = []
        t = np.arange(0, 0.1, 1 / robot.rate_hz)
        with RobotSession(robot, cal, opener=opener, port="sim", log=notes.append) as session:
            session.stream(unshaped(Trajectory(t, np.zeros((len(t), len(params.channels))), params.channels), cal, robot),
                           status=False)
        rows = sim.trace_rows()
        assert sim.chip.awake_at == awake_since      # its oscillator was never stopped
    assert "does not know where the servos are" not in "".join(notes)
    voice = next(t for t, _, c, _ in rows if c == "voice_start")
    start = min(t for t, _, c, _ in rows if c == "goal" and t > 0.3)
    jaw = cal.ids[cal.servo_names.index("jaw")]
    present = [(t, v) for t, s, c, v in rows if s == jaw and c == "present" and start <= t <= voice]
    p = np.array([v for _, v in present])
    ts = np.array([t for t, _ in present])
    # Where it was held (give or take one sample period at the neutral speed), then neutral.
    assert abs(p[0] - 1800) <= 5 + robot.neutral_speed / robot.rate_hz and abs(p[-1] - 1500) <= 10
    # The speed over windows of 0.2 s: a frame's step reaches the pin at the next PWM period, and
    # with frames and periods both about 20 ms two steps now and then land in one period.
    k = max(1, round(0.2 * robot.rate_hz))
    assert (np.abs(p[k:] - p[:-k]) / (ts[k:] - ts[:-k])).max() <= 1.15 * robot.neutral_speed
