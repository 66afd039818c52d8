"""Closure benchmark (docs/performance.md): do lips close on the simulated robot, with and without shaping?

    python3 benchmarks/bench_closure.py [--heads dynamixel,maestro,ssc32,feetech,pca9685] [--speeds 1,1.5,2]
                                        [--texts it,en] [--repeat 2] [--solve-repeat 5] [--solve-only]

For each text (simrun.py's Italian paragraph; an English one as dense in /p b m/), Festival's timing at
each speed, each shipped head (config/robots/) and shaping off and on:

1. streams the utterance through `--port sim` in real time (the session, driver and simulator code
   of `say`, no audio, same clock) and reads the simulator's trace back on the voice clock: the
   bilabials the servos closed (lip aperture ULO + LLO <= 0.5 mm inside the acoustic segment), best
   of `--repeat` runs, the tracking RMSE (achieved vs the calibrated plan, mm) and, with shaping,
   the model fidelity (predicted vs achieved, mm; on the progress line also at the constant delay
   within +/- 20 ms that fits best, and that delay);
2. times the shaping stage per second of speech (best of `--solve-repeat`) beside a baseline measured
   in the same run: the engine's `plan()` of the same utterance, and `shape(..., enabled=False)`.

Progress on stderr; the Markdown tables (for docs/performance.md) on stdout, with the machine's load.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def progress(text: str) -> None:
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def best_time(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def timings(text: str, lang: str, speeds: list[float]) -> dict[float, list]:
    from animatronic.tts.festival import synthesize
    tmp = tempfile.mkdtemp(prefix="bench-closure-")
    return {s: synthesize(text, lang=lang, speed=s, wav_path=os.path.join(tmp, f"{s}.wav")) for s in speeds}


def measure(head: str, lang: str, speed: float, segments, shaping: bool, repeat: int) -> dict:
    """Best of `repeat` streams through the simulator (most bilabials closed)."""
    from animatronic.simrun import best_delay_fidelity, run_on_sim
    from animatronic.engine.params import load_default_params
    from animatronic.errors import FaultError
    from calib.robot import load_robot

    params = load_default_params(lang)
    robot = load_robot(ROOT / "config" / "robots" / f"{head}-head.yaml", channels=params.channels)
    best = None
    for k in range(repeat + 2):
        if best is not None and k >= repeat:
            break
        try:
            run = run_on_sim(robot, params, segments, shaping=shaping)
        except FaultError as e:   # a starved simulator stops answering on a loaded machine
            progress(f"  run ended by the bus ({e}): not counted")
            continue
        made, total = run.report.count("achieved")
        if best is None or made > best["made"]:
            best = dict(made=made, total=total, plan=run.report.count("plan")[0],
                        tracking=run.tracking_rmse_mm, fidelity=run.fidelity_rmse_mm,
                        late=run.late + run.skipped, delayed=best_delay_fidelity(run, robot) if shaping else None,
                        missed=[f"{c.label}@{c.start:.2f}" for c in run.report.missed("achieved")])
    if best is None:
        raise SystemExit(f"{head} {speed:g}x: every run ended by a bus fault (machine too loaded?)")
    return best


def solve_times(head: str, lang: str, segments, repeat: int) -> dict:
    """Seconds per second of speech: plan (baseline), shape off, shape on."""
    from animatronic.engine.model import plan
    from animatronic.engine.params import load_default_params
    from calib.robot import load_robot
    from calib.transmission import Calibration

    params = load_default_params(lang)
    robot = load_robot(ROOT / "config" / "robots" / f"{head}-head.yaml", channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    traj = plan(list(segments), params, rate=robot.rate_hz)
    seconds = float(traj.times[-1] - traj.times[0])
    from animatronic.shaping import shape
    return {"plan": best_time(lambda: plan(list(segments), params, rate=robot.rate_hz), repeat) / seconds,
            "off": best_time(lambda: shape(traj, segments, params, robot, cal, enabled=False), repeat) / seconds,
            "on": best_time(lambda: shape(traj, segments, params, robot, cal, enabled=True), repeat) / seconds}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--heads", default="dynamixel,maestro,ssc32,feetech,pca9685")
    ap.add_argument("--speeds", default="1,1.5,2")
    ap.add_argument("--texts", default="it,en")
    ap.add_argument("--repeat", type=int, default=2, help="streams per case; the best counts (default 2)")
    ap.add_argument("--solve-repeat", type=int, default=5, help="timed shaping solves per case (default 5)")
    ap.add_argument("--solve-only", action="store_true",
                    help="time the shaping stage only (no streams: a minute instead of ten)")
    args = ap.parse_args(argv)
    from animatronic.simrun import TEXTS

    heads = args.heads.split(",")
    speeds = [float(s) for s in args.speeds.split(",")]
    modes = [] if args.solve_only else [False, True]
    results: dict = {}
    solves: dict = {}
    started = time.monotonic()
    for lang in args.texts.split(","):
        progress(f"[{time.monotonic() - started:6.1f} s] {lang}: Festival timings at {args.speeds}x")
        segs = timings(TEXTS[lang], lang, speeds)
        for head in heads:
            for speed in speeds:
                solves[lang, head, speed] = solve_times(head, lang, segs[speed], args.solve_repeat)
                for shaping in modes:
                    r = measure(head, lang, speed, segs[speed], shaping, args.repeat)
                    results[lang, head, speed, shaping] = r
                    progress(f"[{time.monotonic() - started:6.1f} s] {lang} {head} {speed:g}x shaping "
                             f"{'on ' if shaping else 'off'}: closed {r['made']}/{r['total']}, tracking "
                             f"{r['tracking']:.2f} mm, fidelity {r['fidelity']:.2f} mm"
                             + (f" ({r['delayed'][0]:.2f} mm at {r['delayed'][1] * 1000:+.1f} ms)" if r['delayed'] else "")
                             + ", "
                             f"{r['late']} frames late or skipped"
                             + (f"; missed {' '.join(r['missed'])}" if r['missed'] else ""))

    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {os.cpu_count()} cores; "
          f"best of {args.repeat} streams per case\n")
    for lang in args.texts.split(",") if results else ():
        print(f"**{lang}**: bilabials closed by the simulated servos (shaping off -> on), tracking RMSE "
              "(achieved vs calibrated plan, mm, off -> on), model fidelity (predicted vs achieved, mm)\n")
        print("| head | " + " | ".join(f"{s:g}x closed" for s in speeds) + " | tracking RMSE "
              + " / ".join(f"{s:g}x" for s in speeds) + " | fidelity " + " / ".join(f"{s:g}x" for s in speeds) + " |")
        print("|---|" + "---|" * (len(speeds) + 2))
        for head in heads:
            cells, tracking, fidelity = [], [], []
            for s in speeds:
                off, on = results[lang, head, s, False], results[lang, head, s, True]
                cells.append(f"{off['made']}/{off['total']} -> **{on['made']}/{on['total']}**")
                tracking.append(f"{off['tracking']:.2f} -> {on['tracking']:.2f}")
                fidelity.append(f"{off['fidelity']:.2f} -> {on['fidelity']:.2f}")
            print(f"| {head} | " + " | ".join(cells) + " | " + " / ".join(tracking) + " | "
                  + " / ".join(fidelity) + " |")
        print()
    print("Solve time per second of speech (ms), best of", args.solve_repeat,
          "(the target: 50 ms per 10 s of speech, 5 ms per second)\n")
    print("| text | head | speed | plan() (baseline) | shape off | shape on | on / plan | ms per 10 s |")
    print("|---|---|---|---|---|---|---|---|")
    for (lang, head, speed), t in solves.items():
        print(f"| {lang} | {head} | {speed:g}x | {t['plan'] * 1000:.2f} | {t['off'] * 1000:.2f} | "
              f"{t['on'] * 1000:.2f} | {t['on'] / t['plan']:.1f}x | {t['on'] * 10_000:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
