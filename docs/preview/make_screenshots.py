"""docs/preview.md's screenshots: "Il papà mangia una mela buona." at an /m/ and at an /a/.

    python docs/preview/make_screenshots.py [--robot config/robots/dynamixel-head.yaml]

Runs `animatronic preview` on the sentence (Festival), opens the page in headless Chromium with the
same PreviewBrowser the tests use, seeks to the /m/'s most closed frame and to the /a/ with the
widest jaw, and saves the page there as docs/preview/papa-m.png and docs/preview/papa-a.png; with
`--robot`, also docs/preview/papa-robot.png at the frame where plan and robot differ most in lip
aperture.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SENTENCE = "Il papà mangia una mela buona."


def frame_times(data: dict) -> tuple[float, float]:
    """(the /m/'s most closed frame, the /a/ frame with the widest jaw) from the page's own data."""
    v = data["faces"][0]["values"]
    rate, t0 = data["rate"], data["t0"]

    def frames(labels: tuple[str, ...]) -> list[int]:
        out = []
        for s in data["segments"]:
            if s["label"] in labels:
                out += [k for k in range(len(v["JO"])) if s["start"] <= t0 + k / rate < s["end"]]
        return out

    closed = min(frames(("m",)), key=lambda k: v["ULO"][k] + v["LLO"][k])
    widest = max(frames(("a", "a1")), key=lambda k: v["JO"][k])
    return t0 + closed / rate, t0 + widest / rate


def largest_difference(data: dict) -> float:
    """Time of the frame where the second face's lip aperture is farthest from the first's."""
    a, b = (data["faces"][i]["values"] for i in (0, 1))
    gap = [abs(max(0.0, a["ULO"][k] + a["LLO"][k]) - max(0.0, b["ULO"][k] + b["LLO"][k]))
           for k in range(len(a["ULO"]))]
    return data["t0"] + max(range(len(gap)), key=gap.__getitem__) / data["rate"]


def main() -> int:
    from animatronic.preview.browser import PreviewBrowser
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", help="also show the robot's face")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "papa.html"
        cmd = [sys.executable, "-m", "animatronic", "preview", SENTENCE, "-o", str(page)]
        if args.robot:
            cmd += ["--robot", args.robot]
        subprocess.run(cmd, check=True)
        with PreviewBrowser(width=1280, height=900) as browser:
            browser.load(page)
            data = browser.script("return window.previewData")
            shots = list(zip(("papa-m.png", "papa-a.png"), frame_times(data)))
            if args.robot:
                shots.append(("papa-robot.png", largest_difference(data)))
            for name, t in shots:
                state = browser.seek(t + 1e-4)
                (HERE / name).write_bytes(browser.page_png())
                apertures = ", ".join(f"{f['aperture_mm']:.1f}" for f in state["faces"])
                print(f"{name}: t = {t:.2f} s, /{state['segment']['label']}/, lip aperture {apertures} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
