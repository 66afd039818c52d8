"""`animatronic serve` across a network: the token and its `hello`, TLS, the per-client limits,
and stopping with clients connected. Each server is a real subprocess on the simulator; what the
servos received is read back from its trace."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import ssl
import subprocess
import sys
import time

import pytest

from animatronic.serve.access import FIRST_DELAY_S, MAX_DELAY_S, FailureLog, load_token, token_matches
from animatronic.errors import ConfigError
from test_serve import Conn, Serve, assert_safe_trace

TOKEN = "s3cret-token-for-the-tests-0123456789"
SENTENCE = "Il papà mangia una mela buona, e la mamma una pera."


@pytest.fixture
def token_file(tmp_path) -> str:
    path = tmp_path / "token"
    path.write_text(TOKEN + "\n")
    path.chmod(0o600)
    return str(path)


def connect(serve: Serve, source: str = "127.0.0.1") -> Conn:
    host, port = serve.listening().split(" ")[0].rsplit(":", 1)
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind((source, 0))                 # a loopback address of its own: its own failure count
    sock.connect((host, int(port)))
    return Conn(sock)


def closed(conn: Conn, timeout: float = 10.0) -> bool:
    """True once the server closed the connection (EOF), with nothing else left to read."""
    conn.sock.settimeout(timeout)
    rest = conn.buffer
    while True:
        try:
            chunk = conn.sock.recv(65536)
        except (ConnectionResetError, socket.timeout):
            return False
        if not chunk:
            return not rest.strip()
        rest += chunk


class TLSConn(Conn):
    """Events read through the TLS layer (Conn reads the raw descriptor)."""

    def event(self, timeout: float = 30.0) -> dict:
        deadline = time.monotonic() + timeout
        while b"\n" not in self.buffer:
            self.sock.settimeout(max(0.01, deadline - time.monotonic()))
            chunk = self.sock.recv(65536)
            assert chunk, "stream closed"
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return json.loads(line)


def hello(conn: Conn, token: str = TOKEN) -> dict:
    conn.send({"op": "hello", "token": token})
    return conn.event()


def run_serve(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "animatronic", "serve", "--port", "sim", "--no-audio",
                           *args], capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL,
                          env=env)


# ---- options -------------------------------------------------------------------------------

def test_a_reachable_listener_needs_a_token(tmp_path, token_file):
    r = run_serve("--listen", "0.0.0.0:0")
    assert r.returncode == 2 and r.stderr.startswith("error: --listen: 0.0.0.0 is not a loopback")
    assert "--token-file" in r.stderr and len(r.stderr.splitlines()) == 1
    r = run_serve("--listen", "0.0.0.0:0", "--allow-remote")
    assert r.returncode == 2 and r.stderr.startswith("error: --allow-remote: ") and "token" in r.stderr
    short = tmp_path / "short"
    short.write_text("abc\n")
    r = run_serve("--listen", "0", "--token-file", str(short))
    assert r.returncode == 2 and r.stderr.startswith(f"error: --token-file: {short}: the token has 3")
    r = run_serve("--listen", "0", "--token-file", str(tmp_path / "absent"))
    assert r.returncode == 2 and r.stderr.startswith("error: --token-file: ") and "absent" in r.stderr
    r = run_serve("--listen", "0", "--tls-cert", token_file)
    assert r.returncode == 2 and r.stderr.startswith("error: --tls-cert and --tls-key: give both")
    r = run_serve("--listen", "0", "--tls-cert", token_file, "--tls-key", token_file)
    assert r.returncode == 2 and r.stderr.startswith("error: --tls-cert/--tls-key: ")
    r = run_serve("--max-clients", "0")
    assert r.returncode == 2 and r.stderr.startswith("error: --max-clients: 0 is not a valid limit")
    assert "Traceback" not in r.stderr


def test_token_file_read_by_others_is_warned_about(tmp_path):
    path = tmp_path / "token"
    path.write_text(TOKEN)
    path.chmod(0o644)
    warnings: list[str] = []
    assert load_token(str(path), warn=warnings.append) == TOKEN
    assert warnings and "chmod 600" in warnings[0]
    assert load_token(None, environ={"ANIMATRONIC_SERVE_TOKEN": f" {TOKEN}\n"}) == TOKEN
    assert load_token(None, environ={}) is None
    with pytest.raises(ConfigError, match="ANIMATRONIC_SERVE_TOKEN: the token is empty"):
        load_token(None, environ={"ANIMATRONIC_SERVE_TOKEN": "  "})


def test_token_comparison():
    assert token_matches(TOKEN, TOKEN)
    assert not token_matches(TOKEN, TOKEN[:-1]) and not token_matches(TOKEN, TOKEN + "x")
    assert not token_matches(TOKEN, None) and not token_matches(TOKEN, 12)
    assert not token_matches("é" * 16, "e" * 16)


def test_wrong_tokens_wait_longer_and_longer_and_add_up():
    now = [100.0]
    log = FailureLog(clock=lambda: now[0])
    assert log.wait("a") == 0.0
    waits = []
    for _ in range(8):
        log.failed("a")
        waits.append(log.wait("a"))
    # Each failure adds its own delay to the one still pending: many connections at once
    # guess no faster than one.
    steps = [min(MAX_DELAY_S, FIRST_DELAY_S * 2 ** k) for k in range(8)]
    assert waits == pytest.approx([sum(steps[:k + 1]) for k in range(8)])
    assert log.wait("b") == 0.0                          # another address is not slowed
    now[0] += waits[-1]
    assert log.wait("a") == 0.0
    log.failed("a")
    assert log.wait("a") == MAX_DELAY_S                  # the count goes on: 9th failure
    log.succeeded("a")
    assert log.wait("a") == 0.0
    log.failed("a")
    now[0] += 10_000                                     # a failure long ago is forgotten
    log.failed("a")
    assert log.wait("a") == FIRST_DELAY_S


# ---- the handshake -------------------------------------------------------------------------

def test_hello_first_or_the_connection_is_closed(tmp_path, token_file, syllable):
    serve = Serve(tmp_path, "--listen", "0", "--token-file", token_file)
    c = connect(serve, "127.0.0.2")
    c.send({"id": 1, "op": "play", "timings": syllable, "no_audio": True})
    e = c.event()
    assert e["event"] == "error" and e["message"].startswith("hello: the first line must be")
    assert closed(c)
    c = connect(serve, "127.0.0.3")
    e = hello(c, TOKEN + "x")
    assert e == {"id": None, "event": "error", "message": "hello: wrong token; closing"}
    assert closed(c)
    c = connect(serve, "127.0.0.4")
    c.send({"id": "h", "op": "hello", "token": TOKEN})
    assert c.event() == {"id": "h", "event": "hello", "robot": "dynamixel-head"}
    c.send({"id": 1, "op": "play", "timings": syllable, "no_audio": True})
    assert [e["event"] for e in c.until(1, "finished") if e["id"] == 1] == ["queued", "started", "finished"]
    c.send({"id": 2, "op": "quit"})
    c.until(2, "finished")
    assert serve.finish() == 0
    log = "".join(serve.stderr)
    assert "serve: no hello from 127.0.0.2 (1 in a row)" in log
    assert "serve: a wrong token from 127.0.0.3 (1 in a row)" in log
    assert TOKEN not in log and "Traceback" not in log
    assert_safe_trace(serve.trace)


def test_the_stdin_client_and_a_socket_with_a_token(tmp_path, token_file, syllable):
    path = str(tmp_path / "head.sock")
    serve = Serve(tmp_path, "--socket", path, "--token-file", token_file)
    assert os.stat(path).st_mode & 0o777 == 0o600
    c = Conn(socket.socket(socket.AF_UNIX, socket.SOCK_STREAM))
    c.sock.connect(path)
    c.send({"id": 1, "op": "status"})
    assert c.event()["message"].startswith("hello: the first line must be")
    c = Conn(socket.socket(socket.AF_UNIX, socket.SOCK_STREAM))
    c.sock.connect(path)
    assert hello(c)["event"] == "hello"
    c.send({"id": 1, "op": "status"})
    assert c.event()["event"] == "status"
    serve.send({"id": 2, "op": "status"})          # stdin is the operator's own: no hello
    assert serve.until(2, "status")[-1]["state"] == "idle"
    serve.send({"id": 3, "op": "quit"})
    assert serve.finish() == 0


# ---- TLS -----------------------------------------------------------------------------------

@pytest.fixture
def certificate(tmp_path) -> tuple[str, str]:
    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed (it makes the test's self-signed certificate)")
    cert, key = str(tmp_path / "cert.pem"), str(tmp_path / "key.pem")
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key,
                    "-out", cert, "-days", "2", "-subj", "/CN=localhost",
                    "-addext", "subjectAltName=DNS:localhost,IP:127.0.0.1"],
                   check=True, capture_output=True)
    return cert, key


def test_tls_carries_the_hello_and_the_speech(tmp_path, token_file, certificate, syllable):
    cert, key = certificate
    serve = Serve(tmp_path, "--listen", "0", "--token-file", token_file, "--tls-cert", cert,
                  "--tls-key", key)
    assert serve.listening().endswith("(TLS)")
    host, port = serve.listening().split(" ")[0].rsplit(":", 1)
    # A client in clear gets nothing it can read, and the server logs one line, no traceback.
    plain = socket.create_connection((host, int(port)))
    plain.sendall(json.dumps({"op": "hello", "token": TOKEN}).encode() + b"\n")
    plain.settimeout(10)
    try:
        data = plain.recv(65536)
    except (ConnectionResetError, socket.timeout):
        data = b""
    assert b"hello" not in data and b"robot" not in data
    plain.close()
    context = ssl.create_default_context(cafile=cert)     # the client trusts this one certificate
    c = TLSConn(context.wrap_socket(socket.create_connection((host, int(port))), server_hostname="localhost"))
    assert c.sock.version() in ("TLSv1.2", "TLSv1.3")
    assert hello(c)["event"] == "hello"
    c.send({"id": 1, "op": "play", "timings": syllable, "no_audio": True})
    assert c.until(1, "finished")[-1]["frames"] > 0
    c.send({"id": 2, "op": "quit"})
    c.until(2, "finished")
    assert serve.finish() == 0
    assert "Traceback" not in "".join(serve.stderr)


# ---- limits --------------------------------------------------------------------------------

def test_each_limit_is_refused_by_name_and_the_others_go_on(tmp_path, syllable):
    serve = Serve(tmp_path, "--listen", "0", "--max-text", "40", "--max-queued", "2",
                  "--max-clients", "2", "--max-line", "2000", "--idle-timeout", "3")
    a, b = connect(serve), connect(serve)
    b.send({"id": 7, "op": "play", "timings": syllable, "no_audio": True})
    time.sleep(0.3)
    third = connect(serve)
    e = third.event()
    assert e["event"] == "error" and e["message"].startswith("max_clients: 2 clients are connected")
    assert closed(third)
    a.send({"id": 1, "op": "say", "text": "x" * 41})
    assert a.event()["message"].startswith("max_text: say: the text has 41 characters")
    a.send({"id": 2, "op": "status", "pad": "y" * 3000})
    assert a.event()["message"].startswith("max_line: a line longer than 2000 bytes")
    # The connection goes on after an over-long line: the next request is served.
    a.send({"id": 3, "op": "say", "text": SENTENCE[:40]})
    a.until(3, "started")
    a.send(*({"id": k, "op": "play", "timings": syllable, "no_audio": True} for k in (4, 5, 6)))
    events = a.until(6, "error")
    assert events[-1]["message"].startswith("max_queued: play: 2 utterances of this client")
    assert [e["event"] for e in events if e["id"] in (4, 5)] == ["queued", "queued"]
    # Another client's queue is its own; a client waiting for its speech is not idle.
    assert b.until(7, "finished")
    a.until(5, "finished")
    # Silent for longer than the idle timeout, nothing of its own to wait for: told, then closed.
    e = b.event(timeout=10)
    assert e["event"] == "error" and e["message"].startswith("idle_timeout: nothing received for 3 s")
    assert closed(b)
    serve.send({"id": 8, "op": "quit"})
    serve.until(8, "finished")
    assert serve.finish() == 0
    assert_safe_trace(serve.trace)


# ---- stopping with clients connected --------------------------------------------------------

@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_stop_signal_with_clients_connected(tmp_path, syllable, sig, code):
    serve = Serve(tmp_path, "--listen", "0")
    a, idle = connect(serve), connect(serve)
    a.send({"id": 1, "op": "say", "text": SENTENCE},
           {"id": 2, "op": "play", "timings": syllable, "no_audio": True})
    a.until(1, "started")
    time.sleep(0.4)
    serve.proc.send_signal(sig)
    events = a.until(None, "closing")
    ends = {e["id"]: e["event"] for e in events if e["event"] in ("stopped", "finished")}
    assert ends == {1: "stopped", 2: "stopped"}, events
    assert events[-1]["reason"] == signal.Signals(sig).name
    assert idle.until(None, "closing")[-1]["message"].startswith("the head is going away")
    assert closed(a) and closed(idle)
    assert serve.proc.wait(30) == code
    stderr = "".join(serve.stderr) + serve.proc.stderr.read().decode()
    assert "Traceback" not in stderr and "CancelledError" not in stderr, stderr
    assert stderr.splitlines()[-1].startswith("error: interrupted"), stderr
    assert_safe_trace(serve.trace)


# ---- speech from a remote brain ------------------------------------------------------------

def test_play_takes_the_audio_inline(tmp_path, token_file):
    """A client on another machine sends its TTS reply's bytes (`audio_base64`) with the text, or
    with its timings inline (`timings_text`): aligned or read, played, finished; the head's copies
    are gone once the utterance ended; bad audio is one error naming the field."""
    import base64
    import glob
    import tempfile

    pytest.importorskip("pocketsphinx")
    soundfile = pytest.importorskip("soundfile")
    if shutil.which("festival") is None:
        pytest.skip("festival not installed")
    from animatronic.tts.festival import synthesize
    text = "Maybe Bob may bump my blue map."
    truth = synthesize(text, lang="en", wav_path=tmp_path / "reply.wav")
    x, rate = soundfile.read(tmp_path / "reply.wav", dtype="float32")
    soundfile.write(tmp_path / "reply.mp3", x, rate, subtype="MPEG_LAYER_III")
    wav64 = base64.b64encode((tmp_path / "reply.wav").read_bytes()).decode()
    mp3_64 = base64.b64encode((tmp_path / "reply.mp3").read_bytes()).decode()
    csv = "start,end,label\n" + "".join(f"{s.start:.3f},{s.end:.3f},{s.label}\n" for s in truth)
    leftovers = lambda: set(glob.glob(os.path.join(tempfile.gettempdir(), "animatronic-serve-*")))
    before = leftovers()

    serve = Serve(tmp_path, "--listen", "0", "--token-file", token_file, "--lang", "en",
                  "--max-audio", str(len(base64.b64decode(wav64)) + 10))
    c = connect(serve)
    assert hello(c)["event"] == "hello"
    c.send({"id": 1, "op": "play", "audio_base64": wav64, "text": text, "no_audio": True})
    done = c.until(1, "finished", timeout=60)[-1]
    assert abs(done["frames"] - truth[-1].end * 100) < 10      # as long as the recording
    c.send({"id": 2, "op": "play", "audio_base64": mp3_64, "timings_text": csv, "no_audio": True})
    assert c.until(2, "finished", timeout=60)[-1]["frames"] > 0
    refusals = {
        3: ({"audio_base64": "not base64!!", "text": text}, "audio_base64: not base64"),
        4: ({"audio_base64": base64.b64encode(b"hello, not audio").decode(), "text": text},
            "audio_base64: not WAV, FLAC, OGG or MP3 audio"),
        5: ({"audio_base64": base64.b64encode(b"RIFF" + b"\0" * 200_000).decode(), "text": text},
            "max_audio: play: audio_base64 holds"),
        6: ({"audio_base64": wav64, "wav": "/x.wav", "text": text}, "play: audio_base64 or wav, not both"),
        7: ({"audio_base64": wav64, "text": "Good morning everybody, how are you today?"},
            "audio_base64"),
    }
    for rid, (fields, message) in refusals.items():
        c.send({"id": rid, "op": "play", "no_audio": True, **fields})
        e = c.until(rid, "error", timeout=60)[-1]
        assert e["message"].startswith(message) or (rid == 7 and message in e["message"]), e
        assert "animatronic-serve-" not in e["message"], e          # never the head's own copy
    c.send({"id": 8, "op": "quit"})
    c.until(8, "finished")
    assert serve.finish() == 0
    assert leftovers() == before                                  # every inline copy removed


def test_the_limits_defaults_in_help_are_numbers_the_option_takes():
    """`serve --help` shows each limit's default as a value the option accepts (an int option
    printed with %g, `1.67772e+07`, is neither the default nor a valid --max-line)."""
    import argparse
    import re

    from animatronic.serve.limits import OPTIONS, Limits, add_arguments, from_args
    p = argparse.ArgumentParser()
    add_arguments(p)
    text = " ".join(p.format_help().split())
    for option, name in (("--max-line", "max_line"), ("--max-audio", "max_audio"),
                         ("--max-text", "max_text"), ("--max-clients", "max_clients")):
        helptext = re.escape(f"{option} N {OPTIONS[option][1]} (default ")
        shown = re.search(helptext + r"([^):]+)", text).group(1)
        args = p.parse_args([option, shown])
        assert getattr(from_args(args), name) == getattr(Limits(), name), (option, shown)
