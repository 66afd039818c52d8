"""A head that stays on (docs/head.md), on the simulator: latency, gaps, barge-in, and a soak.

    python benchmarks/bench_serve.py [--repeat 5] [--requests 1000] [--plot OUT.png]
    python benchmarks/bench_serve.py --long [--repeat 10]   # a 400-word reply against one sentence
    python benchmarks/bench_serve.py --align [--repeat 3] [--lang it]   # aligned while one speaks

1. `say` latency: with the head open (`animatronic.Head`, in-process simulator, no audio), the time
   from `say()` to the first frame sent, split into synthesis (`tts_s`), plan + shaping (`plan_s`)
   and the rest (queue hand-off, the player, frame 0's deadline). Baseline in the same run: the
   same sentences synthesised by Festival alone.
2. `play` latency: a one-syllable timing file, request to first frame.
3. Ten queued replies: the gap between one reply's last frame and the next one's first, in frame
   periods beyond the one period between any two frames.
4. Barge-in: `stop()` mid-sentence; the time until the last goal is at neutral (from the
   simulator's record of what it received), against the time the speed limits need for the way
   back from the pose at the cut.
5. Soak: `animatronic serve --no-audio` as its own process against `animatronic sim` in another
   (so the simulator's in-memory record is not counted), `--requests` one-syllable `play`s over
   stdin, four outstanding at a time: every request answered, every goal the simulator received
   within the limits and the speed limit, and the server's RSS from the 100th answer to the last.

6. `--align`: a short recording speaks while a ~20 s one, queued behind it, is aligned: the speaking
   one's frames skipped and late, and the longest stall of a 10 ms ticker thread in the head's
   process, with the alignment in the head's worker process (head/aligner.py) and, the baseline
   beside it, in the head's own process (what the head did before); the short one alone too; and
   the worker at the head's own priority (niceness 0; its default is NICENESS, 10).
   Then the first play's cost of the worker: a fresh head's first recording against its next
   ones, in a fresh process each, worker and in-process.

Prints `uptime` first: the machine's load changes every number here.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import select
import subprocess
import sys
import tempfile
import time

import numpy as np

SENTENCES = ["Ciao, come stai?", "Il papà mangia una mela buona.", "Oggi il mare è calmo.",
             "Va bene, a domani.", "Mi piace molto la musica.", "Dove vai stasera?",
             "La mamma prepara la pasta.", "Buongiorno a tutti.", "Che bella giornata!",
             "Parliamo di un libro."]
LONG = "Il papà mangia una mela buona, e la mamma mangia una pera matura."
SYLLABLE = "start,end,label\n0,0.06,#\n0.06,0.12,p\n0.12,0.24,a\n0.24,0.3,#\n"


def pct(values, q) -> float:
    return float(np.percentile(np.asarray(values), q))


def bench_say_latency(head, repeat: int) -> None:
    from animatronic.tts.festival import synthesize
    rows, baseline = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeat):
            text = SENTENCES[k % len(SENTENCES)]
            t0 = time.monotonic()
            synthesize(text, lang="it", wav_path=os.path.join(tmp, "b.wav"))
            baseline.append(time.monotonic() - t0)
            steps: dict = {}
            head.on_event = lambda uid, name, f: steps.update(f) if name == "started" else None
            r = head.say(text).result
            rows.append((r.latency_s, steps["tts_s"], steps["plan_s"]))
    lat, tts, plan = (np.array(c) for c in zip(*rows))
    rest = lat - tts - plan
    print(f"say -> first frame ({repeat} sentences): median {1000 * np.median(lat):.0f} ms, "
          f"max {1000 * lat.max():.0f} ms (target 350 ms)")
    print(f"  of which: synthesis {1000 * np.median(tts):.0f} ms, plan + shaping "
          f"{1000 * np.median(plan):.1f} ms, hand-off + player + frame 0 {1000 * np.median(rest):.1f} ms "
          f"(median; max {1000 * rest.max():.1f} ms)")
    print(f"  baseline, Festival alone on the same sentences: median {1000 * np.median(baseline):.0f} ms "
          f"-> latency / synthesis {np.median(lat) / np.median(baseline):.2f}")


def bench_play_latency(head, syllable: str, repeat: int) -> None:
    lat = [head.play(syllable, no_audio=True).result.latency_s for _ in range(repeat)]
    print(f"play -> first frame ({repeat} requests): median {1000 * np.median(lat):.1f} ms, "
          f"max {1000 * max(lat):.1f} ms (target 50 ms)")


def bench_gaps(head) -> None:
    done: dict = {}
    head.on_event = lambda uid, name, f: done.__setitem__(uid, f) if name == "finished" else None
    handles = [head.say(text, wait=False) for text in SENTENCES]
    for h in handles:
        r = h.wait(timeout=60)
        assert r.state == "finished", f"reply {h.id}: {r.state} {r.message}"
    period = 1.0 / head.robot.rate_hz
    gaps = [(done[b.id]["first_frame_at"] - done[a.id]["last_frame_at"]) / period - 1.0
            for a, b in zip(handles, handles[1:])]
    skipped = sum(h.result.skipped for h in handles)
    print(f"ten queued replies: gap beyond one period, in periods: max {max(gaps):.2f}, "
          f"median {np.median(gaps):.2f} (target <= 1); {skipped} frames skipped")


def bench_stop(head, repeat: int) -> None:
    session = head._session
    sim, stage, neutral = session.sim, session.stage, session.neutral
    excess, needed_all = [], []
    for k in range(repeat):
        u = head.say(LONG, wait=False)
        while u.first_frame_at is None:
            time.sleep(0.002)
        time.sleep(0.4 + 0.15 * k)
        t_stop = time.monotonic()
        head.stop()
        u.wait(timeout=10)
        rows = sim.trace_rows()
        # Trace time -> monotonic: the last voice_start row was recorded at the utterance's t0.
        t_voice = max(t for t, s, c, v in rows if c == "voice_start")
        offset = u.first_frame_at - t_voice
        goals = [(t + offset, s, int(v)) for t, s, c, v in rows if c == "goal"]
        ids = list(session.ids)
        pose = {i: None for i in ids}
        at_cut = None
        t_neutral = None
        for t, s, v in goals:
            if t <= t_stop:
                pose[s] = v
                continue
            if at_cut is None:
                at_cut = dict(pose)
            pose[s] = v
            if all(pose[i] == n for i, n in zip(ids, neutral)) and t_neutral is None:
                t_neutral = t
        assert at_cut is not None and t_neutral is not None, "no way back to neutral recorded"
        frames = max(math.ceil(abs(at_cut[i] - n) / step) for i, n, step in
                     zip(ids, neutral, stage.max_step) if math.isfinite(step))
        needed = (frames - 1) / session.rate_hz     # the first step can go at once, then one per period
        needed_all.append(needed)
        excess.append(t_neutral - t_stop - needed)
    print(f"stop -> last goal at neutral ({repeat} cuts): the speed limits need "
          f"{1000 * min(needed_all):.0f}-{1000 * max(needed_all):.0f} ms; the head takes that plus "
          f"median {1000 * np.median(excess):.1f} ms, max {1000 * max(excess):.1f} ms (target +50 ms)")

#: The body of a long reply: about 400 words of sentences (head/phrases.py cuts it into parts).
BODY = " ".join(([LONG] + SENTENCES) * 8)


def bench_long(head, repeat: int) -> None:
    """A 400-word reply's latency (request to first frame) against a one-sentence reply's, the
    same sentence the long one begins with, alternating in the same run; then what the first
    frame waited for before (the whole text synthesised and planned in one piece), and the
    joined plan against the one-piece plan of the same phones."""
    one, long_, words = [], [], 0
    for k in range(repeat):
        first = SENTENCES[k % len(SENTENCES)]
        text = f"{first} {BODY}"
        words = len(text.split())
        one.append(head.say(first).result.latency_s)
        time.sleep(0.5)      # at rest again, as before the sentence: no frame slot to wait for
        u = head.say(text, wait=False)
        while u.first_frame_at is None and not u.done:
            time.sleep(0.002)
        head.stop()
        assert u.wait(timeout=30).state == "stopped", u.result
        long_.append(u.result.latency_s)
        time.sleep(0.5)      # the part being prepared at the stop is given up: not the next one's wait
    one_ms, long_ms = 1000 * np.median(one), 1000 * np.median(long_)
    print(f"{words}-word reply -> first frame ({repeat} runs): median {long_ms:.0f} ms, max "
          f"{1000 * max(long_):.0f} ms; the one sentence it begins with: median {one_ms:.0f} ms "
          f"-> ratio {long_ms / one_ms:.2f} (target 1.5)")
    t0 = time.monotonic()
    whole = head.planner.say(text)
    whole.discard()
    print(f"  before (the whole text synthesised and planned first): {1000 * (time.monotonic() - t0):.0f} ms")
    bench_joins(head, text)


def bench_joins(head, text: str) -> None:
    """The reply prepared part by part (as the head does, without streaming it) against its
    phones planned and shaped in one piece: mm of the plan, device units of the goals, away
    from the joins (farther than 0.4 s, tests/test_head_long.py) and near them."""
    from animatronic.engine.model import plan
    from animatronic.head.phrases import split_reply
    from animatronic.shaping import shape
    from animatronic.trajectory import Trajectory
    reply = head.planner.reply(split_reply(text))
    try:
        while reply.prepare_next():
            pass
        assert reply.error is None, reply.error
        params, cal = head.planner.for_lang(None)
        rate = head.robot.rate_hz
        one = plan(reply.segments(), params, rate=rate)
        joined = reply.plan_mm()
        goals = np.concatenate([p.goals for p in reply.parts]).astype(float)
        motion = shape(one, reply.segments(), params, head.robot, cal)
        whole = motion.goals.astype(float)
        # Each part's stretch of the one-piece plan shaped alone, from where the one-piece
        # motion is at the frame before: what shaping a shorter utterance changes by itself.
        alone = np.concatenate([
            shape(Trajectory(np.arange(p.first, p.first + p.count) / rate,
                             one.values[p.first:p.first + p.count], params.channels),
                  [s for s in reply.segments() if p.first / rate <= s.start < (p.first + p.count) / rate],
                  params, head.robot, cal,
                  start=None if p.first == 0 else (motion.predicted[p.first - 1], whole[p.first - 1])).goals
            for p in reply.parts]).astype(float)
    finally:
        reply.discard()
    t = np.arange(len(joined)) / rate
    near = np.zeros(len(t), bool)
    for j in reply.joins():
        near |= np.abs(t - j / rate) <= 0.4
    mm = np.abs(joined - one.values).max(axis=1)
    units = np.abs(goals - whole).max(axis=1)
    print(f"  joined plan vs one-piece plan ({len(reply.parts)} parts, {len(reply.joins())} joins, "
          f"{len(t)} frames): max {mm[~near].max():.2e} mm away from the joins, {mm[near].max():.2e} mm "
          f"within 0.4 s of one (target 0.1 mm)")
    print(f"  shaped goals vs shaped in one piece: max {units[~near].max():.0f} units away from the "
          f"joins, {units[near].max():.0f} near them; median {np.median(units):.0f}")
    reach = [(p.count - p.changed_from) / rate for p in reply.parts[:-1] if p.changed_from is not None]
    print(f"  the next part's phones changed a part's goals from at most {max(reach):.2f} s before its "
          f"end (the next part is prepared from the part's first frame on; parts last "
          f"{min(p.count for p in reply.parts) / rate:.1f} s or more)")
    print(f"  each part's stretch of the one-piece plan shaped alone: max {np.abs(alone - whole).max():.0f} "
          f"units from the one-piece shaping, {np.abs(alone - goals).max():.0f} from the joined goals")


#: Per language: a short recording's text (~2 s) and a long one's (~20 s), spoken by Festival.
ALIGN_TEXTS = {
    "en": ("Hello there, my friend.",
           "The quick brown fox jumps over the lazy dog. Peter Piper picked a peck of pickled "
           "peppers. A big black bug bit a big black bear, and the big black bear bled blood. My "
           "mother makes marvellous lemon pie every Monday morning. Bobby brought a basket of "
           "purple plums to the picnic by the pond."),
    "it": ("Il papà mangia una mela.",
           "Il papà mangia una mela buona, e la mamma mangia una pera matura. Oggi il mare è calmo "
           "e la barca parte presto. Bruno porta il pane e il burro alla nonna, che abita in "
           "montagna. Mi piace molto la musica, soprattutto quando piove. Domani andiamo al mercato "
           "a comprare le patate, i pomodori e le mele."),
}


class InProcess:
    """The baseline: the head's alignments run in the calling thread, as before the worker."""

    def resolve(self, request, audio_path):
        from animatronic.alignworker import _resolve
        return _resolve(request, audio_path)

    def close(self) -> None:
        pass


class Ticker:
    """A thread that wakes every 10 ms and keeps the longest time between two wake-ups: how long
    the head's process left its other threads without the interpreter."""

    def __init__(self, period: float = 0.01) -> None:
        import threading
        self.period, self.longest, self._stop = period, 0.0, threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(self.period):
            now = time.monotonic()
            self.longest = max(self.longest, now - last - self.period)
            last = now

    def __enter__(self) -> "Ticker":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def bench_align_queued(repeat: int, lang: str) -> None:
    from animatronic import Head
    from animatronic.errors import FaultError
    from animatronic.head.aligner import Aligner
    from animatronic.tts.festival import synthesize
    with tempfile.TemporaryDirectory() as tmp:
        short, long_ = os.path.join(tmp, "short.wav"), os.path.join(tmp, "long.wav")
        short_text, long_text = ALIGN_TEXTS[lang]
        synthesize(short_text, lang=lang, wav_path=short)
        synthesize(long_text, lang=lang, wav_path=long_)
        for mode in ("alone", "in-process", "worker", "worker, not niced"):
            skipped, late, stalls, frames, align_s, faults = [], [], [], 0, [], 0
            with Head.open(port="sim", audio=False, lang=lang, log=lambda s: None) as head:
                if mode == "in-process":
                    head.planner.aligner = InProcess()
                elif mode == "worker, not niced":
                    head.planner.aligner = Aligner(niceness=0)
                head.play(wav=short, text=short_text)          # warm: the worker, the caches
                for _ in range(repeat):
                    try:
                        with Ticker() as ticker:
                            first = head.play(wav=short, text=short_text, wait=False)
                            if mode != "alone":
                                t0 = time.monotonic()
                                queued = head.play(wav=long_, text=long_text, wait=False)
                                align_s.append(time.monotonic() - t0)
                            r = first.wait(timeout=60)
                        if mode != "alone":
                            queued.cancel()
                        head.wait_idle(timeout=60)
                    except FaultError:
                        r = first.result
                    stalls.append(ticker.longest)
                    if r.state == "fault" or head.faulted:
                        # The stall starved the in-process simulator too: a servo missed its
                        # replies (the bus watchdog), the head went to rest and faulted.
                        faults += 1
                        head.reset()
                        continue
                    assert r.state == "finished", r
                    skipped.append(r.skipped)
                    late.append(r.late)
                    frames = r.frames + r.skipped
                workers = head.planner.aligner.pids() if mode.startswith("worker") else []
                memory = f"; the worker's RSS {rss_kib(workers[0]) / 1024:.0f} MiB" if workers else ""
            extra = "" if not align_s else f"; the queued one read + aligned in {np.median(align_s):.2f} s (median)"
            print(f"align while speaking [{lang}, {mode}] ({repeat} runs): {faults} faulted; frames skipped "
                  f"of {frames}: {skipped} ({100 * np.mean(skipped or [0]) / max(frames, 1):.0f} %), late {late}; ticker's "
                  f"longest stall: median {1000 * np.median(stalls):.0f} ms, max {1000 * max(stalls):.0f} ms{extra}{memory}")
        # The worker's first-play cost: a fresh head's first recording against its next ones, in a
        # fresh process each (so the in-process baseline pays its imports as a fresh serve would).
        for mode in ("in-process", "worker"):
            firsts, laters = [], []
            for _ in range(repeat):
                out = subprocess.run([sys.executable, __file__, "--first-play", mode, short, lang],
                                     capture_output=True, text=True, check=True).stdout
                reads = json.loads(out.strip().splitlines()[-1])
                firsts.append(reads[0])
                laters.extend(reads[1:])
            print(f"first play of a recording [{lang}, {mode}] ({repeat} fresh processes): read + align "
                  f"{1000 * np.median(firsts):.0f} ms (median), then {1000 * np.median(laters):.0f} ms")


def first_play(mode: str, short: str, lang: str) -> None:
    """One fresh head: the read + align time of its first three plays of `short`, as JSON."""
    from animatronic import Head
    reads = []
    with Head.open(port="sim", audio=False, lang=lang, log=lambda s: None) as head:
        if mode == "in-process":
            head.planner.aligner = InProcess()
        for _ in range(3):
            u = head.play(wav=short, text=ALIGN_TEXTS[lang][0], wait=False, no_audio=True)
            reads.append(u.prepared.steps_s["read_s"])
            u.wait(timeout=60)
    print(json.dumps(reads))


def rss_kib(pid: int) -> int:
    with open(f"/proc/{pid}/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))


def bench_soak(n: int, syllable: str, tmp: str) -> None:
    from animatronic.paths import shipped
    from calib.robot import load_robot
    robot_path = shipped("robots", "dynamixel-head.yaml")
    robot = load_robot(robot_path)
    trace = os.path.join(tmp, "soak-trace.csv")
    sim = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", "--robot", robot_path,
                            "--trace", trace], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                           text=True)
    port = sim.stdout.readline().split("port: ", 1)[1].strip()
    serve = subprocess.Popen([sys.executable, "-m", "animatronic", "serve", "--robot", robot_path,
                              "--port", port, "--no-audio"], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    while serve.stderr.readline().strip() != b"ready":
        pass
    buffer, answered, sent, rss = b"", {}, 0, {}
    outstanding = 0
    t0 = time.monotonic()
    fd = serve.stdout.fileno()
    while len(answered) < n:
        while outstanding < 4 and sent < n:
            serve.stdin.write(json.dumps({"id": sent, "op": "play", "timings": syllable,
                                          "no_audio": True}).encode() + b"\n")
            sent += 1
            outstanding += 1
        serve.stdin.flush()
        ready, _, _ = select.select([fd], [], [], 30)
        assert ready, f"no answer for 30 s after {len(answered)} answers"
        buffer += os.read(fd, 65536)
        *lines, buffer = buffer.split(b"\n")
        for line in lines:
            e = json.loads(line)
            if e["event"] in ("fault", "error") and not any(a["event"] in ("fault", "error") for a in answered.values()):
                print(f"soak: first {e['event']} at answer {len(answered)}: {e['message']}")
            if e["event"] in ("finished", "stopped", "error", "fault"):
                answered[e["id"]] = e
                outstanding -= 1
                if len(answered) in (100, n):
                    rss[len(answered)] = rss_kib(serve.pid)
                if len(answered) % 100 == 0:
                    sys.stderr.write(f"\rsoak: {len(answered)} / {n} answered")
    sys.stderr.write("\n")
    wall = time.monotonic() - t0
    serve.stdin.close()
    rc = serve.wait(30)
    sim.send_signal(2)
    sim.wait(30)
    states = {}
    for e in answered.values():
        states[e["event"]] = states.get(e["event"], 0) + 1
    goals, outside, jumps, trips = trace_goals(trace, robot)
    frames = sum(e.get("frames", 0) for e in answered.values())
    skipped = sum(e.get("skipped", 0) for e in answered.values())
    print(f"soak: {n} play requests in {wall:.0f} s, {len(answered)} answered ({states}), serve exit {rc}; "
          f"{frames} frames sent, {skipped} skipped; goals received: "
          f"{sum(len(v) for v in goals.values())}, {outside} outside the limits, {jumps} faster than the speed limit, "
          f"{trips} watchdog trips (each lets one step be longer: see docs/hardware.md)")
    print(f"soak: server RSS {rss[100] / 1024:.1f} MiB at the 100th answer, {rss[n] / 1024:.1f} MiB at "
          f"the last: growth {(rss[n] - rss[100]) / 1024:+.2f} MiB (target < 5 MiB)")


def trace_goals(trace: str, robot) -> tuple[dict[int, list[int]], int, int, int]:
    """What the simulator's trace says the servos received: (goals per servo id, how many outside
    the limits, how many steps beyond one frame's speed limit, watchdog trips: goals that reached a
    servo late were refused, a stall)."""
    goals: dict[int, list[int]] = {s.id: [] for s in robot.servos.values()}
    trips = 0
    with open(trace) as f:
        next(f)
        for line in f:
            _, servo, command, value = line.rstrip("\n").split(",")
            if command == "goal" and int(servo) in goals:
                goals[int(servo)].append(int(float(value)))
            trips += command == "watchdog_expired"
    outside = jumps = 0
    for s in robot.servos.values():
        v = np.asarray(goals[s.id])
        outside += int(np.sum((v < s.limits[0]) | (v > s.limits[1])))
        if s.max_speed:
            jumps += int(np.sum(np.abs(np.diff(v)) > max(1, int(s.max_speed / robot.rate_hz))))
    return goals, outside, jumps, trips


def start_serve(args: list[str], stdin=subprocess.PIPE) -> tuple[subprocess.Popen, list[str]]:
    serve = subprocess.Popen([sys.executable, "-m", "animatronic", "serve", "--no-audio", *args],
                             stdin=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    lines = []
    while True:
        line = serve.stderr.readline().decode()
        if not line:
            raise SystemExit(f"serve ended before ready: {''.join(lines)}")
        lines.append(line)
        if line.strip() == "ready":
            return serve, lines


class Line:
    """Reads event lines from a socket-like object (plain or TLS)."""

    def __init__(self, sock) -> None:
        self.sock, self.buffer = sock, b""

    def send(self, obj: dict) -> None:
        self.sock.sendall(json.dumps(obj).encode() + b"\n")

    def event(self, timeout: float = 60.0) -> dict:
        self.sock.settimeout(timeout)
        while b"\n" not in self.buffer:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise SystemExit("the server closed a connection")
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return json.loads(line)


def bench_first_reply(runs: int, later: int) -> None:
    """A fresh server each run: the first `say` after `ready` against the later ones, each timed
    from the request's line sent to its `started` event read (the client's view)."""
    import socket
    first, rest = [], []
    for run in range(runs):
        serve, lines = start_serve(["--port", "sim", "--listen", "0"], stdin=subprocess.DEVNULL)
        host, port = next(l for l in lines if "listening on" in l).split("listening on ")[1].split()[0].rsplit(":", 1)
        c = Line(socket.create_connection((host, int(port))))
        for k in range(1 + later):
            text = SENTENCES[(run + k) % len(SENTENCES)]
            t0 = time.monotonic()
            c.send({"id": k, "op": "say", "text": text, "no_audio": True})
            while (e := c.event())["event"] != "started":
                pass
            (first if k == 0 else rest).append(time.monotonic() - t0)
            while (e := c.event())["event"] not in ("finished", "stopped", "error", "fault"):
                pass
        c.send({"id": "q", "op": "quit"})
        serve.wait(30)
    print(f"first reply after ready ({runs} fresh servers): median {1e3 * pct(first, 50):.0f} ms "
          f"(range {1e3 * min(first):.0f}-{1e3 * max(first):.0f}); later replies median "
          f"{1e3 * pct(rest, 50):.0f} ms; ratio {pct(first, 50) / pct(rest, 50):.2f} (target <= 1.5)")


def bench_soak_tls(n: int, clients: int, syllable: str, tmp: str) -> None:
    """`clients` TLS connections with a token, `n` requests in all, every tenth a `stop`; what the
    simulator received is read from its trace; the server's RSS from the 100th answer on."""
    import socket
    import ssl
    import threading
    from animatronic.paths import shipped
    from calib.robot import load_robot
    cert, key, token_file = (os.path.join(tmp, name) for name in ("cert.pem", "key.pem", "token"))
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key,
                    "-out", cert, "-days", "2", "-subj", "/CN=localhost",
                    "-addext", "subjectAltName=DNS:localhost"], check=True, capture_output=True)
    with open(token_file, "w") as f:
        f.write("bench-token-0123456789abcdef\n")
    os.chmod(token_file, 0o600)
    robot_path = shipped("robots", "dynamixel-head.yaml")
    robot = load_robot(robot_path)
    trace = os.path.join(tmp, "soak-tls-trace.csv")
    sim = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", "--robot", robot_path,
                            "--trace", trace], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    port_path = sim.stdout.readline().split("port: ", 1)[1].strip()
    serve, lines = start_serve(["--robot", robot_path, "--port", port_path, "--listen", "0",
                                "--token-file", token_file, "--tls-cert", cert, "--tls-key", key],
                               stdin=subprocess.DEVNULL)
    host, port = next(l for l in lines if "listening on" in l).split("listening on ")[1].split()[0].rsplit(":", 1)
    context = ssl.create_default_context(cafile=cert)
    answered: dict[tuple[int, int], str] = {}
    rss: dict[int, int] = {}
    faults: list[str] = []
    lock = threading.Lock()
    per_client = n // clients

    def client(c: int) -> None:
        conn = Line(context.wrap_socket(socket.create_connection((host, int(port))), server_hostname="localhost"))
        conn.send({"op": "hello", "token": "bench-token-0123456789abcdef"})
        assert conn.event()["event"] == "hello"
        pending: set[int] = set()
        for k in range(per_client):
            if k % 10 == 9:
                conn.send({"id": k, "op": "stop"})
            else:
                conn.send({"id": k, "op": "play", "timings": syllable, "no_audio": True})
            pending.add(k)
            while len(pending) >= 2 or (k == per_client - 1 and pending):
                e = conn.event()
                if e["event"] == "fault":
                    # A stall starved the simulator until a servo missed its replies: a real
                    # brain resets the head and goes on (the other clients' requests wait).
                    with lock:
                        faults.append(e.get("message", ""))
                    conn.send({"id": f"reset-{k}", "op": "reset"})
                if e["id"] in pending and e["event"] in ("finished", "stopped", "error", "fault"):
                    pending.discard(e["id"])
                    with lock:
                        answered[(c, e["id"])] = e["event"]
                        if len(answered) == 100:
                            rss[100] = rss_kib(serve.pid)
                        if len(answered) % 100 == 0:
                            sys.stderr.write(f"\rsoak-tls: {len(answered)} / {per_client * clients} answered")

    t0 = time.monotonic()
    threads = [threading.Thread(target=client, args=(c,)) for c in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    rss[len(answered)] = rss_kib(serve.pid)
    wall = time.monotonic() - t0
    sys.stderr.write("\n")
    serve.send_signal(15)
    serve.wait(30)
    sim.send_signal(2)
    sim.wait(30)
    goals, outside, jumps, _ = trace_goals(trace, robot)
    states: dict[str, int] = {}
    for state in answered.values():
        states[state] = states.get(state, 0) + 1
    last = max(rss)
    print(f"soak-tls: {clients} TLS clients, {per_client * clients} requests (every tenth a stop) in "
          f"{wall:.0f} s: {len(answered)} answered ({states}); goals received "
          f"{sum(len(v) for v in goals.values())}, {outside} outside the limits, {jumps} beyond one "
          f"speed step; server RSS {rss[100] / 1024:.1f} MiB at the 100th answer, "
          f"{rss[last] / 1024:.1f} MiB at the last: growth {(rss[last] - rss[100]) / 1024:+.2f} MiB (target < 5); "
          f"{len(faults)} faults (each reset by its client){': ' + faults[0] if faults else ''}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--requests", type=int, default=1000, help="soak requests (0: no soak)")
    ap.add_argument("--first", type=int, default=0, metavar="RUNS",
                    help="only: the first reply after ready, on RUNS fresh servers")
    ap.add_argument("--long", action="store_true",
                    help="only: a 400-word reply's latency against one sentence's, and its joins")
    ap.add_argument("--align", action="store_true",
                    help="only: a recording aligned while another speaks, worker vs in-process")
    ap.add_argument("--first-play", nargs=3, metavar=("MODE", "REC", "LANG"), help=argparse.SUPPRESS)
    ap.add_argument("--lang", default="en", choices=sorted(ALIGN_TEXTS), help="--align's language")
    ap.add_argument("--soak-tls", type=int, default=0, metavar="N",
                    help="only: N requests from 4 TLS clients with a token, every tenth a stop")
    args = ap.parse_args()
    if args.first_play:
        first_play(*args.first_play)
        return
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    if args.align:
        bench_align_queued(args.repeat, args.lang)
        return
    if args.first or args.soak_tls:
        with tempfile.TemporaryDirectory() as tmp:
            syllable = os.path.join(tmp, "pa.csv")
            with open(syllable, "w") as f:
                f.write(SYLLABLE)
            if args.first:
                bench_first_reply(args.first, later=4)
            if args.soak_tls:
                bench_soak_tls(args.soak_tls, 4, syllable, tmp)
        return
    from animatronic import Head
    with tempfile.TemporaryDirectory() as tmp:
        syllable = os.path.join(tmp, "pa.csv")
        with open(syllable, "w") as f:
            f.write(SYLLABLE)
        with Head.open(port="sim", audio=False, log=lambda s: None) as head:
            head.say("Ciao.")                     # warm-up: Festival's files in the page cache
            if args.long:
                bench_long(head, args.repeat)
                return
            bench_say_latency(head, args.repeat)
            bench_play_latency(head, syllable, args.repeat * 4)
            bench_gaps(head)
            bench_stop(head, args.repeat)
        if args.requests:
            bench_soak(args.requests, syllable, tmp)
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()
