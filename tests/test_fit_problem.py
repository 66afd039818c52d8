"""The free-parameter map: x <-> table with ties, boxes that keep every coefficient valid."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from animatronic.errors import ConfigError
from animatronic.fit.problem import BOXES, HARD, build_problem, parse_bounds, parse_free, parse_ties
from animatronic.fit.synthetic import truth_params
from animatronic.engine.params import COEFFICIENTS, IDX

RANGES = np.array([[-5.0, 12.0], [-3.0, 5.0]])
PS = truth_params()


@settings(max_examples=50, deadline=None)
@given(free=st.lists(st.sampled_from(COEFFICIENTS), min_size=1, max_size=5, unique=True),
       tied=st.lists(st.sampled_from(["a", "i", "u", "p", "b"]), min_size=2, max_size=4, unique=True),
       seed=st.integers(0, 1000))
def test_table_round_trip_with_ties(free, tied, seed):
    ties = parse_ties([f"{free[0]}={','.join(tied)}"], free, PS)
    phonemes = list(range(len(PS.phonemes)))
    problem = build_problem(PS, phonemes, free, ties, RANGES)
    # Every free coefficient of every phoneme and channel appears exactly once; a tie is one entry.
    assert len(problem.free) == len(free) * len(PS.channels) * len(phonemes) - len(PS.channels) * (len(tied) - 1)
    # Boxes contain the start, are never empty, and never leave docs/model.md's valid range.
    assert np.all(problem.lower <= problem.x0) and np.all(problem.x0 <= problem.upper)
    assert np.all(problem.lower < problem.upper)
    for fp, lo, hi in zip(problem.free, problem.lower, problem.upper):
        hard = HARD.get(fp.coef, (-np.inf, np.inf))
        assert hard[0] <= lo and hi <= hard[1]
    rng = np.random.default_rng(seed)
    x = rng.uniform(problem.lower, np.minimum(problem.upper, problem.lower + 10))
    table = problem.table(x)
    for j, fp in enumerate(problem.free):
        assert np.all(table[IDX[fp.coef], list(fp.phonemes), fp.channel] == x[j])
    tied_idx = [PS.phoneme_index(p) for p in tied]
    for c in range(len(PS.channels)):
        assert len(set(table[IDX[free[0]], tied_idx, c])) == 1
    # Nothing that is not free moves.
    fixed = [k for k, name in enumerate(COEFFICIENTS) if name not in free]
    np.testing.assert_array_equal(table[fixed], PS.table[fixed])
    # The ParamSet built from x is valid for the engine (the validity limits hold).
    ps = problem.paramset(x)
    assert np.all(ps.table[IDX["alpha"]] > 0) and np.all(ps.table[IDX["c_bw"]] > 0)
    assert np.all((ps.table[IDX["resistance"]] >= 0) & (ps.table[IDX["resistance"]] <= 1))


def test_user_bounds_clip_the_start():
    b = parse_bounds(["theta_bw=20:30", "c_fw=:1.5"], ["theta_bw", "c_fw"])
    problem = build_problem(PS, [PS.phoneme_index("a")], ["theta_bw", "c_fw"], [], RANGES, b)
    for fp, x0, lo, hi in zip(problem.free, problem.x0, problem.lower, problem.upper):
        if fp.coef == "theta_bw":
            assert (lo, hi) == (20, 30) and 20 <= x0 <= 30
        else:
            assert lo == HARD["c_fw"][0] and hi == 1.5


def test_practical_box_widens_to_include_the_start():
    table = PS.table.copy()
    table[IDX["theta_fw"], PS.phoneme_index("a"), :] = 5000.0      # beyond the practical box
    ps = PS.with_table(table)
    problem = build_problem(ps, [ps.phoneme_index("a")], ["theta_fw"], [], RANGES)
    assert np.all(problem.upper >= 5000.0) and BOXES["theta_fw"][1] < 5000.0


@pytest.mark.parametrize("call", [
    lambda: parse_free("target,nope"),
    lambda: parse_ties(["theta_fw:a,i"], ["theta_fw"], PS),
    lambda: parse_ties(["theta_fw=a,zz"], ["theta_fw"], PS),
    lambda: parse_ties(["theta_fw=a,i", "theta_fw=i,u"], ["theta_fw"], PS),
    lambda: parse_bounds(["resistance=2:3"], ["resistance"]),
    lambda: parse_bounds(["theta_bw=5:1"], ["theta_bw"]),
])
def test_bad_specs(call):
    with pytest.raises(ConfigError):
        call()


def test_standard_errors_flag_what_the_data_cannot_see():
    from animatronic.fit.solve import standard_errors

    rng = np.random.default_rng(0)
    J = rng.normal(size=(200, 3))
    J[:, 2] = 0.0                        # a coefficient the model ignores
    r = rng.normal(0, 0.1, 200)
    se = standard_errors(J, r, 3)
    assert np.isinf(se[2]) and np.all(np.isfinite(se[:2]))
    # The seen ones: the textbook sqrt(s^2 (J^T J)^-1).
    s2 = r @ r / 197
    np.testing.assert_allclose(se[:2], np.sqrt(np.diag(np.linalg.inv(J[:, :2].T @ J[:, :2])) * s2), rtol=1e-9)


@pytest.mark.parametrize("coef", COEFFICIENTS)
def test_any_point_of_any_box_is_a_valid_parameter_file(coef):
    """However wide --bound is, the corners of the box still make a file `plan` loads."""
    from animatronic.engine.params import parse_params, to_document

    phonemes = list(range(len(PS.phonemes)))
    for spec in (f"{coef}=-1e12:1e12", f"{coef}=:"):
        problem = build_problem(PS, phonemes, [coef], [], RANGES, parse_bounds([spec], [coef]))
        for corner in (problem.lower, problem.upper):
            parse_params(to_document(problem.paramset(corner)), f"<{coef} corner>")
