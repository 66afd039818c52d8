"""The shaping QP: per utterance, the servo motion closest to the calibrated plan that the servos
can follow and that closes where the closures say. Solved with OSQP (sparse ADMM, warm-started).

Variables: each servo's predicted position p[i, k] at frame k (device units), as the deviation
d = p - plan (small numbers: better conditioned than ~2000 units), plus one slack per closure row.

    minimise   sum_ik w_ik d_ik^2  +  SMOOTH * sum_ik w_ik (second difference of d)^2
               + sum_r (RHO * s_r + RHO2 * s_r^2)
    subject to p[i, 0] = start_i                  (the servo is at neutral when the stream starts)
               lo_i <= p[i, k] <= hi_i            (limits, at the frames asked for)
               |p[i, k+1] - p[i, k]| <= step_i     (the servo's speed and the robot's max_speed)
               |second difference| <= acc_i        (the servo's acceleration)
               A p - s <= b,  s >= 0              (closure rows, soft: where the dynamics cannot
                                                   make a closure in time, the best it can)

`w_ik` is (mm per unit)^2 of the servo's curve at the plan, so the cost is least squares in mm.
Set up once per utterance: rows linearised anew (another segment of a servo's curve) have the
same pattern, so `relinearise` only updates their values and bounds in the solver.
The solver's tolerance is a small fraction of a millimetre; `shape` then rounds and enforces limits
and `max_speed` exactly on the integer goals (plant.limit_goals), whatever the solver returned.
"""

from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from animatronic.shaping.closures import Rows

#: Weight of the deviation's second difference against the deviation itself: a little smoothing
#: so the solution does not chatter between the speed bounds.
SMOOTH = 0.5
#: Cost per mm (and per mm^2) a closure row is missed by: an exact penalty, above the rows'
#: multipliers, so a closure is given up only where the servos cannot make it; no higher, since
#: more costs iterations (measured: docs/performance.md, "How the QP's settings were chosen").
RHO, RHO2 = 3e2, 3e2
#: OSQP's tolerances, on the QP's variables (millimetres, see `scale`): the loosest that predicts
#: the same closures and tracking error (docs/performance.md).
EPS = 5e-2
MAX_ITER = 8000
#: check_termination 10: warm solves stop near where they converge, not at the next multiple of 25;
#: scaling 4: variables already in millimetres need few equilibration passes (docs/performance.md).
SETTINGS = dict(rho=0.01, eps_abs=EPS, eps_rel=EPS, max_iter=MAX_ITER, polishing=False, verbose=False, adaptive_rho=True,
                check_termination=10, scaling=4)


@dataclass
class Bounds:
    """Per servo (arrays of length m): limits, start, step and acceleration bounds per frame."""
    lo: np.ndarray
    hi: np.ndarray
    start: np.ndarray
    step: np.ndarray
    acc: np.ndarray

    def select(self, servos: list[int]) -> "Bounds":
        return Bounds(self.lo[servos], self.hi[servos], self.start[servos], self.step[servos], self.acc[servos])


def preload() -> None:
    """Import the solver and scipy.sparse (a few hundred ms), e.g. in a thread while `say` waits."""
    import osqp  # noqa: F401
    import scipy.sparse  # noqa: F401


def _band(n: int, m: int, offsets: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Row and column of every entry of m stacked (n - len(offsets) + 1, n) difference blocks
    whose row j has its entries at columns j + offsets (block-diagonal, servo-major)."""
    rows_per = max(n - offsets[-1], 0)
    j = np.arange(rows_per)
    block = np.arange(m)[:, np.newaxis, np.newaxis]
    row = np.broadcast_to(block * rows_per + j[np.newaxis, :, np.newaxis], (m, rows_per, len(offsets)))
    col = block * n + j[np.newaxis, :, np.newaxis] + np.array(offsets)[np.newaxis, np.newaxis, :]
    return row.reshape(-1), col.reshape(-1)


class ShapingQP:
    """The QP set up once (OSQP factorises it then); `solve(tighten=...)` moves the closure rows'
    bounds and solves again from the last solution, without setting up anew. `limited` (frames,
    servos; bool): the frames whose limits are rows (all by default; the first frame's start
    always): the caller checks the others (problem.ShapingProblem)."""

    def __init__(self, planned: np.ndarray, weights: np.ndarray, bounds: Bounds, rows: "Rows",
                 limited: np.ndarray | None = None) -> None:
        import osqp
        import scipy.sparse as sp
        n, m = planned.shape
        self.n, self.m, self.nv, self.nr = n, m, n * m, len(rows.b)
        nv, nr = self.nv, self.nr
        self.planned = planned
        self.plan = plan = planned.T.reshape(-1)                      # servo-major: i * n + k
        w = np.maximum(weights.T.reshape(-1), 1e-12)

        # ---- cost: the deviation's weights on the diagonal, plus SMOOTH times the squared second
        # difference d[k] - 2 d[k+1] + d[k+2], weighted by the middle frame's w: within each servo's
        # block a band of five diagonals (its upper triangle: offsets 0, 1, 2). The matrices are
        # assembled from index arrays in one conversion each (scipy's block operations cost ~100
        # us a call, and they were most of the set-up).
        c = np.zeros((m, n))
        if n >= 3:
            c[:, :n - 2] = SMOOTH * w.reshape(m, n)[:, 1:-1]
        c = c.reshape(-1)
        c1 = np.concatenate([[0.0], c[:-1]])            # c[a - 1]
        c2 = np.concatenate([[0.0, 0.0], c[:-2]])[:nv]  # c[a - 2]
        at = np.arange(nv)
        k = at % n
        diag0 = w + c + 4.0 * c1 + c2
        one, two = at[k <= n - 2], at[k <= n - 3]        # (a, a + 1) and (a, a + 2) inside a block
        p_row = np.concatenate([at, one, two, nv + np.arange(nr)])
        p_col = np.concatenate([at, one + 1, two + 2, nv + np.arange(nr)])
        p_val = np.concatenate([diag0, -2.0 * (c[one] + c1[one]), c[two], np.full(nr, RHO2)])
        q = np.concatenate([np.zeros(nv), np.full(nr, RHO)])

        # ---- constraints on d (p = plan + d) and s, in this order of rows: limits, first
        # differences (speed), second differences (acceleration), closure rows, slacks >= 0
        lo = np.repeat(bounds.lo.astype(float), n) - plan
        hi = np.repeat(bounds.hi.astype(float), n) - plan
        first = np.arange(m) * n
        lo[first] = hi[first] = bounds.start - plan[first]
        keep = np.ones(nv, bool) if limited is None else limited.T.reshape(-1).copy()
        keep[first] = True
        box = np.flatnonzero(keep)
        lo, hi = lo[box], hi[box]
        n1, n2 = m * max(n - 1, 0), m * max(n - 2, 0)
        step = np.repeat(bounds.step, n - 1) if n >= 2 else np.zeros(0)
        acc = np.repeat(bounds.acc, n - 2) if n >= 3 else np.zeros(0)
        dp1 = np.diff(planned.T, 1, axis=1).reshape(-1)
        dp2 = np.diff(planned.T, 2, axis=1).reshape(-1) if n >= 3 else np.zeros(0)
        lows = [lo, -step - dp1, -acc - dp2]
        highs = [hi, step - dp1, acc - dp2]
        nb = len(box)
        hard = nb + n1 + n2
        r1, k1 = _band(n, m, (0, 1))
        r2, k2 = _band(n, m, (0, 1, 2))
        a_row = [np.arange(nb), nb + r1, nb + n1 + r2]
        a_col = [box, k1, k2]
        a_val = [np.ones(nb), np.tile([-1.0, 1.0], n1), np.tile([1.0, -2.0, 1.0], n2)]
        if nr:
            closure = rows.A.tocoo()
            slack = nv + np.arange(nr)
            a_row += [hard + closure.row, hard + np.arange(nr), hard + nr + np.arange(nr)]
            a_col += [closure.col, slack, slack]
            a_val += [closure.data, -np.ones(nr), np.ones(nr)]
            lows += [np.full(nr, -np.inf), np.zeros(nr)]
            highs += [rows.b - rows.A @ plan, np.full(nr, np.inf)]
        a_row, a_col, a_val = np.concatenate(a_row), np.concatenate(a_col), np.concatenate(a_val)
        shape_a = (hard + 2 * nr, nv + nr)
        self.rows_at = slice(hard, hard + nr)
        self.u = np.concatenate(highs)
        # Variables in millimetres (each servo's units times its median mm per unit): costs and
        # closure rows then live on one scale, which OSQP converges on in far fewer iterations.
        self.scale = np.concatenate([np.repeat(np.sqrt(np.median(w[i * n:(i + 1) * n])), n) for i in range(m)]
                                    + [np.ones(nr)])
        # Scaled as diag(1/scale) P diag(1/scale) and A diag(1/scale), entry by entry; OSQP reads
        # P's upper triangle.
        P_scaled = sp.csc_matrix((p_val / (self.scale[p_row] * self.scale[p_col]), (p_row, p_col)),
                                 shape=(nv + nr, nv + nr))
        A_scaled = sp.csc_matrix((a_val / self.scale[a_col], (a_row, a_col)), shape=shape_a)
        A_scaled.sort_indices()
        # Where the closure rows' entries sit in A's data (column-major, rows sorted: the order
        # of rows.A.tocsc()'s), so that rows linearised anew with the same pattern are an update.
        entry_col = np.repeat(np.arange(A_scaled.shape[1]), np.diff(A_scaled.indptr))
        self._rows_idx = np.flatnonzero((A_scaled.indices >= hard) & (A_scaled.indices < hard + nr)
                                        & (entry_col < nv))
        self._rows_scale = self.scale[entry_col[self._rows_idx]]
        self._rows_pattern = self._pattern(rows) if nr else None
        if self._rows_pattern is not None:
            indptr, indices, _ = self._rows_pattern
            embedded = (len(self._rows_idx) == len(indices)
                        and np.array_equal(A_scaled.indices[self._rows_idx] - hard, indices)
                        and np.array_equal(np.bincount(entry_col[self._rows_idx], minlength=nv)[:nv],
                                           np.diff(indptr)))
            if not embedded:         # (a sparse library that stores them otherwise: set up anew)
                self._rows_pattern = None
        self.solver = osqp.OSQP(algebra="builtin")   # (not the default: it tries to import the CUDA and MKL
                                                     # builds first, each time, and fails)
        self.l = np.concatenate(lows)
        self.solver.setup(P=P_scaled, q=q / self.scale, A=A_scaled, l=self.l, u=self.u, **SETTINGS)

    @staticmethod
    def _pattern(rows: "Rows"):
        csc = rows.A.tocsc()
        csc.sort_indices()
        return csc.indptr, csc.indices, csc

    def relinearise(self, rows: "Rows") -> bool:
        """Take closure rows linearised anew (same rows, new coefficients and bounds) without
        setting the solver up again: OSQP updates A's values and refactorises. False when their
        sparsity differs from the rows the QP was built with (then build a new one)."""
        if self._rows_pattern is None or len(rows.b) != self.nr:
            return False
        indptr, indices, new = self._pattern(rows)
        old_indptr, old_indices, _ = self._rows_pattern
        if not (np.array_equal(indptr, old_indptr) and np.array_equal(indices, old_indices)):
            return False
        self.solver.update(Ax=new.data / self._rows_scale, Ax_idx=self._rows_idx)
        self.u[self.rows_at] = rows.b - rows.A @ self.plan
        # l with u: after a matrix update OSQP checks a new u alone against its rescaled l, and
        # refuses it ('Problem data validation') though l <= u holds.
        self.solver.update(l=self.l, u=self.u)
        return True

    def solve(self, warm: np.ndarray | None = None,
              tighten: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, str]:
        """(positions p [frames, servos], slack per row, solver status); `tighten` (mm per row)
        lowers the closure rows' bounds by that much."""
        if tighten is not None and self.nr:
            u = self.u.copy()
            u[self.rows_at] -= tighten
            self.solver.update(l=self.l, u=u)
        if warm is not None:
            self.solver.warm_start(x=np.concatenate([warm.T.reshape(-1) - self.plan, np.zeros(self.nr)]) * self.scale)
        res = self.solver.solve(raise_error=False)
        x = None if res.x is None else res.x / self.scale
        status = f"{res.info.status} ({res.info.iter} iterations)"
        if x is None or not np.all(np.isfinite(x)):
            return self.planned.copy(), np.zeros(self.nr), status
        return (self.plan + x[:self.nv]).reshape(self.m, self.n).T, x[self.nv:], status
