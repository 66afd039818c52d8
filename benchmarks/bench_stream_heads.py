"""Streaming to each bus-servo head on the simulator, side by side: late frames, period jitter, CPU.

    python3 benchmarks/bench_stream_heads.py [--heads dynamixel,feetech] [--rate 100] [--seconds 5]
                                             [--repeat 3]

For each round (`--repeat`), in turn: the scheduler loop alone sending nothing (the baseline: what
the OS does to the period), then a synthetic `--seconds`-long trajectory (bench_stream.py's
syllable-rate motion) streamed at `--rate` through `--port sim` to each shipped head
(config/robots/<head>-head.yaml: five XL330 at 1 Mbaud, five STS3215 at 1 Mbaud), telemetry on.
Interleaving the heads inside each round keeps a change of machine load from favouring one.
Prints per head the frames late and skipped (sum over rounds, and the best round), the period
jitter p50/p99 (median over rounds), its p99 against the baseline's, the streaming thread's CPU
per second of speech, and the telemetry counters; and the load average at the start and the end.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def stream_once(head: str, rate: float, seconds: float) -> dict:
    from bench_stream import synthetic_trajectory
    from animatronic.paths import shipped
    from animatronic.simbus import open_robot_bus
    from animatronic.stream.session import RobotSession, unshaped
    from calib.robot import load_robot
    from calib.transmission import Calibration

    robot = dataclasses.replace(load_robot(shipped("robots", f"{head}-head.yaml")), rate_hz=rate)
    cal = Calibration(robot)
    traj = synthetic_trajectory(seconds, rate, robot.channels)
    with RobotSession(robot, cal, opener=open_robot_bus, port="sim", log=lambda s: None) as session:
        result = session.stream(unshaped(traj, cal, robot), status=False)
    s = result.stats
    p50, p99 = s.period_jitter_ms()
    return dict(late=s.late, skipped=s.skipped, sent=s.frames_sent, total=s.frames_total, p50=p50,
                p99=p99, cpu=100 * s.cpu_s / (s.frames_total / rate), telemetry=result.telemetry)


def main(argv: list[str] | None = None) -> int:
    from bench_stream import clock_alone
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--heads", default="dynamixel,feetech")
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    heads = args.heads.split(",")
    load_start = os.getloadavg()[0]
    runs: dict[str, list[dict]] = {h: [] for h in heads + ["baseline"]}
    for k in range(args.repeat):
        runs["baseline"].append(clock_alone(args.seconds, args.rate))
        for head in heads:
            runs[head].append(stream_once(head, args.rate, args.seconds))
            r = runs[head][-1]
            sys.stderr.write(f"round {k + 1} {head}: {r['late']} late, {r['skipped']} skipped, "
                             f"p99 {r['p99']:.3f} ms\n")
    base_p99 = float(np.median([b["p99"] for b in runs["baseline"]]))
    print(f"{args.repeat} rounds of {args.seconds:g} s at {args.rate:g} Hz per head (--port sim, "
          f"1 Mbaud, telemetry on, no audio); baseline: the loop sending nothing, each round\n")
    print("| head | frames | late (sum / best round) | skipped (sum / best) | p50 ms | p99 ms | "
          "p99 / baseline | CPU %/s | telemetry (last round) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for head in heads + ["baseline"]:
        rs = runs[head]
        frames = sum(r.get("total", r.get("sent", 0) + r.get("skipped", 0)) for r in rs)
        late = [r["late"] for r in rs]
        skipped = [r["skipped"] for r in rs]
        p50 = float(np.median([r["p50"] for r in rs]))
        p99 = float(np.median([r["p99"] for r in rs]))
        ratio = p99 / base_p99 if base_p99 > 0 else float("inf")
        cpu = float(np.median([r["cpu"] for r in rs]))
        tel = ", ".join(f"{k} {v}" for k, v in rs[-1].get("telemetry", {}).items()) or "-"
        print(f"| {head} | {frames} | {sum(late)} / {min(late)} | {sum(skipped)} / {min(skipped)} | "
              f"{p50:.3f} | {p99:.3f} | {ratio:.1f} | {cpu:.1f} | {tel} |")
    print(f"\nload average (1 min) {load_start:.2f} at the start, {os.getloadavg()[0]:.2f} at the end, "
          f"on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
