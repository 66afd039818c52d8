"""Real speech: the MOCHA-TIMIT and X-ray microbeam samples, imported and fitted. They are research
data under their owners' terms, never copied into this repository: found where tests/articulatory.py
says, and the tests skip (saying where to get them) where they are absent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import articulatory
from animatronic.cli import main
from animatronic.fit.corpus import load_corpus
from animatronic.fit.pipeline import Options, fit_corpus
from animatronic.engine.params import load_default_params, load_params

#: The fits below start where docs/fit.md's do: from the English set mapped from the Italian
#: measurements, the set these recordings were first fitted from (the shipped en.yaml is now
#: itself fitted on them, so it would start near the end).
MAPPED_EN = Path(__file__).resolve().parents[1] / "docs" / "fit" / "en-mapped.yaml"

MOCHA = "mocha/fsew0_001.ema"
XRMB = "xrmb/jw11_tp005.txy"

needs_data = articulatory.needs(MOCHA, XRMB)


@pytest.fixture(scope="module")
def corpora(tmp_path_factory):
    mocha, xrmb = articulatory.sample(MOCHA), articulatory.sample(XRMB)
    root = tmp_path_factory.mktemp("real")
    assert main(["import", "mocha", str(mocha), "-o", str(root / "mocha")]) == 0
    assert main(["import", "xrmb", str(xrmb), "-o", str(root / "xrmb"), "--split-at", "s"]) == 0
    return root / "mocha", root / "xrmb"


@needs_data
def test_imported_corpora(corpora):
    mocha, xrmb = corpora
    en = load_default_params("en")
    (m,) = load_corpus(mocha)
    x = load_corpus(xrmb)
    assert len(x) == 9                                         # nine /sa/ repetitions
    for tok in [m, *x]:
        assert tok.recording.channels == ("ULO", "LLO", "ULP", "LLP", "JO")
        assert all(en.resolve_label(s.label) for s in tok.segments)   # labels mapped to en.yaml
        np.testing.assert_allclose(np.diff(tok.recording.times), 0.01, atol=1e-9)
    # Repetitions do not share frames and run in order through the series.
    for a, b in zip(x, x[1:]):
        assert a.recording.times[-1] < b.recording.times[0]
    # Zero aperture at the tightest constriction of the speech (no bilabial in either sample).
    aperture = np.concatenate([t.recording.channel("ULO") + t.recording.channel("LLO") for t in x])
    assert abs(aperture.min()) < 1e-9
    assert 10 < aperture.max() < 40                           # mm: an open /a/, not microns or cm
    jaw = np.concatenate([t.recording.channel("JO") for t in x])
    assert 8 < jaw.max() < 30


@needs_data
def test_fit_xrmb_holding_out_repetitions(corpora):
    _, xrmb = corpora
    o = fit_corpus(xrmb, load_params(MAPPED_EN), Options(holdout=3))
    assert [t.name for t in o.held_tokens] == ["jw11_tp005_03", "jw11_tp005_05", "jw11_tp005_07"]
    assert o.after.rmse < o.before.rmse / 4
    # Held out: what the fitted model says about repetitions it never saw. The speaker's
    # repetitions differ by several mm in jaw opening, which one target per phoneme cannot follow.
    assert o.held_after.rmse < o.held_before.rmse / 2.5 and o.held_after.rmse < 2.0


@needs_data
def test_fit_mocha_sentence(corpora):
    mocha, _ = corpora
    o = fit_corpus(mocha, load_params(MAPPED_EN), Options(free="target,theta_bw,theta_fw"))
    assert o.after.rmse < 0.5 < o.before.rmse


@needs_data
def test_fitted_real_parameters_drive_plan(corpora, tmp_path):
    """The fit command on the imported corpus writes a file `plan` accepts, with its RMSE inside."""
    from animatronic.trajectory import read_csv

    _, xrmb = corpora
    fitted = tmp_path / "xrmb.yaml"
    en = str(Path(__file__).resolve().parents[1] / "config" / "params" / "en.yaml")
    assert main(["fit", str(xrmb), "--params", en, "-o", str(fitted), "--holdout", "3", "--quiet"]) == 0
    assert "RMSE on held-out tokens:" in fitted.read_text()
    out = tmp_path / "plan.csv"
    assert main(["plan", str(xrmb / "jw11_tp005_01.lab"), "--params", str(fitted), "-o", str(out)]) == 0
    traj = read_csv(out)
    assert traj.channels == ("ULO", "LLO", "ULP", "LLP", "LW", "JO")
    assert np.isfinite(traj.values).all() and traj.channel("JO").max() > 10
