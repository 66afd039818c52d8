"""`animatronic fit` end to end: corpus + initial parameters + options -> fitted parameters and scores.

Kept apart from the command module so tests and benchmarks run the same path without argparse.
Scores come from the engine's own `evaluate` (what `plan` computes), not from the solver's dense
copy, so the RMSE written into FITTED.yaml is the RMSE a user gets.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from animatronic.errors import ConfigError
from animatronic.fit.corpus import Token, common_channels, holdout_split, load_corpus
from animatronic.fit.problem import (DEFAULT_SHARPNESS, Problem, build_problem, parse_bounds, parse_free,
                                     parse_ties)
from animatronic.fit.solve import FitToken, Progress, Solution, solve
from animatronic.engine.params import ParamSet, dump_params
from animatronic.engine.model import evaluate, resolve


#: Prior factor of a target that moves with its class only (Options.target_classes): its own
#: deviation from start + shift is pinned.
PINNED = 10.0


@dataclass(frozen=True)
class Options:
    free: str | None = None                 # comma list, default problem.DEFAULT_FREE
    phonemes: str | None = None             # comma list, default every phoneme the corpus uses
    channels: str | None = None             # comma list, default every channel the corpus records
    ties: Sequence[str] = ()
    bounds: Sequence[str] = ()
    holdout: int = 0
    max_evaluations: int = 100
    ftol: float = 1e-4
    sharpness: float | None = DEFAULT_SHARPNESS   # see problem.SHARPNESS_SCALE_S; None = no limit
    normalise: bool = False                 # an offset and a gain per speaker and channel (speakers.py)
    prior: float = 0.0                      # weight of the pull towards the initial values (speakers.py)
    tie_classes: bool = False               # phonemes with identical initial coefficients fit as one
    keep_closures: bool = False             # closure phones keep their dominance (problem.keep_closures)
    speech_only: bool = False               # score and fit the frames inside speech segments only
    leave_out: bool = False                 # also fit once per recording left out, and score on it
    lead: float | None = None               # s: the fitted file's lead (docs/model.md); None: INIT's
    # Guards of a fit of few recordings (docs/fit.md, "Plausible targets"), all off by default:
    min_frames: int = 0                     # a phoneme with fewer frames inside its segments stays as INIT has it
    thin_frames: float = 0.0                # prior of a phoneme seen in n frames x sqrt(1 + thin_frames / n)
    gain_range: tuple[float, float] | None = None   # each speaker's gain inside it (--normalise)
    offset_margin: float | None = None      # mm: each offset within this of the speaker's tightest posture
    target_boxes: Sequence[tuple[str, str, float, float]] = ()   # (phoneme, channel, lo, hi) of its target
    # (channel, phonemes): classes whose targets on a channel share a shift under the prior
    # (speakers.NormalisedResiduals); members with too little evidence move with their class only.
    target_classes: Sequence[tuple[str, Sequence[str]]] = ()
    class_freedom: float = 1.0              # the class shift's sigma over its members' (--normalise)


@dataclass
class Scores:
    """RMSE (mm) of some tokens: overall, per channel, per phoneme (frames inside its segments)."""

    rmse: float
    per_channel: dict[str, float]
    per_phoneme: dict[str, float]
    frames: int


@dataclass
class FitOutcome:
    initial: ParamSet                  # the whole INIT set
    fitted: ParamSet                   # the whole set with the fitted coefficients
    problem: Problem
    solution: Solution
    tokens: list[Token]
    fit_tokens: list[FitToken]
    held_tokens: list[FitToken]
    before: Scores
    after: Scores
    held_before: Scores | None
    held_after: Scores | None
    notes: list[str] = field(default_factory=list)
    left_out: list = field(default_factory=list)        # LeftOut folds, with Options.leave_out


def _names(spec: str | None) -> list[str] | None:
    return None if spec is None else [n.strip() for n in spec.split(",") if n.strip()]


def prepare(tokens: Sequence[Token], init: ParamSet, channels: list[str],
            speech_only: bool = False) -> list[FitToken]:
    """The tokens' recorded frames of `channels` (with `speech_only`, those inside a segment that is
    not the silence phoneme: a pause's posture is the speaker's own, and need not be the model's rest)."""
    ps = init.select_channels(channels)
    out = []
    for t in tokens:
        y = np.column_stack([t.recording.channel(ch) for ch in channels])
        timeline = resolve(list(t.segments), ps)
        keep = speech_mask(timeline, ps, t.recording.times) if speech_only else np.ones(len(y), bool)
        if keep.sum() < 2:
            raise ConfigError(f"{t.name}: fewer than two recorded frames inside its speech")
        out.append(FitToken(t.name, t.recording.times[keep], y[keep], timeline))
    return out


def speech_mask(timeline, ps: ParamSet, times: np.ndarray) -> np.ndarray:
    """Frames inside a segment whose phoneme is not the parameter file's silence."""
    seg = np.searchsorted(timeline.start, times, side="right") - 1
    inside = (seg >= 0) & (times <= timeline.end[np.clip(seg, 0, None)])
    silence = ps.phoneme_index(ps.silence) if ps.silence is not None else -1
    return inside & (timeline.phoneme[np.clip(seg, 0, None)] != silence)


def choose_channels(tokens: Sequence[Token], init: ParamSet, spec: str | None, notes: list[str]) -> list[str]:
    recorded = common_channels(tokens)
    asked = _names(spec)
    if asked is None:
        unknown = [ch for ch in recorded if ch not in init.channels]
        if unknown:
            notes.append(f"channels {', '.join(unknown)} are recorded but not in {init.path}: not fitted")
        chosen = [ch for ch in recorded if ch in init.channels]
        if not chosen:
            raise ConfigError(f"the corpus records {', '.join(recorded)}; {init.path} has none of them")
        return chosen
    for ch in asked:
        if ch not in init.channels:
            raise ConfigError(f"--channels: {ch!r} is not a channel of {init.path}")
        if ch not in recorded:
            raise ConfigError(f"--channels: {ch!r} is not recorded in every token of the corpus")
    if not asked:
        raise ConfigError("--channels: no channel named")
    return list(dict.fromkeys(asked))


def recorded_phonemes(token: FitToken) -> np.ndarray:
    """Phonemes of the segments that overlap the recorded frames (a token's labels may reach
    beyond its recording: phonemes only out there are barely constrained by it)."""
    tl = token.timeline
    inside = (tl.end > token.times[0]) & (tl.start <= token.times[-1])
    return tl.phoneme[inside]


def choose_phonemes(fit_tokens: Sequence[FitToken], ps: ParamSet, spec: str | None) -> list[int]:
    used = sorted({int(p) for t in fit_tokens for p in recorded_phonemes(t)})
    asked = _names(spec)
    if asked is None:
        return used
    out = []
    for name in asked:
        ph = ps.resolve_label(name)
        if ph is None:
            raise ConfigError(f"--phonemes: {name!r} is not a phoneme or alias of {ps.path}")
        idx = ps.phoneme_index(ph)
        if idx not in used:
            raise ConfigError(f"--phonemes: {name!r} does not occur in the fitted tokens")
        out.append(idx)
    return list(dict.fromkeys(out))


def score(tokens: Sequence[FitToken], ps: ParamSet, normalisation=None) -> Scores:
    """Engine predictions against the recordings (through each speaker's normalisation, if given;
    a speaker it does not know is scored through the best offset and gain for its own frames)."""
    sq_ch = np.zeros(len(ps.channels))
    sq_ph: dict[str, list[float]] = {}
    frames = 0
    for t in tokens:
        err = predict(t, ps, normalisation) - t.y
        sq_ch += (err ** 2).sum(axis=0)
        frames += len(t.times)
        seg = np.clip(np.searchsorted(t.timeline.start, t.times, side="right") - 1, 0, len(t.timeline) - 1)
        per_frame = (err ** 2).sum(axis=1)
        for p in np.unique(t.timeline.phoneme[seg]):
            sel = t.timeline.phoneme[seg] == p
            acc = sq_ph.setdefault(ps.phonemes[p], [0.0, 0])
            acc[0] += float(per_frame[sel].sum())
            acc[1] += int(sel.sum()) * len(ps.channels)
    n = max(frames, 1)
    return Scores(
        rmse=float(np.sqrt(sq_ch.sum() / (n * len(ps.channels)))),
        per_channel={ch: float(np.sqrt(sq_ch[c] / n)) for c, ch in enumerate(ps.channels)},
        per_phoneme={ph: float(np.sqrt(s / max(k, 1))) for ph, (s, k) in sorted(sq_ph.items())},
        frames=frames,
    )


def predict(token: FitToken, ps: ParamSet, normalisation=None) -> np.ndarray:
    """The engine's prediction of a token's recording, normalised to its speaker when asked."""
    f = evaluate(token.timeline, ps, token.times)
    if normalisation is None:
        return f
    from animatronic.fit.speakers import best_affine, speaker_of

    speaker = speaker_of(token.name)
    if speaker in normalisation.speakers:
        return normalisation.apply(speaker, f)
    return best_affine(f, token.y)


def correlations(tokens: Sequence[FitToken], ps: ParamSet) -> dict[str, float]:
    """Pearson r, pooled over the tokens' frames, of the canonical model against each recorded
    channel, and of the lip aperture LA = ULO + LLO when both are fitted: what a speaker's size and
    zero cannot change, so it judges recordings of speakers the fit never saw."""
    f = np.concatenate([evaluate(t.timeline, ps, t.times) for t in tokens])
    y = np.concatenate([t.y for t in tokens])
    pairs = {ch: (f[:, c], y[:, c]) for c, ch in enumerate(ps.channels)}
    if "ULO" in ps.channels and "LLO" in ps.channels:
        u, l_ = ps.channels.index("ULO"), ps.channels.index("LLO")
        pairs = {"LA": (f[:, u] + f[:, l_], y[:, u] + y[:, l_]), **pairs}
    return {name: pearson(a, b) for name, (a, b) in pairs.items()}


def pearson(a: np.ndarray, b: np.ndarray) -> float:
    """r of two series; 0 where either does not vary (a flat prediction follows nothing)."""
    a, b = a - a.mean(), b - b.mean()
    den = float(np.sqrt((a * a).sum() * (b * b).sum()))
    return float((a * b).sum() / den) if den > 1e-12 else 0.0


def merge(init: ParamSet, fitted_channels: ParamSet) -> ParamSet:
    """The whole initial set with the fitted channels' coefficients replaced."""
    table = init.table.copy()
    for c, ch in enumerate(fitted_channels.channels):
        table[:, :, init.channels.index(ch)] = fitted_channels.table[:, :, c]
    return init.with_table(table)


def fit_corpus(corpus_dir: str | os.PathLike[str], init: ParamSet, options: Options,
               progress: Progress | None = None) -> FitOutcome:
    tokens = load_corpus(corpus_dir)
    notes: list[str] = []
    init = with_lead(init, options.lead)
    channels = choose_channels(tokens, init, options.channels, notes)
    fit_idx, held_idx = holdout_split(tokens, options.holdout)
    prepared = prepare(tokens, init, channels, options.speech_only)
    fit_tokens = [prepared[i] for i in fit_idx]
    held_tokens = [prepared[i] for i in held_idx]
    outcome = fit_prepared(init, channels, fit_tokens, held_tokens, options, notes, progress)
    outcome.tokens = list(tokens)
    if options.leave_out:
        outcome.left_out = leave_one_out(init, channels, fit_tokens, options, progress)
    return outcome


def with_lead(init: ParamSet, lead: float | None) -> ParamSet:
    """INIT with the lead the fit is to use (docs/model.md, "Lead"), checked as the file's would be."""
    if lead is None:
        return init
    from dataclasses import replace

    from animatronic.engine.params import MAX_LEAD_S
    if not (np.isfinite(lead) and abs(lead) <= MAX_LEAD_S):
        raise ConfigError(f"--lead: must be seconds between -{MAX_LEAD_S:g} and {MAX_LEAD_S:g}, got {lead}")
    return replace(init, lead=float(lead))


def fit_prepared(init: ParamSet, channels: list[str], fit_tokens: list[FitToken], held_tokens: list[FitToken],
                 options: Options, notes: list[str] | None = None,
                 progress: Progress | None = None) -> FitOutcome:
    """The fit of prepared tokens (fit_corpus without the corpus folder): also each leave-one-out fold."""
    notes = [] if notes is None else notes
    ps = init.select_channels(channels)
    free = parse_free(options.free)
    phonemes = choose_phonemes(fit_tokens, ps, options.phonemes)
    frames = phoneme_frames(fit_tokens, len(ps.phonemes))
    if options.min_frames:
        thin = [ps.phonemes[p] for p in phonemes if frames[p] < options.min_frames]
        if thin:
            notes.append(f"fewer than {options.min_frames} frames, kept as {init.path} has them: {', '.join(thin)}")
        phonemes = [p for p in phonemes if frames[p] >= options.min_frames]
    # Class members the fit has too little of (or none): their targets move with their class only.
    pinned = sorted({ps.phoneme_index(n) for _, names in options.target_classes for n in names
                     if n in ps.phonemes} - set(phonemes))
    phonemes = list(phonemes) + pinned
    ties = parse_ties(options.ties, free, ps)
    if options.tie_classes:
        from animatronic.fit.problem import identical_classes
        # Every free coefficient a user's --tie does not already share among these phonemes.
        for members in identical_classes(ps, phonemes):
            coefs = {c for c in free if not any(c in uc and set(members) & set(up) for uc, up in ties)}
            if coefs:
                ties.append((coefs, members))
    fitted_names = {ps.phonemes[p] for p in phonemes}
    for coefs, tied in ties:
        absent = [ph for ph in tied if ph not in fitted_names]
        if absent:
            notes.append(f"--tie {','.join(sorted(coefs))}: {', '.join(absent)} not fitted here "
                         f"(not in the fitted tokens or not in --phonemes): tied without them")
    bounds = parse_bounds(options.bounds, free)
    ys = np.concatenate([t.y for t in fit_tokens])
    ranges = np.column_stack([ys.min(axis=0), ys.max(axis=0)])
    problem = build_problem(ps, phonemes, free, ties, ranges, bounds, options.sharpness)
    if options.keep_closures:
        from animatronic.fit.problem import keep_closures
        problem = keep_closures(problem)
    if options.target_boxes:
        problem = box_targets(problem, options.target_boxes)
    if options.normalise:
        from animatronic.fit.speakers import solve_normalised
        # A phoneme seen in few frames is pulled harder towards its start (its evidence is thin).
        factor = np.array([PINNED if set(fp.phonemes) <= set(pinned) else
                           np.sqrt(1.0 + options.thin_frames / max(float(sum(frames[p] for p in fp.phonemes)), 1.0))
                           for fp in problem.free])
        classes = []
        for ch, names in options.target_classes:
            idx = {ps.phoneme_index(n) for n in names if n in ps.phonemes}
            members = [j for j, fp in enumerate(problem.free) if fp.coef == "target"
                       and ps.channels[fp.channel] == ch and len(fp.phonemes) == 1 and fp.phonemes[0] in idx]
            if members:
                classes.append(members)
        solution = solve_normalised(problem, fit_tokens, prior_weight=options.prior,
                                    max_evaluations=options.max_evaluations, ftol=options.ftol,
                                    progress=progress, prior_factor=factor,
                                    gain_range=options.gain_range, offset_margin=options.offset_margin,
                                    classes=classes, class_freedom=options.class_freedom)
        norm = solution.normalisation
        # Before the fit, each speaker is seen through its best offset and gain for the initial set.
        before = score(fit_tokens, ps, _EMPTY)
    else:
        if options.prior:
            raise ConfigError("--prior: only with --normalise")
        solution = solve(problem, fit_tokens, max_evaluations=options.max_evaluations,
                         ftol=options.ftol, progress=progress)
        norm = None
        before = score(fit_tokens, ps)
    fitted = merge(init, solution.params)
    held_norm = _EMPTY if options.normalise else None
    return FitOutcome(
        initial=init, fitted=fitted, problem=problem, solution=solution, tokens=[],
        fit_tokens=fit_tokens, held_tokens=held_tokens,
        before=before, after=score(fit_tokens, solution.params, norm),
        held_before=score(held_tokens, ps, held_norm) if held_tokens else None,
        held_after=score(held_tokens, solution.params, held_norm) if held_tokens else None,
        notes=notes,
    )


def phoneme_frames(tokens: Sequence[FitToken], n_phonemes: int) -> np.ndarray:
    """Per phoneme index, the tokens' frames inside its segments: the evidence a fit has of it."""
    out = np.zeros(n_phonemes, int)
    for t in tokens:
        seg = np.clip(np.searchsorted(t.timeline.start, t.times, side="right") - 1, 0, len(t.timeline) - 1)
        np.add.at(out, t.timeline.phoneme[seg], 1)
    return out


def box_targets(problem: Problem, boxes: Sequence[tuple[str, str, float, float]]) -> Problem:
    """The problem with each named phoneme's free target on a channel held inside [lo, hi] (a tied
    class inside every member's box); the start is clipped into the box as well."""
    from dataclasses import replace

    ps = problem.params
    box = {(ph, ch): (lo, hi) for ph, ch, lo, hi in boxes}
    lower, upper = problem.lower.copy(), problem.upper.copy()
    for j, fp in enumerate(problem.free):
        if fp.coef != "target":
            continue
        for p in fp.phonemes:
            lo, hi = box.get((ps.phonemes[p], ps.channels[fp.channel]), (-np.inf, np.inf))
            lower[j], upper[j] = max(lower[j], lo), min(upper[j], hi)
        if lower[j] > upper[j]:
            raise ConfigError(f"{fp.label(ps)}: its boxes do not overlap")
    x0 = np.clip(problem.x0, lower, upper)
    return replace(problem, lower=lower, upper=upper, x0=x0)


class _Empty:
    """A normalisation that knows no speaker: every token through its own best offset and gain."""
    speakers: tuple[str, ...] = ()


_EMPTY = _Empty()


def recording_of(name: str) -> str:
    """The recording a token was cut from: its name without a trailing repetition number."""
    from animatronic.fit.corpus import item_of
    return item_of(name)


@dataclass
class LeftOut:
    """One leave-one-out fold: the recording held back, and the fit of all the others."""

    recording: str
    outcome: FitOutcome
    tokens: list[FitToken]        # the recording's tokens


def leave_one_out(init: ParamSet, channels: list[str], tokens: Sequence[FitToken], options: Options,
                  progress: Progress | None = None) -> list[LeftOut]:
    """Fit once per recording, on all the others, keeping that recording's tokens for scoring."""
    recordings = list(dict.fromkeys(recording_of(t.name) for t in tokens))
    if len(recordings) < 2:
        raise ConfigError("--leave-out: the corpus has a single recording; nothing to fit the others on")
    folds = []
    for k, rec in enumerate(recordings, start=1):
        held = [t for t in tokens if recording_of(t.name) == rec]
        rest = [t for t in tokens if recording_of(t.name) != rec]
        name = held[0].name if len(held) == 1 else rec    # a lone token is its own recording
        if progress is not None:
            sys.stderr.write(f"leave-one-out {k}/{len(recordings)}: fitting without {name}\n")
        folds.append(LeftOut(name, fit_prepared(init, channels, rest, held, options, [], progress), held))
    return folds


def summary(outcome: FitOutcome, corpus_dir: str | os.PathLike[str]) -> str:
    """The comment at the top of FITTED.yaml."""
    o = outcome
    lines = [
        f"Fitted by `animatronic fit` from {os.fspath(corpus_dir)} (initial: {o.initial.path})",
        f"tokens fitted: {len(o.fit_tokens)}, held out: {len(o.held_tokens)}; "
        f"channels: {', '.join(o.problem.params.channels)}; free parameters: {len(o.problem.free)}",
        f"RMSE on fitted tokens: {o.after.rmse:.4f} mm (initial {o.before.rmse:.4f} mm)",
    ]
    lines.append("  per channel: " + ", ".join(f"{ch} {v:.4f}" for ch, v in o.after.per_channel.items()))
    if o.held_after is not None:
        lines.append(f"RMSE on held-out tokens: {o.held_after.rmse:.4f} mm")
        lines.append("  per channel: " + ", ".join(f"{ch} {v:.4f}" for ch, v in o.held_after.per_channel.items()))
    if hasattr(o.solution, "normalisation"):
        n = o.solution.normalisation
        lines.append("per-speaker normalisation (offset mm, gain): " + "; ".join(
            f"{sp} " + ", ".join(f"{ch} {n.offset[s, c]:+.2f} x{n.gain[s, c]:.2f}" for c, ch in enumerate(n.channels))
            for s, sp in enumerate(n.speakers)))
    for fold in o.left_out:
        r = correlations(fold.tokens, fold.outcome.solution.params)
        lines.append(f"left out {fold.recording} (fitted on the others): r " +
                     ", ".join(f"{k} {v:.3f}" for k, v in r.items()))
    lines.append(f"trust-region iterations: {o.solution.iterations}, evaluations: {o.solution.evaluations}, "
                 f"{o.solution.seconds:.2f} s")
    return "\n".join(lines)


def write_fitted(outcome: FitOutcome, path: str | os.PathLike[str], corpus_dir: str | os.PathLike[str]) -> None:
    dump_params(outcome.fitted, path, comment=summary(outcome, corpus_dir))


def stderr_progress(iteration: int, rmse: float, evaluations: int, seconds: float) -> None:
    sys.stderr.write(f"iteration {iteration:3d}  RMSE {rmse:.4f} mm  ({evaluations} evaluations, {seconds:.1f} s)\n")
    sys.stderr.flush()
