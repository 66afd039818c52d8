"""The head's alignment worker (animatronic/head/aligner.py, docs/head.md): a recording the head
plays is aligned in one child process, started by the first and reused; its errors arrive as the
same error with the same message; it ends with the head however the head ends (closed mid-alignment,
SIGTERM, Ctrl-C to the whole process group, the parent killed outright), and no child is left.

No timing is asserted here (benchmarks/bench_serve.py --align measures what the worker is for: the
frames a speaking utterance keeps while a queued recording is aligned)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from animatronic import Head
from animatronic.errors import ConfigError, TimingError
from test_serve import assert_safe_trace, read_event

pytest.importorskip("pocketsphinx")
pytestmark = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")

SHORT = "Maybe Bob may bump my blue map."
LONG = ("The quick brown fox jumps over the lazy dog. Peter Piper picked a peck of pickled peppers. "
        "A big black bug bit a big black bear, and the big black bear bled blood. My mother makes "
        "marvellous lemon pie every Monday morning. Bobby brought a basket of purple plums to the "
        "picnic by the pond.")
WRONG = "Good morning everybody, how are you?"
#: How long a process that must end is given to be gone (a liveness bound, not a speed target).
GONE_S = 20.0


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """Festival English: a short recording (~2 s) and a long one (~20 s, aligned in seconds)."""
    from animatronic.tts.festival import synthesize
    tmp = tmp_path_factory.mktemp("recordings")
    short, long_ = str(tmp / "short.wav"), str(tmp / "long.wav")
    synthesize(SHORT, lang="en", wav_path=short)
    synthesize(LONG, lang="en", wav_path=long_)
    return short, long_


def open_head(**kw) -> Head:
    return Head.open(port="sim", audio=False, lang="en", log=lambda s: None, **kw)


def stat(pid: int) -> tuple[str, int] | None:
    """(state, parent pid) of a live process; None once it is gone or a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except FileNotFoundError:
        return None
    return None if fields[0] in "ZX" else (fields[0], int(fields[1]))


def children(pid: int) -> list[int]:
    """The live processes whose parent is `pid`."""
    found = []
    for name in os.listdir("/proc"):
        if name.isdigit() and (s := stat(int(name))) is not None and s[1] == pid:
            found.append(int(name))
    return found


def wait_gone(pid: int, timeout: float = GONE_S) -> bool:
    deadline = time.monotonic() + timeout
    while stat(pid) is not None:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_recordings_are_aligned_in_one_worker_process_reused_and_planned_as_in_process(recordings, syllable):
    from animatronic.resolver import resolve
    short, _ = recordings
    with open_head() as head:
        assert head.planner.aligner.pids() == []          # started by the first recording, not at open
        timing = head.play(syllable, lang="it", wait=False)
        assert timing.prepared.resolved_in == os.getpid()  # a timing file is read in the head itself
        first = head.play(wav=short, text=SHORT, wait=False)
        queued = head.play(wav=short, text=SHORT, wait=False)
        worker = first.prepared.resolved_in
        assert worker != os.getpid() and queued.prepared.resolved_in == worker
        assert head.planner.aligner.pids() == [worker]
        assert stat(worker)[1] == os.getpid()               # the head's own child
        # what the worker sent back plans to the very goals the same request resolved here gives
        request = head.planner.request(short, ("audio",), "en", transcript=SHORT)
        here = resolve(request, params=head.planner.for_lang("en")[0], note=lambda line: None,
                       audio_path=os.path.join(first.prepared.tmpdir, "here.wav"))
        assert np.array_equal(head.planner.plan(here, "en"), first.prepared.goals)
        for u in (timing, first, queued):
            assert u.wait(timeout=60).state == "finished"
    assert wait_gone(worker, 0.0), "the worker outlived the head"


def test_an_error_in_the_worker_is_the_same_error_with_the_same_message(recordings, tmp_path):
    from animatronic.resolver import Request, resolve
    short, _ = recordings
    noise = tmp_path / "noise.wav"
    noise.write_bytes(b"RIFF\x24\x00\x00\x00WAVEfmt " + bytes(40))   # a WAV header with no audio
    cases = [(short, WRONG), (str(noise), SHORT)]
    expected = []
    for wav, text in cases:
        with pytest.raises(Exception) as here:
            resolve(Request(wav, ("audio",), lang="en", transcript=text, named="field"),
                    note=lambda line: None, audio_path=str(tmp_path / "out.wav"))
        assert isinstance(here.value, TimingError), here.value
        expected.append(here.value)
    with open_head() as head:
        for (wav, text), want in zip(cases, expected):
            with pytest.raises(Exception) as got:
                head.play(wav=wav, text=text)
            assert type(got.value) is type(want) and str(got.value) == str(want)
        worker = head.planner.aligner.pids()
        assert len(worker) == 1                      # an error costs the request, not the worker
        assert head.play(wav=short, text=SHORT).result.state == "finished"
        assert head.planner.aligner.pids() == worker


def test_closing_the_head_mid_alignment_drops_it_ends_the_worker_and_rests(recordings):
    from test_head import assert_safe_trace as assert_safe_head_trace
    from test_head import remember
    short, long_ = recordings
    head = open_head()
    sim = remember(head)
    head.play(wav=short, text=SHORT)                 # the worker up, so the long one is mid-alignment
    worker = head.planner.aligner.pids()[0]
    submitted, outcome = threading.Event(), {}
    resolve = head.planner.aligner.resolve

    def resolve_marked(*args):
        submitted.set()
        return resolve(*args)

    head.planner.aligner.resolve = resolve_marked

    def play():
        try:
            outcome["result"] = head.play(wav=long_, text=LONG, wait=False)
        except BaseException as e:  # noqa: BLE001 - judged below
            outcome["error"] = e

    t = threading.Thread(target=play)
    t.start()
    assert submitted.wait(30)
    time.sleep(0.2)                                  # in the worker (a 20 s recording takes seconds)
    head.close()
    t.join(30)
    assert not t.is_alive()
    error = outcome.get("error")
    assert isinstance(error, ConfigError) and str(error) == "the head is closed", outcome
    assert stat(worker) is None                      # gone when close returned: not left to time
    assert not [p for p in children(os.getpid()) if p == worker]
    assert_safe_head_trace(head, sim)


PARENT = """
import sys, threading, time
from animatronic.head.aligner import Aligner
from animatronic.resolver import Request
if __name__ == "__main__":
    aligner = Aligner()
    request = Request(sys.argv[1], ("audio",), lang="en", transcript=sys.argv[2], named="field")
    threading.Thread(target=aligner.resolve, args=(request, sys.argv[3]), daemon=True).start()
    while not aligner.pids():
        time.sleep(0.01)
    print(aligner.pids()[0], flush=True)
    time.sleep(120)
"""


def test_the_worker_does_not_outlive_a_parent_killed_outright(recordings, tmp_path):
    """Killed mid-alignment, it ends then, not when the alignment is done: the WAV an MP3 is
    decoded into once it is aligned (resolver._aligned) is never written."""
    soundfile = pytest.importorskip("soundfile")
    _, long_ = recordings
    x, rate = soundfile.read(long_, dtype="float32")
    mp3, out = tmp_path / "long.mp3", tmp_path / "out.wav"
    soundfile.write(mp3, np.concatenate([x, x]), rate, subtype="MPEG_LAYER_III")   # ~40 s
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    parent = subprocess.Popen([sys.executable, str(script), str(mp3), f"{LONG} {LONG}", str(out)],
                              stdout=subprocess.PIPE, text=True)
    try:
        worker = int(parent.stdout.readline())
        assert stat(worker)[1] == parent.pid
        time.sleep(0.5)                              # mid-alignment
    finally:
        parent.kill()                                # SIGKILL: no handler, no close
        parent.wait(30)
    assert wait_gone(worker), "the worker outlived its killed parent"
    assert not out.exists(), "the worker went on aligning for a parent that was gone"


def start_serve(tmp_path) -> subprocess.Popen:
    """`animatronic serve --lang en` in a process group of its own, as a terminal runs it."""
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "serve", "--port", "sim",
                             "--no-audio", "--lang", "en", "--trace", str(tmp_path / "trace.csv")],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    for line in proc.stderr:
        if line.strip() == b"ready":
            return proc
    raise AssertionError("serve exited before ready")


def serve_until(proc, holder, rid, name) -> None:
    while True:
        e = read_event(proc.stdout.fileno(), holder, 60)
        if e["id"] == rid and e["event"] in (name, "error", "fault"):
            assert e["event"] == name, e
            return


def spawned(pid: int) -> list[int]:
    """The children of `pid` that are alignment workers."""
    found = []
    for child in children(pid):
        with open(f"/proc/{child}/cmdline", "rb") as f:
            if b"animatronic.alignworker" in f.read():
                found.append(child)
    return found


@pytest.mark.parametrize("how, code", [("sigterm", 143), ("ctrl-c", 130)])
def test_serve_stopped_mid_alignment_leaves_no_child_and_ends_at_neutral(recordings, tmp_path, how, code):
    """SIGTERM to serve alone; Ctrl-C as a terminal sends it, SIGINT to the whole process group
    (the worker ignores it: closing the head ends it)."""
    short, long_ = recordings
    proc = start_serve(tmp_path)

    class Holder:
        buffer = b""

    try:
        send = lambda r: (proc.stdin.write(json.dumps(r).encode() + b"\n"), proc.stdin.flush())  # noqa: E731
        send({"id": 1, "op": "play", "wav": short, "text": SHORT})
        serve_until(proc, Holder, 1, "queued")
        send({"id": 2, "op": "play", "wav": long_, "text": LONG})
        time.sleep(0.5)                              # speaking 1 while 2 is aligned
        workers = spawned(proc.pid)
        assert workers, "no worker process"
        if how == "sigterm":
            proc.send_signal(signal.SIGTERM)
        else:
            os.killpg(proc.pid, signal.SIGINT)
        assert proc.wait(60) == code
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)
    stderr = proc.stderr.read().decode()
    assert "Traceback" not in stderr, stderr
    assert "does not answer" not in stderr, stderr
    for pid in workers:
        assert wait_gone(pid), f"{pid} outlived serve: {stderr}"
    assert_safe_trace(str(tmp_path / "trace.csv"))
