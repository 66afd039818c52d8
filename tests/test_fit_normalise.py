"""The per-speaker normalisation of `fit --normalise` (animatronic/fit/speakers.py): recovery of known
offsets, gains and targets on synthetic speakers made with the engine, the prior, and the CLI."""

from __future__ import annotations


from dataclasses import replace

import numpy as np
import pytest

from animatronic.cli import main
from animatronic.engine.model import plan, resolve
from animatronic.engine.params import IDX, dump_params, load_params
from animatronic.fit.pipeline import Options, correlations, fit_prepared
from animatronic.fit.solve import FitToken
from animatronic.fit.speakers import best_affine, speaker_of
from animatronic.fit.synthetic import CONSONANTS, VOWELS, truth_params, vcv_segments

#: (offset mm, gain) per channel (LLO, ULP) of each synthetic speaker.
SPEAKERS = {"big": ((3.0, -1.0), (1.5, 0.7)), "small": ((-2.0, 0.5), (0.6, 1.3))}
FITTED = "a,i,u,t,l"        # /p b m/ stay as the truth has them: they pin the frame (see below)


def speaker_tokens(truth, rng, noise_mm=0.05, repetitions=2) -> list[FitToken]:
    tokens = []
    for speaker, (offset, gain) in SPEAKERS.items():
        for v in VOWELS:
            for c in CONSONANTS:
                for rep in range(1, repetitions + 1):
                    segments = vcv_segments(v, c, rng)
                    clean = plan(segments, truth)
                    y = np.asarray(offset) + np.asarray(gain) * clean.values
                    y = y + rng.normal(0.0, noise_mm, y.shape)
                    tokens.append(FitToken(f"{speaker}_{v}{c}{v}_{rep}", clean.times, y, resolve(segments, truth)))
    return tokens


def off_start(truth):
    """The truth with the FITTED phonemes' targets off by up to 1.5 mm (the rest exact)."""
    table = truth.table.copy()
    rng = np.random.default_rng(3)
    for ph in FITTED.split(","):
        table[IDX["target"], truth.phoneme_index(ph)] += rng.uniform(-1.5, 1.5, len(truth.channels))
    return truth.with_table(table)


@pytest.fixture(scope="module")
def recovered():
    truth = truth_params()
    start = off_start(truth)
    tokens = speaker_tokens(truth, np.random.default_rng(7))
    o = fit_prepared(start, list(truth.channels), tokens, [],
                     Options(free="target", phonemes=FITTED, normalise=True, max_evaluations=200))
    return truth, start, tokens, o


def test_offsets_and_gains_recovered(recovered):
    """The fixed /p b m/ targets pin the model's frame (all targets shifted or scaled together would
    otherwise fit as well), so each speaker's offset and gain come back themselves."""
    _, _, _, o = recovered
    n = o.solution.normalisation
    assert set(n.speakers) == set(SPEAKERS)
    for speaker, (offset, gain) in SPEAKERS.items():
        s = n.speakers.index(speaker)
        np.testing.assert_allclose(n.gain[s], gain, rtol=0.03)
        np.testing.assert_allclose(n.offset[s], offset, atol=0.1)


def test_targets_recovered_and_residual_at_the_noise(recovered):
    truth, start, _, o = recovered
    fitted = o.solution.params
    for ph in FITTED.split(","):
        p = truth.phoneme_index(ph)
        np.testing.assert_allclose(fitted.table[IDX["target"], p], truth.table[IDX["target"], p], atol=0.1)
    assert np.abs(start.table[IDX["target"]] - truth.table[IDX["target"]]).max() > 0.5   # it did move
    assert o.after.rmse < 0.06


def test_without_normalisation_the_speakers_do_not_fit(recovered):
    truth, start, tokens, o = recovered
    plain = fit_prepared(start, list(truth.channels), tokens, [],
                         Options(free="target", phonemes=FITTED, max_evaluations=200))
    assert plain.after.rmse > 10 * o.after.rmse


def test_r_does_not_see_a_speakers_size(recovered):
    truth, _, tokens, _ = recovered
    for speaker in SPEAKERS:          # per speaker: one offset and gain over all its frames
        r = correlations([t for t in tokens if speaker_of(t.name) == speaker], truth)
        assert r["LLO"] > 0.99 and r["ULP"] > 0.99
    # And a speaker the fit never saw is scored through its own best offset and gain.
    tok = tokens[0]
    f = plan(list(_segments(tok)), truth).values
    np.testing.assert_allclose(best_affine(f, tok.y), tok.y, atol=0.25)


def _segments(tok: FitToken):
    from animatronic.segments import Segment
    tl = tok.timeline
    return [Segment(lab, float(a), float(b)) for lab, a, b in zip(tl.labels, tl.start, tl.end)]


def test_prior_keeps_what_the_data_barely_see(recovered):
    truth, start, tokens, _ = recovered
    strong = fit_prepared(start, list(truth.channels), tokens, [],
                          Options(free="target", phonemes=FITTED, normalise=True, prior=100.0,
                                  max_evaluations=200))
    moved = np.abs(strong.solution.params.table[IDX["target"]] - start.table[IDX["target"]]).max()
    free_moved = np.abs(truth.table[IDX["target"]] - start.table[IDX["target"]]).max()
    assert moved < 0.1 * free_moved


def test_speaker_of_names():
    assert speaker_of("F01_B01_S01_R01_N") == "F01"
    assert speaker_of("jw11_tp005_03") == "jw11"
    assert speaker_of("apa") == "apa"


def test_cli_normalise_and_leave_out(tmp_path, capsys):
    truth = truth_params()
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    from animatronic.fileio import atomic_write
    from animatronic.timings import htk
    from animatronic.trajectory import Trajectory, write_csv
    rng = np.random.default_rng(1)
    for tok in speaker_tokens(truth, rng, repetitions=1):
        write_csv(Trajectory(tok.times, tok.y, truth.channels), corpus / f"{tok.name}.csv")
        with atomic_write(corpus / f"{tok.name}.lab") as f:
            htk.write(_segments(tok), f)
    init = tmp_path / "init.yaml"
    dump_params(off_start(truth), init)
    out = tmp_path / "fitted.yaml"
    assert main(["fit", str(corpus), "--params", str(init), "-o", str(out), "--free", "target",
                 "--phonemes", FITTED, "--normalise", "--prior", "0.0001", "--leave-out", "--lead", "0.01"]) == 0
    err = capsys.readouterr().err
    assert "iteration" in err and "left out big_" in err   # progress, and one fold per recording
    text = out.read_text()
    assert "per-speaker normalisation" in text and "left out" in text
    assert load_params(out).lead == 0.01
    assert main(["fit", str(corpus), "--params", str(init), "-o", str(tmp_path / "x.yaml"), "--prior", "1"]) == 2
    assert capsys.readouterr().err.startswith("error: --prior: only with --normalise")


def test_gain_range_and_offset_margin_bind(recovered):
    """Speaker "big" has an LLO gain of 1.5 and "small" a ULP gain of 1.3: a gain range of 0.8-1.2
    holds both at its end, and every offset stays within the margin of the speaker's tightest
    posture (2nd percentile of its frames), as the English fit relies on."""
    truth, start, tokens, _ = recovered
    o = fit_prepared(start, list(truth.channels), tokens, [],
                     Options(free="target", phonemes=FITTED, normalise=True, max_evaluations=200,
                             gain_range=(0.8, 1.2), offset_margin=0.5))
    n = o.solution.normalisation
    assert n.gain.min() >= 0.8 - 1e-9 and n.gain.max() <= 1.2 + 1e-9
    assert n.gain[n.speakers.index("big"), 0] == pytest.approx(1.2)
    for s, sp in enumerate(n.speakers):
        y = np.concatenate([t.y for t in tokens if speaker_of(t.name) == sp])
        assert np.all(np.abs(n.offset[s] - np.percentile(y, 2, axis=0)) <= 0.5 + 1e-9)


def test_min_frames_keeps_thin_phonemes_and_boxes_bind(recovered):
    """A phoneme with fewer frames than min_frames is not moved (/l/, left in one token, while the
    others have many); a box on a target holds it inside."""
    from animatronic.fit.pipeline import phoneme_frames

    truth, start, tokens, _ = recovered
    with_l = [t for t in tokens if "l" in t.name.split("_")[1]]
    few = [t for t in tokens if t not in with_l] + with_l[:1]
    frames = phoneme_frames(few, len(truth.phonemes))
    n_l = frames[truth.phoneme_index("l")]
    assert all(frames[truth.phoneme_index(ph)] > 3 * n_l for ph in "aiut")
    kept = fit_prepared(start, list(truth.channels), few, [],
                        Options(free="target", phonemes=FITTED, normalise=True, min_frames=n_l + 1,
                                max_evaluations=100))
    moved = {truth.phonemes[p] for fp in kept.problem.free for p in fp.phonemes}
    assert moved == set("aiut")
    t = IDX["target"]
    assert np.array_equal(kept.fitted.table[t, truth.phoneme_index("l")], start.table[t, truth.phoneme_index("l")])
    assert not np.array_equal(kept.fitted.table[t, truth.phoneme_index("a")], start.table[t, truth.phoneme_index("a")])
    p, c = truth.phoneme_index("a"), truth.channels.index("LLO")
    true_a = truth.table[IDX["target"], p, c]
    box = (("a", "LLO", true_a - 3.0, true_a - 2.0),)
    boxed = fit_prepared(start, list(truth.channels), tokens, [],
                         Options(free="target", phonemes=FITTED, normalise=True, target_boxes=box,
                                 max_evaluations=100))
    got = boxed.solution.params.table[IDX["target"], p, c]
    assert true_a - 3.0 - 1e-9 <= got <= true_a - 2.0 + 1e-9
    assert got == pytest.approx(true_a - 2.0, abs=0.05)     # the data pull it to the box's edge


def test_thin_prior_pulls_harder(recovered):
    """thin_frames strengthens the prior of a phoneme by sqrt(1 + thin_frames / its frames): with a
    huge one, the targets stay near their start where the plain prior lets them move."""
    truth, start, tokens, _ = recovered
    opts = Options(free="target", phonemes=FITTED, normalise=True, prior=1e-3, max_evaluations=200)
    plain = fit_prepared(start, list(truth.channels), tokens, [], opts)
    thin = fit_prepared(start, list(truth.channels), tokens, [], replace(opts, thin_frames=1e7))
    t0 = start.table[IDX["target"]]
    moved_plain = np.abs(plain.solution.params.table[IDX["target"]] - t0).max()
    moved_thin = np.abs(thin.solution.params.table[IDX["target"]] - t0).max()
    assert moved_plain > 0.5 and moved_thin < 0.2 * moved_plain


def test_class_moves_a_phoneme_the_tokens_lack():
    """Targets tied through a class (Options.target_classes): the start has every vowel's LLO target
    1.5 mm above the truth; tokens speak /a/ and /i/ only. The data fix z + d_a = z + d_i = -1.5
    (shift z, deviations d); equal priors on z, d_a, d_i then give z = -1.0: /u/ (no frame at all)
    moves by it, two thirds of the way to the truth, and /a i/ come back; without the class, /u/
    stays at its start (a prior alone keeps an unseen target exactly there)."""
    truth = truth_params()
    llo = truth.channels.index("LLO")
    table = truth.table.copy()
    for v in VOWELS:
        table[IDX["target"], truth.phoneme_index(v), llo] += 1.5
    start = truth.with_table(table)
    tokens = [t for t in speaker_tokens(truth, np.random.default_rng(11)) if "u" not in t.name.split("_")[1]]
    u = truth.phoneme_index("u")
    base = Options(free="target", phonemes="a,i", normalise=True, prior=1e-3, ftol=1e-8, max_evaluations=300)
    tied = fit_prepared(start, list(truth.channels), tokens, [],
                        replace(base, target_classes=(("LLO", VOWELS),))).solution.params
    alone = fit_prepared(start, list(truth.channels), tokens, [], base).solution.params
    t = IDX["target"]
    assert alone.table[t, u, llo] == pytest.approx(start.table[t, u, llo], abs=1e-9)
    assert tied.table[t, u, llo] - start.table[t, u, llo] == pytest.approx(-1.0, abs=0.05)
    for v in ("a", "i"):
        p = truth.phoneme_index(v)
        assert tied.table[t, p, llo] == pytest.approx(truth.table[t, p, llo], abs=0.15)


def test_class_jacobian_matches_differences():
    """NormalisedResiduals' Jacobian with a class shift against central differences."""
    from animatronic.fit.problem import build_problem
    from animatronic.fit.speakers import NormalisedResiduals

    truth = truth_params()
    tokens = speaker_tokens(truth, np.random.default_rng(5), repetitions=1)[:6]
    ps = truth.select_channels(list(truth.channels))
    phon = [truth.phoneme_index(p) for p in ("a", "i", "u")]
    problem = build_problem(ps, phon, ("target",), [], np.array([[-5.0, 15.0]] * len(ps.channels)))
    members = [j for j, fp in enumerate(problem.free) if fp.channel == 0]
    res = NormalisedResiduals(problem, tokens, 1e-2, classes=[members], class_freedom=2.0)
    x = res.x0() + np.random.default_rng(1).normal(0, 0.2, res.x0().shape)
    J = res.jacobian(x).toarray()
    h = 1e-6
    num = np.column_stack([(res.residual(x + h * e) - res.residual(x - h * e)) / (2 * h) for e in np.eye(len(x))])
    np.testing.assert_allclose(J, num, atol=1e-5)
