"""`animatronic plan` as docs/cli.md states it: formats, CSV, plot, errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from animatronic.cli import main
from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.segments import Segment
from animatronic.trajectory import read_csv

SEGMENTS = [("#", 0.0, 0.3), ("i1", 0.3, 0.3471), ("l", 0.3471, 0.3936), ("p", 0.3936, 0.4691),
            ("a", 0.4691, 0.5229), ("p", 0.5229, 0.5989), ("a1", 0.5989, 0.7335), ("#", 0.7335, 1.0)]


@pytest.fixture
def xlabel(tmp_path):
    p = tmp_path / "papa.segs"
    p.write_text("#\n" + "".join(f"{end:.4f} 100 {lab}\n" for lab, _, end in SEGMENTS))
    return p


@pytest.fixture
def htk(tmp_path):
    p = tmp_path / "papa.lab"
    p.write_text("".join(f"{round(a * 1e7)} {round(b * 1e7)} {lab}\n" for lab, a, b in SEGMENTS))
    return p


def run_cli(*args: str) -> tuple[int, str, str]:
    r = subprocess.run([sys.executable, "-m", "animatronic", *args], capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


def test_xlabel_and_htk_give_the_engine_result(xlabel, htk, tmp_path):
    expect = plan([Segment(*s) for s in SEGMENTS], load_default_params("it"))
    for src in (xlabel, htk):
        out = tmp_path / f"{src.suffix[1:]}.csv"
        assert main(["plan", str(src), "-o", str(out)]) == 0
        tr = read_csv(out)
        assert tr.channels == ("ULO", "LLO", "ULP", "LLP", "LW", "JO")
        assert len(tr.times) == 101 and tr.times[-1] == pytest.approx(1.0)
        np.testing.assert_allclose(tr.values, expect.values, atol=1e-6)
    header, first = out.read_text().splitlines()[:2]
    assert header == "time_s,ULO,LLO,ULP,LLP,LW,JO"
    assert all(len(v.split(".")[1]) >= 6 for v in first.split(","))


def test_stdout_rate_model_and_module_entry(xlabel):
    code, out, err = run_cli("plan", str(xlabel), "--rate", "50", "--model", "cohen-massaro")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert len(lines) == 1 + 51
    cm = plan([Segment(*s) for s in SEGMENTS], load_default_params("it").with_model("cohen-massaro"), rate=50)
    np.testing.assert_allclose([float(x) for x in lines[-1].split(",")[1:]], cm.values[-1], atol=1e-6)


def test_plot_is_written(xlabel, tmp_path):
    png = tmp_path / "plot.png"
    assert main(["plan", str(xlabel), "-o", str(tmp_path / "x.csv"), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000


def test_english_set(tmp_path):
    lab = tmp_path / "hello.segs"
    lab.write_text("#\n0.2 100 pau\n0.3 100 hh\n0.4 100 ax\n0.5 100 l\n0.7 100 ow\n0.9 100 pau\n")
    code, out, err = run_cli("plan", str(lab), "--lang", "en")
    assert code == 0, err


@pytest.mark.parametrize("args, words", [
    (["plan", "{missing}"], ["missing.lab"]),
    (["plan", "{bad_label}"], ["'zz'", "bad.lab:2"]),
    (["plan", "{xlabel}", "--rate", "0"], ["--rate"]),
    (["plan", "{xlabel}", "--params", "{xlabel}"], ["papa.segs"]),
    (["plan", "{xlabel}", "--lang", "fr"], ["--lang"]),
    (["plan", "{xlabel}", "--plot", "{tmp}"], ["--plot", "is a folder"]),
    (["plan", "{xlabel}", "--plot", "{tmp}/no/such/dir/p.png"], ["--plot", "does not exist"]),
])
def test_errors_are_one_line_exit_2_and_leave_output_alone(args, words, xlabel, tmp_path):
    bad = tmp_path / "bad.lab"
    bad.write_text("0 1000000 a\n1000000 2000000 zz\n")
    out = tmp_path / "keep.csv"
    out.write_text("precious\n")
    names = {"missing": str(tmp_path / "missing.lab"), "bad_label": str(bad), "xlabel": str(xlabel),
             "tmp": str(tmp_path)}
    code, stdout, err = run_cli(*[a.format(**names) for a in args], "-o", str(out))
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    for w in words:
        assert w in err, err
    assert out.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_output_that_cannot_be_written_is_refused_before_anything_is_written(xlabel, tmp_path):
    png = tmp_path / "ok.png"
    code, _, err = run_cli("plan", str(xlabel), "--plot", str(png), "-o", str(tmp_path / "missing" / "x.csv"))
    assert code == 2 and err.startswith("error: -o ") and err.count("\n") == 1
    assert not png.exists()
    code, _, err = run_cli("plan", str(xlabel), "-o", str(tmp_path))
    assert code == 2 and "is a folder" in err


def test_foreign_phone_set_is_guessed_and_fallback_reaches_the_mapping(tmp_path):
    lab = tmp_path / "mocha.lab"  # MOCHA-TIMIT labels, seconds
    lab.write_text("0 0.25 sil\n0.25 0.35 dh\n0.35 0.42 i\n0.42 0.5 s\n0.5 0.6 @\n0.6 0.8 sil\n")
    code, out, err = run_cli("plan", str(lab), "--lang", "en")
    assert code == 0 and "labels read as phone set mocha" in err
    assert len(out.splitlines()) == 1 + 81
    odd = tmp_path / "odd.lab"
    odd.write_text("0 0.25 sil\n0.25 0.35 zzz\n0.35 0.5 @\n")
    code, _, err = run_cli("plan", str(odd), "--lang", "en", "--phoneset", "mocha")
    assert code == 2 and "zzz" in err
    code, _, err = run_cli("plan", str(odd), "--lang", "en", "--phoneset", "mocha", "--fallback", "pau")
    assert code == 0, err
