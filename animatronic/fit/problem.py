"""The least-squares problem: which coefficients move, how they map onto the ParamSet table, bounds.

A free parameter is one coefficient of one channel for one phoneme, or for a tied class of
phonemes that share it (`--tie theta_fw=a,i,u`). The vector x holds the free parameters; every
other coefficient stays as the initial parameter file has it. Bounds keep every coefficient valid
(docs/model.md: theta >= 0, alpha > 0, c > 0, p > 0, resistance and anchor in [0, 1]) inside practical
boxes, widened where the initial value lies outside them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from animatronic.errors import ConfigError
from animatronic.engine.params import COEFFICIENTS, IDX, MAX_EXPONENT, MAX_MAGNITUDE, ParamSet

DEFAULT_FREE = ("target", "theta_bw", "theta_fw", "c_bw", "c_fw")
#: Practical boxes (the hard validity limits are the closed ends that are 0 or 1).
BOXES: dict[str, tuple[float, float]] = {
    # c below ~0.25 turns a dominance into a spike at its target instant (|tau|^c jumps from 0
    # to ~1 within a frame): a degenerate fit of noise, not a coarticulation. The paper's values
    # span c 0.386..2.072 and theta 3..9 (s^-c); the boxes leave ample room around them.
    "alpha": (1e-2, 1e2), "theta_bw": (0.0, 1e3), "theta_fw": (0.0, 1e3),
    "c_bw": (0.25, 4.0), "c_fw": (0.25, 4.0), "resistance": (0.0, 1.0),
    "beta_bw": (-0.9, 10.0), "beta_fw": (-0.9, 10.0), "p_bw": (0.25, 4.0), "p_fw": (0.25, 4.0),
    "anchor": (0.0, 1.0),
}
#: Targets may lie this far (mm) beyond the recorded range: resistant phonemes aim past what they reach.
TARGET_MARGIN_MM = 20.0
#: Limits no box may cross: docs/model.md's validity, and the parameter file's own ceilings
#: (params.MAX_EXPONENT, MAX_MAGNITUDE), so that FITTED.yaml always loads, whatever --bound says.
HARD: dict[str, tuple[float, float]] = {
    "target": (-MAX_MAGNITUDE, MAX_MAGNITUDE), "beta_bw": (-MAX_MAGNITUDE, MAX_MAGNITUDE),
    "beta_fw": (-MAX_MAGNITUDE, MAX_MAGNITUDE),
    "alpha": (1e-12, MAX_MAGNITUDE), "theta_bw": (0.0, MAX_MAGNITUDE), "theta_fw": (0.0, MAX_MAGNITUDE),
    "c_bw": (1e-6, MAX_EXPONENT), "c_fw": (1e-6, MAX_EXPONENT), "p_bw": (1e-6, MAX_EXPONENT),
    "p_fw": (1e-6, MAX_EXPONENT), "resistance": (0.0, 1.0), "anchor": (0.0, 1.0),
}


@dataclass(frozen=True)
class FreeParameter:
    """One entry of x: coefficient `coef` of fit channel `channel`, shared by `phonemes` (indices)."""

    coef: str
    channel: int
    phonemes: tuple[int, ...]

    def label(self, ps: ParamSet) -> str:
        names = ",".join(ps.phonemes[p] for p in self.phonemes)
        return f"{self.coef}[{names}/{ps.channels[self.channel]}]"


#: The sharpness limit: no dominance may fall below e^-K of its peak within this many seconds of
#: its target instant, i.e. theta * SHARPNESS_SCALE_S^c <= K on each side. Without it, a small c
#: with a large theta makes a dominance a spike at its target instant, invisible between 100 Hz
#: frames (so least squares is free to use it on noise) and a jerk wherever it lands on a frame.
#: K = 3 admits every value of the paper's Table 2 (the sharpest, /m/'s theta_bw 8.907 with
#: c_bw 0.386, gives 2.81) and the Cohen-Massaro defaults (theta 15, c 1: 0.75).
SHARPNESS_SCALE_S = 0.05
DEFAULT_SHARPNESS = 3.0


@dataclass(frozen=True)
class SharpnessCell:
    """One side of one phoneme's dominance on one channel: free-parameter indices (-1 = fixed)."""

    theta: int
    c: int
    theta_value: float   # the fixed value when theta is not free
    c_value: float


@dataclass(frozen=True)
class Problem:
    """The map x <-> table for a ParamSet restricted to the fitted channels."""

    params: ParamSet               # restricted to the fitted channels, in fit order
    free: tuple[FreeParameter, ...]
    x0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    sharpness: float | None = DEFAULT_SHARPNESS
    cells: tuple[SharpnessCell, ...] = ()

    def table(self, x: np.ndarray) -> np.ndarray:
        table = self.params.table.copy()
        for j, fp in enumerate(self.free):
            table[IDX[fp.coef], list(fp.phonemes), fp.channel] = x[j]
        return table

    def paramset(self, x: np.ndarray) -> ParamSet:
        return self.params.with_table(self.table(x))

    def labels(self) -> list[str]:
        return [fp.label(self.params) for fp in self.free]


def parse_ties(specs: Sequence[str], free: Sequence[str], ps: ParamSet) -> list[tuple[set[str], tuple[str, ...]]]:
    """`--tie COEF[,COEF...]=PH,PH,...` -> [(coefficients, phonemes)]."""
    ties: list[tuple[set[str], tuple[str, ...]]] = []
    for spec in specs:
        if "=" not in spec:
            raise ConfigError(f"--tie: {spec!r} is not COEF[,COEF]=PHONEME,PHONEME,...")
        left, right = spec.split("=", 1)
        coefs = {c.strip() for c in left.split(",") if c.strip()}
        phonemes = tuple(_resolve(ps, p.strip(), "--tie") for p in right.split(",") if p.strip())
        for c in coefs:
            if c not in free:
                raise ConfigError(f"--tie: {c!r} is not a free coefficient (--free {','.join(free)})")
        if len(phonemes) < 2:
            raise ConfigError(f"--tie: {spec!r} ties fewer than two phonemes")
        for other_coefs, other_ph in ties:
            if coefs & other_coefs and set(phonemes) & set(other_ph):
                raise ConfigError(f"--tie: {spec!r} overlaps another tie of {','.join(sorted(coefs & other_coefs))}")
        ties.append((coefs, phonemes))
    return ties


def _resolve(ps: ParamSet, name: str, option: str) -> str:
    ph = ps.resolve_label(name)
    if ph is None:
        raise ConfigError(f"{option}: {name!r} is not a phoneme or alias of {ps.path}")
    return ph


def parse_free(spec: str | None) -> tuple[str, ...]:
    if spec is None:
        return DEFAULT_FREE
    names = tuple(dict.fromkeys(n.strip() for n in spec.split(",") if n.strip()))
    if not names:
        raise ConfigError(f"--free: no coefficient named (choose from {', '.join(COEFFICIENTS)})")
    unknown = [n for n in names if n not in COEFFICIENTS]
    if unknown:
        raise ConfigError(f"--free: {', '.join(unknown)} not among {', '.join(COEFFICIENTS)}")
    return names


def parse_bounds(specs: Sequence[str], free: Sequence[str]) -> dict[str, tuple[float, float]]:
    """`--bound COEF=LO:HI` (either side may be empty: keep the default there)."""
    out: dict[str, tuple[float, float]] = {}
    for spec in specs:
        try:
            coef, rng = spec.split("=", 1)
            lo_s, hi_s = rng.split(":", 1)
            lo = float(lo_s) if lo_s.strip() else -np.inf
            hi = float(hi_s) if hi_s.strip() else np.inf
        except ValueError:
            raise ConfigError(f"--bound: {spec!r} is not COEF=LO:HI") from None
        coef = coef.strip()
        if coef not in free:
            raise ConfigError(f"--bound: {coef!r} is not a free coefficient")
        hard = HARD.get(coef, (-np.inf, np.inf))
        if not lo < hi or hi < hard[0] or lo > hard[1]:
            raise ConfigError(f"--bound: {spec!r} is empty or outside the valid range of {coef}")
        out[coef] = (lo, hi)
    return out


def build_problem(ps: ParamSet, phonemes: Sequence[int], free: Sequence[str],
                  ties: Sequence[tuple[set[str], tuple[str, ...]]],
                  recorded_range: np.ndarray, bounds: dict[str, tuple[float, float]] | None = None,
                  sharpness: float | None = DEFAULT_SHARPNESS) -> Problem:
    """The free parameters for `phonemes` (indices) x channels of `ps` x `free` coefficients.

    `recorded_range[c] = (min, max)` of channel c in the corpus sets the target box.
    """
    bounds = bounds or {}
    index = {ps.phonemes[p]: p for p in phonemes}
    free_params: list[FreeParameter] = []
    for coef in free:
        for c in range(len(ps.channels)):
            done: set[int] = set()
            for coefs, tied in ties:
                if coef in coefs:
                    members = tuple(index[p] for p in tied if p in index)
                    if members:
                        free_params.append(FreeParameter(coef, c, members))
                        done.update(members)
            free_params.extend(FreeParameter(coef, c, (p,)) for p in phonemes if p not in done)
    if not free_params:
        raise ConfigError("nothing to fit: no free coefficient of a phoneme the corpus uses")
    x0 = np.empty(len(free_params))
    lo = np.empty_like(x0)
    hi = np.empty_like(x0)
    for j, fp in enumerate(free_params):
        x0[j] = float(np.mean(ps.table[IDX[fp.coef], list(fp.phonemes), fp.channel]))
        if fp.coef == "target":
            rmin, rmax = recorded_range[fp.channel]
            box = (rmin - TARGET_MARGIN_MM, rmax + TARGET_MARGIN_MM)
        else:
            box = BOXES[fp.coef]
        hard = HARD.get(fp.coef, (-np.inf, np.inf))
        if fp.coef in bounds:
            # The user's box is the box: the start moves into it.
            lo[j], hi[j] = max(bounds[fp.coef][0], hard[0]), min(bounds[fp.coef][1], hard[1])
            x0[j] = min(max(x0[j], lo[j]), hi[j])
        else:
            # A practical box never excludes where the user started.
            lo[j] = max(min(box[0], x0[j]), hard[0])
            hi[j] = min(max(box[1], x0[j]), hard[1])
        if not lo[j] < hi[j]:  # pinned at a hard limit: open the box inwards a little
            lo[j], hi[j] = (lo[j], lo[j] + 1e-6) if lo[j] == hard[0] else (hi[j] - 1e-6, hi[j])
    return Problem(ps, tuple(free_params), x0, lo, hi, sharpness,
                   _sharpness_cells(ps, phonemes, free_params) if sharpness else ())


def _sharpness_cells(ps: ParamSet, phonemes: Sequence[int], free: Sequence[FreeParameter]) -> tuple[SharpnessCell, ...]:
    where = {(fp.coef, fp.channel, p): j for j, fp in enumerate(free) for p in fp.phonemes}
    cells = []
    for c in range(len(ps.channels)):
        for p in phonemes:
            for side in ("bw", "fw"):
                tj = where.get((f"theta_{side}", c, p), -1)
                cj = where.get((f"c_{side}", c, p), -1)
                if tj >= 0 or cj >= 0:
                    cells.append(SharpnessCell(tj, cj, float(ps.table[IDX[f"theta_{side}"], p, c]),
                                               float(ps.table[IDX[f"c_{side}"], p, c])))
    return tuple(cells)


def identical_classes(ps: ParamSet, phonemes: Sequence[int]) -> list[tuple[str, ...]]:
    """Groups (of two or more) of `phonemes` to which `ps` gives identical coefficients on every channel.

    A parameter file built by mapping each phone onto the nearest measured one (the shipped English
    set takes the Italian measurement of the nearest articulation) holds its classes this way; fitting
    them as one (`--tie-classes`) lets a phone the corpus covers carry its class-mates, and spends one
    free parameter per class instead of one per phone on a corpus of a few sentences.
    """
    groups: dict[bytes, list[int]] = {}
    for p in phonemes:
        groups.setdefault(np.ascontiguousarray(ps.table[:, p, :]).tobytes(), []).append(p)
    return [tuple(ps.phonemes[p] for p in members) for members in groups.values() if len(members) > 1]


def keep_closures(problem: Problem, lip_channels: Sequence[str] = ("ULO", "LLO")) -> Problem:
    """The problem without the file's closure phones' dominance, resistance and lip targets
    (`--keep-closures`): of those phones only the targets of the other channels (the jaw) move.

    The closure phones' resistance and dominance (Table 2 for /p b m/ in the shipped sets) are what
    makes the lips close at any speech rate (docs/model.md, property 3), and their lip targets say
    how far they press: a corpus of sentences pins the first poorly, and articulography cannot see
    the second (the lips stop at contact). Kept, they also pin the model's frame on the lip
    channels, which a per-speaker offset and gain (--normalise) would otherwise leave free: every
    other phone's lip target is fitted relative to the closure.
    """
    ps = problem.params
    closing = {p for p in range(len(ps.phonemes)) if ps.closure_kind(ps.phonemes[p]) is not None}
    def kept(fp: FreeParameter) -> bool:
        return bool(closing & set(fp.phonemes)) and (fp.coef != "target" or ps.channels[fp.channel] in lip_channels)

    keep = [j for j, fp in enumerate(problem.free) if not kept(fp)]
    if not keep:
        raise ConfigError("--keep-closures: nothing left to fit (every free coefficient is a closure phone's)")
    free = tuple(problem.free[j] for j in keep)
    lower, upper, x0 = problem.lower[keep], problem.upper[keep], problem.x0[keep]
    used = sorted({p for fp in free for p in fp.phonemes})
    cells = _sharpness_cells(ps, used, free) if problem.sharpness else ()
    from dataclasses import replace
    return replace(problem, free=free, x0=x0, lower=lower, upper=upper, cells=cells)
