"""A head that stays on (docs/head.md), on the simulator: latency, gaps, barge-in, and a soak.

    python benchmarks/bench_serve.py [--repeat 5] [--requests 1000] [--plot OUT.png]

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
    goals: dict[int, list[int]] = {s.id: [] for s in robot.servos.values()}
    trips = 0          # watchdog trips: goals that reached a servo late were refused (a stall)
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
    frames = sum(e.get("frames", 0) for e in answered.values())
    skipped = sum(e.get("skipped", 0) for e in answered.values())
    print(f"soak: {n} play requests in {wall:.0f} s, {len(answered)} answered ({states}), serve exit {rc}; "
          f"{frames} frames sent, {skipped} skipped; goals received: "
          f"{sum(len(v) for v in goals.values())}, {outside} outside the limits, {jumps} faster than the speed limit, "
          f"{trips} watchdog trips (each lets one step be longer: see docs/hardware.md)")
    print(f"soak: server RSS {rss[100] / 1024:.1f} MiB at the 100th answer, {rss[n] / 1024:.1f} MiB at "
          f"the last: growth {(rss[n] - rss[100]) / 1024:+.2f} MiB (target < 5 MiB)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--requests", type=int, default=1000, help="soak requests (0: no soak)")
    args = ap.parse_args()
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    from animatronic import Head
    with tempfile.TemporaryDirectory() as tmp:
        syllable = os.path.join(tmp, "pa.csv")
        with open(syllable, "w") as f:
            f.write(SYLLABLE)
        with Head.open(port="sim", audio=False, log=lambda s: None) as head:
            head.say("Ciao.")                     # warm-up: Festival's files in the page cache
            bench_say_latency(head, args.repeat)
            bench_play_latency(head, syllable, args.repeat * 4)
            bench_gaps(head)
            bench_stop(head, args.repeat)
        if args.requests:
            bench_soak(args.requests, syllable, tmp)
    print("load:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()
