"""Fingerprints of the shaped motion of the closure benchmark's 18 cases (Italian and English text,
the Dynamixel, Maestro and SSC-32 heads, 1x, 1.5x, 2x), for telling whether a change to the code
changed what the servos are sent: run it on two checkouts and compare the lines.

    python benchmarks/goals_fingerprint.py [--root CHECKOUT] [--params-root CHECKOUT]

Each line hashes the frame times, goals, predictions and planned values with shaping off and on.
`--root` is the checkout whose code runs (default: this one); `--params-root` the checkout whose
config/params/*.yaml are read, so that two versions of the code are compared on the same
parameter files. Festival synthesises the texts (the same segments for both, from the same voice).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=str(HERE), help="the checkout whose code runs")
    ap.add_argument("--params-root", default=None, help="the checkout whose parameter files are read")
    args = ap.parse_args()
    root = os.path.abspath(args.root)
    sys.path.insert(0, root)
    try:
        from animatronic.simrun import TEXTS
    except ImportError:                        # older checkouts kept it among the commands
        from animatronic.commands.simrun import TEXTS
    import animatronic
    from animatronic.engine.model import plan
    from animatronic.engine.params import load_params
    from animatronic.shaping import shape
    from animatronic.tts.festival import synthesize
    from calib.robot import load_robot
    from calib.transmission import Calibration
    assert animatronic.__file__.startswith(root), f"imported {animatronic.__file__}, not {root}"
    params_root = os.path.abspath(args.params_root or root)
    with tempfile.TemporaryDirectory() as tmp:
        for lang in ("it", "en"):
            params = load_params(os.path.join(params_root, "config", "params", f"{lang}.yaml"))
            for speed in (1.0, 1.5, 2.0):
                segments = synthesize(TEXTS[lang], lang=lang, speed=speed,
                                      wav_path=os.path.join(tmp, f"{lang}{speed}.wav"))
                for head in ("dynamixel", "maestro", "ssc32"):
                    robot = load_robot(os.path.join(root, "config", "robots", f"{head}-head.yaml"),
                                       channels=params.channels)
                    cal = Calibration(robot, channels=params.channels)
                    traj = plan(list(segments), params, rate=robot.rate_hz)
                    digest = hashlib.sha256()
                    for enabled in (False, True):
                        motion = shape(traj, segments, params, robot, cal, enabled=enabled)
                        for values in (motion.times, motion.goals, motion.predicted, motion.planned):
                            digest.update(values.tobytes())
                    print(f"{lang} {speed:g}x {head} {digest.hexdigest()[:16]}", flush=True)


if __name__ == "__main__":
    main()
