"""docs/fap.md's figure: the 100 Hz plan of docs/papa.segs and the 25 fps FAP file made from it.

    python docs/fap/make_figure.py [OUT.png]      # default docs/fap/papa-fap.png
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from animatronic.engine.model import plan  # noqa: E402
from animatronic.engine.params import load_default_params  # noqa: E402
from animatronic.fap.convert import fap_text, read_fap_trajectory  # noqa: E402
from animatronic.timings import read_timings  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main(out: str) -> None:
    segments = read_timings(str(ROOT / "docs" / "papa.segs"))
    traj = plan(segments, load_default_params("it"))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "papa.fap"
        path.write_text(fap_text(traj, "papa"))
        back = read_fap_trajectory(path)
    fig, axes = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    aperture = traj.channel("ULO") + traj.channel("LLO")
    fap_aperture = back.channel("ULO") + back.channel("LLO")
    pairs = ((axes[0], aperture, fap_aperture, "lip aperture ULO + LLO (mm)"),
             (axes[1], traj.channel("JO"), back.channel("JO"), "jaw opening JO (mm)"))
    for ax, planned, frames, label in pairs:
        ax.plot(traj.times, planned, color="0.3", lw=1.2, label="plan, 100 Hz")
        ax.plot(back.times, frames, "o", ms=4, color="tab:blue",
                label="FAP file, 25 fps, read back (FAP 4+5 / FAP 3)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    closed = aperture <= 0
    for ax in axes:
        ax.fill_between(traj.times, 0, 1, where=closed, transform=ax.get_xaxis_transform(),
                        color="tab:red", alpha=0.12, lw=0)
    for s in segments:
        axes[0].text((s.start + s.end) / 2, axes[0].get_ylim()[1], s.label, ha="center", va="bottom", fontsize=8)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("time (s)")
    fig.suptitle("docs/papa.segs: every closure (red) of the plan is closed in the FAP frames", y=0.995)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print(f"{out}: {int(np.sum(fap_aperture <= 0))} closed FAP frames of {len(back.times)}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "docs" / "fap" / "papa-fap.png"))
