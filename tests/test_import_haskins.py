"""`animatronic import haskins`: MVIEW .mat files of the Haskins IEEE rate-comparison database.

Most tests write a small .mat in the database's layout with scipy.io.savemat (a struct array, one
element per signal: NAME, SRATE, SIGNAL, SOURCE, SENTENCE, WORDS, PHONES, LABELS; PHONES a struct
array of LABEL + OFFS), with movements known in advance; the last reads the shared F01 recording
when it is present (tests/articulatory.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import articulatory
from animatronic.cli import main
from animatronic.engine.params import load_default_params
from animatronic.fit.corpus import load_corpus
from animatronic.importers.haskins import load_haskins
from animatronic.errors import TimingError

FIELDS = ("NAME", "SRATE", "SIGNAL", "SOURCE", "SENTENCE", "WORDS", "PHONES", "LABELS")
RATE = 100.0
N = 120                      # frames: 1.2 s
PHONES = [("sp", 0.0, 0.2), ("B", 0.2, 0.3), ("AH0", 0.3, 0.45), ("ER1", 0.45, 0.6),
          ("M", 0.6, 0.7), ("AA1", 0.7, 0.9), ("sp", 0.9, 1.19)]


def _structs(items, fields):
    arr = np.zeros((1, len(items)), dtype=[(f, "O") for f in fields])
    for k, item in enumerate(items):
        for f in fields:
            arr[0, k][f] = item.get(f, np.zeros((0, 0)))
    return arr


def motions(t: np.ndarray) -> dict[str, np.ndarray]:
    """Sensor positions (frames x 6, mm; x forward, y lateral, z up) with known movement."""
    ul = np.zeros((len(t), 6))
    ll = np.zeros((len(t), 6))
    jaw = np.zeros((len(t), 6))
    ul[:, 0], ul[:, 2] = 10.0 + 0.5 * np.sin(2 * np.pi * t), 5.0 + 1.0 * np.sin(3 * t)
    ll[:, 0], ll[:, 2] = 8.0, -15.0 - 6.0 * np.sin(np.pi * t) ** 2
    jaw[:, 0], jaw[:, 2] = -5.0, -22.0 - 4.0 * np.sin(np.pi * t) ** 2
    ul[:, 1] = ll[:, 1] = 0.3                      # lateral: ignored
    return {"UL": ul, "LL": ll, "JAW": jaw, "TT": np.full((len(t), 6), -20.0)}


def write_mat(path: Path, *, phones=PHONES, drop: slice | None = None, sensors=None) -> Path:
    from scipy.io import savemat

    t = np.arange(N) / RATE
    sensors = motions(t) if sensors is None else sensors
    if drop is not None:
        for sig in sensors.values():
            sig[drop, :3] = np.nan
    audio = {"NAME": "AUDIO", "SRATE": 44100.0, "SIGNAL": np.zeros(int(N / RATE * 44100)),
             "SENTENCE": "The birch.", "PHONES": _structs([{"LABEL": lab, "OFFS": np.array([a, b])}
                                                           for lab, a, b in phones], ("LABEL", "OFFS")),
             "WORDS": _structs([{"LABEL": "THE", "OFFS": np.array([0.2, 0.45])}], ("LABEL", "OFFS"))}
    items = [audio] + [{"NAME": name, "SRATE": RATE, "SIGNAL": sig} for name, sig in sensors.items()]
    savemat(path, {path.stem: _structs(items, FIELDS)})
    return path


def test_channels_from_known_movement(tmp_path):
    mat = write_mat(tmp_path / "X01_B01_S01_R01_N.mat")
    (tok,) = load_haskins(mat, lowpass_hz=None)
    t = tok.recording.times
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-12)
    assert t[0] == pytest.approx(0.2) and t[-1] == pytest.approx(0.9)    # first to last speech segment
    m = motions(t)
    aperture = m["UL"][:, 2] - m["LL"][:, 2]
    la = tok.recording.channel("ULO") + tok.recording.channel("LLO")
    # Zero at the tightest constriction of the speech: the coil-to-coil aperture minus its minimum.
    np.testing.assert_allclose(la, aperture - aperture.min(), atol=1e-9)
    # Jaw lowering from the leading pause's mean height (which the token does not include).
    t_all = np.arange(N) / RATE
    rest = motions(t_all)["JAW"][t_all < 0.2, 2].mean()
    np.testing.assert_allclose(tok.recording.channel("JO"), rest - m["JAW"][:, 2], atol=1e-9)
    rest_x = motions(t_all)["UL"][t_all < 0.2, 0].mean()
    np.testing.assert_allclose(tok.recording.channel("ULP"), m["UL"][:, 0] - rest_x, atol=1e-9)
    assert tok.recording.channel("LLP") == pytest.approx(np.zeros(len(t)))


def test_labels_are_arpabet_mapped_to_the_english_set(tmp_path):
    out = tmp_path / "corpus"
    assert main(["import", "haskins", str(write_mat(tmp_path / "X01_B01_S01_R01_N.mat")), "-o", str(out)]) == 0
    (tok,) = load_corpus(out)
    assert [s.label for s in tok.segments] == ["pau", "b", "ax", "er", "m", "aa", "pau"]
    en = load_default_params("en")
    assert all(en.resolve_label(s.label) for s in tok.segments)


def test_a_folder_of_mat_files(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for name in ("X01_B01_S01_R01_N", "X02_B01_S01_R01_F"):
        write_mat(src / f"{name}.mat")
    out = tmp_path / "corpus"
    assert main(["import", "haskins", str(src), "-o", str(out)]) == 0
    assert [t.name for t in load_corpus(out)] == ["X01_B01_S01_R01_N", "X02_B01_S01_R01_F"]


def test_short_dropouts_bridged_long_ones_refused(tmp_path, capsys):
    mat = write_mat(tmp_path / "short.mat", drop=slice(40, 45))       # 50 ms of NaN
    (tok,) = load_haskins(mat, lowpass_hz=None)
    assert np.isfinite(tok.recording.values).all()
    t = tok.recording.times
    jo = tok.recording.channel("JO")
    inside = (t > 0.395) & (t < 0.445)
    # Bridged linearly between the frames either side of the hole.
    np.testing.assert_allclose(np.diff(jo[inside], 2), 0.0, atol=1e-9)
    long_ = write_mat(tmp_path / "long.mat", drop=slice(40, 70))
    out = tmp_path / "corpus"
    assert main(["import", "haskins", str(long_), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "dropout" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("break_it, words", [
    (lambda p: p.write_bytes(b"not a mat file"), "not a MATLAB .mat file"),
    (lambda p: write_mat(p, sensors={k: v for k, v in motions(np.arange(N) / RATE).items() if k != "JAW"}),
     "no sensor JAW"),
    (lambda p: write_mat(p, phones=[("AH0", 0.3, 0.2)]), "negative duration"),
    (lambda p: write_mat(p, phones=[("sp", 0.0, 0.2), ("QQ1", 0.2, 0.5)]), "QQ1"),
])
def test_bad_files_are_one_error_line(tmp_path, capsys, break_it, words):
    mat = tmp_path / "X01_B01_S01_R01_N.mat"
    break_it(mat)
    out = tmp_path / "corpus"
    assert main(["import", "haskins", str(mat), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and words in err, err
    assert "Traceback" not in err and not out.exists()


def test_loader_errors_name_the_file(tmp_path):
    bad = tmp_path / "x.mat"
    bad.write_bytes(b"\x00" * 10)
    with pytest.raises(TimingError, match="x.mat"):
        load_haskins(bad)


HASKINS = "haskins/F01_B01_S01_R01_N.mat"


@articulatory.needs(HASKINS)
def test_shared_recording(tmp_path):
    out = tmp_path / "corpus"
    assert main(["import", "haskins", str(articulatory.sample(HASKINS)), "-o", str(out)]) == 0
    (tok,) = load_corpus(out)
    assert tok.name == "F01_B01_S01_R01_N"
    assert tok.recording.channels == ("ULO", "LLO", "ULP", "LLP", "JO")
    labels = [s.label for s in tok.segments]
    # "The birch canoe slid on the smooth planks."
    assert labels[:6] == ["pau", "dh", "ax", "b", "er", "ch"] and labels[-1] == "pau"
    assert {"b", "m", "p"} <= set(labels)
    t = tok.recording.times
    la = tok.recording.channel("ULO") + tok.recording.channel("LLO")
    assert abs(la.min()) < 1e-9 and 8 < la.max() < 30          # mm, zero at the tightest closure

    def mean_in(label: str) -> float:
        return float(np.mean([la[(t >= s.start) & (t < s.end)].mean() for s in tok.segments if s.label == label]))
    # The lips are nearer closed in the bilabials than in the open vowels around them.
    assert max(mean_in("b"), mean_in("m")) < min(mean_in("aa"), mean_in("ae"))
    jo = tok.recording.channel("JO")
    assert 2 < jo.max() - jo.min() < 20
