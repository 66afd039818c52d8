"""Reproduce docs/fit/: import the real-speech samples, fit them, plot recorded vs fitted.

    python docs/fit/make_figures.py [--data FOLDER]

FOLDER holds `mocha/fsew0_001.{ema,lab}` and `xrmb/jw11_tp005.{txy,lab}` (default:
$ANIMATRONIC_ARTICULATORY, else ../shared/data/articulatory beside the repository); they are
research data obtained from their owners (docs/cli.md, "Getting the recordings") and never copied
here. Works in a temporary folder and writes only the PNGs below plus the numbers on stdout
(quoted in docs/fit.md):

- xrmb-sa-series.png: the X-ray microbeam /sa/ series, nine repetitions, three held out (shaded),
  recorded (black) and fitted (red) for every channel.
- mocha-fsew0_001.png: the MOCHA-TIMIT sentence in the style of Cosi et al. Fig. 12 (fitted model,
  normalised dominance of each segment dashed underneath).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from animatronic.cli import main as cli
from animatronic.fit.pipeline import FitOutcome, Options, fit_corpus
from animatronic.fit.report import plot_token
from animatronic.engine.params import load_params

HERE = Path(__file__).resolve().parent
DATA = Path(os.environ.get("ANIMATRONIC_ARTICULATORY") or HERE.parents[1].parent / "shared" / "data" / "articulatory")
RECORDINGS = ("xrmb/jw11_tp005.txy", "xrmb/jw11_tp005.lab", "mocha/fsew0_001.ema", "mocha/fsew0_001.lab")


def missing_recordings(data: Path) -> str | None:
    """Why the recordings cannot be used (one line), or None when they are all there."""
    missing = [r for r in RECORDINGS if not (data / r).is_file()]
    if not missing:
        return None
    return (f"real-speech recordings not found ({', '.join(missing)} under {data}); pass --data FOLDER "
            f"or set $ANIMATRONIC_ARTICULATORY. They are research data not shipped with animatronic: "
            f"MOCHA-TIMIT fsew0 from CSTR Edinburgh (https://www.cstr.ed.ac.uk/research/projects/artic/mocha.html), "
            f"X-ray microbeam jw11 tp005 from the University of Wisconsin (https://ubeam.engr.wisc.edu/ubeam.html); "
            f"see docs/cli.md, 'Getting the recordings'")


def series_plot(o: FitOutcome, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from animatronic.engine.model import evaluate

    ps = o.solution.params
    held = {t.name for t in o.held_tokens}
    tokens = sorted(o.fit_tokens + o.held_tokens, key=lambda t: t.times[0])
    fig, axes = plt.subplots(len(ps.channels), 1, figsize=(11, 1.9 * len(ps.channels) + 0.8), sharex=True)
    for c, ax in enumerate(axes):
        for k, tok in enumerate(tokens):
            t = np.linspace(tok.times[0], tok.times[-1], 4 * len(tok.times))
            if tok.name in held:
                ax.axvspan(tok.times[0], tok.times[-1], color="0.88", zorder=0)
            ax.plot(tok.times, tok.y[:, c], color="black", lw=1.5, label="recorded" if k == 0 else None)
            ax.plot(t, evaluate(tok.timeline, ps, t)[:, c], color="tab:red", lw=1.2,
                    label="fitted" if k == 0 else None)
        ax.set_ylabel(f"{ps.channels[c]} (mm)")
    axes[0].legend(loc="upper right", fontsize=8, ncol=2)
    axes[-1].set_xlabel("time (s)")
    h = o.held_after
    fig.suptitle(f"X-ray microbeam jw11 /sa/ x 9: fitted on 6 repetitions (RMSE {o.after.rmse:.2f} mm), "
                 f"held out 3 (shaded, RMSE {h.rmse:.2f} mm)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def report(name: str, o: FitOutcome) -> None:
    s = o.solution
    print(f"{name}: {len(o.fit_tokens)} fitted, {len(o.held_tokens)} held out, {len(o.problem.free)} free; "
          f"{s.iterations} iterations, {s.seconds:.2f} s")
    print(f"  RMSE fitted {o.before.rmse:.3f} -> {o.after.rmse:.3f} mm; per channel "
          + ", ".join(f"{k} {v:.3f}" for k, v in o.after.per_channel.items()))
    if o.held_after:
        print(f"  RMSE held out {o.held_before.rmse:.3f} -> {o.held_after.rmse:.3f} mm; per channel "
              + ", ".join(f"{k} {v:.3f}" for k, v in o.held_after.per_channel.items()))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", type=Path, default=DATA)
    args = ap.parse_args()
    problem = missing_recordings(args.data)
    if problem:                       # before any work: no traceback, no half-made figures
        print(f"error: {problem}", file=sys.stderr)
        raise SystemExit(2)
    # The start these figures and the README's numbers were made from: the Italian-mapped English
    # set (config/params/en.yaml is now fitted on real English, partly on these very recordings).
    en = load_params(HERE / "en-mapped.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        cli(["import", "xrmb", str(args.data / "xrmb" / "jw11_tp005.txy"), "-o", str(root / "xrmb"), "--split-at", "s"])
        cli(["import", "mocha", str(args.data / "mocha" / "fsew0_001.ema"), "-o", str(root / "mocha")])
        x = fit_corpus(root / "xrmb", en, Options(holdout=3))
        report("xrmb", x)
        series_plot(x, HERE / "xrmb-sa-series.png")
        m = fit_corpus(root / "mocha", en, Options(free="target,theta_bw,theta_fw"))
        report("mocha", m)
        (tok,) = m.fit_tokens
        keep = [m.problem.params.channels.index(ch) for ch in ("ULO", "LLO", "JO")]
        sub = lambda ps: ps.select_channels(["ULO", "LLO", "JO"])
        from animatronic.fit.solve import FitToken
        tok3 = FitToken(tok.name, tok.times, tok.y[:, keep], tok.timeline)
        plot_token(tok3, sub(m.solution.params), sub(m.problem.params), HERE / "mocha-fsew0_001.png",
                   title=f"MOCHA-TIMIT fsew0 \"This was easy for us.\": fitted RMSE {m.after.rmse:.2f} mm "
                         f"(all five channels)")


if __name__ == "__main__":
    main()
