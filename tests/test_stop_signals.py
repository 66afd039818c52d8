"""SIGTERM and SIGHUP stop a run as Ctrl-C does (docs/cli.md): neutral, torque as configured, trace
written, one `error:` line, exit 128 + signal. The servos are a separate `animatronic sim` process,
as a user (or systemd, Docker, `timeout`) would run them; their state is read back afterwards with
the real dynamixel-sdk."""

from __future__ import annotations

import csv
import os
import select
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import dynamixel_sdk as sdk
import numpy as np
import pytest

from animatronic import signals
from animatronic.errors import Stopped
from animatronic.paths import shipped
from calib.robot import load_robot

LONG = "Il papà mangia una mela buona, e poi beve un bicchiere di acqua fresca con la mamma."
ROBOT = shipped("robots", "dynamixel-head.yaml")
REPO = Path(__file__).resolve().parents[1]
STREAMING = "streaming on the same clock"      # say --no-audio's line as the stream starts


# ---- the mechanism, in this process -------------------------------------------------------------

@pytest.fixture
def installed():
    previous = signals.install()
    yield
    signals.restore(previous)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_stop_signal_raises_a_keyboard_interrupt_carrying_it(installed, sig):
    with pytest.raises(KeyboardInterrupt) as caught:
        os.kill(os.getpid(), sig)
        time.sleep(1.0)                         # the handler runs at the next bytecode
    assert isinstance(caught.value, Stopped) and caught.value.signum == sig
    assert signals.exit_status(caught.value) == 128 + sig
    name = signal.Signals(sig).name
    assert signals.describe(caught.value) == ("interrupted" if sig == signal.SIGINT else f"interrupted by {name}")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_deferred_holds_every_stop_signal_until_the_block_is_done(installed, sig):
    handlers = {s: signal.getsignal(s) for s in signals.STOP_SIGNALS}
    done = []
    with pytest.raises(KeyboardInterrupt) as caught:
        with signals.deferred():
            os.kill(os.getpid(), sig)
            os.kill(os.getpid(), signal.SIGTERM)     # a second one adds nothing
            time.sleep(0.2)
            done.append(True)
    assert done == [True]
    assert signals.exit_status(caught.value) == 128 + sig
    assert isinstance(caught.value, Stopped) and caught.value.signum == sig
    assert {s: signal.getsignal(s) for s in signals.STOP_SIGNALS} == handlers   # handlers restored


def test_an_ignored_signal_stays_ignored(installed):
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)     # as under `nohup`
    try:
        assert signal.SIGHUP not in signals.install()
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
        with signals.deferred():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(0.1)
    finally:
        signal.signal(signal.SIGHUP, previous)


# A command (`plan`'s run, replaced) that meets a Ctrl-C as `say` did now and then under load:
# the CLI must end with its own status and one error line, whatever the signal's exception met.
COMMAND = """
import os, signal, sys, time
import animatronic.commands.plan as plan
from animatronic import cli

def run(args):
{body}
plan.run = run
sys.argv = ["animatronic", "plan", sys.argv[1]]
raise SystemExit(cli.run_module())
"""


def run_command(tmp_path, body: str) -> subprocess.CompletedProcess:
    """`python -m` a module whose command runs `body` (it returns, unlike `python -c`, the status
    CPython's interrupt handling looks at)."""
    (tmp_path / "ctrl_c_command.py").write_text(COMMAND.format(body=body))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")])))
    return subprocess.run([sys.executable, "-m", "ctrl_c_command", str(REPO / "docs" / "papa.segs")],
                          capture_output=True, text=True, timeout=60, env=env)


def test_a_ctrl_c_inside_exec_ends_with_the_commands_status_not_by_sigint(tmp_path):
    """CPython marks a plain KeyboardInterrupt that leaves exec'd code (dataclasses build their
    methods so, at import) as unhandled and, under `python -m`, kills the process with SIGINT at
    exit (status -2) although the CLI caught it: `say` + Ctrl-C under load did so 4-6 times in 100.
    The CLI's Ctrl-C is a KeyboardInterrupt subclass, never marked."""
    proc = run_command(tmp_path, '    exec("os.kill(os.getpid(), signal.SIGINT)\\ntime.sleep(5)")')
    assert proc.stderr == "error: interrupted\n"
    assert proc.returncode == 128 + signal.SIGINT


def test_a_ctrl_c_inside_a_weakref_callback_still_stops_the_command(tmp_path):
    """Raised inside a weakref callback (importlib's module locks have them), the interrupt was
    "Exception ignored", a traceback, and the command went on to the end, exit 0."""
    body = """    import weakref
    class Thing: pass
    def callback(ref):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10**7): pass            # the handler runs in here
    thing = Thing()
    ref = weakref.ref(thing, callback)
    del thing                                  # the callback runs now
    time.sleep(5)
    return 0"""
    proc = run_command(tmp_path, body)
    assert proc.stderr == "error: interrupted\n"
    assert proc.returncode == 128 + signal.SIGINT


def test_a_ctrl_c_that_c_code_replaced_with_an_import_error_is_the_interrupt(tmp_path):
    """numpy's PyCapsule_Import drops the interrupt and raises an ImportError of its own: it was a
    traceback and exit 1."""
    body = """    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)
    except KeyboardInterrupt:                  # dropped, as that C code does
        pass
    raise ImportError('PyCapsule_Import could not import module "datetime"')"""
    proc = run_command(tmp_path, body)
    assert proc.stderr == "error: interrupted\n"
    assert proc.returncode == 128 + signal.SIGINT


def test_an_import_error_with_no_signal_is_still_a_bug_with_its_traceback(tmp_path):
    proc = run_command(tmp_path, "    raise ImportError('a real one')")
    assert "Traceback" in proc.stderr and "ImportError: a real one" in proc.stderr
    assert proc.returncode == 1


# ---- the commands, against a separate simulator process ----------------------------------------

@pytest.fixture(scope="module")
def external_sim(tmp_path_factory):
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", "dynamixel", "--robot", str(ROBOT)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready, _, _ = select.select([proc.stdout], [], [], 30)
    assert ready, "the simulator printed no port line"
    port = proc.stdout.readline().split("port: ")[1].strip()
    yield port
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=30)


def catching_sigterm(pid: int) -> bool:
    """Whether the process has a handler for SIGTERM (the CLI's main() is running)."""
    with open(f"/proc/{pid}/status") as f:
        caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt:"))
    return bool(caught & (1 << (signal.SIGTERM - 1)))


def run_and_stop(args: list[str], sig: int, after: str, delay: float) -> tuple[int, str]:
    """Run the CLI; `delay` s after `after` ("main": its handlers are set; STREAMING: say's line
    as the stream starts) send `sig`. Returns (exit status, stderr)."""
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    seen = threading.Event()

    def read() -> None:
        for line in proc.stderr:
            lines.append(line)
            if after in line:
                seen.set()
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if seen.is_set() or (after == "main" and catching_sigterm(proc.pid)):
            break
        time.sleep(0.005)
    if proc.poll() is None:
        time.sleep(delay)
        proc.send_signal(sig)
    proc.wait(timeout=60)
    reader.join(timeout=10)
    return proc.returncode, "".join(lines)


def starved(code: int, err: str) -> bool:
    """A run that ended, before any signal, because the simulator process starved of CPU missed
    its replies (several suites on two cores): not what is tested here, so it is run again."""
    return code == 1 and any(w in err for w in ("no reply", "does not answer", "stopped answering"))


def run_and_stop_retrying(args: list[str], sig: int, after: str, delay: float) -> tuple[int, str]:
    for _ in range(3):
        code, err = run_and_stop(args, sig, after, delay)
        if not starved(code, err):
            break
    return code, err


def servo_state(port: str) -> dict[int, dict[str, int]]:
    """Goal, present position, torque and Bus Watchdog of every servo, read with the real SDK
    (a reply the loaded machine delays past the SDK's timeout is asked for again)."""
    handler, packet = sdk.PortHandler(port), sdk.PacketHandler(2.0)
    assert handler.openPort()

    def read(fn, servo_id: int, address: int) -> int:
        for _ in range(5):
            value, result, _ = fn(handler, servo_id, address)
            if result == sdk.COMM_SUCCESS:
                return value
        raise AssertionError(f"servo {servo_id} does not answer a read of {address}: {result}")
    try:
        return {s.id: {"goal": read(packet.read4ByteTxRx, s.id, 116),
                       "present": read(packet.read4ByteTxRx, s.id, 132),
                       "torque": read(packet.read1ByteTxRx, s.id, 64),
                       "watchdog": read(packet.read1ByteTxRx, s.id, 98)}
                for s in load_robot(ROBOT).servos.values()}
    finally:
        handler.closePort()


def assert_at_rest(port: str, before: dict[int, dict[str, int]], touched: bool, err: str = "") -> None:
    """At neutral, torque as the robot file says, watchdog off; or, where the run was stopped
    before it sent the servos anything but pings, as it was before."""
    robot = load_robot(ROBOT)
    time.sleep(0.3)                              # the last gentle steps settle
    state = servo_state(port)
    if not touched:
        assert state == before
        return
    for s in robot.servos.values():
        got = state[s.id]
        assert got["goal"] == s.neutral, (s.name, got, err)
        assert abs(got["present"] - s.neutral) <= 25, (s.name, got, err)
        assert got["torque"] == (1 if robot.on_exit == "hold" else 0), (s.name, got, err)
        assert got["watchdog"] == 0, (s.name, got, err)     # disarmed: a held pose stays held


def assert_stopped_by(code: int, err: str, sig: int) -> None:
    assert code == 128 + sig, err
    assert "Traceback" not in err, err
    errors = [line for line in err.splitlines() if line.startswith("error: ")]
    assert errors == [f"error: interrupted by {signal.Signals(sig).name}"], err


def sent_anything(trace: Path) -> bool:
    """Whether the run's trace (driver side) records any write to the servos."""
    with open(trace, newline="") as f:
        return len(list(csv.reader(f))) > 1


def last_goals(trace: Path) -> dict[int, int]:
    with open(trace, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time_s", "servo", "command", "value"]
    return {int(r[1]): int(r[3]) for r in rows[1:] if r[2] == "goal"}


# Moments: while starting (TTS, imports, opening the bus, the approach to neutral) and while
# streaming (first frames, mid-word, later).
@pytest.mark.parametrize("sig, after, delay", [
    (signal.SIGTERM, "main", 0.0), (signal.SIGTERM, "main", 0.25), (signal.SIGTERM, "main", 0.6),
    (signal.SIGTERM, STREAMING, 0.0), (signal.SIGTERM, STREAMING, 0.13),
    (signal.SIGTERM, STREAMING, 0.71), (signal.SIGTERM, STREAMING, 1.9),
    (signal.SIGHUP, "main", 0.4), (signal.SIGHUP, STREAMING, 0.37),
])
def test_say_stopped_by_a_signal_ends_at_rest_with_its_trace(external_sim, tmp_path, sig, after, delay):
    trace = tmp_path / "trace.csv"
    for _ in range(3):
        before = servo_state(external_sim)
        code, err = run_and_stop(["say", LONG, "--no-audio", "--port", external_sim, "--trace",
                                  str(trace)], sig, after, delay)
        if not starved(code, err):
            break
    assert_stopped_by(code, err, sig)
    assert trace.exists() or after == "main"     # written once the bus was opened
    assert_at_rest(external_sim, before, touched=trace.exists() and sent_anything(trace), err=err)
    if trace.exists():
        neutral = {s.id: s.neutral for s in load_robot(ROBOT).servos.values()}
        goals = last_goals(trace)
        assert goals == {} or goals == neutral
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["trace.csv"])   # no temporary files


@pytest.mark.parametrize("sig, delay", [(signal.SIGTERM, 0.4), (signal.SIGHUP, 1.1)])
def test_stream_stopped_by_a_signal_ends_at_rest(external_sim, tmp_path, sig, delay):
    import wave
    silence = tmp_path / "silence.wav"          # --wav with --no-audio: its line marks the start
    with wave.open(str(silence), "wb") as w:
        w.setnchannels(1), w.setsampwidth(2), w.setframerate(16000)
        w.writeframes(bytes(2 * 16000 * 3))
    trace = tmp_path / "trace.csv"
    code, err = run_and_stop_retrying(["stream", str(REPO / "docs" / "papa.segs"), "--robot", str(ROBOT),
                              "--port", external_sim, "--trace", str(trace), "--wav", str(silence),
                              "--no-audio"], sig, STREAMING, delay)
    assert_stopped_by(code, err, sig)
    assert_at_rest(external_sim, {}, touched=True, err=err)
    neutral = {s.id: s.neutral for s in load_robot(ROBOT).servos.values()}
    assert last_goals(trace) == neutral


HELD_FESTIVAL = """#!/bin/sh
# A Festival that runs until the test releases it (at most 30 s), then says it has finished.
touch "$FESTIVAL_STARTED"
i=0
while [ ! -e "$FESTIVAL_RELEASE" ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i + 1)); done
touch "$FESTIVAL_DONE"
exit 1
"""


def test_say_stopped_while_waiting_for_the_speech_waits_for_its_synthesiser(tmp_path):
    """A stop while `say` waits for the speech (the bus open, the head at neutral, Festival still
    running) ends with the synthesiser finished and its files gone, then one error line: the
    interpreter never exits under a running Festival (an interrupted Thread.join did that: its
    temporary directory removed beneath it, a traceback after the error line)."""
    bin_dir, tmp = tmp_path / "bin", tmp_path / "tmp"
    bin_dir.mkdir(), tmp.mkdir()
    festival = bin_dir / "festival"
    festival.write_text(HELD_FESTIVAL)
    festival.chmod(0o755)
    started, release, done = tmp_path / "started", tmp_path / "release", tmp_path / "done"
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", "TMPDIR": str(tmp),
           "FESTIVAL_STARTED": str(started), "FESTIVAL_RELEASE": str(release), "FESTIVAL_DONE": str(done)}
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "say", LONG, "--no-audio",
                             "--port", "sim"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        deadline = time.monotonic() + 30
        while not (started.exists() and catching_sigterm(proc.pid)) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert started.exists() and proc.poll() is None
        time.sleep(1.5)     # the in-process simulator started, the head homed: waiting for Festival
        proc.send_signal(signal.SIGTERM)
        time.sleep(0.5)
        assert proc.poll() is None          # still waiting for its synthesiser
    finally:
        release.touch()
    _, err = proc.communicate(timeout=60)
    assert done.exists(), err               # it exited only after Festival had finished
    assert_stopped_by(proc.returncode, err, signal.SIGTERM)
    assert list(tmp.iterdir()) == []        # the synthesiser's and say's directories removed


HANG_UP = r"""
import os, pty, select, sys, time
pid, fd = pty.fork()                  # the child's controlling terminal is this pty
if pid == 0:
    os.execv(sys.executable, [sys.executable, "-m", "animatronic", *sys.argv[1:]])
seen, deadline = b"", time.monotonic() + 60
while b"streaming" not in seen and time.monotonic() < deadline:
    if select.select([fd], [], [], 0.1)[0]:
        try:
            seen += os.read(fd, 4096)
        except OSError:               # EIO: the child ended (and closed the terminal) first
            break
time.sleep(0.5)
os.close(fd)                          # the terminal goes away: the kernel hangs up its session
print(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]))
print(seen.decode("utf-8", "replace"), file=sys.stderr)
"""


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pty")
def test_say_on_a_terminal_that_closes_ends_at_rest_exit_129(external_sim, tmp_path):
    """The terminal closing mid-sentence (SIGHUP, then EIO on every write to it, the live status
    line included) ends as any stop does, not in an error about the vanished terminal."""
    trace = tmp_path / "trace.csv"
    for _ in range(3):
        done = subprocess.run([sys.executable, "-c", HANG_UP, "say", LONG, "--no-audio", "--port",
                               external_sim, "--trace", str(trace)], capture_output=True, text=True,
                              timeout=120)
        if done.stdout.strip() != "1":          # 1: the starved simulator missed replies (above)
            break
    assert done.stdout.strip() == "129", done
    assert_at_rest(external_sim, {}, touched=True)
    assert last_goals(trace) == {s.id: s.neutral for s in load_robot(ROBOT).servos.values()}


def test_a_signal_during_a_c_extension_import_is_the_signal_not_an_import_error(monkeypatch, capsys):
    """numpy turns a KeyboardInterrupt raised while it imports into an ImportError (seen with
    Ctrl-C 40 ms after start): the CLI still reports the stop, as one line and its exit status."""
    from animatronic import cli
    from animatronic.commands import plan

    def interrupted_import(args):
        try:
            raise Stopped(signal.SIGTERM)
        except KeyboardInterrupt as e:
            raise ImportError("Importing the numpy C-extensions failed.") from e
    monkeypatch.setattr(plan, "run", interrupted_import)
    assert cli.main(["plan", "x.segs"]) == 143
    assert capsys.readouterr().err == "error: interrupted by SIGTERM\n"



def interrupted_open_mouth(tmp_path, patch=None):
    """A session streaming a wide-open mouth, interrupted after 1 s: (sim trace rows, session)."""
    import _thread
    from animatronic.simbus import open_robot_bus
    from animatronic.engine.params import load_default_params
    from animatronic.stream.session import RobotSession, unshaped
    from animatronic.trajectory import Trajectory
    from calib.transmission import Calibration
    from animatronic.tracefile import read_trace_csv
    params = load_default_params("it")
    robot = load_robot(ROBOT, channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    t = np.arange(0, 3, 0.01)
    values = np.zeros((len(t), len(params.channels)))
    values[:, params.channels.index("JO")] = 12.0                 # mouth wide open
    trace = tmp_path / "trace.csv"
    session = RobotSession(robot, cal, opener=open_robot_bus, port="sim", trace_path=str(trace),
                           log=lambda s: None)
    timer = threading.Timer(1.0, _thread.interrupt_main)
    with pytest.raises(KeyboardInterrupt):
        with session:
            if patch is not None:
                patch(session.bus)
            timer.start()
            session.stream(unshaped(Trajectory(t, values, params.channels), cal, robot), status=False)
    timer.join()
    return read_trace_csv(trace), session


def test_the_way_home_arms_no_watchdog(tmp_path):
    """After a stop the servos go home in gentle steps with their Bus Watchdog off: armed, a stall
    longer than it (seen: a separate simulator starved on a loaded machine) made the servos refuse
    the rest of the way, and the jaw stayed open at 2185 though every goal home had been sent."""
    rows, _ = interrupted_open_mouth(tmp_path)
    voice = next(r[0] for r in rows if r[2] == "voice_start")
    stop = next(r[0] for r in rows if r[2] == "bus_watchdog" and r[3] == 0 and r[0] > voice)
    home = [r for r in rows if r[0] >= stop]
    assert [r for r in home if r[2] == "bus_watchdog" and r[3] != 0] == []
    jaw = [r[3] for r in home if r[1] == 1 and r[2] == "goal"]
    assert len(jaw) > 10 and jaw[-1] == 2048 and jaw[0] > 2300      # the whole way, in steps


def test_a_servo_that_misses_the_shutdowns_first_pings_still_goes_home(tmp_path):
    """Seen on a loaded machine: the jaw missed the shutdown's pings and was left open at 2394."""
    def deaf_once(bus):
        answering = bus.answering
        calls = []

        def first_without_the_jaw(ids):
            calls.append(list(ids))
            found = answering(ids)
            return [i for i in found if i != 1] if len(calls) == 1 else found
        bus.answering = first_without_the_jaw
    rows, session = interrupted_open_mouth(tmp_path, deaf_once)
    assert not any("left where it is" in note for note in session.shutdown_notes)
    jaw = [r[3] for r in rows if r[1] == 1 and r[2] == "goal"]
    assert jaw[-1] == 2048


# ---- the Feetech and PCA9685 heads, simulated in-process (`--port sim`) ----------------------

@pytest.mark.parametrize("robot_file", ["feetech-head.yaml", "pca9685-head.yaml"])
@pytest.mark.parametrize("on_exit", ["hold", "release"])
def test_say_on_the_other_heads_stopped_mid_utterance_ends_at_rest(tmp_path, robot_file, on_exit):
    """SIGTERM mid-utterance on the Feetech and PCA9685 heads: one error line, exit 143, and the
    simulator's trace (what the servos received) ends at neutral with torque as the robot file's
    on_exit says (release: torque off on Feetech, full OFF, no pulses, on the PCA9685)."""
    import yaml
    doc = yaml.safe_load(shipped("robots", robot_file).read_text())
    doc["on_exit"] = on_exit
    robot_path = tmp_path / robot_file
    robot_path.write_text(yaml.safe_dump(doc))
    trace = tmp_path / "trace.csv"
    code, err = run_and_stop_retrying(["say", LONG, "--robot", str(robot_path), "--port", "sim",
                                       "--no-audio", "--trace", str(trace)], signal.SIGTERM, STREAMING, 0.7)
    assert_stopped_by(code, err, signal.SIGTERM)
    robot = load_robot(robot_path)
    with open(trace, newline="") as f:
        rows = list(csv.reader(f))[1:]
    voice = next(float(r[0]) for r in rows if r[2] == "voice_start")
    goals = [(float(r[0]), int(r[1]), int(r[3])) for r in rows if r[2] == "goal"]
    assert max(t for t, _, _ in goals) > voice + 0.3          # stopped mid-utterance, not before
    # PCA9685: whole counts of 4.88 µs, so neutral is the nearest count to it.
    tolerance = 3 if robot.bus.kind == "pca9685" else 0
    for s in robot.servos.values():
        t_last, last = [(t, v) for t, i, v in goals if i == s.id][-1]
        assert abs(last - s.neutral) <= tolerance, (s.name, last, s.neutral, err)
        # The PCA9685's trace has torque rows only for full OFF (its pulses are the torque).
        torque = [(float(r[0]), int(r[3])) for r in rows if r[2] == "torque" and int(r[1]) == s.id]
        if on_exit == "hold":
            assert not torque or torque[-1][1] == 1, (s.name, torque, err)
        else:
            assert torque and torque[-1][1] == 0 and torque[-1][0] >= t_last, (s.name, torque, t_last, err)
