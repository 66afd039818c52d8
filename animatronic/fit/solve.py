"""The solver: scipy's trust-region-reflective least squares on (model - recorded), analytic Jacobian.

The residual vector is (F - Y) over tokens x fitted channels x recorded frames (paper eq. 18).
Each (token, channel) block is evaluated densely with the engine's own normalised weights
(`animatronic.engine.model.weights`) and per-segment terms (`channel_terms`), so model and derivatives are
the engine's formulas; the dense sum has no skip rule and agrees with `evaluate` far below 1e-6 mm.

Jacobian. With the normalised weights wn_i = w_i / sum_j w_j and F = sum_i T_i S_i wn_i, a coefficient
x that enters only log w_i gives dF/dx = wn_i (T_i S_i - F) d(log w_i)/dx; targets give S_i wn_i and
the shape coefficients T_i wn_i dS_i/dx. That covers target, alpha, theta, c, beta and p in closed
form. Resistance and anchor move other segments' extents (h, g, t_i), so their columns are central
differences of the one block they touch. Every column is non-zero only in the blocks of the tokens
that contain its phonemes: the Jacobian is returned sparse, and `trf` with `tr_solver="lsmr"` solves
each trust-region step in a two-dimensional subspace, the method of Cosi et al. (section 5).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from animatronic.fit.problem import SHARPNESS_SCALE_S, Problem
from animatronic.engine.model import ChannelTerms, channel_terms, weights
from animatronic.engine.params import ParamSet
from animatronic.engine.timeline import Timeline

ANALYTIC = frozenset({"target", "alpha", "theta_bw", "theta_fw", "c_bw", "c_fw",
                      "beta_bw", "beta_fw", "p_bw", "p_fw"})

#: Weight of the sharpness limit's residual, in mm per e-fold beyond the limit and per square root
#: of the number of data residuals: an excess of 0.03 e-fold then costs as much as raising the
#: RMSE of every frame by 0.1 mm, so the limit acts as a constraint the solution sits on. (A
#: stiffer weight only slows the trust region down: 10 doubles the iterations of the benchmark.)
PENALTY_MM = 3.0

#: progress(iteration, rmse_mm, function_evaluations, seconds)
Progress = Callable[[int, float, int, float], None]


@dataclass(frozen=True)
class FitToken:
    """A token ready for fitting: recorded frames of the fitted channels and its resolved timeline."""

    name: str
    times: np.ndarray
    y: np.ndarray          # (frames, fitted channels), mm
    timeline: Timeline


@dataclass
class _Block:
    """One (token, channel): the engine's terms, tau and normalised weights per (frame, segment), F."""

    terms: ChannelTerms
    tau: np.ndarray
    wn: np.ndarray
    shape: np.ndarray
    f: np.ndarray


def dense_block(timeline: Timeline, ps: ParamSet, channel: int, times: np.ndarray) -> _Block:
    """F of one channel at `times` over every segment, with the pieces the Jacobian needs.

    The normalised weights are the engine's own dense `weights` (no skip rule), so the model the
    solver fits is the engine's; only the shape factor and the weighted sum are formed here."""
    terms = channel_terms(timeline, ps, channel)
    wn = weights(timeline, ps, times, channel)
    n = len(terms.t)
    tau = np.subtract.outer(times, terms.t)
    shape = terms.shape(np.tile(np.arange(n), len(times)), tau.ravel()).reshape(len(times), n)
    f = (terms.target[None, :] * shape * wn).sum(axis=1)
    return _Block(terms, tau, wn, shape, f)


class Residuals:
    """r(x) and its sparse Jacobian for a Problem over some tokens."""

    def __init__(self, problem: Problem, tokens: Sequence[FitToken]):
        self.problem = problem
        self.tokens = list(tokens)
        n_ch = len(problem.params.channels)
        self.offsets: list[int] = []
        off = 0
        for tok in self.tokens:
            self.offsets.append(off)
            off += len(tok.times) * n_ch
        self.n_rows = off
        # For every (token, channel) block: the free parameters that touch it, with the mask of
        # the block's segments whose phoneme the parameter sets.
        self.touching: list[list[list[tuple[int, np.ndarray]]]] = []
        for tok in self.tokens:
            per_channel: list[list[tuple[int, np.ndarray]]] = [[] for _ in range(n_ch)]
            for j, fp in enumerate(problem.free):
                mask = np.isin(tok.timeline.phoneme, fp.phonemes)
                if mask.any():
                    per_channel[fp.channel].append((j, mask))
            self.touching.append(per_channel)
        self._x: np.ndarray | None = None
        self._blocks: list[list[_Block]] = []
        self.cells = problem.cells if problem.sharpness else ()
        self.penalty = PENALTY_MM * float(np.sqrt(max(self.n_rows, 1)))
        self.log_limit = float(np.log(problem.sharpness)) if problem.sharpness else 0.0

    def _sharpness(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Excess log-fall of each cell over the limit (0 when within it), with its theta and c."""
        if not self.cells:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        theta = np.array([x[cl.theta] if cl.theta >= 0 else cl.theta_value for cl in self.cells])
        c = np.array([x[cl.c] if cl.c >= 0 else cl.c_value for cl in self.cells])
        with np.errstate(divide="ignore"):
            log_fall = np.log(theta) + c * np.log(SHARPNESS_SCALE_S)
        return np.maximum(log_fall - self.log_limit, 0.0), theta, c

    def _evaluate(self, x: np.ndarray) -> None:
        if self._x is not None and np.array_equal(x, self._x):
            return
        ps = self.problem.paramset(x)
        self._blocks = [[dense_block(tok.timeline, ps, c, tok.times) for c in range(len(ps.channels))]
                        for tok in self.tokens]
        self._x = x.copy()

    def residual(self, x: np.ndarray) -> np.ndarray:
        self._evaluate(x)
        parts = [blk.f - tok.y[:, c] for tok, blocks in zip(self.tokens, self._blocks)
                 for c, blk in enumerate(blocks)]
        parts.append(self.penalty * self._sharpness(x)[0])
        return np.concatenate(parts)

    def jacobian(self, x: np.ndarray):
        from scipy.sparse import csr_matrix

        self._evaluate(x)
        ps = self.problem.paramset(x)
        rows: list[np.ndarray] = []
        cols: list[np.ndarray] = []
        vals: list[np.ndarray] = []
        for t, tok in enumerate(self.tokens):
            nf = len(tok.times)
            for c, blk in enumerate(self._blocks[t]):
                touching = self.touching[t][c]
                if not touching:
                    continue
                cache: dict[str, np.ndarray] = {}
                r = self.offsets[t] + c * nf + np.arange(nf)
                for j, mask in touching:
                    coef = self.problem.free[j].coef
                    if coef in ANALYTIC:
                        if coef not in cache:
                            cache[coef] = _analytic(coef, blk, ps.model == "cosi")
                        col = cache[coef][:, mask].sum(axis=1)
                    else:
                        col = self._difference(x, j, tok, c, blk)
                    rows.append(r)
                    cols.append(np.full(nf, j))
                    vals.append(col)
        excess, theta, _ = self._sharpness(x)
        for k, cl in enumerate(self.cells):
            if excess[k] > 0:
                for j, d in ((cl.theta, 1.0 / theta[k]), (cl.c, np.log(SHARPNESS_SCALE_S))):
                    if j >= 0:
                        rows.append(np.array([self.n_rows + k]))
                        cols.append(np.array([j]))
                        vals.append(np.array([self.penalty * d]))
        shape = (self.n_rows + len(self.cells), len(x))
        if rows:
            data = (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols)))
            return csr_matrix(data, shape=shape)
        return csr_matrix(shape)

    def _difference(self, x: np.ndarray, j: int, tok: FitToken, c: int, blk: _Block) -> np.ndarray:
        """Central difference of one block for one parameter; one-sided at the edge of its box."""
        h = 1e-5 * max(1.0, abs(x[j]))
        up = x[j] + h <= self.problem.upper[j]
        down = x[j] - h >= self.problem.lower[j]

        def at(step: float) -> np.ndarray:
            xs = x.copy()
            xs[j] += step
            return dense_block(tok.timeline, self.problem.paramset(xs), c, tok.times).f

        if up and down:
            return (at(h) - at(-h)) / (2 * h)
        if up:
            return (at(h) - blk.f) / h
        return (blk.f - at(-h)) / h


def _analytic(coef: str, blk: _Block, cosi: bool) -> np.ndarray:
    """dF/d(coef of segment i) for every frame and segment i: a (frames, segments) array."""
    terms = blk.terms
    tau, wn, shape = blk.tau, blk.wn, blk.shape
    target = terms.target[None, :]
    if coef == "target":
        return shape * wn
    n = tau.shape[1]
    backward = tau < 0                     # the engine's side convention (side 1 = backward)
    side = 2 * np.arange(n)[None, :] + backward
    a = np.abs(tau)
    common = wn * (target * shape - blk.f[:, None])
    if coef == "alpha":
        return common / np.exp(terms.log_alpha)[None, :]
    on_side = backward if coef.endswith("_bw") else ~backward
    if coef in ("theta_bw", "theta_fw", "c_bw", "c_fw"):
        c = terms.c[side]
        powc = np.where(c == 1.0, a, np.power(a, c))
        if coef.startswith("theta"):
            return np.where(on_side, -common * powc, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            log_a = np.where(a > 0, np.log(np.where(a > 0, a, 1.0)), 0.0)
        return np.where(on_side, -common * terms.theta[side] * powc * log_a, 0.0)
    if not cosi:  # cohen-massaro ignores the shape function: its coefficients do nothing
        return np.zeros_like(tau)
    ratio = a / terms.g[side]
    p = terms.p[side]
    powp = np.power(ratio, p)
    if coef.startswith("beta"):
        return np.where(on_side, target * wn * powp, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_r = np.where(ratio > 0, np.log(np.where(ratio > 0, ratio, 1.0)), 0.0)
    return np.where(on_side, target * wn * terms.beta[side] * powp * log_r, 0.0)


@dataclass(frozen=True)
class Solution:
    x: np.ndarray
    params: ParamSet          # the fitted channels only
    iterations: int           # Jacobian evaluations (one per accepted trust-region iteration)
    evaluations: int          # residual evaluations
    seconds: float
    rmse: float               # on the fitted tokens, mm
    message: str
    std_error: np.ndarray     # per free parameter, from the Jacobian at the solution


#: Stop when an iteration lowers the cost by less than this fraction. Past that point a noisy
#: corpus only trades coefficients the data barely pin (their standard errors say so).
FTOL = 1e-4


def solve(problem: Problem, tokens: Sequence[FitToken], *, max_evaluations: int = 100,
          ftol: float = FTOL, progress: Progress | None = None) -> Solution:
    """Least squares from problem.x0 within the bounds (scipy `least_squares`, method `trf`)."""
    res = Residuals(problem, tokens)
    out, seconds, rmse = least_squares_trf(res.residual, res.jacobian, res.n_rows, problem.x0,
                                           (problem.lower, problem.upper), ftol=ftol,
                                           max_evaluations=max_evaluations, progress=progress)
    r = out.fun[: res.n_rows]
    J = out.jac[: res.n_rows]
    return Solution(out.x, problem.paramset(out.x), int(out.njev), int(out.nfev), seconds, rmse,
                    str(out.message), standard_errors(J, r, len(out.x)))


def least_squares_trf(residual: Callable[[np.ndarray], np.ndarray], jacobian: Callable[[np.ndarray], Any],
                      n_data: int, x0: np.ndarray, bounds: tuple[np.ndarray, np.ndarray], *, ftol: float,
                      max_evaluations: int, progress: Progress | None = None):
    """scipy `least_squares` (`trf`, `lsmr`) from x0 (clipped into the bounds), counting the
    evaluations for `progress`, which gets the RMSE of the first `n_data` rows (the data; the rest
    are penalties and priors). Returns (scipy's result, seconds, RMSE of the data rows at the
    solution). `solve` and the per-speaker fit (fit/speakers.py) share it."""
    from scipy.optimize import least_squares

    started = time.perf_counter()
    counts = {"f": 0, "j": 0}

    def fun(x: np.ndarray) -> np.ndarray:
        counts["f"] += 1
        return residual(x)

    def jac(x: np.ndarray):
        counts["j"] += 1
        J = jacobian(x)
        if progress is not None:
            r = residual(x)[:n_data]
            progress(counts["j"] - 1, float(np.sqrt(np.mean(r * r))), counts["f"], time.perf_counter() - started)
        return J

    lo, hi = bounds
    out = least_squares(fun, np.clip(x0, lo, hi), jac=jac, bounds=(lo, hi), method="trf",
                        tr_solver="lsmr", x_scale="jac", ftol=ftol, xtol=1e-8, gtol=1e-8,
                        max_nfev=max_evaluations)
    seconds = time.perf_counter() - started
    r = out.fun[:n_data]
    rmse = float(np.sqrt(np.mean(r * r))) if r.size else 0.0
    return out, seconds, rmse


def standard_errors(jac, r: np.ndarray, n: int) -> np.ndarray:
    """sqrt(diag(s^2 (J^T J)^-1)), s^2 = |r|^2 / (m - n): how well the data pin each parameter.

    A parameter with a share in a direction the data do not see at all (an eigenvalue of J^T J
    below 1e-12 of the largest, e.g. a coefficient the model ignores) gets an infinite error,
    not the zero a pseudo-inverse would report.
    """
    if n == 0:
        return np.zeros(0)
    dof = max(len(r) - n, 1)
    s2 = float(r @ r) / dof
    jtj = jac.T @ jac   # sparse stays sparse until it is n x n
    w, V = np.linalg.eigh(jtj.toarray() if hasattr(jtj, "toarray") else np.asarray(jtj))
    blind = w <= 1e-12 * max(float(w.max()), 1e-300)
    inv = np.where(blind, 0.0, 1.0 / np.where(blind, 1.0, w))
    var = (V * V) @ inv * s2
    unseen = (V[:, blind] ** 2).sum(axis=1) > 1e-6
    return np.where(unseen, np.inf, np.sqrt(np.clip(var, 0.0, None)))
