"""`animatronic calibrate` end to end against the simulator: the real drivers (dynamixel-sdk for
Dynamixel) talking to firmware_sim on a pty, a scripted hand moving the limp servo, scripted keys;
then the CLI itself over a pipe and over a real terminal (arrow keys as escape sequences)."""

from __future__ import annotations

import io
import os
import pty
import re
import select
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from animatronic.paths import shipped
from animatronic.calibrate.busio import open_robot_bus
from animatronic.calibrate.terminal import PlainScreen, ScriptedKeys
from animatronic.calibrate.run import run_calibration
from calib.robot import load_robot


def copy_robot(tmp_path: Path, name: str) -> Path:
    p = tmp_path / f"{name}.yaml"
    shutil.copy(shipped("robots", f"{name}.yaml"), p)
    return p


def hand(sim, sid: int, target: int, speed: float = 4000.0):
    """A hand pushing the limp horn to `target` (or until a hard stop holds it)."""
    def move() -> None:
        s = sim.servo(sid)
        s.push_by_hand(target, speed)
        deadline = time.monotonic() + 5.0
        last = None
        while time.monotonic() < deadline:
            p = s.physical_position
            if abs(p - target) < 0.5 or (last is not None and abs(p - last) < 0.01):
                return
            last = p
            time.sleep(0.02)
    return move


def goals_while_torque_on(rows, sid: int) -> list[int]:
    """Goal values the simulator received for `sid` while its torque was on, in order."""
    on, out = False, []
    for _, servo, command, value in rows:
        if servo != sid:
            continue
        if command == "torque":
            on = bool(value)
        elif command == "goal" and on:
            out.append(int(value))
    return out


def settle(sim, sid: int, goal: int, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while abs(sim.servo(sid).present_position - goal) > 2 and time.monotonic() < deadline:
        time.sleep(0.02)


def test_dynamixel_jaw_by_hand_on_the_simulator(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "dynamixel-head")
    robot = load_robot(path)
    with open_robot_bus(robot) as bus:
        sim = bus.sim
        sim.servo(1).set_hard_stops((1950, 2650))           # the linkage's mechanical stops
        script = [hand(sim, 1, 2900), None,                  # pushed past the stop: stays at 2650
                  hand(sim, 1, 1700), None,                  # and the other way: 1950
                  hand(sim, 1, 2060), None,
                  "enter", "enter",                          # travel 1950..2650 -> limits 1971..2629
                  "left", "left", "left", "enter",           # rest at 2048
                  *["up"] * 6, lambda: settle(sim, 1, 2288), "enter", "8",
                  *["up"] * 7, "16.5",
                  *["up"] * 20,                              # try to push past the limit
                  "d", "enter", "enter"]                     # dynamics measured, and saved
        out = io.StringIO()
        outcome = run_calibration(path, bus, ["jaw"], ScriptedKeys(script, out), PlainScreen(out))
        settle(sim, 1, 2048)
        assert abs(sim.servo(1).present_position - 2048) <= 2     # back at the new neutral
        assert sim.servo(1).torque_enabled                          # on_exit: hold
        rows = sim.trace_rows()
    r = outcome.results[0]
    assert r.recorded == (1950, 2650), out.getvalue()
    assert r.limits == (1971, 2629)
    assert r.points == [(0.0, 2048), (8.0, 2288), (16.5, 2568)]
    jaw = load_robot(path).servos["jaw"]
    assert (jaw.calibration, jaw.limits, jaw.neutral) == ([(0.0, 2048), (8.0, 2288), (16.5, 2568)], (1971, 2629), 2048)
    # The simulated XL330's own physics (firmware_sim: 103 rpm = 7031 ticks/s, 150 000 ticks/s^2,
    # deadband 1 tick, no lag beyond the wire), not the planner's datasheet table (5977, 79 700).
    assert abs(jaw.dynamics.speed - 7031) / 7031 < 0.05 and abs(jaw.dynamics.accel - 150_000) / 150_000 < 0.15
    assert jaw.dynamics.lag_s < 0.005 and abs(jaw.dynamics.deadband - 1) <= 1
    # Shown as measured, the value saved (a loaded machine may measure 6 9xx: within the 5 %).
    shown = re.search(r"dynamics \(measured\): speed (\d+) ", out.getvalue())
    assert shown and int(shown.group(1)) == round(jaw.dynamics.speed), out.getvalue()
    # What the servo itself received: torque off for the hand, and under torque never a goal
    # outside the proposed limits, even with 20 presses past the end.
    torque = [v for _, s, c, v in rows if s == 1 and c == "torque"]
    assert 0 in torque and torque[-1] == 1
    goals = goals_while_torque_on(rows, 1)
    assert goals and min(goals) >= 1971 and max(goals) == 2629


def test_maestro_hobby_servo_jogged_to_its_ends_on_the_simulator(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "maestro-head")
    robot = load_robot(path)
    with open_robot_bus(robot) as bus:
        sim = bus.sim
        script = [*["down"] * 4, "enter",             # 6000 - 800 = 5200
                  *["up"] * 12, "enter",              # 5200 + 2400 = 7600
                  "enter",                            # limits 5272..7528 (margin 72)
                  *["down"] * 7, "enter",             # rest: 7600 clamped to 7528, minus 1400 = 6128
                  *["up"] * 5, "9", "d", "enter"]     # dynamics: the model's values
        out = io.StringIO()
        outcome = run_calibration(path, bus, ["jaw"], ScriptedKeys(script, out), PlainScreen(out))
        rows = sim.trace_rows()
    r = outcome.results[0]
    assert r.recorded == (5200, 7600), out.getvalue()
    assert r.limits == (5272, 7528)
    assert r.points == [(0.0, 6128), (9.0, 7128)]
    goals = [int(v) for _, s, c, v in rows if s == 0 and c == "goal"]
    assert goals and all(5200 <= g <= 7600 for g in goals)
    assert load_robot(path).servos["jaw"].limits == (5272, 7528)


def run_cli(args: list[str], stdin: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "animatronic", *args], input=stdin, capture_output=True,
                          text=True, timeout=timeout)


def test_cli_over_a_pipe_with_the_simulated_hand(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "dynamixel-head")
    before = path.read_text()
    png = tmp_path / "curve.png"
    keys = "wait=3.5\n\n\nright right\n\n++ ++ ++ ++ ++ ++\n\n8.0\n++ ++ ++ ++ ++ ++\n16\nd\ns\n"
    proc = run_cli(["calibrate", "--robot", str(path), "--port", "sim", "--servo", "jaw", "--plot", str(png)], keys)
    assert proc.returncode == 0, proc.stderr
    jaw = load_robot(path).servos["jaw"]
    # The simulated linkage stops 6 % of the span beyond the old limits 1990..2600: 1953..2637.
    travel = (1953, 2637)
    margin = max(20, round(0.03 * (travel[1] - travel[0])))
    assert jaw.limits == (travel[0] + margin, travel[1] - margin)
    rest = jaw.calibration[0][1]
    assert [p[0] for p in jaw.calibration] == [0.0, 8.0, 16.0]
    assert [p[1] - rest for p in jaw.calibration] == [0, 240, 480]
    assert jaw.neutral == rest
    assert png.stat().st_size > 10_000
    after = path.read_text()
    assert before.split("  upper_lip:")[1] == after.split("  upper_lip:")[1]     # the rest untouched
    assert "# rest pose (neutral)" in after and "# never commanded outside these" in after


def test_cli_bad_servo_name_is_one_line(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "dynamixel-head")
    proc = run_cli(["calibrate", "--robot", str(path), "--servo", "nose"], "")
    assert proc.returncode == 2 and proc.stderr.startswith("error: --servo: no servo 'nose'")
    assert proc.stderr.count("\n") == 1


def test_cli_unwritable_plot_is_refused_before_the_session(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "dynamixel-head")
    before = path.read_bytes()
    proc = run_cli(["calibrate", "--robot", str(path), "--port", "sim", "--plot", str(tmp_path / "no" / "c.png")], "")
    assert proc.returncode == 2 and proc.stderr.startswith(f"error: --plot {tmp_path / 'no' / 'c.png'}: no writable")
    assert proc.stderr.count("\n") == 1 and proc.stdout == ""          # nothing started, nothing asked
    assert path.read_bytes() == before


def test_cli_plot_path_that_is_a_folder_is_refused_before_the_session(tmp_path: Path) -> None:
    """A folder named like a plot passed the check and failed only after the whole session."""
    path = copy_robot(tmp_path, "dynamixel-head")
    folder = tmp_path / "c.png"
    folder.mkdir()
    proc = run_cli(["calibrate", "--robot", str(path), "--port", "sim", "--plot", str(folder)], "")
    assert proc.returncode == 2 and proc.stderr == f"error: --plot {folder}: is a folder, not a file\n", proc.stderr
    assert proc.stdout == ""


def test_cli_end_of_input_quits_safely_and_changes_nothing(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "ssc32-head")
    before = path.read_bytes()
    proc = run_cli(["calibrate", "--robot", str(path), "--port", "sim"], "++\n++\n")
    assert proc.returncode == 0, proc.stderr
    assert "stopped: 'jaw' not saved; nothing saved" in proc.stdout
    assert path.read_bytes() == before


class Terminal:
    """The CLI on a real pseudo-terminal: what a user at a keyboard sees and types."""

    def __init__(self, args: list[str]) -> None:
        self.master, slave = pty.openpty()
        self.proc = subprocess.Popen([sys.executable, "-m", "animatronic", *args], stdin=slave, stdout=slave,
                                     stderr=slave, close_fds=True)
        os.close(slave)
        self.screen = ""

    def expect(self, text: str, timeout: float = 20.0, after: str | None = None) -> None:
        """Wait until `text` is on screen (after the last `after`, when given)."""
        deadline = time.monotonic() + timeout

        def seen() -> bool:
            start = self.screen.rfind(after) if after else 0
            return start >= 0 and text in self.screen[start:]

        while not seen():
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"{text!r} never appeared; screen ends:\n{self.screen[-3000:]}")
            ready, _, _ = select.select([self.master], [], [], left)
            if ready:
                try:
                    self.screen += os.read(self.master, 4096).decode("utf-8", "replace")
                except OSError:
                    break

    def type(self, keys: str) -> None:
        os.write(self.master, keys.encode())

    def close(self) -> int:
        try:
            rc = self.proc.wait(timeout=20)
        finally:
            os.close(self.master)
        return rc


@pytest.mark.skipif(sys.platform == "win32", reason="needs a pty")
def test_cli_on_a_terminal_with_arrow_keys(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "dynamixel-head")
    term = Terminal(["calibrate", "--robot", str(path), "--port", "sim", "--servo", "upper_lip"])
    term.expect("Move the upper_lip by hand")
    term.expect("travel 1614..2286")                # the simulated hand reached both stops
    term.expect("at  2048 ", after="at  1614 ")     # and brought the lip back to rest
    term.type("\r")
    term.expect("Enter: accept, r: redo")
    term.type("\r")
    term.expect("Jog to the REST pose")
    term.type("\r")                                  # rest where the hand left it (the old neutral)
    term.expect("rest pose: 0 mm = 2048")
    term.type("\x1b[B" * 5 + "\x1b[D" * 2)          # down 5 coarse, left 2 fine: 2048 - 200 - 8
    term.expect("goal  1840")
    term.type("\r")
    term.expect("measured mm: ")
    term.type("5.5\r")
    term.expect("point 2: 5.5 mm = 1840")
    term.type("d")
    term.expect("Enter: measure")
    term.type("s")
    assert term.close() == 0
    lip = load_robot(path).servos["upper_lip"]
    assert lip.calibration == [(0.0, 2048), (5.5, 1840)] and not lip.increasing


@pytest.mark.parametrize("sig, status, line", [
    (2, 130, "error: interrupted"),                   # Ctrl-C
    (15, 143, "error: interrupted by SIGTERM"),       # kill, timeout, systemd (docs/cli.md)
    (1, 129, "error: interrupted by SIGHUP"),         # the terminal closed
])
def test_ctrl_c_while_jogging_exits_130_and_changes_nothing(tmp_path: Path, sig: int, status: int,
                                                            line: str) -> None:
    path = copy_robot(tmp_path, "dynamixel-head")
    before = path.read_bytes()
    term = Terminal(["calibrate", "--robot", str(path), "--port", "sim", "--servo", "jaw"])
    term.expect("at  1953 ")                         # the hand reached the low stop
    term.expect("at  2048 ", after="at  1953 ")      # and came back
    term.type("\r")
    term.expect("Enter: accept, r: redo")
    term.type("\r")
    term.expect("Jog to the REST pose")
    term.type("\x1b[A" * 5)
    term.expect("goal  2248")
    term.proc.send_signal(sig)                       # SIGINT: what Ctrl-C does on a terminal
    term.expect(line)
    assert term.close() == status
    assert path.read_bytes() == before
    assert "Traceback" not in term.screen


def test_interrupt_brings_the_servo_back_to_neutral_on_the_simulator(tmp_path: Path) -> None:
    path = copy_robot(tmp_path, "dynamixel-head")
    robot = load_robot(path)

    def ctrl_c() -> None:
        raise KeyboardInterrupt

    with open_robot_bus(robot) as bus:
        sim = bus.sim
        script = [hand(sim, 1, 1800), None, hand(sim, 1, 2700), None, "enter", "enter",
                  *["up"] * 3, lambda: settle(sim, 1, 2673), ctrl_c]
        with pytest.raises(KeyboardInterrupt):
            run_calibration(path, bus, ["jaw"], ScriptedKeys(script), PlainScreen(io.StringIO()))
        # the hand left the jaw at 2700, held at the limit 2673 under torque; the interrupt brought it home
        assert abs(sim.servo(1).present_position - 2048) <= 8
        assert sim.servo(1).torque_enabled


def test_cli_on_a_bus_of_the_other_protocol_says_what_was_tried(tmp_path: Path) -> None:
    """calibrate --port on a protocol-1 bus with a protocol-2 robot file: the one error line says
    which protocol and baud were tried and what else may be wrong (a wrong baud: a newcomer's first error)."""
    from firmware_sim import SimServoSpec, start_sim
    path = copy_robot(tmp_path, "dynamixel-head")
    with start_sim("dynamixel", [SimServoSpec(id=i, model="AX-12A") for i in (1, 2, 3, 4, 5)],
                   protocol=1, baud=1_000_000) as sim:
        proc = run_cli(["calibrate", "--robot", str(path), "--port", sim.port, "--servo", "jaw"], "")
    assert proc.returncode == 2
    error = proc.stderr.strip()
    assert error.startswith("error: servo 'jaw' (id 1) does not answer on ") and "\n" not in error
    assert error.endswith("tried Dynamixel protocol 2 at 1000000 baud: servos set to protocol 1 (bus.protocol) "
                          "or to a different baud (bus.baud) do not answer")
