"""The preview's targets: page size and time to ready for a 10 s utterance, video rendering speed.

    python benchmarks/bench_preview.py [--repeat 5] [--robot config/robots/dynamixel-head.yaml]

A 10.0 s Italian utterance (Festival, 16 kHz) is previewed by the CLI; the page is opened `--repeat`
times in one headless Chromium (PreviewBrowser, as the tests do) and the seconds from request to
`previewReady` are taken, beside a baseline in the same browser: a blank page that embeds the same
WAV as a data URI (what any page with this voice costs). The video is rendered at 640x480, 25 fps,
beside a baseline that pipes the same number of blank frames through the same ffmpeg command (the
encoding alone). Targets (docs/performance.md): page <= 2 MB, ready < 1 s, <= 0.5 s of rendering per second of
speech.
"""

from __future__ import annotations

import argparse
import base64
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TEXT = ("Il papà mangia una mela buona, e poi beve un bicchiere di acqua fresca con la mamma. "
        "Domani andiamo al mare con gli amici, e mangiamo un gelato alla fragola.")   # 10.0 s


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--robot", help="also add the robot's face (two faces)")
    args = parser.parse_args()
    from animatronic.preview.browser import PreviewBrowser
    from animatronic.preview.page import Face
    from animatronic.preview.video import FrameRenderer, render_video
    from animatronic.engine.model import plan
    from animatronic.engine.params import load_default_params
    from animatronic.tts.festival import synthesize

    print(f"load average: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (2 cores)")
    with tempfile.TemporaryDirectory() as tmp:
        page, wav, mp4 = Path(tmp, "p.html"), Path(tmp, "v.wav"), Path(tmp, "v.mp4")
        cmd = [sys.executable, "-m", "animatronic", "preview", TEXT, "-o", str(page)]
        if args.robot:
            cmd += ["--robot", args.robot]
        started = time.perf_counter()
        subprocess.run(cmd, check=True)
        cli_s = time.perf_counter() - started
        segments = synthesize(TEXT, lang="it", wav_path=wav)
        speech = segments[-1].end
        blank = Path(tmp, "blank.html")
        blank.write_text('<!DOCTYPE html><audio preload="auto" src="data:audio/wav;base64,'
                         + base64.b64encode(wav.read_bytes()).decode() + '"></audio>'
                         "<script>window.previewReady = true;</script>")
        with PreviewBrowser() as browser:
            browser.load(blank)                     # the first load warms the browser up
            ready = [browser.load(page) for _ in range(args.repeat)]
            base = [browser.load(blank) for _ in range(args.repeat)]
        size = page.stat().st_size
        print(f"speech {speech:.2f} s; `animatronic preview` (Festival included) {cli_s:.2f} s")
        print("| measure | result | baseline | target |")
        print("|---|---|---|---|")
        print(f"| page size | {size / 1e6:.2f} MB (WAV {wav.stat().st_size / 1e6:.2f} MB of it raw) | | <= 2 MB |")
        print(f"| file:// load to ready, median of {args.repeat} | {statistics.median(ready) * 1000:.0f} ms "
              f"(max {max(ready) * 1000:.0f}) | {statistics.median(base) * 1000:.0f} ms (blank page, same WAV) | < 1 s |")

        traj = plan(segments, load_default_params("it"), rate=100.0)
        faces = [Face("plan", traj)]
        if args.robot:
            from animatronic.preview.motion import robot_motion
            from calib.robot import load_robot
            from calib.transmission import Calibration
            params = load_default_params("it")
            robot = load_robot(args.robot, channels=params.channels)
            traj = plan(segments, params, rate=robot.rate_hz)
            faces = [Face("plan", traj), Face("as the robot will move", robot_motion(
                traj, segments, params, robot, Calibration(robot, channels=params.channels)))]
        renderer = FrameRenderer(faces, segments, {}, audio_seconds=speech)
        runs, drawing = [], []
        for _ in range(3):                      # the median of 3: other work on the machine varies
            started = time.perf_counter()
            frames = render_video(renderer, str(wav), str(mp4), fps=25)
            runs.append(time.perf_counter() - started)
            started = time.perf_counter()
            for k in range(frames):
                renderer.frame(k / 25)
            drawing.append(time.perf_counter() - started)
        started = time.perf_counter()
        _encode_blank(frames, str(wav), Path(tmp, "blank.mp4"))
        encode_s = time.perf_counter() - started
        render_s, draw_s = statistics.median(runs), statistics.median(drawing)
        print(f"| video 640x480 25 fps, s of rendering per s of speech, median of 3 | {render_s / speech:.3f} "
              f"({frames} frames in {render_s:.2f} s; drawing alone {draw_s / speech:.3f}) | "
              f"{encode_s / speech:.3f} (blank frames through the same ffmpeg) | <= 0.5 |")
    return 0


def _encode_blank(frames: int, wav: str, out: Path) -> None:
    from animatronic.preview.video import ffmpeg_command
    frame = bytes(640 * 480 * 4)
    proc = subprocess.Popen(ffmpeg_command((640, 480), 25, wav, str(out)), stdin=subprocess.PIPE)
    for _ in range(frames):
        proc.stdin.write(frame)
    proc.stdin.close()
    proc.wait()


if __name__ == "__main__":
    raise SystemExit(main())
