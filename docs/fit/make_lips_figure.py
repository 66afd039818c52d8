"""Reproduce docs/fit/haskins-F01-held-out.png: the plan against a real speaker it was not fitted on.

    python docs/fit/make_lips_figure.py [--data FOLDER]

Haskins F01 ("The birch canoe slid on the smooth planks.") held out: the sentence fit
(animatronic/fit/english.py) of the two other shared recordings (MOCHA-TIMIT fsew0_001 informs the
targets; the X-ray microbeam jw11 /sa/ series, two phones, informs none) plans the sentence from its
reference phone timings; plotted against
the speaker's lip-sensor distance and jaw-sensor distance from the upper incisor, beside the
Italian-mapped set it starts from. r is blind to a speaker's size and zero, so each plan is drawn
through the offset and gain that fit the recording best over the speech (least squares), and the
figure's title gives r. FOLDER as for benchmarks/bench_lips.py; the recordings are research data
obtained from their owners (docs/cli.md, "Getting the recordings"), never copied here.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

HELD_OUT = "haskins/F01_B01_S01_R01_N.mat"
OTHERS = ("mocha/fsew0_001.ema", "xrmb/jw11_tp005.txy")
OUT = HERE / "haskins-F01-held-out.png"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT / "tests"))
    import articulatory
    root = args.data or articulatory.root()
    missing = [r for r in (HELD_OUT, *OTHERS) if not (root / r).is_file()]
    if missing:
        print(f"error: real-speech recordings not found ({', '.join(missing)} under {root}); pass --data "
              f"FOLDER or set ${articulatory.ENV}; see docs/cli.md, 'Getting the recordings'", file=sys.stderr)
        return 2

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from animatronic.engine.model import evaluate, resolve
    from animatronic.engine.params import load_params
    from animatronic.fileio import atomic_path
    from animatronic.fit.english import SENTENCE_FIT, fit, judged, load_recording
    from animatronic.importers.common import speech_frames

    held = load_recording(root / HELD_OUT)
    before = load_params(HERE / "en-mapped.yaml")
    fitted = fit([load_recording(root / r) for r in OTHERS], before, SENTENCE_FIT).fitted
    times = held.token.recording.times
    speech = speech_frames(times, held.token.segments)

    def curves(ps):
        f = evaluate(resolve(list(held.token.segments), ps), ps, times)
        ch = list(ps.channels)
        return f[:, ch.index("ULO")] + f[:, ch.index("LLO")], f[:, ch.index("JO")]

    def scaled(model: np.ndarray, real: np.ndarray) -> np.ndarray:
        m, r = model[speech], real[speech]
        g = np.cov(m, r)[0, 1] / np.var(m, ddof=1)
        return r.mean() + g * (model - m.mean())

    fig, axes = plt.subplots(2, 1, figsize=(10, 5.6), sharex=True)
    r_before, r_fitted = judged(held, before), judged(held, fitted)
    for k, (ax, real, what) in enumerate(zip(axes, (held.lips_mm, held.jaw_mm),
                                             ("lip-sensor distance (mm)", "jaw sensor to upper incisor (mm)"))):
        ax.plot(times, real, color="black", lw=1.8, label="real (F01)")
        ax.plot(times, scaled(curves(before)[k], real), color="0.55", lw=1.1, ls=":",
                label=f"mapped set, r {r_before[k]:.2f}")
        ax.plot(times, scaled(curves(fitted)[k], real), color="tab:red", lw=1.4,
                label=f"fitted without F01, r {r_fitted[k]:.2f}")
        ax.set_ylabel(what)
        ax.legend(loc="upper right", fontsize=8, ncol=3, frameon=False)
        lo, hi = ax.get_ylim()
        for s in held.token.segments:
            if s.label != "pau" and times[0] <= (s.start + s.end) / 2 <= times[-1]:
                ax.axvline(s.start, color="0.9", lw=0.6, zorder=0)
                if k == 0:
                    ax.text((s.start + s.end) / 2, hi, s.label, ha="center", va="bottom", fontsize=7)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Haskins F01 \"The birch canoe slid on the smooth planks.\", held out: plan from the "
                 "reference timings (zero lag), each plan scaled to the speaker", fontsize=9, y=0.995)
    fig.tight_layout()
    with atomic_path(OUT) as tmp:
        fig.savefig(tmp, dpi=80, format="png")
    plt.close(fig)
    print(f"F01 held out: lips r {r_before[0]:.3f} -> {r_fitted[0]:.3f}, jaw r {r_before[1]:.3f} -> {r_fitted[1]:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
