"""The shipped parameter sets: coverage of Festival's phone sets, and the paper's point about
bilabials: with `cosi` the lips close at every /p b m/ at normal and 1.5x speed, with
`cohen-massaro` (same file) they do not."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from animatronic.engine.model import plan
from animatronic.engine.params import IDX, load_default_params
from animatronic.segments import Segment

# docs/tts.md: the 41 phones of Festival's Italian voices, and the English radio set.
ITALIAN = ("i e E a o O u i1 e1 E1 a1 o1 O1 u1 j w p t k b d g f s S v z Z ts tS dz dZ "
           "m n J ng nf l L r #").split()
ENGLISH = ("aa ae ah ao aw ax axr ay b ch d dh dx eh el em en er ey f g hh hv ih iy jh k l "
           "m n nx ng ow oy p r s sh t th uh uw v w y z zh pau h# brth").split()

SENTENCE = "Il papà mangia una mela buona. Mamma, vuoi bere un po' di vino? Abbiamo fame."


@pytest.mark.parametrize("lang, phones", [("it", ITALIAN), ("en", ENGLISH)])
def test_covers_festival_phone_set(lang, phones):
    ps = load_default_params(lang)
    assert len(phones) == (41 if lang == "it" else len(phones))
    missing = [p for p in phones if ps.resolve_label(p) is None]
    assert not missing
    assert ps.model == "cosi" and ps.channels == ("ULO", "LLO", "ULP", "LLP", "LW", "JO")


@pytest.mark.parametrize("lang", ["it", "en"])
def test_bilabials_follow_table_2(lang):
    ps = load_default_params(lang)
    table2 = {"p": (-2.0, 8.907, 3.0, 0.881, 2.072), "b": (-1.0, 8.907, 3.0, 0.584, 2.072),
              "m": (-0.2, 8.907, 3.0, 0.386, 0.595)}
    for ph, (_, th_bw, th_fw, c_bw, c_fw) in table2.items():
        p = ps.phoneme_index(ph)
        col = ps.table[:, p, ps.channels.index("LLO")]
        assert (col[IDX["theta_bw"]], col[IDX["theta_fw"]], col[IDX["c_bw"]], col[IDX["c_fw"]]) == \
            (th_bw, th_fw, c_bw, c_fw)
        assert col[IDX["beta_bw"]] == col[IDX["beta_fw"]] == 0.025 and col[IDX["alpha"]] == 1.0
    # Resistance 1 on every lip channel; the English jaw of labials follows the vowels (ordinary
    # dominance and resistance on JO: animatronic/fit/english.py, JAW_FOLLOWERS).
    lips = [c for c, ch in enumerate(ps.channels) if lang == "it" or ch != "JO"]
    for ph in "pbmfv":
        assert np.all(ps.table[IDX["resistance"], ps.phoneme_index(ph), lips] == 1.0)


def _lip_aperture_at_bilabials(segments, params):
    tr = plan(segments, params, rate=1000.0)
    la = tr.channel("ULO") + tr.channel("LLO")
    out = []
    for s in segments:
        if s.label in ("p", "b", "m"):
            inside = (tr.times >= s.start) & (tr.times <= s.end)
            out.append(float(la[inside].min()))
    return out


@pytest.fixture(scope="module")
def festival_timings(tmp_path_factory):
    if shutil.which("festival") is None:
        pytest.skip("festival is not installed (apt-get install festival festvox-itapc16k)")
    from animatronic.tts.festival import synthesize
    d = tmp_path_factory.mktemp("fest")
    return {speed: synthesize(SENTENCE, lang="it", speed=speed, wav_path=d / f"s{speed}.wav")
            for speed in (1.0, 1.5)}


@pytest.mark.parametrize("speed", [1.0, 1.5])
def test_lips_close_at_every_bilabial_with_cosi(festival_timings, speed):
    segments = festival_timings[speed]
    apertures = _lip_aperture_at_bilabials(segments, load_default_params("it"))
    assert len(apertures) >= 10
    assert max(apertures) <= 0.0, apertures


@pytest.mark.parametrize("speed", [1.0, 1.5])
def test_cohen_massaro_loses_bilabial_targets(festival_timings, speed):
    segments = festival_timings[speed]
    apertures = _lip_aperture_at_bilabials(segments, load_default_params("it").with_model("cohen-massaro"))
    open_ = [a for a in apertures if a > 0.0]
    # The paper's target loss: a good share of the closures fail, and more at the faster rate.
    assert len(open_) >= len(apertures) // 3, apertures


def test_target_loss_grows_with_speed(festival_timings):
    cm = load_default_params("it").with_model("cohen-massaro")
    normal = np.mean(_lip_aperture_at_bilabials(festival_timings[1.0], cm))
    fast = np.mean(_lip_aperture_at_bilabials(festival_timings[1.5], cm))
    assert fast > normal


def test_closure_on_synthetic_fast_vcv():
    # Without Festival too: /apa/, /aba/, /ama/ with 40 ms consonants (very fast speech).
    ps = load_default_params("it")
    for c in "pbm":
        s = [Segment("#", 0, 0.2), Segment("a", 0.2, 0.28), Segment(c, 0.28, 0.32), Segment("a", 0.32, 0.4),
             Segment("#", 0.4, 0.6)]
        assert max(_lip_aperture_at_bilabials(s, ps)) <= 0.0
        assert max(_lip_aperture_at_bilabials(s, ps.with_model("cohen-massaro"))) > 0.0
