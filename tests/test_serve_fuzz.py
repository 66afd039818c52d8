"""The protocol fuzzed over loopback: random bytes, random JSON, random requests, over-long lines,
floods, half-open connections and wrong tokens, against one `serve` on the simulator. The server
must answer every line it reads with well-formed events, never crash, never send a goal outside
the limits, and end at neutral. Bounded: a fixed number of examples, each a few connections."""

from __future__ import annotations

import json
import random
import socket
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from animatronic.serve.protocol import FIELDS
from test_serve import Serve, assert_safe_trace

TOKEN = "fuzz-token-0123456789abcdefghij"

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-2**40, 2**40) | st.floats(allow_nan=False)
    | st.text(max_size=30),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12)
# Text that Festival speaks quickly: a few syllables, sometimes empty.
speakable = st.text(alphabet="pamiue ,.", max_size=24)
ops = sorted(op for op in FIELDS if op != "quit")           # quit would end the fuzzed server


@st.composite
def requests(draw) -> bytes:
    op = draw(st.sampled_from(ops + ["nope"]))
    obj: dict = {"op": op}
    if draw(st.booleans()):
        obj["id"] = draw(st.integers(0, 99) | st.text(max_size=5) | json_values)
    fields = list(FIELDS.get(op, {})) + ["junk"]
    for key in draw(st.lists(st.sampled_from(fields), max_size=3, unique=True)):
        if key == "text":
            obj[key] = draw(speakable)
        elif key == "speed":
            obj[key] = draw(st.floats(0.1, 5) | st.integers(-3, 10))
        elif key == "timings":
            obj[key] = draw(st.sampled_from(["/nonexistent.csv", "/etc/passwd", ""]))
        elif key == "wav":
            obj[key] = draw(st.sampled_from(["/nonexistent.wav", "/etc/hostname"]))
        elif key == "lang":
            obj[key] = draw(st.sampled_from(["it", "en", "xx"]))
        elif key == "no_audio":
            obj[key] = True
        else:
            obj[key] = draw(json_values)
    return json.dumps(obj).encode() + b"\n"


chunks = st.one_of(
    st.binary(max_size=300).map(lambda b: b + b"\n"),                 # random bytes
    json_values.map(lambda v: json.dumps(v).encode() + b"\n"),        # random JSON
    requests(),
    st.integers(5_000, 40_000).map(lambda n: b"{" + b"a" * n + b"\n"),  # over --max-line
    st.just(b'{"id": 1, "op": "status"}\n' * 60),                     # a flood
    st.binary(min_size=1, max_size=50).filter(lambda b: b"\n" not in b),  # half a line, then gone
)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    token = tmp / "token"
    token.write_text(TOKEN)
    token.chmod(0o600)
    serve = Serve(tmp, "--listen", "0", "--token-file", str(token), "--max-line", "4096",
                  "--max-text", "40", "--max-queued", "2", "--idle-timeout", "5")
    yield serve
    if serve.proc.poll() is None:
        serve.proc.kill()


def address(serve: Serve) -> tuple[str, int]:
    host, port = serve.listening().split(" ")[0].rsplit(":", 1)
    return host, int(port)


def talk(serve: Serve, source: str, lines: list[bytes], authenticate: bool, token: str,
         half_close: bool) -> None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind((source, 0))
    sock.connect(address(serve))
    sock.settimeout(0.3)
    received = b""
    try:
        if authenticate:
            sock.sendall(json.dumps({"op": "hello", "token": token}).encode() + b"\n")
        for chunk in lines:
            sock.sendall(chunk)
        if half_close:
            sock.shutdown(socket.SHUT_WR)
        deadline = time.monotonic() + 0.6
        while time.monotonic() < deadline:
            try:
                data = sock.recv(65536)
            except socket.timeout:
                continue
            except ConnectionResetError:
                break
            if not data:
                break
            received += data
    except OSError:                    # (broken pipe, reset, not connected)
        pass                           # the server closed first (a wrong token, max_clients)
    finally:
        sock.close()
    for line in received.splitlines():
        if line:
            event = json.loads(line)   # every line the server sends is a well-formed event
            assert "event" in event and "id" in event, event
    assert serve.proc.poll() is None, "the server ended"


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(lines=st.lists(chunks, min_size=1, max_size=4), authenticate=st.booleans(),
       wrong=st.booleans(), half_close=st.booleans(), seed=st.integers(0, 2**16))
def test_fuzzed_sessions(server, lines, authenticate, wrong, half_close, seed):
    rng = random.Random(seed)
    # Wrong tokens come from addresses of their own, so that the slow-down they earn is theirs.
    source = f"127.0.{rng.randint(1, 250)}.{rng.randint(1, 250)}" if wrong or not authenticate \
        else "127.0.0.9"
    token = TOKEN + "x" if wrong else TOKEN
    talk(server, source, lines, authenticate, token, half_close)


def test_the_head_is_still_there_and_ends_at_rest(server):
    sock = socket.create_connection(address(server))
    f = sock.makefile("rwb")
    f.write(json.dumps({"op": "hello", "token": TOKEN}).encode() + b"\n")
    f.write(b'{"id": "s", "op": "stop", "flush": true}\n{"id": "st", "op": "status"}\n')
    f.flush()
    sock.settimeout(30)
    seen = []
    while not any(e.get("id") == "st" for e in seen):
        seen.append(json.loads(f.readline()))
    status = next(e for e in seen if e["id"] == "st")
    assert status["event"] == "status" and status["state"] != "closed", status
    if status["state"] == "fault":       # a fuzzed reset on a loaded machine may have faulted it
        f.write(b'{"id": "r", "op": "reset"}\n')
        f.flush()
    f.write(b'{"id": "q", "op": "quit"}\n')
    f.flush()
    while json.loads(f.readline()).get("id") != "q":
        pass
    assert server.finish() in (0, 1)
    log = "".join(server.stderr)
    assert "Traceback" not in log and "internal error" not in log, log
    assert_safe_trace(server.trace)
