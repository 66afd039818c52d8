"""`animatronic serve` as a user runs it: a subprocess on the simulator, spoken to in JSON lines
over stdin/stdout, a Unix socket and a loopback TCP port; what the servos received is read back
from its `--trace` (docs/cli.md, Trace CSV)."""

from __future__ import annotations

import csv
import json
import os
import select
import signal
import socket
import subprocess
import sys
import time

import pytest

from animatronic.paths import shipped
from calib.robot import load_robot
from simtrace import goal_jumps

ROBOT = load_robot(shipped("robots", "dynamixel-head.yaml"))


class Serve:
    """A running `animatronic serve --port sim`; lines in on stdin, events out on stdout."""

    def __init__(self, tmp_path, *args: str, port: str = "sim") -> None:
        self.trace = str(tmp_path / "trace.csv")
        trace = ["--trace", self.trace] if port == "sim" else []
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "animatronic", "serve", "--port", port, "--no-audio", *trace, *args],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.stderr: list[str] = []
        self.buffer = b""
        while True:                          # `ready` once the head is homed
            line = self.proc.stderr.readline().decode()
            assert line, f"serve exited before ready: {''.join(self.stderr)}"
            self.stderr.append(line)
            if line.strip() == "ready":
                break

    def listening(self) -> str:
        return next(l.split("listening on ", 1)[1].strip() for l in self.stderr if "listening on" in l)

    def send(self, *requests) -> None:
        for r in requests:
            self.proc.stdin.write((r if isinstance(r, str) else json.dumps(r)).encode() + b"\n")
        self.proc.stdin.flush()

    def event(self, timeout: float = 30.0) -> dict:
        return read_event(self.proc.stdout.fileno(), self, timeout)

    def until(self, rid, name: str, timeout: float = 30.0) -> list[dict]:
        """Events up to and including `name` for `rid`."""
        seen = []
        while True:
            e = self.event(timeout)
            seen.append(e)
            if e["id"] == rid and e["event"] == name:
                return seen
            assert e["event"] != "fault" or name == "fault", f"unexpected fault: {e}"

    def finish(self, timeout: float = 30.0) -> int:
        self.proc.stdin.close()
        rc = self.proc.wait(timeout)
        self.stderr.append(self.proc.stderr.read().decode())
        return rc


def read_event(fd: int, holder, timeout: float) -> dict:
    deadline = time.monotonic() + timeout
    while b"\n" not in holder.buffer:
        ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
        assert ready, f"no event in {timeout} s"
        chunk = os.read(fd, 65536)
        assert chunk, "stream closed"
        holder.buffer += chunk
    line, holder.buffer = holder.buffer.split(b"\n", 1)
    return json.loads(line)


class Conn:
    def __init__(self, sock: socket.socket) -> None:
        self.sock, self.buffer = sock, b""

    def send(self, *requests) -> None:
        self.sock.sendall(b"".join(json.dumps(r).encode() + b"\n" for r in requests))

    def event(self, timeout: float = 30.0) -> dict:
        return read_event(self.sock.fileno(), self, timeout)

    until = Serve.until


def trace_rows(path: str) -> list[tuple[float, int, str, float]]:
    with open(path, newline="") as f:
        return [(float(r["time_s"]), int(r["servo"]), r["command"], float(r["value"]))
                for r in csv.DictReader(f)]


def trace_goals(path: str) -> dict[int, list[int]]:
    goals: dict[int, list[int]] = {s.id: [] for s in ROBOT.servos.values()}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["command"] == "goal" and int(row["servo"]) in goals:
                goals[int(row["servo"])].append(int(row["value"]))
    return goals


def assert_safe_trace(path: str, skip=()) -> None:
    """Within the limits, never faster than the speed limit, the last goal at neutral."""
    for servo in ROBOT.servos.values():
        values = trace_goals(path)[servo.id]
        assert values, f"{servo.name}: no goal"
        lo, hi = servo.limits
        assert lo <= min(values) and max(values) <= hi, f"{servo.name}: a goal outside the limits"
        if servo.max_speed:
            step = max(1, int(servo.max_speed / ROBOT.rate_hz))
            jumps = goal_jumps(trace_rows(path), servo.id, step, ROBOT.rate_hz)
            assert not jumps, f"{servo.name}: a jump: {jumps}"
        if servo.id not in skip:
            assert values[-1] == servo.neutral, f"{servo.name} not at neutral"


def test_stdin_round_trip_queue_order_and_bad_lines(tmp_path, syllable):
    serve = Serve(tmp_path)
    serve.send({"id": 1, "op": "say", "text": "Ciao!"},
               "this is not json",
               {"id": "x", "op": "dance"},
               {"id": 2, "op": "play", "timings": syllable},
               {"id": 3, "op": "say", "text": "  "},
               {"id": 4, "op": "play", "timings": str(tmp_path / "missing.lab")},
               {"id": 5, "op": "say", "text": "Ciao", "speed": "fast"},
               {"id": 6, "op": "say", "txt": "Ciao"},
               [1, 2],
               {"op": "status"},
               {"id": 7, "op": "play", "timings": syllable},
               {"id": 8, "op": "status"})
    events = serve.until(7, "finished")
    replies = [(e["id"], e["event"]) for e in events]
    # Replies to the requests come in request order; the utterances speak in queue order.
    assert [r for r in replies if r[1] not in ("started", "finished")] == [
        (1, "queued"), (None, "error"), ("x", "error"), (2, "queued"), (3, "error"), (4, "error"),
        (5, "error"), (6, "error"), (None, "error"), (None, "error"), (7, "queued"), (8, "status")]
    assert [r for r in replies if r[1] == "started"] == [(1, "started"), (2, "started"), (7, "started")]
    messages = {e["id"]: e.get("message") for e in events if e["event"] == "error"}
    assert messages[3] == "text: nothing to say"
    assert messages[4].endswith("missing.lab: cannot read: No such file or directory")
    assert messages[5] == "say: 'speed' must be a number"
    assert messages[6].startswith("say: unknown field 'txt'")
    assert messages["x"].startswith("request: unknown op 'dance'")
    status = next(e for e in events if e["event"] == "status")
    # Nothing has finished yet (1 speaks for longer than the requests take to read): 1 is speaking
    # or still queued (its synthesis takes ~10 ms, its audio ~0.5 s), then 2 and 7 in order.
    waiting = ([status["current"]] if status["current"] is not None else []) + status["queued"]
    assert waiting == [1, 2, 7] and status["state"] in ("preparing", "speaking")
    started = {e["id"]: e for e in events if e["event"] == "started"}
    assert started[1]["latency_s"] > started[1]["tts_s"] > 0
    finished = {e["id"]: e for e in events if e["event"] == "finished"}
    # 0.4 s at 100 Hz: frames 0..40, each sent or (on a loaded machine) skipped.
    assert [finished[k]["frames"] + finished[k]["skipped"] for k in (2, 7)] == [41, 41]
    assert serve.finish() == 0                 # end of stdin: quit once the queue is spoken
    assert_safe_trace(serve.trace)


def test_barge_in_over_a_unix_socket_and_a_vanishing_client(tmp_path, syllable):
    path = str(tmp_path / "head.sock")
    serve = Serve(tmp_path, "--socket", path)
    assert oct(os.stat(path).st_mode & 0o777) == "0o600"
    a = Conn(socket.socket(socket.AF_UNIX))
    a.sock.connect(path)
    a.send({"id": "long", "op": "say", "text": "Il papà mangia una mela buona, e la mamma una pera."},
           {"id": "next", "op": "play", "timings": syllable})
    a.until("long", "started")
    time.sleep(0.5)
    a.send({"id": "cut", "op": "stop"})
    events = a.until("next", "finished")
    kinds = [(e["id"], e["event"]) for e in events]
    assert ("cut", "stopped") in kinds and ("long", "stopped") in kinds
    assert kinds.index(("long", "stopped")) < kinds.index(("next", "started"))
    assert next(e for e in events if e["event"] == "stopped" and e["id"] == "cut")["cut"] == "long"
    # A client that goes away mid-utterance: the head finishes it and rests at neutral.
    a.send({"id": "orphan", "op": "play", "timings": syllable})
    a.until("orphan", "started")
    a.sock.close()
    b = Conn(socket.socket(socket.AF_UNIX))
    b.sock.connect(path)
    for _ in range(100):
        b.send({"id": "s", "op": "status"})
        status = b.until("s", "status")[-1]
        if status["state"] == "idle":
            break
        time.sleep(0.05)
    assert status["spoken"] == 2 and status["state"] == "idle"
    b.send({"id": "q", "op": "quit"})
    assert b.until("q", "finished")[-1]["op"] == "quit"
    assert serve.finish() == 0
    assert not os.path.exists(path)
    assert_safe_trace(serve.trace)


def test_tcp_is_loopback_only_unless_asked(tmp_path, syllable):
    r = subprocess.run([sys.executable, "-m", "animatronic", "serve", "--port", "sim",
                        "--listen", "0.0.0.0:0"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.startswith("error: --listen: 0.0.0.0 is not a loopback")
    serve = Serve(tmp_path, "--listen", "0")
    host, port = serve.listening().rsplit(":", 1)
    assert host == "127.0.0.1"
    c = Conn(socket.create_connection((host, int(port))))
    c.send({"id": 1, "op": "play", "timings": syllable, "no_audio": True}, {"id": 2, "op": "status"})
    events = c.until(1, "finished")
    assert [e["event"] for e in events if e["id"] == 1] == ["queued", "started", "finished"]
    c.send({"id": 3, "op": "quit"})
    c.until(3, "finished")
    assert serve.finish() == 0


def test_servo_unplugged_mid_utterance_then_reset(tmp_path, syllable):
    serve = Serve(tmp_path, "--sim-faults", "seed=1,unplug=3@1.0")
    serve.send({"id": 1, "op": "say", "text": "Il papà mangia una mela buona, e la mamma una pera."})
    fault = serve.until(1, "fault")[-1]
    assert fault["servo"] == "lower_lip" and "lower_lip" in fault["message"]
    serve.send({"id": 2, "op": "say", "text": "Ciao"}, {"id": 3, "op": "status"})
    refused = serve.until(2, "error")[-1]
    assert "reset" in refused["message"]
    assert serve.until(3, "status")[-1]["state"] == "fault"
    serve.send({"id": 4, "op": "reset"}, {"id": 5, "op": "status"})
    assert serve.until(4, "finished")[-1]["op"] == "reset"
    assert serve.until(5, "status")[-1]["state"] == "idle"
    serve.send({"id": 6, "op": "quit"})
    assert serve.finish() == 0


def test_a_servo_unplugged_while_the_head_rests_is_reported_at_once(tmp_path):
    # Nobody is speaking: the fault is the head's own, told to every client with id null.
    serve = Serve(tmp_path, "--sim-faults", "unplug=2@1.5")
    t0 = time.monotonic()
    fault = serve.event(timeout=20)
    assert fault["event"] == "fault" and fault["id"] is None, fault
    assert fault["servo"] == "upper_lip" and "upper_lip" in fault["message"], fault
    assert time.monotonic() - t0 < 10
    serve.send({"id": 1, "op": "status"}, {"id": 2, "op": "say", "text": "Ciao"})
    assert serve.until(1, "status")[-1]["state"] == "fault"
    assert "reset" in serve.until(2, "error")[-1]["message"]
    serve.send({"id": 3, "op": "reset"}, {"id": 4, "op": "status"})
    assert serve.until(3, "finished")[-1]["op"] == "reset"
    assert serve.until(4, "status")[-1]["state"] == "idle"
    serve.send({"id": 5, "op": "quit"})
    assert serve.finish() == 0


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_signal_mid_utterance_ends_at_neutral(tmp_path, sig, code):
    serve = Serve(tmp_path)
    serve.send({"id": 1, "op": "say", "text": "Il papà mangia una mela buona, e la mamma una pera."})
    serve.until(1, "started")
    time.sleep(0.5)
    serve.proc.send_signal(sig)
    assert serve.proc.wait(30) == code
    stderr = serve.proc.stderr.read().decode()
    assert stderr.splitlines()[-1].startswith("error: interrupted"), stderr
    assert "does not answer" not in stderr, stderr      # every servo was brought to rest
    assert_safe_trace(serve.trace)


def test_soak_short(tmp_path, syllable):
    """Forty requests in a row, every one answered, every goal safe. On this project's shared
    2-core machines a stall can still starve the simulator's thread until a servo misses its
    replies: that is then a fault, rightly, and must end as one (the fault event naming the servo,
    everything after it answered `stopped`, the other servos at neutral)."""
    n = 40
    serve = Serve(tmp_path)
    serve.send(*({"id": k, "op": "play", "timings": syllable, "no_audio": True} for k in range(n)))
    ends: dict[int, dict] = {}
    while len(ends) < n:
        e = serve.event(timeout=60)
        if e["event"] in ("finished", "stopped", "fault", "error"):
            assert e["id"] not in ends, f"request {e['id']} answered twice"
            ends[e["id"]] = e
    kinds = [ends[k]["event"] for k in range(n)]
    faulted = [k for k in range(n) if kinds[k] == "fault"]
    if not faulted:
        assert kinds == ["finished"] * n
        assert all(e["frames"] + e["skipped"] == 41 for e in ends.values())
    else:
        (k,) = faulted
        assert kinds == ["finished"] * k + ["fault"] + ["stopped"] * (n - k - 1)
        assert ends[k]["servo"] in {s.name for s in ROBOT.servos.values()}
    assert serve.finish() == (1 if faulted else 0)
    gone = {s.id for s in ROBOT.servos.values() if faulted and s.name == ends[faulted[0]]["servo"]}
    assert_safe_trace(serve.trace, skip=gone)
    with open(serve.trace, newline="") as f:
        marks = [r for r in csv.DictReader(f) if r["command"] == "voice_start"]
    assert len(marks) == (faulted[0] + 1 if faulted else n)   # each utterance's time zero is marked
