"""The coarticulation engine: docs/model.md's F(t) for every channel, vectorised, exact to the skip rule.

F(t) = sum_i T_i S_i R_i D_i / sum_i R_i D_i, with the weights w_i = R_i D_i computed in the log
domain and normalised per frame by the frame's largest log-weight.

Cost. A segment whose weight is below 1e-15 of a frame's largest weight may be skipped (docs/model.md).
`reach` bounds, for every segment, the run of target intervals in which it can still matter, from
its own coefficients and a per-interval lower bound on the frame maximum; each frame then evaluates
one contiguous run of segments instead of all N. Nothing is assumed about how far a tail reaches.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from animatronic.engine.params import IDX, ParamSet
from animatronic.engine.resistance import lookahead_extents, resistance_extents
from animatronic.segments import Segment
from animatronic.engine.timeline import Timeline, frame_times, resolve
from animatronic.trajectory import Trajectory

__all__ = ["Timeline", "resolve", "evaluate", "plan", "weights", "channel_terms", "ChannelTerms"]

#: ln(1e15): a weight this far below a frame's maximum (in log) may be skipped (docs/model.md). One more
#: keeps rounding in the bounds from ever dropping a segment the rule keeps; `reach` adds, per
#: segment, the log of its largest |T_i S_i|, so that what a skipped segment would have added to
#: the numerator, not only its weight, stays below 1e-15 (a look-ahead shape over a 1 ms extent
#: can multiply a target by 1e12).
SKIP_LOG = math.log(1e15) + 1.0
#: From this many pairs in a chunk on, the numerators go through a scipy sparse product.
SPARSE_FROM = 20_000
#: Threads that evaluate chunks of frames side by side.
WORKERS = min(4, os.cpu_count() or 1)
#: Evaluate at most about this many (frame, segment) pairs at once: bounds peak memory.
PAIR_CHUNK = 1 << 17


@dataclass(frozen=True)
class ChannelTerms:
    """Per-segment quantities of one channel. Side 0 = forward (tau >= 0), side 1 = backward (tau < 0);
    the (N, 2) arrays are flattened so one gather by `2 * i + side` picks a segment's side."""

    t: np.ndarray        # target instants (N,)
    target: np.ndarray   # T (N,)
    log_alpha: np.ndarray
    theta: np.ndarray    # (2N,)
    c: np.ndarray        # (2N,)
    rho: np.ndarray      # 6 / h^4, 0 where h = inf (2N,)
    beta: np.ndarray     # (2N,)
    p: np.ndarray        # (2N,)
    g: np.ndarray        # shape extent, 1 for time-locked (2N,)

    def __post_init__(self) -> None:
        # Flags that let the hot loop skip work most pairs do not need: most phones have c = 1,
        # beta = 0 and alpha = 1.
        object.__setattr__(self, "bent", self.c != 1.0)
        object.__setattr__(self, "shaped", self.beta != 0.0)
        object.__setattr__(self, "unit_alpha", not self.log_alpha.any())

    @staticmethod
    def sides(seg: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Index into the flattened (N, 2) arrays: 2 i for tau >= 0, 2 i + 1 for tau < 0."""
        side = seg << 1
        side += tau < 0
        return side

    def log_weight(self, seg: np.ndarray, tau: np.ndarray, side: np.ndarray | None = None) -> np.ndarray:
        """log(R_i D_i)(tau) for paired arrays of segment indices and tau = t - t_i."""
        if side is None:
            side = self.sides(seg, tau)
        a = np.abs(tau)
        # |tau|^c only where c != 1: np.power is the costliest step and most phones have c = 1.
        bent = np.flatnonzero(self.bent[side])
        if bent.size:
            powc = a.copy()
            sb = side[bent]
            powc[bent] = np.power(a[bent], self.c[sb])
        else:
            powc = a
        out = self.theta[side]
        out *= powc
        np.negative(out, out=out)
        if not self.unit_alpha:
            out += self.log_alpha[seg]
        a *= a
        a *= a
        a *= self.rho[side]
        out -= a
        return out

    def shape(self, seg: np.ndarray, tau: np.ndarray, side: np.ndarray | None = None) -> np.ndarray:
        """S_i(tau), paired like `log_weight`."""
        return self.shape_times(np.ones_like(tau), tau, self.sides(seg, tau) if side is None else side)

    def shape_times(self, w: np.ndarray, tau: np.ndarray, side: np.ndarray) -> np.ndarray:
        """w * S_i(tau) in place (S = 1 wherever beta = 0, which is most pairs)."""
        nz = np.flatnonzero(self.shaped[side])
        if nz.size:
            s = side[nz]
            w[nz] *= 1.0 + self.beta[s] * np.power(np.abs(tau[nz]) / self.g[s], self.p[s])
        return w


def _sides(fw: np.ndarray, bw: np.ndarray) -> np.ndarray:
    return np.column_stack([fw, bw]).ravel()


def channel_terms(timeline: Timeline, params: ParamSet, channel: int) -> ChannelTerms:
    """Gather one channel's coefficients per segment and build its extents (docs/model.md)."""
    coef = params.table[:, timeline.phoneme, channel]  # (n_coefficients, N)
    start, end = timeline.start, timeline.end
    t = start + coef[IDX["anchor"]] * (end - start)
    cosi = params.model == "cosi"
    n = len(t)
    if cosi:
        h_bw, h_fw = resistance_extents(t, coef[IDX["resistance"]])
        with np.errstate(divide="ignore"):
            rho_bw = np.where(np.isinf(h_bw), 0.0, 6.0 / h_bw ** 4)
            rho_fw = np.where(np.isinf(h_fw), 0.0, 6.0 / h_fw ** 4)
        beta_bw, beta_fw = coef[IDX["beta_bw"]], coef[IDX["beta_fw"]]
    else:  # cohen-massaro: R = 1 and S = 1
        rho_bw = rho_fw = beta_bw = beta_fw = np.zeros(n)
    if params.shape == "look-ahead":
        g_bw, g_fw = lookahead_extents(t, start, end)
    else:
        g_bw = g_fw = np.ones(n)
    # The lead shifts the timings earlier before the model: every target instant, and with it every
    # extent's ends; the extents (differences) are the same, so only the instants move.
    return ChannelTerms(
        t=t - params.lead if params.lead else t, target=coef[IDX["target"]].copy(), log_alpha=np.log(coef[IDX["alpha"]]),
        theta=_sides(coef[IDX["theta_fw"]], coef[IDX["theta_bw"]]),
        c=_sides(coef[IDX["c_fw"]], coef[IDX["c_bw"]]),
        rho=_sides(rho_fw, rho_bw), beta=_sides(beta_fw, beta_bw),
        p=_sides(coef[IDX["p_fw"]], coef[IDX["p_bw"]]), g=_sides(g_fw, g_bw),
    )


def reach(terms: ChannelTerms, times: np.ndarray, bracket: np.ndarray,
          target_scale: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """For each frame, the contiguous run [lo, hi] of segments that can carry weight there.

    Interval b holds the frames with t_b <= t < t_{b+1} (b = -1 before the first target). Lmin[b]
    is a lower bound of the maximum log-weight at every frame of interval b, from its two
    bracketing segments. Going forward from its target, segment i is dropped from interval b
    on once its log-weight at the near edge of b is below min(Lmin[b:]) - SKIP_LOG: weights only
    fall with distance, and no later interval has a lower bound than that suffix minimum.
    Backwards likewise with prefix minima.
    """
    n = len(terms.t)
    t = terms.t
    # Lower bound of the frame maximum over each interval (index b + 1 in 0..n; +inf without
    # frames): at any frame of interval b, segment b's weight is at least its value at the
    # interval's last frame and segment b + 1's at least its value at the first frame.
    slot = bracket + 1
    first = np.flatnonzero(np.r_[True, slot[1:] != slot[:-1]])
    last = np.r_[first[1:] - 1, len(times) - 1]
    b_int = slot[first] - 1
    left = np.clip(b_int, 0, n - 1)
    right = np.clip(b_int + 1, 0, n - 1)
    low = np.maximum(np.where(b_int >= 0, terms.log_weight(left, times[last] - t[left]), -np.inf),
                     np.where(b_int + 1 <= n - 1, terms.log_weight(right, times[first] - t[right]), -np.inf))
    lmin = np.full(n + 1, np.inf)
    lmin[slot[first]] = low
    suffix = np.minimum.accumulate(lmin[::-1])[::-1]
    prefix = np.minimum.accumulate(lmin)

    idx = np.arange(n)
    skip = SKIP_LOG + _term_scale(terms, times, target_scale)

    # Forward: stop[i] = the first interval b >= i from which segment i is negligible (n: none).
    def gone_forward(i: np.ndarray, off: np.ndarray) -> np.ndarray:
        b = i + off
        return terms.log_weight(i, t[b] - t[i]) < suffix[b + 1] - skip[i]

    stop = idx + _first_true(gone_forward, n - 1 - idx)

    # Backward: begin[i] = the first interval (>= -1) in which segment i can still matter.
    def gone_backward(i: np.ndarray, off: np.ndarray) -> np.ndarray:
        b = i - 1 - off
        return terms.log_weight(i, t[b + 1] - t[i]) < prefix[b + 1] - skip[i]

    begin = idx - _first_true(gone_backward, idx)

    # Per interval: the first segment still active from the left, the last from the right.
    intervals = np.arange(-1, n)
    first_active = np.searchsorted(np.maximum.accumulate(stop), intervals, side="right")
    last_active = np.searchsorted(np.minimum.accumulate(begin[::-1])[::-1], intervals, side="right") - 1
    lo = np.minimum(first_active, intervals + 1)
    hi = np.minimum(np.maximum(last_active, intervals), n - 1)
    # The segment that sets a frame's lower bound always passes the tests above; guard an empty
    # run anyway (it could only come from rounding) by keeping the nearer bracketing segment.
    empty = hi < lo
    if empty.any():
        keep = np.clip(intervals[empty] + 1, 0, n - 1)
        lo[empty] = hi[empty] = keep
    return lo[slot], hi[slot]


def _term_scale(terms: ChannelTerms, times: np.ndarray, target_scale: np.ndarray | None) -> np.ndarray:
    """log(1 + max |T_i S_i|) per segment over the frames' span; inf where S overflows (never skipped)."""
    if target_scale is None:
        target_scale = np.abs(terms.target)
    smax = np.ones(len(terms.t))
    with np.errstate(over="ignore", invalid="ignore"):
        for side, far in ((0, np.maximum(times[-1] - terms.t, 0.0)), (1, np.maximum(terms.t - times[0], 0.0))):
            beta = terms.beta[side::2]
            if beta.any():
                s = np.abs(1.0 + beta * np.power(far / terms.g[side::2], terms.p[side::2]))
                smax = np.fmax(smax, np.where(np.isnan(s), np.inf, s))
        return np.log1p(target_scale * smax)


def _first_true(pred: Callable[[np.ndarray, np.ndarray], np.ndarray], limit: np.ndarray) -> np.ndarray:
    """Per segment i, the smallest offset o in [0, limit[i]] with pred(i, o), else limit[i] + 1.

    pred must be monotone in o (false ... false true ... true), which `reach`'s tests are: the
    weight only falls with distance while the bound it is compared with only rises. Galloping
    (o = 0, 1, 3, 7, ...) then bisection: O(log reach) evaluations per segment.
    """
    n = len(limit)
    idx = np.arange(n)
    known_false = np.full(n, -1)
    known_true = limit + 1
    active = idx
    k = 0
    while active.size:
        off = np.minimum((1 << k) - 1, limit[active])
        ok = pred(active, off)
        known_true[active[ok]] = off[ok]
        known_false[active[~ok]] = off[~ok]
        active = active[~ok & (off < limit[active])]
        k += 1
    active = idx[known_true - known_false > 1]
    while active.size:
        mid = (known_false[active] + known_true[active]) // 2
        ok = pred(active, mid)
        known_true[active[ok]] = mid[ok]
        known_false[active[~ok]] = mid[~ok]
        active = active[known_true[active] - known_false[active] > 1]
    return known_true


def evaluate_terms(terms: ChannelTerms, times: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """F at sorted `times` for channels that share `terms`' weights: targets (N, k) -> (frames, k)."""
    bracket = np.searchsorted(terms.t, times, side="right") - 1
    lo, hi = reach(terms, times, bracket, np.abs(targets).max(axis=1))
    counts = hi - lo + 1
    out = np.empty((len(times), targets.shape[1]))
    # Chunk frames so that a chunk's (frame, segment) pairs stay near PAIR_CHUNK: bounded memory,
    # and chunks run on every core (numpy releases the GIL inside each operation).
    cum = np.cumsum(counts)
    edges = np.searchsorted(cum, np.arange(PAIR_CHUNK, cum[-1], PAIR_CHUNK), side="left")
    bounds = np.unique(np.r_[0, edges, len(times)])

    def chunk(a: int, b: int) -> None:
        cnt = counts[a:b]
        starts = np.r_[0, np.cumsum(cnt)[:-1]]
        seg = np.arange(starts[-1] + cnt[-1]) + np.repeat(lo[a:b] - starts, cnt)
        tau = np.repeat(times[a:b], cnt)
        tau -= terms.t[seg]
        side = terms.sides(seg, tau)
        lw = terms.log_weight(seg, tau, side)
        lw -= np.repeat(np.maximum.reduceat(lw, starts), cnt)
        w = np.exp(lw, out=lw)
        den = np.add.reduceat(w, starts)
        ws = terms.shape_times(w, tau, side)  # w is not needed after den: shape it in place
        # sum_i T_i S_i w_i for every channel at once.
        if len(seg) < SPARSE_FROM:
            num = np.add.reduceat(ws[:, None] * targets[seg], starts, axis=0)
        else:
            # Many pairs: as a CSR matrix (frames x N) times the targets, scipy is faster. It is
            # imported only here, keeping scipy's import off the path of a short `say`.
            from scipy.sparse import csr_matrix
            indptr = np.r_[starts, len(seg)]
            num = csr_matrix((ws, seg, indptr), shape=(b - a, len(terms.t))) @ targets
        out[a:b] = num / den[:, None]

    spans = list(zip(bounds[:-1].tolist(), bounds[1:].tolist()))
    if len(spans) > 1 and WORKERS > 1:
        with ThreadPoolExecutor(WORKERS) as pool:
            list(pool.map(lambda ab: chunk(*ab), spans))
    else:
        for ab in spans:
            chunk(*ab)
    return out


def weight_groups(timeline: Timeline, params: ParamSet) -> list[list[int]]:
    """Channels whose weights and shapes are identical on this timeline (every coefficient but the
    target equal for the phonemes used): they share one evaluation of the weights."""
    used = np.flatnonzero(np.bincount(timeline.phoneme))  # (np.unique would import numpy.ma)
    rest = np.delete(params.table[:, used, :], IDX["target"], axis=0)
    groups: list[list[int]] = []
    for c in range(len(params.channels)):
        for g in groups:
            if np.array_equal(rest[:, :, g[0]], rest[:, :, c]):
                g.append(c)
                break
        else:
            groups.append([c])
    return groups


def evaluate(timeline: Timeline, params: ParamSet, times: np.ndarray) -> np.ndarray:
    """F for every channel of `params` at `times` (seconds): an array (len(times), n_channels), mm."""
    times = np.asarray(times, dtype=float)
    order = None
    if times.size > 1 and np.any(np.diff(times) < 0):
        order = np.argsort(times, kind="stable")
        times = times[order]
    out = np.empty((len(times), len(params.channels)))
    if len(times):
        target = params.table[IDX["target"]][timeline.phoneme]  # (N, channels)
        for group in weight_groups(timeline, params):
            out[:, group] = evaluate_terms(channel_terms(timeline, params, group[0]), times, target[:, group])
    if order is not None:
        restored = np.empty_like(out)
        restored[order] = out
        out = restored
    return out


def plan(segments: Sequence[Segment], params: ParamSet, rate: float = 100.0,
         fallback: str | None = None) -> Trajectory:
    """The whole engine: segments -> trajectory of every channel at `rate` frames per second."""
    timeline = resolve(segments, params, fallback)
    times = frame_times(timeline, rate)
    return Trajectory(times, evaluate(timeline, params, times), params.channels)


def _dense(terms: ChannelTerms, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every segment at every frame: (seg, tau, weights normalised by each frame's largest), the
    last shaped (len(times), N)."""
    n = len(terms.t)
    seg = np.tile(np.arange(n), len(times))
    tau = np.repeat(times, n) - terms.t[seg]
    lw = terms.log_weight(seg, tau).reshape(len(times), n)
    return seg, tau, np.exp(lw - lw.max(axis=1, keepdims=True))


def weights(timeline: Timeline, params: ParamSet, times: np.ndarray, channel: int) -> np.ndarray:
    """Normalised weights R_i D_i / sum_j R_j D_j, dense (len(times), N): for plots of small inputs."""
    _, _, w = _dense(channel_terms(timeline, params, channel), np.asarray(times, dtype=float))
    return w / w.sum(axis=1, keepdims=True)


def evaluate_all_segments(timeline: Timeline, params: ParamSet, times: np.ndarray) -> np.ndarray:
    """The naive evaluation over every segment at every frame (no skip rule): the benchmark's baseline."""
    times = np.asarray(times, dtype=float)
    out = np.empty((len(times), len(params.channels)))
    for c in range(len(params.channels)):
        terms = channel_terms(timeline, params, c)
        seg, tau, w = _dense(terms, times)
        s = terms.shape(seg, tau).reshape(w.shape)
        out[:, c] = (w * s * terms.target[None, :]).sum(axis=1) / w.sum(axis=1)
    return out
