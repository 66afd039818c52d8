"""`animatronic sim` as users run it (docs/cli.md), the trace it writes, its plot, scenarios."""

from __future__ import annotations

import csv
import os
import select
import signal
import subprocess
import sys
import time

import dynamixel_sdk as sdk
import numpy as np
import pytest

from animatronic.errors import ConfigError
from firmware_sim import SimServoSpec, start_sim
from firmware_sim.scenario import load_scenario
from animatronic.tracefile import read_trace_csv, write_trace_csv
from firmware_sim.trace import plot_trace

# The SDK waits `bytes x byte_time + 2 x LATENCY_TIMER + 2` ms for a reply. Its default, 16 ms
# (34 ms in all), is shorter than the scheduling stalls of a machine running several suites at
# once (measured up to ~90 ms with the simulator thread starved); 40 ms gives every reply 82 ms.
CLIENT_LATENCY_MS = 40


@pytest.fixture(autouse=True)
def _client_timeouts(monkeypatch):
    monkeypatch.setattr(sdk.port_handler, "LATENCY_TIMER", CLIENT_LATENCY_MS)


def start_cli(*args: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready, _, _ = select.select([proc.stdout], [], [], 30)
    assert ready, "no port line"
    line = proc.stdout.readline()
    assert line.startswith("port: /dev/pts/"), line
    return proc, line[len("port: "):].strip()


def stop_cli(proc: subprocess.Popen, sig: int) -> tuple[int, str, str]:
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    return proc.returncode, out, err


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_cli_serves_the_real_sdk_and_exits_0_on_signal(tmp_path, sig):
    trace, plot = tmp_path / "trace.csv", tmp_path / "plot.png"
    proc, path = start_cli("dynamixel", "--ids", "1,3", "--model", "XL430-W250-T", "--trace", str(trace),
                           "--plot", str(plot))
    try:
        port = sdk.PortHandler(path)
        assert port.openPort()
        ph = sdk.PacketHandler(2.0)
        assert ph.ping(port, 1) == (1060, sdk.COMM_SUCCESS, 0)
        assert ph.ping(port, 3) == (1060, sdk.COMM_SUCCESS, 0)
        assert ph.ping(port, 2)[1] == sdk.COMM_RX_TIMEOUT
        assert ph.write1ByteTxRx(port, 3, 64, 1) == (0, 0)
        assert ph.write4ByteTxRx(port, 3, 116, 2400) == (0, 0)
        time.sleep(0.5)
        port.closePort()
    finally:
        code, out, err = stop_cli(proc, sig)
    assert code == 0, err
    assert out == ""                                   # the port line was the only output
    rows = read_trace_csv(trace)
    assert trace.read_text().splitlines()[0] == "time_s,servo,command,value"
    assert [(s, c, v) for _, s, c, v in rows if c in ("torque", "goal")] == [(3, "torque", 1), (3, "goal", 2400)]
    present = [v for _, s, c, v in rows if s == 3 and c == "present"]
    assert present[0] == 2048 and present[-1] == 2400
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(tmp_path)) == ["plot.png", "trace.csv"]       # no temporary files left


@pytest.mark.parametrize("args, words", [
    (["dynamixel", "--faults", "drop=7"], ["--faults", "drop=7"]),
    (["dynamixel", "--ids", "1,,x"], ["--ids"]),
    # An empty list was taken for no --ids at all (the default id): said, as any other bad list.
    (["feetech", "--ids", ""], ["--ids ''", "no ids given"]),
    (["dynamixel", "--ids", " , "], ["--ids ' , '", "no ids given"]),
    (["dynamixel", "--model", "MX-64"], ["MX-64"]),
    (["maestro", "--ids", "40"], ["channel 40"]),
    (["ssc32", "--faults", "overheat=0@1"], ["overheat"]),
    (["dynamixel", "--scenario", "/nonexistent/s.yaml"], ["/nonexistent/s.yaml"]),
    (["dynamixel", "--plot", "out.txt"], ["--plot out.txt: matplotlib cannot write .txt"]),
    (["dynamixel", "--rate", "inf"], ["--rate", "inf"]),
    (["dynamixel", "--baud", "0"], ["--baud 0"]),
    (["dynamixel", "--position", "99999"], ["start position 99999", "0..4095"]),
    (["ssc32", "--position", "9000"], ["channel 0", "start position 9000", "500..2500"]),
    # A protocol for a bus that has none was ignored: said, since the user believes it another bus.
    (["maestro", "--protocol", "2"], ["--protocol 2", "maestro bus has no protocol"]),
    (["ssc32", "--protocol", "sts"], ["--protocol sts", "ssc32 bus has no protocol"]),
])
def test_cli_bad_input_is_one_error_line_and_exit_2(args, words, tmp_path):
    result = subprocess.run([sys.executable, "-m", "animatronic", "sim", *args, "--trace", str(tmp_path / "t.csv")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert all(w in lines[0] for w in words)
    assert result.stdout == "" and not (tmp_path / "t.csv").exists()


def test_trace_into_a_missing_directory_is_refused_before_anything_runs(tmp_path):
    result = subprocess.run([sys.executable, "-m", "animatronic", "sim", "ssc32", "--trace",
                             str(tmp_path / "missing" / "t.csv")], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.startswith("error: --trace ") and len(result.stderr.splitlines()) == 1


def test_present_rows_are_sampled_at_the_stream_rate():
    with start_sim("dynamixel", [SimServoSpec(id=1), SimServoSpec(id=2)], stream_rate_hz=50.0) as sim:
        time.sleep(0.5)
        rows = sim.trace_rows()
    for servo in (1, 2):
        times = np.array([t for t, s, c, _ in rows if s == servo and c == "present"])
        assert len(times) >= 10
        # Samples sit on the 20 ms grid (each taken at or just after its grid time).
        assert np.median(np.diff(times)) == pytest.approx(0.02, abs=0.005)


def test_plot_of_a_trace_is_written_atomically(tmp_path):
    rows = [(0.01 * i, 1, "present", 2048 + 5 * i) for i in range(50)] + [(0.0, 1, "goal", 2300)]
    out = tmp_path / "p.png"
    plot_trace(rows, out)
    assert out.read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ConfigError):
        plot_trace([(0.0, 1, "ping", 0)], tmp_path / "empty.png")
    assert sorted(os.listdir(tmp_path)) == ["p.png"]


def test_scenario_file_pushes_a_limp_servo_and_sets_hard_stops(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "servos:\n"
        "  - {id: 1, model: XL330-M288-T, position: 2048}\n"
        "  - {id: 2, model: XL330-M288-T, position: 2048, hard_stops: [1800, 2300]}\n"
        "events:\n"
        "  - {at: 0.05, push: {id: 1, to: 1500, speed: 4000}}\n"
        "  - {at: 0.05, push: {id: 2, to: 3000, speed: 4000}}\n"
        "  - {at: 0.1, hard_stops: {id: 1, stops: [1600, 2500]}}\n")
    sc = load_scenario(scenario)
    sc.check_ids({1, 2}, str(scenario))
    with start_sim("dynamixel", sc.servos, events=sc.timed_actions()) as sim:
        while sim.now() < 0.5:
            time.sleep(0.02)
        assert sim.servo(1).present_position == 1600       # pushed, then caught by the new stop
        assert sim.servo(2).present_position == 2300


@pytest.mark.parametrize("text, words", [
    ("servos: [{id: 1, colour: red}]\n", ["servos[0]", "colour"]),
    ("servos: [{id: 1}]\nevents: [{at: 1, push: {id: 1}}]\n", ["events[0]", "push"]),
    ("events: [{at: -1, fault: brownout}]\n", ["events[0]", "at"]),
    ("events: [{at: 1, fault: explode, id: 1}]\n", ["events[0]", "explode"]),
    ("servos: [{id: 1, hard_stops: [9, 2]}]\n", ["servos[0]", "hard_stops"]),
    ("servos: [\n", ["s.yaml"]),
    ("kind: [dynamixel]\n", ["s.yaml", "kind"]),
    ("faults: 5\n", ["s.yaml", "faults", "5"]),
    ("servos: 5\n", ["s.yaml", "servos", "list"]),
    ("events: {at: 1}\n", ["s.yaml", "events", "list"]),
    ("events: [{at: .nan, fault: brownout}]\n", ["events[0]", "at", "finite"]),
    ("servos: [{id: 1}]\nevents: [{at: 1, push: {id: 1, to: .inf}}]\n", ["events[0]", "push.to", "finite"]),
    ("servos: [{id: 1}]\nevents: [{at: 1, push: {id: 1, to: 9, speed: .nan}}]\n", ["events[0]", "push.speed"]),
])
def test_bad_scenarios_name_the_file_and_entry(tmp_path, text, words):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_scenario_servos_default_to_the_model_of_their_bus(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("kind: maestro\nservos: [{id: 0, position: 6000}]\n")
    assert [s.model for s in load_scenario(path).servos] == ["hobby"]
    path.write_text("protocol: 1\nservos: [{id: 1}]\n")
    assert [s.model for s in load_scenario(path).servos] == ["AX-12A"]
    path.write_text("servos: [{id: 3}]\n")
    assert [s.model for s in load_scenario(path, kind="ssc32").servos] == ["hobby"]
    assert [s.model for s in load_scenario(path).servos] == ["XL330-M288-T"]


def test_scenario_event_naming_a_missing_servo(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("events: [{at: 1, fault: unplug, id: 5}]\n")
    with pytest.raises(ConfigError, match="events\\[0\\]: no servo 5"):
        load_scenario(path).check_ids({1}, str(path))


def test_trace_csv_round_trips(tmp_path):
    path = tmp_path / "t.csv"
    with start_sim("maestro", [SimServoSpec(id=3, model="hobby")], trace_path=path) as sim:
        import serial
        with serial.Serial(sim.port, timeout=0.5) as ser:
            ser.write(bytes([0x87, 3, 20, 0, 0x84, 3, 0x70, 0x2E + 2]))
            ser.write(bytes([0x90, 3]))
            assert len(ser.read(2)) == 2
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time_s", "servo", "command", "value"]
    assert [r[1:] for r in rows[1:] if r[2] != "present"] == [["3", "velocity", "20"], ["3", "goal", "6256"]]


def test_cli_simulates_the_servos_of_a_robot_file():
    from animatronic.paths import shipped
    from calib.robot import load_robot
    robot_path = shipped("robots", "dynamixel-head.yaml")
    robot = load_robot(robot_path)
    proc, path = start_cli("--robot", str(robot_path))
    try:
        port = sdk.PortHandler(path)
        assert port.openPort()
        ph = sdk.PacketHandler(2.0)
        for servo in robot.servos.values():
            assert ph.ping(port, servo.id)[1] == sdk.COMM_SUCCESS
            assert ph.read4ByteTxRx(port, servo.id, 132)[0] == servo.neutral      # starts at neutral
        port.closePort()
    finally:
        code, _, err = stop_cli(proc, signal.SIGTERM)
    assert code == 0, err


def test_trace_and_plot_that_cannot_be_written_are_config_errors(tmp_path):
    # The directory vanished while the simulator ran: one error line, not an OSError traceback.
    rows = [(0.0, 1, "goal", 2048), (0.01, 1, "present", 2048)]
    with pytest.raises(ConfigError, match="--trace .*gone.*cannot write"):
        write_trace_csv(rows, tmp_path / "gone" / "t.csv")
    with pytest.raises(ConfigError, match="--plot .*gone.*cannot write"):
        plot_trace(rows, tmp_path / "gone" / "t.png")
    assert os.listdir(tmp_path) == []
