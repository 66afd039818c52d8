"""The engine against docs/model.md: values derived by hand, the listed properties, and a second,
independent implementation (tests/reference_model.py) on generated inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from animatronic.engine.model import evaluate, evaluate_all_segments, plan, resolve, weights
from animatronic.engine.params import parse_params
from animatronic.engine.resistance import resistance_extents
from animatronic.segments import Segment
from animatronic.engine.timeline import frame_times

import reference_model as ref


def params(phonemes, model="cosi", shape="look-ahead", channels=("X",), **top):
    return parse_params({"model": model, "shape": shape, "channels": list(channels), "phonemes": phonemes, **top})


def segs(*items):
    return [Segment(lab, a, b) for lab, a, b in items]


# ------------------------------------------------------------------ values derived by hand

def test_single_segment_is_its_target_everywhere():
    ps = params({"a": {"X": 4.25}})
    tr = plan(segs(("a", 0.0, 0.5)), ps, rate=100)
    assert len(tr.times) == 51  # n = 0 .. floor(0.5 * 100 + 1e-9)
    np.testing.assert_allclose(tr.values[:, 0], 4.25, atol=1e-12)


def test_two_targets_cohen_massaro_by_hand():
    # t_a = 0.1, t_b = 0.3 (anchor 0.5), theta 15, c 1. At t = 0.15: D_a = e^-0.75, D_b = e^-2.25,
    # F = 10 e^-2.25 / (e^-0.75 + e^-2.25) = 10 / (1 + e^1.5) = 1.8242552380635635.
    # At t = 0.2 the dominances cross: F = 5 (eq. 4).
    ps = params({"a": {"X": 0.0}, "b": {"X": 10.0}}, model="cohen-massaro")
    tl = resolve(segs(("a", 0.0, 0.2), ("b", 0.2, 0.4)), ps)
    y = evaluate(tl, ps, np.array([0.15, 0.2]))[:, 0]
    assert y[0] == pytest.approx(10 / (1 + math.exp(1.5)), abs=1e-12)
    assert y[1] == pytest.approx(5.0, abs=1e-12)


def test_asymmetric_exponents_by_hand():
    # a at 0.1 (theta_fw 10, c_fw 2), b at 0.3 (theta_bw 20, c_bw 0.5), cohen-massaro.
    # At t = 0.2: log D_a = -10 * 0.1^2 = -0.1, log D_b = -20 * 0.1^0.5.
    ps = params({"a": {"X": {"target": 1.0, "theta_fw": 10.0, "c_fw": 2.0}},
                 "b": {"X": {"target": 3.0, "theta_bw": 20.0, "c_bw": 0.5}}}, model="cohen-massaro")
    tl = resolve(segs(("a", 0.0, 0.2), ("b", 0.2, 0.4)), ps)
    da, db = math.exp(-0.1), math.exp(-20 * math.sqrt(0.1))
    assert evaluate(tl, ps, np.array([0.2]))[0, 0] == pytest.approx((da + 3 * db) / (da + db), abs=1e-12)


def test_resistance_recursion_by_hand():
    t = np.array([0.1, 0.2, 0.35, 0.5])
    h_bw, h_fw = resistance_extents(t, np.array([0.97, 0.97, 1.0, 0.97]))
    # forward: h[3] = inf; h[2] = 0.15 + 0.97 * inf = inf; h[1] = 0.15 (k_2 = 1); h[0] = 0.1 + 0.97 * 0.15
    assert h_fw[3] == math.inf and h_fw[2] == math.inf
    assert h_fw[1] == pytest.approx(0.15)
    assert h_fw[0] == pytest.approx(0.1 + 0.97 * 0.15)
    # backward: h[0] = inf; h[1] = 0.1 + 0.97 * inf = inf; h[2] = inf; h[3] = 0.15 (k_2 = 1)
    assert h_bw[0] == math.inf and h_bw[1] == math.inf and h_bw[2] == math.inf
    assert h_bw[3] == pytest.approx(0.15)


def test_zero_resistance_times_infinity_is_zero():
    t = np.array([0.0, 0.2, 0.5])
    h_bw, h_fw = resistance_extents(t, np.array([0.0, 0.0, 0.0]))
    assert h_fw.tolist() == pytest.approx([0.2, 0.3, math.inf])
    assert h_bw.tolist() == pytest.approx([math.inf, 0.2, 0.3])


def test_coinciding_target_instants_are_floored():
    t = np.array([0.2, 0.2, 0.2])
    h_bw, h_fw = resistance_extents(t, np.array([1.0, 1.0, 1.0]))
    assert h_fw[:2].tolist() == [0.001, 0.001] and h_bw[1:].tolist() == [0.001, 0.001]


def test_resistant_neighbour_collapses_weight_to_e_minus_6():
    # Property 3: with k_{i+1} = 1, R_i(t_{i+1} - t_i) = e^-6. Equal dominances (theta 0) isolate R:
    # at t_b the weights are a: e^-6, b: 1, so F = (0 * e^-6 + 1 * 1) / (e^-6 + 1).
    ps = params({"a": {"X": {"target": 0.0, "theta_fw": 0.0, "theta_bw": 0.0}},
                 "b": {"resistance": 1.0, "X": {"target": 1.0, "theta_bw": 0.0, "theta_fw": 0.0}}})
    tl = resolve(segs(("a", 0.0, 0.2), ("b", 0.2, 0.4)), ps)
    w = weights(tl, ps, np.array([0.3]), 0)[0]
    assert w[0] / w[1] == pytest.approx(math.exp(-6), rel=1e-12)
    assert evaluate(tl, ps, np.array([0.3]))[0, 0] == pytest.approx(1 / (1 + math.exp(-6)), abs=1e-12)


def test_shape_time_locked_by_hand():
    # One segment: F = T * S(tau); time-locked S = 1 + beta |tau|^p.
    ps = params({"a": {"X": {"target": 2.0, "beta_fw": 0.5, "p_fw": 2.0, "beta_bw": 0.25}}}, shape="time-locked")
    tl = resolve(segs(("a", 0.0, 1.0)), ps)
    y = evaluate(tl, ps, np.array([0.0, 0.5, 0.9]))[:, 0]
    assert y.tolist() == pytest.approx([2 * (1 + 0.25 * 0.5), 2.0, 2 * (1 + 0.5 * 0.4 ** 2)], abs=1e-12)


def test_shape_look_ahead_uses_segment_edge_without_neighbour():
    # Look-ahead: g_fw = end - t = 0.5 for the only segment; at t = 0.75, S = 1 + 1 * (0.25 / 0.5)^1.
    ps = params({"a": {"X": {"target": 2.0, "beta_fw": 1.0}}})
    tl = resolve(segs(("a", 0.0, 1.0)), ps)
    assert evaluate(tl, ps, np.array([0.75]))[0, 0] == pytest.approx(2 * 1.5, abs=1e-12)


def test_cohen_massaro_ignores_shape_and_resistance():
    body = {"a": {"X": 0.0}, "p": {"resistance": 1.0, "X": {"target": 5.0, "beta_fw": 3.0}}}
    cm = params(body, model="cohen-massaro")
    plain = params({"a": {"X": 0.0}, "p": {"X": 5.0}}, model="cohen-massaro")
    s = segs(("a", 0.0, 0.1), ("p", 0.1, 0.15), ("a", 0.15, 0.3))
    np.testing.assert_allclose(plan(s, cm).values, plan(s, plain).values, atol=1e-12)


def test_gaps_fill_with_silence_and_long_silence_is_cut():
    ps = params({"sil": {"X": 0.0}, "a": {"X": 1.0}}, silence="sil", silence_max=0.3)
    tl = resolve(segs(("a", 0.5, 0.6), ("a", 1.3, 1.4)), ps)
    # 0 .. 0.5 -> 2 pieces of 0.25; 0.6 .. 1.3 (0.7 s) -> 3 pieces; 0.6 s would be exactly 2.
    assert [ps.phonemes[p] for p in tl.phoneme] == ["sil", "sil", "a", "sil", "sil", "sil", "a"]
    assert tl.start.tolist() == pytest.approx([0.0, 0.25, 0.5, 0.6, 0.6 + 0.7 / 3, 0.6 + 1.4 / 3, 1.3])
    tl2 = resolve(segs(("sil", 0.0, 0.6)), ps)
    assert len(tl2) == 2


def test_gaps_stay_gaps_without_silence():
    ps = params({"a": {"X": 1.0}, "b": {"X": 3.0}})
    tl = resolve(segs(("a", 0.0, 0.1), ("b", 5.0, 5.1)), ps)
    assert len(tl) == 2


def test_frame_count_rule():
    ps = params({"a": {"X": 1.0}})
    tl = resolve(segs(("a", 0.0, 0.999999999999)), ps)
    assert len(frame_times(tl, 100)) == 101  # floor(99.9999999999 + 1e-9) = 100 -> 101 frames
    tl = resolve(segs(("a", 0.0, 0.0149)), ps)
    assert len(frame_times(tl, 100)) == 2


def test_far_from_every_target_is_finite_and_exact():
    # 40 s between targets, theta 50: plain weights underflow (e^-1000); log domain gives the ratio.
    ps = params({"a": {"X": {"target": 1.0, "theta_fw": 50.0}}, "b": {"X": {"target": 3.0, "theta_bw": 49.0}}},
                model="cohen-massaro")
    tl = resolve(segs(("a", 0.0, 0.2), ("b", 40.0, 40.2)), ps)
    times = np.array([10.0, 20.0, 30.0])
    y = evaluate(tl, ps, times)[:, 0]
    assert np.all(np.isfinite(y))
    expect = ref.trajectory([("a", 0.0, 0.2), ("b", 40.0, 40.2)], ref.coefficients_of(ps), "X", 100,
                            model="cohen-massaro", times=times.tolist())
    np.testing.assert_allclose(y, expect, atol=1e-9)


# ------------------------------------------------------------------ the reference implementation

LABELS = ("sil", "a", "i", "p", "m", "t")


@st.composite
def coefficient_sets(draw):
    def coef():
        return {
            "target": draw(st.floats(-5, 20)),
            "alpha": draw(st.floats(0.05, 3)),
            "theta_bw": draw(st.sampled_from([0.0, 3.0, 8.907, 15.0, 40.0]) | st.floats(0, 60)),
            "theta_fw": draw(st.floats(0, 60)),
            "c_bw": draw(st.sampled_from([0.386, 1.0, 2.072]) | st.floats(0.3, 3)),
            "c_fw": draw(st.floats(0.3, 3)),
            "resistance": draw(st.sampled_from([0.0, 0.5, 0.97, 1.0]) | st.floats(0, 1)),
            "beta_bw": draw(st.sampled_from([0.0, 0.025]) | st.floats(-0.5, 0.5)),
            "beta_fw": draw(st.floats(-0.5, 0.5)),
            "p_bw": draw(st.floats(0.5, 3)),
            "p_fw": draw(st.floats(0.5, 3)),
            "anchor": draw(st.sampled_from([0.0, 0.5, 1.0]) | st.floats(0, 1)),
        }
    return {lab: {"Y": coef(), "Z": coef()} for lab in LABELS}


@st.composite
def segment_lists(draw):
    n = draw(st.integers(1, 12))
    t = draw(st.floats(0, 0.4))
    out = []
    for _ in range(n):
        if draw(st.booleans()):
            t += draw(st.sampled_from([0.0, 0.5e-9, 0.01, 0.7]) | st.floats(0, 1.2))
        d = draw(st.floats(0.005, 0.4))
        out.append((draw(st.sampled_from(LABELS)), t, t + d))
        t += d
    return out


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(coefficient_sets(), segment_lists(), st.sampled_from(["cosi", "cohen-massaro"]),
       st.sampled_from(["look-ahead", "time-locked"]), st.booleans(), st.sampled_from([50.0, 100.0, 173.0]),
       st.sampled_from([0.0, 0.0, 0.02]) | st.floats(-0.1, 0.2))
def test_agrees_with_reference_implementation(phon, seg_list, model, shape, use_silence, rate, lead):
    top = {"silence": "sil", "silence_max": 0.25} if use_silence else {}
    if lead:
        top["lead"] = lead
    ps = params(phon, model=model, shape=shape, channels=("Y", "Z"), **top)
    tr = plan([Segment(*s) for s in seg_list], ps, rate=rate)
    filled = ref.fill_and_split(seg_list, *(("sil", 0.25) if use_silence else (None, None)))
    coef = ref.coefficients_of(ps)
    for c, ch in enumerate(ps.channels):
        expect = ref.trajectory(filled, coef, ch, rate, model=model, shape=shape, lead=lead)
        assert len(expect) == len(tr.times)
        assert np.all(np.isfinite(tr.values[:, c]))
        np.testing.assert_allclose(tr.values[:, c], expect, atol=1e-6, rtol=0)


@settings(max_examples=12, deadline=None)
@given(coefficient_sets(), st.integers(0, 2**31 - 1), st.sampled_from(["cosi", "cohen-massaro"]))
def test_skip_rule_equals_all_segments_on_long_inputs(phon, seed, model):
    rng = np.random.default_rng(seed)
    ps = params(phon, model=model, channels=("Y", "Z"), silence="sil", silence_max=0.3)
    t, items = 0.0, []
    for _ in range(150):
        t += float(rng.choice([0.0, 0.0, 0.0, rng.uniform(0, 2.0)]))
        d = float(rng.uniform(0.02, 0.3))
        items.append(Segment(str(rng.choice(LABELS)), t, t + d))
        t += d
    tl = resolve(items, ps)
    times = frame_times(tl, 100.0)
    # docs/model.md: skipping weights below 1e-15 of the maximum keeps the result within 1e-6 mm. (Where
    # the look-ahead shape over a 1 ms extent makes F reach 1e9 mm, summation order alone moves the
    # last digits: there only float64's relative precision can hold, hence the rtol.)
    np.testing.assert_allclose(evaluate(tl, ps, times), evaluate_all_segments(tl, ps, times),
                               atol=1e-6, rtol=1e-12)


def test_lead_moves_the_movement_earlier_and_keeps_the_frames():
    """docs/model.md, "Lead": a file's lead L plans at t what the same file without it plans at
    t + L; the frames stay those of the timings (the audio's clock)."""
    phon = {"a": {"X": 10.0}, "p": {"resistance": 1.0, "X": -2.0}, "sil": {"X": 0.0}}
    items = segs(("a", 0.0, 0.2), ("p", 0.2, 0.3), ("a", 0.3, 0.5))
    base = params(phon, silence="sil")
    led = params(phon, silence="sil", lead=0.04)
    with_lead = plan(items, led)
    assert len(with_lead.times) == len(plan(items, base).times) == 51
    tl = resolve(items, base)
    np.testing.assert_allclose(with_lead.values, evaluate(tl, base, with_lead.times + 0.04), atol=1e-12)
    # The /p/ closure is reached 40 ms before its acoustic middle.
    la = with_lead.channel("X")
    assert abs(with_lead.times[int(np.argmin(la))] - 0.21) < 0.011


def test_lead_must_be_a_small_number_of_seconds():
    from animatronic.errors import ConfigError
    for bad in (0.8, -0.6, "soon"):
        with pytest.raises(ConfigError, match="lead"):
            params({"a": {"X": 1.0}}, lead=bad)


# ------------------------------------------------------------------ docs/model.md's properties

@settings(max_examples=60, deadline=None)
@given(segment_lists(), st.lists(st.floats(-10, 10), min_size=len(LABELS), max_size=len(LABELS)),
       st.sampled_from(["cosi", "cohen-massaro"]))
def test_property_2_without_shape_F_stays_between_targets(seg_list, targets, model):
    body = {lab: {"resistance": 1.0 if lab in ("p", "m") else 0.97, "X": {"target": tg, "c_bw": 0.6}}
            for lab, tg in zip(LABELS, targets)}
    ps = params(body, model=model)
    y = plan([Segment(*s) for s in seg_list], ps).values[:, 0]
    used = [tg for lab, tg in zip(LABELS, targets) if any(s[0] == lab for s in seg_list)]
    assert y.min() >= min(used) - 1e-9 and y.max() <= max(used) + 1e-9


@settings(max_examples=60, deadline=None)
@given(st.floats(0.5, 2.0), st.integers(0, 2**31 - 1))
def test_property_4_time_scaling(s, seed):
    # Scaling every time by s and every theta by s^-c leaves F unchanged at the scaled instants.
    rng = np.random.default_rng(seed)
    labs = ["a", "p", "i", "m"]
    c = {lab: (float(rng.uniform(0.4, 2.5)), float(rng.uniform(0.4, 2.5))) for lab in labs}
    th = {lab: (float(rng.uniform(1, 30)), float(rng.uniform(1, 30))) for lab in labs}

    def body(scale):
        return {lab: {"resistance": 1.0 if lab in "pm" else 0.97,
                      "X": {"target": float(k), "c_bw": c[lab][0], "c_fw": c[lab][1],
                            "theta_bw": th[lab][0] * scale ** -c[lab][0],
                            "theta_fw": th[lab][1] * scale ** -c[lab][1], "beta_fw": 0.3, "beta_bw": 0.1}}
                for k, lab in enumerate(labs)}
    t, items = 0.0, []
    for _ in range(8):
        d = float(rng.uniform(0.05, 0.25))
        items.append((str(rng.choice(labs)), t, t + d))
        t += d
    ps1, ps2 = params(body(1.0)), params(body(s))
    times = np.linspace(0, t, 37)
    y1 = evaluate(resolve([Segment(*x) for x in items], ps1), ps1, times)
    y2 = evaluate(resolve([Segment(lab, a * s, b * s) for lab, a, b in items], ps2), ps2, times * s)
    np.testing.assert_allclose(y1, y2, atol=1e-9)


def test_property_1_equal_weights_give_the_mean():
    ps = params({"a": {"X": {"target": 2.0, "theta_fw": 7.0, "c_fw": 1.7}},
                 "b": {"X": {"target": 6.0, "theta_bw": 7.0, "c_bw": 1.7}}}, model="cohen-massaro")
    tl = resolve(segs(("a", 0.0, 0.2), ("b", 0.2, 0.6)), ps)
    # t_a = 0.1, t_b = 0.4: symmetric coefficients cross at the midpoint 0.25.
    assert evaluate(tl, ps, np.array([0.25]))[0, 0] == pytest.approx(4.0, abs=1e-12)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["a", "b", "c"]), st.floats(0, 5000), st.floats(1e-6, 300)),
                min_size=1, max_size=6),
       st.fixed_dictionaries({k: st.sampled_from(v) for k, v in {
           "theta_bw": [0.0, 1e-9, 1e6], "theta_fw": [0.0, 1e6], "c_bw": [1e-6, 20.0], "c_fw": [1e-6, 20.0],
           "p_bw": [1e-6, 20.0], "p_fw": [20.0], "beta_bw": [-1e6, 0.0, 1e6], "beta_fw": [1e6, -1e6],
           "resistance": [0.0, 1.0, 0.999], "alpha": [1e-6, 1e6], "anchor": [0.0, 1.0]}.items()}),
       st.sampled_from(["cosi", "cohen-massaro"]))
def test_never_nan_or_inf_at_the_extremes_of_every_coefficient(items, coef, model):
    # Gaps of hours, exponents and magnitudes at the validation bounds: every frame stays finite.
    t, seg_list = 0.0, []
    for lab, gap, d in items:
        start = t + gap
        t = start + d
        seg_list.append(Segment(lab, start, t))
    body = {lab: {"X": {"target": tg, **coef}} for lab, tg in (("a", 1e6), ("b", -1e6), ("c", 0.0))}
    tr = plan(seg_list, params(body, model=model), rate=0.5)
    assert np.all(np.isfinite(tr.values))


def test_skipped_segments_are_bounded_by_their_shaped_term_not_only_their_weight():
    # A review's counterexample: /b/'s weight at t = 5.5 is ~e^-37 of the maximum (skippable by
    # weight alone), but its look-ahead shape over a ~1 ms extent is ~1e12: skipping it moved F by
    # 8e-4 mm. The exact value (mpmath, 50 digits) is -6.783239031.
    ps = params({
        "b": {"X": {"target": -8.953703860233794, "theta_bw": 15, "theta_fw": 15, "c_bw": 3, "c_fw": 0.595,
                    "resistance": 0.5, "beta_fw": 0.5, "p_bw": 2, "p_fw": 4, "anchor": 1}},
        "c": {"X": {"target": -7.865685710229298, "alpha": 50, "theta_bw": 0, "theta_fw": 3, "c_bw": 2,
                    "c_fw": 2.072, "resistance": 0.5, "p_fw": 3, "anchor": 0.9}},
        "d": {"X": {"target": -3.7523140223212543, "alpha": 50, "theta_bw": 8.907, "theta_fw": 60, "c_fw": 2.072,
                    "resistance": 0.5, "beta_bw": 1, "beta_fw": 0.5, "p_bw": 0.5, "anchor": 0.5}},
    }, silence="d", silence_max=0.1)
    items = [("d", 0.5, 0.8), ("b", 0.8, 0.88), ("d", 0.880000002, 0.883000002), ("c", 0.883000002, 0.903000002),
             ("c", 7.903000002, 8.203000002), ("b", 8.203000004, 8.503000004), ("b", 8.503000004, 8.504000004),
             ("b", 8.504000004, 8.584000004)]
    tr = plan([Segment(*x) for x in items], ps, rate=2)
    assert tr.values[list(tr.times).index(5.5), 0] == pytest.approx(-6.783239031, abs=1e-6)
    tl = resolve([Segment(*x) for x in items], ps)
    np.testing.assert_allclose(tr.values, evaluate_all_segments(tl, ps, tr.times), atol=1e-6, rtol=1e-12)
