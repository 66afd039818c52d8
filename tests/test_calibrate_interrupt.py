"""A stop signal in `animatronic calibrate` never lands inside a bus transaction, and
the servo always goes back to rest. The CLI runs on a real pseudo-terminal (Ctrl-C typed as the
byte 0x03, so the terminal's line discipline raises SIGINT, as at a keyboard; SIGTERM and SIGHUP
sent as `kill` and a closing terminal would), against an external simulator that outlives it, so
that where the servo ended up can be read back afterwards through the real dynamixel-sdk. Each
signal lands at a random moment while the user jogs (the issue: "port busy", exit 1, no goal back
to rest in 4 of 8 tries), or while the dynamics are measured, when the bus is busy nearly all the
time (reads back to back): there, before the fix, most stops cut a transaction in half."""

from __future__ import annotations

import fcntl
import os
import random
import select
import shutil
import signal
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest

from animatronic.paths import shipped

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="needs a pty")

NEUTRAL = 2048                     # the jaw's neutral in the shipped Dynamixel head
GOAL_POSITION, PRESENT_POSITION, TORQUE_ENABLE = 116, 132, 64


def _controlling_tty() -> None:    # in the child: the pty becomes its terminal, as a login shell's is
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)


class Session:
    """`calibrate` on its own pseudo-terminal (stdin/stdout/stderr), the terminal controlling it."""

    def __init__(self, args: list[str]) -> None:
        self.master, slave = os.openpty()
        self.proc = subprocess.Popen([sys.executable, "-m", "animatronic", *args], stdin=slave, stdout=slave,
                                     stderr=slave, close_fds=True, start_new_session=True,
                                     preexec_fn=_controlling_tty)
        os.close(slave)
        self.screen = ""

    def read(self, timeout: float) -> None:
        ready, _, _ = select.select([self.master], [], [], timeout)
        if ready:
            try:
                self.screen += os.read(self.master, 65536).decode("utf-8", "replace")
            except OSError:            # the child has gone and closed its side
                time.sleep(timeout)

    def expect(self, text: str, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while text not in self.screen:
            if time.monotonic() > deadline or self.proc.poll() is not None and text not in self.screen:
                self.read(0.2)
                if text in self.screen:
                    return
                raise AssertionError(f"{text!r} never appeared; screen ends:\n{self.screen[-2000:]}")
            self.read(0.05)

    def type(self, keys: str) -> None:
        os.write(self.master, keys.encode())

    def wait(self) -> int:
        deadline = time.monotonic() + 30.0
        while self.proc.poll() is None and time.monotonic() < deadline:
            self.read(0.05)
        self.read(0.05)
        rc = self.proc.wait(timeout=5)
        os.close(self.master)
        return rc


@pytest.fixture
def external_sim(tmp_path: Path):
    robot = tmp_path / "head.yaml"
    shutil.copy(shipped("robots", "dynamixel-head.yaml"), robot)
    sim = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", "--robot", str(robot)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = sim.stdout.readline()
    assert line.startswith("port: "), sim.stderr.read()
    yield robot, line.split()[1]
    sim.send_signal(signal.SIGINT)
    sim.wait(timeout=10)


def jaw_state(port: str) -> tuple[int, int, int]:
    """(goal, present, torque) of the jaw (id 1), read through the real SDK."""
    import dynamixel_sdk as sdk
    handler = sdk.PortHandler(port)
    assert handler.openPort() and handler.setBaudRate(1_000_000)
    try:
        packets = sdk.PacketHandler(2.0)
        out = []
        for address, size in ((GOAL_POSITION, 4), (PRESENT_POSITION, 4), (TORQUE_ENABLE, 1)):
            read = packets.read4ByteTxRx if size == 4 else packets.read1ByteTxRx
            for _ in range(5):           # a simulator starved on a loaded machine can miss a reply
                value, result, error = read(handler, 1, address)
                if result != sdk.COMM_RX_TIMEOUT:
                    break
            assert result == sdk.COMM_SUCCESS and error == 0
            out.append(value - (1 << 32) if size == 4 and value >= 1 << 31 else value)
        return tuple(out)  # type: ignore[return-value]
    finally:
        handler.closePort()


STOPS = [("ctrl-c", 130)] * 4 + [("SIGTERM", 143)] * 2 + [("SIGHUP", 129)] * 2


def start_jogging(robot: Path, port: str) -> Session:
    session = Session(["calibrate", "--robot", str(robot), "--port", port, "--servo", "jaw"])
    session.expect("Move the jaw by hand")
    session.type("k")                                  # keep the file's limits: torque on where it is
    session.expect("Jog to the REST pose")
    return session


def stop(session: Session, how: str, after_s: float) -> int:
    time.sleep(after_s)
    if how == "ctrl-c":
        session.type("\x03")                           # the terminal turns it into SIGINT
    else:
        session.proc.send_signal(getattr(signal, how))
    return session.wait()


def jog(session: Session) -> float:
    """Up 3 coarse steps (40 ticks each): the stop comes while the jaw goes there."""
    session.type("\x1b[A" * 3)
    session.expect("goal  2168")
    return 0.5


def measure_dynamics(session: Session) -> float:
    """Rest pose, one opening, done, measure: the stop comes while the jaw steps by itself and the
    bus is read back to back."""
    session.type("\r")                                 # the rest pose where it is (2048)
    session.expect("rest pose: 0 mm")
    session.type("\x1b[A" * 5 + "\r")                  # 200 ticks up: an opening
    session.expect("measured mm: ")
    session.type("8\r")
    session.expect("point 2: 8 mm")
    session.type("d")
    session.expect("Enter: measure")
    session.type("\r")
    session.expect("step 1 of 12")
    return 0.8


@pytest.mark.parametrize("phase", [jog, measure_dynamics], ids=["jogging", "measuring"])
@pytest.mark.parametrize("attempt", range(len(STOPS)), ids=[f"{s}-{k}" for k, (s, _) in enumerate(STOPS)])
def test_a_stop_at_a_random_moment_brings_the_jaw_to_rest(external_sim, phase, attempt: int) -> None:
    robot, port = external_sim
    how, status = STOPS[attempt]
    before = robot.read_bytes()
    session = start_jogging(robot, port)
    window = phase(session)
    rc = stop(session, how, random.Random(f"{phase.__name__}{attempt}").uniform(0.0, window))
    assert "port busy" not in session.screen and "Traceback" not in session.screen, session.screen[-1500:]
    assert rc == status, session.screen[-1500:]
    goal, present, torque = jaw_state(port)
    assert goal == NEUTRAL and abs(present - NEUTRAL) <= 8 and torque == 1, (goal, present, torque)
    assert robot.read_bytes() == before
