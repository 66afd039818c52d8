"""The shaping stage's cost in instructions (valgrind's callgrind): what a shared machine's noise does not move.

    python3 benchmarks/bench_shape_instructions.py [--heads dynamixel,maestro,ssc32] [--speeds 1,1.5,2]
                                                   [--texts it,en] [--root DIR]

Wall-clock solve times on these machines vary by +-50 % from one minute to the next (bench_closure.py
prints them, beside the engine's `plan()`); instruction counts repeat to a few in a million. For each
text (bench_closure.py's), Festival's timing at each speed and each shipped head, one process under
callgrind plans the utterance and shapes it, once to warm up and once measured, and the same for the
engine's `plan()` of it (the baseline). It prints millions of instructions per call, per 10 s of
speech, and the ratio to `plan()`.

`--root DIR` measures the code of another checkout (e.g. a `git worktree` of an earlier commit) on the
same timings, with this interpreter: run it once per tree to compare two versions.

How a call is counted without instrumenting the interpreter: callgrind zeroes its counters on entry to
a C function and dumps them on entry to another (`--zero-before`, `--dump-before`); the child calls
`os.getppid()` just before the measured call and `os.getpgrp()` just after it, two functions nothing
else in the process calls (their symbols must be in the interpreter: a stripped build has none). Needs
valgrind (Debian's package).
"""

from __future__ import annotations

import argparse
import glob
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CHILD = r"""
import gc, os, pickle, sys
from pathlib import Path
cases = pickle.load(open(sys.argv[1], "rb"))
root = Path(sys.argv[2])
from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.shaping import shape
from calib.robot import load_robot
from calib.transmission import Calibration
os.getppid()              # a first interval, not counted: callgrind's first one carries costs from
os.getpgrp()              # before its first zeroing
print("- warm-up 0", flush=True)
for name, lang, head, segs in cases:
    params = load_default_params(lang)
    robot = load_robot(root / "config" / "robots" / f"{head}-head.yaml", channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    traj = plan(list(segs), params, rate=robot.rate_hz)
    shape(traj, segs, params, robot, cal)                      # warm: imports, first calls
    for what, call in (("plan", lambda: plan(list(segs), params, rate=robot.rate_hz)),
                       ("shape", lambda: shape(traj, segs, params, robot, cal))):
        gc.collect()      # (a collection the calls before made due is not the measured call's)
        os.getppid()
        call()
        os.getpgrp()
        print(name, what, float(traj.times[-1] - traj.times[0]), flush=True)
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--heads", default="dynamixel,maestro,ssc32")
    ap.add_argument("--speeds", default="1,1.5,2")
    ap.add_argument("--texts", default="it,en")
    ap.add_argument("--root", default=str(ROOT), help="the checkout whose code is measured (default: this one)")
    args = ap.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("error: valgrind is not installed (apt install valgrind)", file=sys.stderr)
        return 2
    from benchmarks.bench_closure import timings
    from animatronic.simrun import TEXTS

    heads, speeds = args.heads.split(","), [float(s) for s in args.speeds.split(",")]
    cases = []
    for lang in args.texts.split(","):
        print(f"{lang}: Festival timings at {args.speeds}x", file=sys.stderr, flush=True)
        segs = timings(TEXTS[lang], lang, speeds)
        cases += [(f"{lang}-{head}-{s:g}x", lang, head, segs[s]) for head in heads for s in speeds]
    root = Path(args.root).resolve()
    with tempfile.TemporaryDirectory(prefix="bench-instr-") as tmp:
        with open(os.path.join(tmp, "cases.pkl"), "wb") as f:
            pickle.dump(cases, f)
        with open(os.path.join(tmp, "child.py"), "w") as f:
            f.write(CHILD)
        print(f"callgrind: {len(cases)} cases, code of {root} (a few minutes)", file=sys.stderr, flush=True)
        env = dict(os.environ, PYTHONPATH=str(root), PYTHONHASHSEED="0")
        run = subprocess.run(["valgrind", "--tool=callgrind", "--zero-before=os_getppid",
                              "--dump-before=os_getpgrp", f"--callgrind-out-file={tmp}/cg.out", sys.executable,
                              os.path.join(tmp, "child.py"), os.path.join(tmp, "cases.pkl"), str(root)],
                             capture_output=True, text=True, env=env, cwd=tmp)
        if run.returncode != 0:
            print(f"error: the measured process failed:\n{run.stderr[-2000:]}", file=sys.stderr)
            return 1
        labels = [line.split() for line in run.stdout.splitlines() if line.strip()]
        counts = []
        for path in sorted(glob.glob(f"{tmp}/cg.out*"), key=lambda p: int(p.rsplit(".", 1)[1]) if p[-1].isdigit() else 0):
            with open(path) as f:
                lines = [line for line in f if line.startswith(("desc: Trigger:", "summary:", "totals:"))]
            trigger = next((line for line in lines if line.startswith("desc: Trigger:")), "")
            total = next((line for line in lines if not line.startswith("desc:")), None)
            if "os_getpgrp" in trigger and total:        # the dumps at the end of a measured call
                counts.append(int(total.split()[1]))
    if len(counts) != len(labels):
        print(f"error: {len(counts)} dumps for {len(labels)} measured calls (callgrind needs the interpreter's "
              "symbols os_getppid and os_getpgrp: a stripped python3 has none; pyenv's and python.org's do)",
              file=sys.stderr)
        return 1
    table: dict[str, dict[str, float]] = {}
    for (name, what, seconds), n in zip(labels, counts):
        if name == "-":
            continue
        table.setdefault(name, {"seconds": float(seconds)})[what] = n / 1e6
    print(f"Instructions per call (millions; callgrind), code of {root.name}\n")
    print("| case | speech (s) | plan() (baseline) | shape() | shape() per 10 s of speech | shape / plan |")
    print("|---|---|---|---|---|---|")
    for name, row in table.items():
        print(f"| {name} | {row['seconds']:.2f} | {row['plan']:.1f} | {row['shape']:.1f} | "
              f"{row['shape'] / row['seconds'] * 10:.0f} | {row['shape'] / row['plan']:.1f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
