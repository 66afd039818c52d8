"""`--report REPORT.md`: the fit's numbers as Markdown, and plots in the style of Cosi et al. Fig. 12.

Each plot shows one token: per channel, the recorded trajectory, the fitted model and the initial
model, with every segment's normalised dominance R_i D_i / sum_j R_j D_j dashed underneath (right
axis, 0..1) and its phoneme written at its target instant. PNGs are written beside the report as
`<REPORT stem>-<token>.png`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from animatronic.fileio import atomic_path, atomic_write
from animatronic.fit.corpus import item_of
from animatronic.fit.pipeline import FitOutcome, Scores
from animatronic.fit.solve import FitToken
from animatronic.engine.params import ParamSet

MAX_PLOTS = 6


def plot_token(token: FitToken, fitted: ParamSet, initial: ParamSet | None, path: Path,
               title: str = "") -> None:
    """One Figure-12-style PNG of `token` (both ParamSets restricted to the fitted channels)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from animatronic.engine.model import channel_terms, evaluate, weights

    t = np.linspace(token.times[0], token.times[-1], max(200, 4 * len(token.times)))
    fit_curve = evaluate(token.timeline, fitted, t)
    init_curve = evaluate(token.timeline, initial, t) if initial is not None else None
    n_ch = len(fitted.channels)
    fig, axes = plt.subplots(n_ch, 1, figsize=(9, 2.6 * n_ch + 0.6), sharex=True, squeeze=False)
    for c, ax in enumerate(axes[:, 0]):
        ax.plot(token.times, token.y[:, c], color="black", lw=1.6, label="recorded")
        if init_curve is not None:
            ax.plot(t, init_curve[:, c], color="0.6", lw=1.0, ls=":", label="initial")
        ax.plot(t, fit_curve[:, c], color="tab:red", lw=1.4, label="fitted")
        ax.set_ylabel(f"{fitted.channels[c]} (mm)")
        dom = ax.twinx()
        w = weights(token.timeline, fitted, t, c)
        instants = channel_terms(token.timeline, fitted, c).t
        for i in range(w.shape[1]):
            if w[:, i].max() < 0.02:
                continue
            colour = f"C{i % 10}"
            dom.plot(t, w[:, i], ls="--", lw=0.9, color=colour, alpha=0.8)
            if t[0] <= instants[i] <= t[-1]:
                dom.text(instants[i], 1.02, fitted.phonemes[token.timeline.phoneme[i]], color=colour,
                         ha="center", va="bottom", fontsize=8)
        dom.set_ylim(0, 1.15)
        dom.set_ylabel("dominance (norm.)", fontsize=8)
        dom.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    # Legend and title above the panels: inside, they would cover the phoneme labels.
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="upper right", ncol=len(names), fontsize=8, frameon=False)
    fig.suptitle(title or token.name, fontsize=10, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)


def _in_model_frame(o: FitOutcome, tok: FitToken) -> tuple[FitToken, str]:
    """With --normalise, the recording through its speaker's fitted offset and gain undone, so that
    it is drawn in the model's millimetres beside the curves it was fitted with."""
    norm = getattr(o.solution, "normalisation", None)
    if norm is None:
        return tok, ""
    from animatronic.fit.speakers import speaker_of

    speaker = speaker_of(tok.name)
    if speaker not in norm.speakers:
        return tok, ""
    s = norm.speakers.index(speaker)
    y = (tok.y - norm.offset[s]) / norm.gain[s]
    return FitToken(tok.name, tok.times, y, tok.timeline), f", recorded in the model's frame ({speaker}'s offset and gain undone)"


def _pick(outcome: FitOutcome, limit: int) -> list[tuple[FitToken, str]]:
    picked: list[tuple[FitToken, str]] = [(t, "held out") for t in outcome.held_tokens[: limit // 2]]
    seen_items: set[str] = set()
    for t in outcome.fit_tokens:
        item = item_of(t.name)
        if item not in seen_items and len(picked) < limit:
            picked.append((t, "fitted"))
            seen_items.add(item)
    for t in outcome.fit_tokens:
        if len(picked) >= limit:
            break
        if all(t is not p for p, _ in picked):
            picked.append((t, "fitted"))
    return picked[:limit]


def _at_sharpness_limit(o: FitOutcome) -> list[str]:
    """Phoneme/channel/side whose fitted dominance sits at (within 2 % of) the sharpness limit."""
    from animatronic.fit.problem import SHARPNESS_SCALE_S
    from animatronic.engine.params import IDX

    ps, table, out = o.problem.params, o.solution.params.table, []
    for c, ch in enumerate(ps.channels):
        for p in sorted({q for fp in o.problem.free for q in fp.phonemes}):
            for side in ("bw", "fw"):
                fall = table[IDX[f"theta_{side}"], p, c] * SHARPNESS_SCALE_S ** table[IDX[f"c_{side}"], p, c]
                if fall > 0.98 * o.problem.sharpness:
                    out.append(f"{ps.phonemes[p]}/{ch}/{side}")
    return out


def _rmse_rows(label: str, before: Scores | None, after: Scores | None) -> str:
    if before is None or after is None:
        return ""
    return f"| {label} | {before.frames} | {before.rmse:.4f} | {after.rmse:.4f} |\n"


def write_report(outcome: FitOutcome, path: str | os.PathLike[str], corpus_dir: str | os.PathLike[str],
                 command: str = "", max_plots: int = MAX_PLOTS) -> list[Path]:
    """Write REPORT.md and its PNGs (all or none of them); returns the PNG paths."""
    o = outcome
    report = Path(path)
    fit_ps = o.solution.params
    init_ps = o.problem.params
    pngs: list[Path] = []
    try:
        for tok, role in _pick(o, max_plots):
            png = report.with_name(f"{report.stem}-{tok.name}.png")
            tok, note = _in_model_frame(o, tok)
            plot_token(tok, fit_ps, init_ps, png, title=f"{tok.name} ({role}){note}")
            pngs.append(png)
        with atomic_write(report) as f:
            f.write(_markdown(o, corpus_dir, command, pngs))
    except BaseException:
        for png in pngs:   # no plots without their report
            png.unlink(missing_ok=True)
        raise
    return pngs


def _markdown(o: FitOutcome, corpus_dir: str | os.PathLike[str], command: str, pngs: list[Path]) -> str:
    sol = o.solution
    fit_ps = sol.params
    md = [f"# Fit report: {os.fspath(corpus_dir)}\n\n"]
    if command:
        md.append(f"    {command}\n\n")
    md.append(f"- initial parameters: `{o.initial.path}` (model `{o.initial.model}`, shape `{o.initial.shape}`)\n")
    md.append(f"- tokens: {len(o.fit_tokens)} fitted, {len(o.held_tokens)} held out"
              + (f" ({', '.join(t.name for t in o.held_tokens)})" if o.held_tokens else "") + "\n")
    md.append(f"- channels: {', '.join(fit_ps.channels)}; free parameters: {len(o.problem.free)}\n")
    md.append(f"- solver: scipy `least_squares`, method `trf` (2-D subspace trust region, `lsmr`), "
              f"analytic sparse Jacobian; {sol.iterations} iterations, {sol.evaluations} evaluations, "
              f"{sol.seconds:.2f} s; {sol.message}\n")
    p = o.problem
    if p.sharpness:
        from animatronic.fit.problem import SHARPNESS_SCALE_S
        at_limit = _at_sharpness_limit(o)
        md.append(f"- sharpness limit: no dominance below e^-{p.sharpness:g} of its peak within "
                  f"{SHARPNESS_SCALE_S * 1000:g} ms of its target (`--sharpness`); "
                  + (f"at the limit: {', '.join(at_limit)}" if at_limit else "no fitted dominance at the limit") + "\n")
    else:
        md.append("- sharpness limit: off\n")
    for note in o.notes:
        md.append(f"- note: {note}\n")
    md.append("\n## RMSE (mm)\n\n| tokens | frames | initial | fitted |\n|---|---|---|---|\n")
    md.append(_rmse_rows("fitted", o.before, o.after))
    md.append(_rmse_rows("held out", o.held_before, o.held_after))

    md.append("\n### Per channel\n\n| channel | fitted: initial | fitted: after |"
              + (" held out: after |" if o.held_after else "") + "\n|---|---|---|" + ("---|" if o.held_after else "") + "\n")
    for ch in fit_ps.channels:
        md.append(f"| {ch} | {o.before.per_channel[ch]:.4f} | {o.after.per_channel[ch]:.4f} |"
                  + (f" {o.held_after.per_channel[ch]:.4f} |" if o.held_after else "") + "\n")
    md.append("\n### Per phoneme (frames inside its segments, all channels)\n\n"
              "| phoneme | initial | fitted |" + (" held out |" if o.held_after else "")
              + "\n|---|---|---|" + ("---|" if o.held_after else "") + "\n")
    for ph, v in o.after.per_phoneme.items():
        held = o.held_after.per_phoneme.get(ph) if o.held_after else None
        md.append(f"| {ph} | {o.before.per_phoneme[ph]:.4f} | {v:.4f} |"
                  + ((f" {held:.4f} |" if held is not None else " |") if o.held_after else "") + "\n")

    md.append("\n## Coefficients\n\nStandard errors from the Jacobian at the solution "
              "(s^2 (J^T J)^+): a large one means the corpus does not pin that coefficient.\n\n"
              "| coefficient[phonemes/channel] | initial | fitted | std. error | lower | upper |\n"
              "|---|---|---|---|---|---|\n")
    for label, x0, x1, se, lo, hi in zip(o.problem.labels(), o.problem.x0, sol.x, sol.std_error,
                                         o.problem.lower, o.problem.upper):
        md.append(f"| {label} | {x0:.4g} | {x1:.4g} | {se:.3g} | {lo:.4g} | {hi:.4g} |\n")

    if pngs:
        md.append("\n## Recorded and fitted trajectories\n\nBlack: recorded; red: fitted; grey dotted: "
                  "initial; dashed: normalised dominance of each segment (right axis).\n\n")
        for png in pngs:
            md.append(f"![{png.stem}]({png.name})\n\n")
    return "".join(md)

