"""Plots of planned trajectories: every channel and the lip aperture, phone labels along time."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from animatronic.fileio import plot_format
from animatronic.segments import Segment
from animatronic.trajectory import Trajectory

#: Phones whose lips close or meet the teeth, highlighted in the plot.
LABIALS = frozenset({"p", "b", "m", "f", "v", "em", "nf"})
#: Beyond this many segments the labels would overlap into a grey bar: only boundaries are drawn.
MAX_LABELS = 400

CHANNEL_TITLES = {
    "ULO": "upper lip opening", "LLO": "lower lip opening", "ULP": "upper lip protrusion",
    "LLP": "lower lip protrusion", "LW": "lip width", "JO": "jaw opening",
}


def plot_trajectory(traj: Trajectory, segments: Sequence[Segment], path: str | os.PathLike[str],
                    title: str = "", others: dict[str, Trajectory] | None = None,
                    image_format: str | None = None) -> None:
    """Write a PNG: lip aperture (ULO + LLO) on top, then one panel per channel, phones below.

    `others` adds more trajectories of the same channels, drawn dashed (e.g. another model).
    `image_format`: `fileio.plot_format` of the user's path, when `path` is a temporary file beside it.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    has_la = "ULO" in traj.channels and "LLO" in traj.channels
    panels = (["LA"] if has_la else []) + list(traj.channels)
    fig, axes = plt.subplots(len(panels) + 1, 1, sharex=True,
                             figsize=(max(10.0, min(40.0, traj.times[-1] * 4.0)), 1.5 * len(panels) + 1.2),
                             gridspec_kw={"height_ratios": [1.0] * len(panels) + [0.35]})
    series = {"": traj, **(others or {})}
    for ax, name in zip(axes, panels):
        for k, (label, tr) in enumerate(series.items()):
            style = {"color": "C0", "lw": 1.4} if k == 0 else {"color": f"C{k}", "lw": 1.1, "ls": "--"}
            if name == "LA":
                y = tr.channel("ULO") + tr.channel("LLO")
                ax.plot(tr.times, np.maximum(y, 0.0), label=label or None, **style)
                if k == 0:
                    ax.fill_between(tr.times, 0, 1, where=y <= 0, color="C3", alpha=0.25,
                                    transform=ax.get_xaxis_transform(), lw=0, label="lips closed")
            else:
                ax.plot(tr.times, tr.channel(name), label=label or None, **style)
        ax.set_ylabel(name, rotation=0, ha="right", va="center", fontweight="bold")
        ax.set_title("lip aperture ULO + LLO (clamped at 0)" if name == "LA" else CHANNEL_TITLES.get(name, name),
                     loc="left", fontsize=8, pad=2)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.grid(axis="y", alpha=0.3)
        _boundaries(ax, segments)
    if len(series) > 1 or has_la:
        axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    phone_labels(axes[-1], segments)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title or "articulatory trajectories (mm)", fontsize=10)
    fig.tight_layout(h_pad=0.3)
    try:
        # Written as is: callers write through `fileio.atomic_path` (plan commits it with the CSV).
        fig.savefig(path, dpi=110, format=image_format or plot_format(path))
    finally:
        plt.close(fig)


def _boundaries(ax, segments: Sequence[Segment]) -> None:
    if len(segments) > MAX_LABELS:
        return
    for s in segments:
        if s.label in LABIALS:
            ax.axvspan(s.start, s.end, color="C1", alpha=0.10, lw=0)
        ax.axvline(s.start, color="0.85", lw=0.5, zorder=0)


def phone_labels(ax, segments: Sequence[Segment]) -> None:
    ax.set_yticks([])
    for side in ("left", "right", "top"):
        ax.spines[side].set_visible(False)
    if len(segments) > MAX_LABELS:
        ax.text(0.5, 0.5, f"{len(segments)} segments (labels omitted)", transform=ax.transAxes,
                ha="center", va="center", fontsize=8)
        return
    for s in segments:
        ax.axvline(s.start, color="0.6", lw=0.5)
        ax.text((s.start + s.end) / 2, 0.5, s.label, ha="center", va="center", fontsize=8,
                color="C1" if s.label in LABIALS else "black",
                fontweight="bold" if s.label in LABIALS else "normal", clip_on=True)
