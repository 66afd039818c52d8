"""The figure of one utterance on a robot: plan, goals sent, predicted and achieved motion, in mm,
with every closure phone marked by whether the servos made it.

Top: the lip aperture ULO + LLO, the quantity a closure is judged on (closed: at most
`achieved.CLOSED_MM` inside the phone). Each bilabial is a band, green where the robot closed
the lips (the servos' present positions when a trace is given, else the prediction), red where it
did not, with the phone and its smallest aperture above it. Below: the jaw, and the phones.
All curves are on the voice clock; goals are drawn at the time they are sent (ahead of the motion
they ask for by each servo's lag).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from animatronic.engine.params import ParamSet
from animatronic.engine.plot import phone_labels
from animatronic.fileio import plot_format
from animatronic.segments import Segment
from animatronic.shaping.achieved import CLOSED_MM, closure_report
from animatronic.trajectory import Trajectory

#: Each curve's look: the plan thin and dashed (what the engine wants), the goals as steps, the
#: prediction and the servos bold (what the robot does).
STYLES = {
    "plan": dict(color="0.45", lw=1.2, ls="--", label="plan (calibrated)"),
    "goals": dict(color="tab:orange", lw=0.9, drawstyle="steps-post", alpha=0.8, label="goals sent"),
    "predicted": dict(color="tab:blue", lw=1.6, label="predicted"),
    "achieved": dict(color="black", lw=1.6, label="servos (simulated)"),
}
MADE, MISSED = "tab:green", "tab:red"


def plot_motion(path: str | os.PathLike[str], plan: Trajectory, segments: Sequence[Segment],
                params: ParamSet | None, *, goals: Trajectory | None = None, predicted: Trajectory | None = None,
                achieved: Trajectory | None = None, title: str = "", image_format: str | None = None) -> None:
    """Write the plot to `path` as is (callers write through `fileio.atomic_path`, and pass
    `image_format`, `fileio.plot_format` of the user's path: the temporary file's name says nothing).

    `plan` is best the calibrated plan mapped back (`ShapedMotion.planned_mm`): what the servos
    were asked for, within their limits and drive mix; `goals` the goals sent, mapped back too."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = {"plan": plan, "goals": goals, "predicted": predicted, "achieved": achieved}
    curves = {k: v for k, v in curves.items() if v is not None}
    if achieved is not None:     # the approach before the voice and the return after it are not the utterance
        keep = (achieved.times >= plan.times[0] - 0.1) & (achieved.times <= plan.times[-1] + 0.3)
        curves["achieved"] = Trajectory(achieved.times[keep], achieved.values[keep], achieved.channels)
    report = closure_report(segments, params, plan=plan, predicted=predicted, achieved=achieved)
    judge = "achieved" if achieved is not None else "predicted" if predicted is not None else "plan"
    end = float(plan.times[-1])
    fig, (top, jaw, phones) = plt.subplots(
        3, 1, sharex=True, figsize=(max(10.0, min(40.0, end * 3.5)), 6.6),
        gridspec_kw={"height_ratios": [2.4, 1.0, 0.3]})
    for name, traj in curves.items():
        if "ULO" in traj.channels and "LLO" in traj.channels:
            top.plot(traj.times, traj.channel("ULO") + traj.channel("LLO"), **STYLES[name])
        if "JO" in traj.channels:
            jaw.plot(traj.times, traj.channel("JO"), **STYLES[name])
    top.axhline(CLOSED_MM, color=MADE, lw=0.8, ls=":")
    top.text(0.998, CLOSED_MM, f"closed: <= {CLOSED_MM:g} mm ", transform=top.get_yaxis_transform(),
             color=MADE, fontsize=7, va="bottom", ha="right")
    for c in report.of("bilabial"):
        made = c.made(judge)
        colour = MADE if made else MISSED
        for ax in (top, jaw):
            ax.axvspan(c.start, c.end, color=colour, alpha=0.22 if made else 0.35, lw=0)
        value = c.measure.get(judge)
        top.annotate(f"{c.label}\n{value:.1f}" if value is not None and np.isfinite(value) else c.label,
                     ((c.start + c.end) / 2, 1.0), xycoords=("data", "axes fraction"),
                     xytext=(0, 2), textcoords="offset points", ha="center", va="bottom",
                     fontsize=7, color=colour, fontweight="bold")
    total = len(report.of("bilabial"))
    who = {"achieved": "servos", "predicted": "predicted motion", "plan": "plan"}[judge]
    top.set_ylabel("lip aperture\nULO + LLO (mm)")
    jaw.set_ylabel("jaw JO (mm)")
    for ax in (top, jaw):
        ax.grid(axis="y", alpha=0.3)
    top.legend(loc="upper right", fontsize=7, ncol=len(curves), framealpha=0.9)
    phone_labels(phones, segments)
    phones.set_xlabel("time on the voice clock (s)")
    counts = ", ".join(f"{s if s != 'achieved' else 'servos'} {report.count(s)[0]}/{total}"
                       for s in ("plan", "predicted", "achieved") if s in curves)
    fig.suptitle((title + ": " if title else "") + f"bilabials closed: {counts}\n"
                 f"band green: the {who} closed the lips (ULO + LLO <= {CLOSED_MM:g} mm inside the phone), "
                 f"red: not; number: smallest aperture (mm)", fontsize=9)
    fig.tight_layout(h_pad=0.4)
    try:
        fig.savefig(path, dpi=110, format=image_format or plot_format(path))
    finally:
        plt.close(fig)
