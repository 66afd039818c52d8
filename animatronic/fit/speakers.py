"""Fitting several speakers at once: a per-speaker normalisation and a prior towards the initial set.

Speakers' lips and jaws differ in size, and each recording measures from its own zero (the
importers zero the lip aperture at the tightest constriction of the speech, which is a closure
only where the speech has a bilabial). So the model does not predict a recording directly: for
speaker s and channel c the recording is

    y_sc(t) = o_sc + exp(u_sc) * F_c(t)

with an offset o_sc (mm) and a log-gain u_sc fitted with the model's coefficients. The canonical
model F is what the parameter file holds and what the robot plays.

Offsets and gains leave the model's frame undetermined (all targets shifted or scaled together fit
as well, the speakers' normalisation undoing it). The frame is pinned the way the result is used:
coefficients not free stay as the initial file has them (the silence `pau` at 0 mm is the rest
pose), and every free coefficient is pulled towards its initial value by a prior, so the fitted
file stays in the initial file's millimetres (the robots' calibrations are made for them) and
phones the data do not cover keep their values consistently. The prior's weight is also the guard
against overfitting a few sentences: `fit` chooses it by held-out score (pipeline.py).

Prior rows, per free coefficient j: sqrt(weight * n_frames) * (x_j - x0_j) / sigma_j, where n_frames
is the number of data residuals per channel (so the weight is a ratio to the mean squared error
per frame and channel, mm^2)
and sigma_j the coefficient's natural scale (PRIOR_SCALE: for a target, the spread (standard
deviation) of the initial file's targets on its channel, which puts the jaw's 20 mm and the
protrusion's 2 mm on one footing; half the initial value for a theta, ...).

Bounds. Free, the offset and gain fit whatever the targets say when a recording speaks few phones
(two /sa/ phones: any two targets, through a jaw gain of x14 and an offset of -61 mm). A fit of
real speakers therefore bounds them (`gain_range`, `offset_margin`): each gain inside a range of
physical size ratios, and each offset within a margin of the speaker's tightest posture on the
channel (the 2nd percentile of its frames), since the model's zero, contact of the lips and the
jaw at rest, is where every speaker is tightest whatever the importer's zero. By default the gain
lies in GAIN_RANGE and the offset is free.

A speaker is the part of a token's name before its first `_` (MOCHA `fsew0_001`, X-ray microbeam
`jw11_tp005_03`, Haskins `F01_B01_S01_R01_N`), or the whole name.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from animatronic.fit.problem import Problem
from animatronic.fit.solve import FitToken, Progress, Residuals, least_squares_trf, standard_errors

#: sigma_j of the prior, by coefficient: an absolute scale; ("relative", f, floor) for f * |x0|, for
#: coefficients whose size varies by orders of magnitude; ("spread", f, floor) for f times the
#: standard deviation of the initial targets on the coefficient's channel.
PRIOR_SCALE: dict[str, float | tuple[str, float, float]] = {
    "target": ("spread", 1.0, 0.1), "theta_bw": ("relative", 0.5, 1.0), "theta_fw": ("relative", 0.5, 1.0),
    "alpha": ("relative", 0.5, 0.05), "c_bw": 0.5, "c_fw": 0.5, "beta_bw": 0.1, "beta_fw": 0.1,
    "p_bw": 0.5, "p_fw": 0.5, "resistance": 0.05, "anchor": 0.2,
}


#: The gains' default box: wide enough for any scale mismatch (the fit's own --normalise); a fit
#: of real speakers narrows it (Options.gain_range).
GAIN_RANGE = (0.02, 50.0)


def speaker_of(name: str) -> str:
    """The speaker of a token: its name up to the first `_` (module docstring)."""
    return name.split("_", 1)[0] or name


def best_affine(f: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Each column of f through the offset and positive gain that fit y's column best (least squares):
    how a speaker the fit never saw is scored, since a new speaker's size is not known in advance."""
    out = np.empty_like(f)
    for c in range(f.shape[1]):
        fc, yc = f[:, c], y[:, c]
        var = float(np.var(fc))
        g = max(float(np.mean((fc - fc.mean()) * (yc - yc.mean()))) / var, 0.0) if var > 1e-12 else 0.0
        out[:, c] = yc.mean() + g * (fc - fc.mean())
    return out


def prior_scale(problem: Problem) -> np.ndarray:
    from animatronic.engine.params import IDX

    targets = problem.params.table[IDX["target"]]
    out = np.empty(len(problem.free))
    for j, fp in enumerate(problem.free):
        spec = PRIOR_SCALE[fp.coef]
        if isinstance(spec, tuple):
            kind, f, floor = spec
            size = float(np.std(targets[:, fp.channel])) if kind == "spread" else abs(problem.x0[j])
            out[j] = max(f * size, floor)
        else:
            out[j] = spec
    return out


@dataclass(frozen=True)
class Normalisation:
    """Fitted offset (mm) and gain per speaker and channel."""

    speakers: tuple[str, ...]
    channels: tuple[str, ...]
    offset: np.ndarray      # (speakers, channels)
    gain: np.ndarray        # (speakers, channels), > 0

    def apply(self, speaker: str, f: np.ndarray) -> np.ndarray:
        s = self.speakers.index(speaker)
        return self.offset[s] + self.gain[s] * f


class NormalisedResiduals:
    """r(x) = o + exp(u) * F(x_model) - y over the tokens, the sharpness rows, and the prior rows.

    x = [model parameters (problem.free), offsets (speakers x channels), log-gains (same)]."""

    def __init__(self, problem: Problem, tokens: Sequence[FitToken], prior_weight: float,
                 prior_factor: np.ndarray | None = None, gain_range: tuple[float, float] | None = None,
                 offset_margin: float | None = None, classes: Sequence[Sequence[int]] = (),
                 class_freedom: float = 1.0):
        self.problem = problem
        self.tokens = list(tokens)
        # The inner residuals on zero recordings are F itself, with the engine's analytic Jacobian.
        zero = [FitToken(t.name, t.times, np.zeros_like(t.y), t.timeline) for t in self.tokens]
        self.inner = Residuals(problem, zero)
        self.n_model = len(problem.free)
        self.speakers = tuple(dict.fromkeys(speaker_of(t.name) for t in self.tokens))
        self.n_ch = len(problem.params.channels)
        n_norm = len(self.speakers) * self.n_ch
        self.n_x = self.n_model + 2 * n_norm
        # Per data row: its (speaker, channel) normalisation index and the recorded value.
        idx, ys = [], []
        for tok in self.tokens:
            s = self.speakers.index(speaker_of(tok.name))
            for c in range(self.n_ch):
                idx.append(np.full(len(tok.times), s * self.n_ch + c))
                ys.append(tok.y[:, c])
        self.norm_index = np.concatenate(idx)
        self.y = np.concatenate(ys)
        self.n_data = len(self.y)
        self.scale = prior_scale(problem)
        # n_data / channels: the weight is per channel, so fitting fewer channels does not change it.
        self.prior = float(np.sqrt(max(prior_weight, 0.0) * self.n_data / max(self.n_ch, 1))) / self.scale
        base = self.prior
        if prior_factor is not None:
            self.prior = self.prior * np.asarray(prior_factor, float)
        self.gain_range = gain_range or GAIN_RANGE
        # Each speaker's tightest posture per channel (2nd percentile of its frames): where the model's
        # contact and rest land, whatever the importer's zero (module docstring, "Bounds").
        self.tightest = np.array([np.percentile(self.y[self.norm_index == k], 2) if (self.norm_index == k).any()
                                  else 0.0 for k in range(n_norm)])
        self.offset_margin = offset_margin
        # Classes (lists of model-parameter indices, each a target of one channel): the prior pulls
        # each member towards its start plus its class's shift z_k, and z_k towards 0 with
        # class_freedom times the member's sigma (the mean of the members'), so a class moves as a
        # whole on what its spoken members say and its unspoken members move with it.
        self.classes = [list(k) for k in classes]
        self.class_of = np.full(self.n_model, -1)
        for k, members in enumerate(self.classes):
            self.class_of[members] = k
        self.class_prior = np.array([float(np.mean(base[m])) / class_freedom for m in self.classes])

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = len(self.speakers) * self.n_ch
        return (x[: self.n_model], x[self.n_model: self.n_model + n],
                x[self.n_model + n: self.n_model + 2 * n])

    def shifts(self, x: np.ndarray) -> np.ndarray:
        """Each model parameter's class shift (0 outside every class)."""
        z = x[self.n_model + 2 * len(self.speakers) * self.n_ch:]
        return np.where(self.class_of >= 0, np.r_[z, 0.0][self.class_of], 0.0)

    def x0(self) -> np.ndarray:
        """The model's start, each speaker's offset and gain from a regression of y on the start's F."""
        xm = np.clip(self.problem.x0, self.problem.lower, self.problem.upper)
        f = self.inner.residual(xm)[: self.n_data]
        n = len(self.speakers) * self.n_ch
        off, logg = np.zeros(n), np.zeros(n)
        for k in range(n):
            sel = self.norm_index == k
            if sel.sum() > 2 and np.std(f[sel]) > 1e-9:
                slope = np.cov(f[sel], self.y[sel])[0, 1] / np.var(f[sel], ddof=1)
                # A gain is a size ratio: a regression slope that is negative or tiny (the start
                # predicts a channel badly) starts at 1 instead.
                g = slope if 0.1 < slope < 10 else 1.0
            else:
                g = 1.0
            logg[k] = np.log(g)
            off[k] = float(np.mean(self.y[sel] - g * f[sel])) if sel.any() else 0.0
        return np.concatenate([xm, off, logg, np.zeros(len(self.classes))])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.speakers) * self.n_ch
        m = self.offset_margin
        off_lo = np.full(n, -np.inf) if m is None else self.tightest - m
        off_hi = np.full(n, np.inf) if m is None else self.tightest + m
        g_lo, g_hi = self.gain_range
        k = len(self.classes)
        lo = np.concatenate([self.problem.lower, off_lo, np.full(n, np.log(g_lo)), np.full(k, -np.inf)])
        hi = np.concatenate([self.problem.upper, off_hi, np.full(n, np.log(g_hi)), np.full(k, np.inf)])
        return lo, hi

    def residual(self, x: np.ndarray) -> np.ndarray:
        xm, off, logg = self.split(x)
        inner = self.inner.residual(xm)
        f = inner[: self.n_data]
        data = off[self.norm_index] + np.exp(logg)[self.norm_index] * f - self.y
        z = x[len(x) - len(self.classes):] if self.classes else np.zeros(0)
        return np.concatenate([data, inner[self.n_data:], self.prior * (xm - self.problem.x0 - self.shifts(x)),
                               self.class_prior * z])

    def jacobian(self, x: np.ndarray):
        from scipy.sparse import csr_matrix, diags, hstack, vstack

        xm, off, logg = self.split(x)
        J = self.inner.jacobian(xm).tocsr()
        f = self.inner.residual(xm)[: self.n_data]
        gain = np.exp(logg)[self.norm_index]
        n = len(self.speakers) * self.n_ch
        rows = np.arange(self.n_data)
        data_model = diags(gain) @ J[: self.n_data]
        data_off = csr_matrix((np.ones(self.n_data), (rows, self.norm_index)), shape=(self.n_data, n))
        data_gain = csr_matrix((gain * f, (rows, self.norm_index)), shape=(self.n_data, n))
        extra = J[self.n_data:]
        m = self.n_model
        prior_w = np.broadcast_to(self.prior, (m,))
        prior = csr_matrix((prior_w, (np.arange(m), np.arange(m))), shape=(m, m))
        k = len(self.classes)
        zeros = lambda r: csr_matrix((r, 2 * n + k))  # noqa: E731
        inside = np.flatnonzero(self.class_of >= 0)
        prior_z = csr_matrix((-prior_w[inside], (inside, self.class_of[inside])), shape=(m, k))
        blocks = [hstack([data_model, data_off, data_gain, csr_matrix((self.n_data, k))]),
                  hstack([extra, zeros(extra.shape[0])]),
                  hstack([prior, csr_matrix((m, 2 * n)), prior_z])]
        if k:
            blocks.append(hstack([csr_matrix((k, m + 2 * n)),
                                  csr_matrix((self.class_prior, (np.arange(k), np.arange(k))), shape=(k, k))]))
        return vstack(blocks).tocsr()

    def normalisation(self, x: np.ndarray) -> Normalisation:
        _, off, logg = self.split(x)
        shape = (len(self.speakers), self.n_ch)
        return Normalisation(self.speakers, tuple(self.problem.params.channels),
                             off.reshape(shape), np.exp(logg).reshape(shape))


@dataclass(frozen=True)
class NormalisedSolution:
    x: np.ndarray             # the model's free parameters
    params: object            # ParamSet of the fitted channels
    normalisation: Normalisation
    iterations: int
    evaluations: int
    seconds: float
    rmse: float               # data rows, after normalisation, mm
    message: str
    std_error: np.ndarray     # per model parameter


def solve_normalised(problem: Problem, tokens: Sequence[FitToken], *, prior_weight: float,
                     max_evaluations: int = 100, ftol: float = 1e-4,
                     progress: Progress | None = None, prior_factor: np.ndarray | None = None,
                     gain_range: tuple[float, float] | None = None,
                     offset_margin: float | None = None, classes: Sequence[Sequence[int]] = (),
                     class_freedom: float = 1.0) -> NormalisedSolution:
    """Least squares of the model with a normalisation per speaker (scipy `least_squares`, `trf`);
    prior_factor multiplies each free parameter's prior row, gain_range and offset_margin bound the
    normalisation (NormalisedResiduals)."""
    res = NormalisedResiduals(problem, tokens, prior_weight, prior_factor, gain_range, offset_margin,
                              classes, class_freedom)
    out, seconds, rmse = least_squares_trf(res.residual, res.jacobian, res.n_data, res.x0(), res.bounds(),
                                           ftol=ftol, max_evaluations=max_evaluations, progress=progress)
    r = out.fun[: res.n_data]
    xm = out.x[: res.n_model]
    J = out.jac[: res.n_data]
    se = standard_errors(J, r, len(out.x))[: res.n_model]
    return NormalisedSolution(xm, problem.paramset(xm), res.normalisation(out.x), int(out.njev),
                              int(out.nfev), seconds, rmse, str(out.message), se)
