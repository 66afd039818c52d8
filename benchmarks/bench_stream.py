"""Streaming benchmark on the simulator: period jitter, say-to-first-frame latency, CPU per speech second.

    python3 benchmarks/bench_stream.py [--seconds 5] [--repeat 3] [--plot OUT.png]

1. Streams a synthetic `--seconds`-long trajectory to the shipped five-servo Dynamixel head on
   `--port sim` at 50, 100 and 200 Hz and prints frames sent, late and skipped frames, the period
   jitter p50/p99 (|actual send period - nominal|) and the streaming thread's CPU time per second
   of speech (the in-process simulator's own CPU is not counted: on hardware it is the servos';
   the whole process's is printed beside it), and the lateness of the last and the worst frame
   against its absolute deadline (no drift: the last frame is as punctual as the others).
   Beside each rate, in the same run and just before it, the baseline: the same scheduler loop
   with nothing sent (what the OS alone does to the period), and the stream's p99 as a multiple of
   the baseline's; the load average at the start and the end says what the machine was doing.
2. Runs `animatronic say "Ciao, come stai?" --no-audio` as a fresh process `--repeat` times (after
   one warm-up run) and prints the time from spawning the process to the first frame
   (CLOCK_MONOTONIC is system-wide, so the child's first-frame timestamp compares with the parent's
   spawn time), and the part of it spent before `say` itself started (interpreter + imports):
   once with the bytecode cached, as an installed package has it, and once compiling every
   module as PYTHONDONTWRITEBYTECODE=1 does.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import subprocess
import sys
import time

import numpy as np


def synthetic_trajectory(seconds: float, rate: float, channels):
    from animatronic.trajectory import Trajectory
    t = np.arange(int(seconds * rate) + 1) / rate
    values = np.zeros((len(t), len(channels)))
    for c, name in enumerate(channels):
        # Syllable-rate motion (4-6 Hz) of a few mm: what speech asks of a jaw.
        values[:, c] = 4.0 * (1 - np.cos(2 * np.pi * (4 + c * 0.4) * t)) * (1 if name != "LW" else -0.5)
    return Trajectory(t, values, tuple(channels))


def bench_rates(seconds: float, rates=(50.0, 100.0, 200.0)) -> list[dict]:
    from animatronic.paths import shipped
    from animatronic.stream.session import RobotSession, unshaped
    from animatronic.simbus import open_robot_bus
    from calib.robot import load_robot
    from calib.transmission import Calibration

    base = load_robot(shipped("robots", "dynamixel-head.yaml"))
    rows = []
    for rate in rates:
        robot = dataclasses.replace(base, rate_hz=rate)
        cal = Calibration(robot)
        traj = synthetic_trajectory(seconds, rate, robot.channels)
        baseline = clock_alone(seconds, rate)          # same run, same rate, just before the stream
        with RobotSession(robot, cal, opener=open_robot_bus, port="sim", log=lambda s: None) as session:
            cpu0 = time.process_time()
            # The plan as it is (no shaping): the stream itself is what is measured.
            result = session.stream(unshaped(traj, cal, robot), status=False)
            process_cpu = time.process_time() - cpu0
        s = result.stats
        t = np.asarray(s.send_times)
        k = np.asarray(s.sent_frames)
        lateness = (t - (t[0] - k[0] / rate + k / rate)) * 1000   # vs the absolute deadlines
        p50, p99 = s.period_jitter_ms()
        rows.append(dict(rate=rate, sent=s.frames_sent, total=s.frames_total, late=s.late,
                         skipped=s.skipped, p50=p50, p99=p99,
                         cpu=100 * s.cpu_s / (s.frames_total / rate),
                         cpu_all=100 * process_cpu / (s.frames_total / rate),
                         last_ms=float(lateness[-1]), max_ms=float(lateness.max()),
                         telemetry=result.telemetry, jitter=_jitter(s), baseline=baseline))
    return rows


def clock_alone(seconds: float, rate: float) -> dict:
    """The scheduler with nothing to send: what the OS alone does to the period (the baseline)."""
    from animatronic.stream.scheduler import run_frames
    s = run_frames(int(seconds * rate) + 1, rate, lambda k, budget: None)
    p50, p99 = s.period_jitter_ms()
    return dict(rate=rate, sent=s.frames_sent, late=s.late, skipped=s.skipped, p50=p50, p99=p99,
                cpu=100 * s.cpu_s / seconds)


def measure_stream(seconds: float, rates=(50.0, 100.0, 200.0)) -> dict:
    """Stream and baseline per rate, with the 1-minute load average before and after them."""
    load_start = os.getloadavg()[0]
    rows = bench_rates(seconds, rates)
    return dict(rows=rows, load_start=load_start, load_end=os.getloadavg()[0], cores=os.cpu_count())


def _jitter(stats) -> np.ndarray:
    t = np.asarray(stats.send_times)
    k = np.asarray(stats.sent_frames)
    ok = np.diff(k) == 1
    return (np.diff(t)[ok] - 1 / stats.rate_hz) * 1000


def bench_say(repeat: int, env: dict[str, str]) -> list[tuple[float, float]]:
    out = []
    for _ in range(repeat):
        spawn = time.monotonic()
        proc = subprocess.run([sys.executable, "-m", "animatronic", "say", "Ciao, come stai?",
                               "--no-audio"], capture_output=True, text=True, env=dict(env, ANIMATRONIC_STAMP="1"))
        if proc.returncode != 0:
            raise SystemExit(f"say failed: {proc.stderr.strip()}")
        m = re.search(r"first frame (\d+) ms after the command started \(monotonic ([\d.]+)\)",
                      proc.stderr)
        if not m:
            raise SystemExit(f"no first-frame line in: {proc.stderr}")
        in_run_ms, first = float(m.group(1)), float(m.group(2))
        total_ms = 1000 * (first - spawn)
        out.append((total_ms, total_ms - in_run_ms))
    return out


def say_environments(cache_dir: str) -> list[tuple[str, dict[str, str]]]:
    """An installed package has its bytecode cached; PYTHONDONTWRITEBYTECODE (set in some dev
    shells) makes every run compile every project module again. Measure both, say which is which."""
    cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    cached["PYTHONPYCACHEPREFIX"] = cache_dir          # keeps the source tree clean
    compiled = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    compiled.pop("PYTHONPYCACHEPREFIX", None)
    return [("bytecode cached (as installed)", cached),
            ("no bytecode cache (PYTHONDONTWRITEBYTECODE=1)", compiled)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--plot", help="histogram of period deviations per rate (PNG)")
    args = ap.parse_args()

    run = measure_stream(args.seconds)
    rows = run["rows"]
    print(f"stream of {args.seconds:g} s to 5 simulated XL330 servos (--port sim, 1 Mbaud, no audio); "
          f"baseline: the same loop sending nothing, run just before each stream")
    print(f"{'rate':>6} {'sent':>6} {'late':>5} {'skip':>5} {'p50 ms':>8} {'p99 ms':>8} | "
          f"{'base late':>9} {'skip':>5} {'p50 ms':>8} {'p99 ms':>8} | {'p99/base':>8} "
          f"{'CPU %/s':>8} {'+sim':>6} {'last ms':>8} {'max ms':>7}  telemetry")
    for r in rows:
        b = r["baseline"]
        tel = ", ".join(f"{k} {v}" for k, v in r["telemetry"].items())
        ratio = r["p99"] / b["p99"] if b["p99"] > 0 else float("inf")
        print(f"{r['rate']:6.0f} {r['sent']:6d} {r['late']:5d} {r['skipped']:5d} {r['p50']:8.3f} "
              f"{r['p99']:8.3f} | {b['late']:9d} {b['skipped']:5d} {b['p50']:8.3f} {b['p99']:8.3f} | "
              f"{ratio:8.1f} {r['cpu']:8.1f} {r['cpu_all']:6.1f} {r['last_ms']:8.3f} "
              f"{r['max_ms']:7.3f}  {tel}")
    print("CPU %/s: the streaming thread's CPU per second of speech; +sim: the whole process, the"
          " in-process simulator included; last/max ms: the last frame's and the worst frame's"
          " lateness against frame 0's send time + k/rate (a drift would grow 'last').")
    print(f"load average (1 min) {run['load_start']:.2f} at the start, {run['load_end']:.2f} at the end, "
          f"on {run['cores']} cores")
    import tempfile
    with tempfile.TemporaryDirectory(prefix="bench-say-pyc-") as cache_dir:
        for label, env in say_environments(cache_dir):
            bench_say(1, env)                              # warm-up (writes the bytecode cache)
            say = bench_say(args.repeat, env)
            totals = [t for t, _ in say]
            print(f"say 'Ciao, come stai?' -> first frame, {label}: median "
                  f"{np.median(totals):.0f} ms (runs: {', '.join(f'{t:.0f}' for t in totals)} ms; "
                  f"of which interpreter + imports before say ran: median "
                  f"{np.median([s for _, s in say]):.0f} ms)")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(8, 4))
        for r in rows:
            ax.hist(r["jitter"], bins=60, histtype="step", label=f"{r['rate']:.0f} Hz")
        ax.set_xlabel("send period - nominal (ms)")
        ax.set_ylabel("frames")
        ax.set_yscale("log")
        ax.set_title("Streaming period deviation on the simulator")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)


if __name__ == "__main__":
    main()
