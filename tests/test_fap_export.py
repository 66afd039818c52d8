"""`plan --fap`: the file's structure against the portable rules, the mapping's signs and
magnitudes against the plan (closures, an open vowel), the round trip plan -> FAP -> mm, the
excerpt in docs/fap.md against what the code writes."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from animatronic.cli import main
from animatronic.engine.model import plan
from animatronic.engine.params import load_default_params
from animatronic.fap.convert import fap_text, read_fap_trajectory
from animatronic.fap.fapfile import parse_fap
from animatronic.fap.fapu import FAPU
from animatronic.fap.mapping import CHANNELS
from animatronic.fap.resample import resample
from animatronic.timings import read_timings
from animatronic.trajectory import Trajectory

ROOT = Path(__file__).resolve().parent.parent
PAPA = ROOT / "docs" / "papa.segs"
WRITTEN = {3, 4, 5, 6, 7, 8, 9, 10, 11, 16, 17, 51, 52, 53, 54, 55, 56, 57, 58}
UPPER, LOWER, CORNERS = (4, 8, 9, 51, 55, 56), (5, 10, 11, 52, 57, 58), (6, 7, 53, 54)


@pytest.fixture(scope="module")
def papa_plan() -> Trajectory:
    return plan(read_timings(str(PAPA)), load_default_params("it"))


@pytest.fixture
def papa_fap(tmp_path) -> Path:
    out = tmp_path / "papa take 1.fap"
    assert main(["plan", str(PAPA), "--fap", str(out)]) == 0
    return out


def fap_columns(values: np.ndarray, fap: int) -> np.ndarray:
    return values[:, fap - 1]


def test_the_file_follows_every_portable_rule(papa_fap, papa_plan, capsys):
    assert capsys.readouterr().out == ""          # --fap alone: no CSV on stdout
    raw = papa_fap.read_bytes()
    assert raw.endswith(b"\n") and b"\r" not in raw and b"#" not in raw and b"\t" not in raw
    lines = raw.decode("ascii").split("\n")[:-1]
    version, name, fps, count = lines[0].split(" ")
    assert (version, name, fps) == ("2.1", "papa_take_1", "25")      # the stem as one token
    n = int(count)
    assert n == math.ceil(papa_plan.times[-1] * 25) + 1 and len(lines) == 1 + 2 * n
    assert all(line and "  " not in line and line == line.strip() for line in lines)
    for k in range(n):
        mask = lines[1 + 2 * k].split(" ")
        assert len(mask) == 68 and set(mask) <= {"0", "1"}
        on = {f for f in range(1, 69) if mask[f - 1] == "1"}
        assert on == WRITTEN                                       # FAP 1 and 2 never on
        values = lines[2 + 2 * k].split(" ")
        assert values[0] == str(k) and len(values) == 1 + len(WRITTEN)
        assert all(re.fullmatch(r"-?\d+", v) for v in values)
    assert parse_fap(raw.decode()).fps == 25


def test_the_worked_frame_of_the_format_notes_with_an_xface_sized_face():
    # JO 9, ULO 2, LLO 12, LW 6, ULP 3, LLP 2 mm with MNS0 30.1538, MW0 50.6392 (Xface's "alice"):
    # 1024/30.1538 = 33.96 units/mm, 1024/50.6392 = 20.22 units/mm.
    traj = Trajectory(np.array([0.0, 0.04]), np.array([[0, 0, 0, 0, 0, 0], [2, 12, 3, 2, 6, 9.0]]), CHANNELS)
    frame = parse_fap(fap_text(traj, "demo", fapu=FAPU(30.1538, 50.6392))).values[1]
    expect = {3: 306, 16: 68, 17: 102} | {f: -68 for f in UPPER} | {f: -408 for f in LOWER} \
        | {f: 61 for f in CORNERS}
    assert {f: int(frame[f - 1]) for f in WRITTEN} == expect


def test_signs_and_magnitudes_on_the_closures_and_the_open_vowels(papa_fap, papa_plan):
    f = parse_fap(papa_fap.read_text())
    fapu = FAPU()
    times = np.arange(len(f.values)) / 25
    at = papa_plan.sample(times)
    ulo, llo, jo = (at[:, papa_plan.channels.index(c)] for c in ("ULO", "LLO", "JO"))
    closed = ulo + llo <= 0
    # Every frame of a bilabial /p m b/ (and the rest at the end) where the plan's lips touch.
    assert closed.sum() >= 10
    for fap in UPPER:
        np.testing.assert_array_equal(fap_columns(f.values, fap), fap_columns(f.values, 4))
    for fap in LOWER:
        np.testing.assert_array_equal(fap_columns(f.values, fap), fap_columns(f.values, 5))
    f3, f4, f5 = (fap_columns(f.values, k) for k in (3, 4, 5))
    # Closed: the upper lip is pressed down (FAP 4 >= 0 means lip down), the lower lip up, together
    # at least touching, with the plan's exact value (within rounding).
    assert np.all(f4[closed] + f5[closed] >= 0)
    np.testing.assert_allclose(f4[closed], -ulo[closed] * fapu.mns, atol=0.5)
    np.testing.assert_allclose(f5[closed], -llo[closed] * fapu.mns, atol=0.5)
    # Open vowels: the widest frames open the jaw (FAP 3 > 0), lift the upper lip (FAP 4 < 0) and
    # drop the lower lip (FAP 5 < 0) by the plan's amount, to 5 % after the anti-aliasing filter
    # (which passes 0..7.5 Hz and rounds off a peak of the 100 Hz plan by a few per cent).
    wide = np.argsort(ulo + llo)[-5:]
    assert np.all(f3[wide] > 0) and np.all(f4[wide] < 0) and np.all(f5[wide] < 0)
    np.testing.assert_allclose(f3[wide], jo[wide] * fapu.mns, rtol=0.05)
    np.testing.assert_allclose(f4[wide], -ulo[wide] * fapu.mns, rtol=0.05)
    np.testing.assert_allclose(f5[wide], -llo[wide] * fapu.mns, rtol=0.05)
    # The widest opening of the sentence (its open vowels) keeps its size: the file's peak is
    # within 3 % of the 100 Hz plan's.
    for fap, channel, sign in ((3, "JO", 1), (4, "ULO", -1), (5, "LLO", -1)):
        peak = np.abs(papa_plan.channel(channel)).max() * fapu.mns
        assert np.abs(fap_columns(f.values, fap)).max() == pytest.approx(peak, rel=0.03)
    assert np.all(f3 >= 0)                                          # FAP 3 is unidirectional


def test_width_is_split_between_the_corners_and_protrusion_is_forward():
    traj = Trajectory(np.array([0.0]), np.array([[0, 0, 2.0, -1.0, 4.0, -3.0]]), CHANNELS)
    frame = parse_fap(fap_text(traj, "x")).values[0]
    fapu = FAPU()
    assert frame[17 - 1] == round(2.0 * fapu.mns) > 0              # upper lip forward
    assert frame[16 - 1] == -round(1.0 * fapu.mns) < 0             # lower lip back
    for corner in CORNERS:                                          # each corner moves 2 of the 4 mm
        assert frame[corner - 1] == round(2.0 * fapu.mw)
    assert frame[3 - 1] == 0                                        # a jaw above rest: FAP 3 stays 0


def test_lower_lip_relative_to_the_jaw_is_an_option():
    traj = Trajectory(np.array([0.0]), np.array([[1.0, 12.0, 0, 0, 0, 9.0]]), CHANNELS)
    absolute = parse_fap(fap_text(traj, "x")).values[0]
    relative = parse_fap(fap_text(traj, "x", lower_lip="jaw")).values[0]
    k = FAPU().mns
    assert absolute[5 - 1] == -round(12.0 * k) and relative[5 - 1] == -round(3.0 * k)
    assert relative[4 - 1] == absolute[4 - 1] and relative[3 - 1] == absolute[3 - 1]


@pytest.mark.parametrize("lower_lip", ["absolute", "jaw"])
def test_round_trip_plan_fap_mm_is_within_one_fap_unit(papa_plan, tmp_path, lower_lip):
    fapu = FAPU(25.0, 48.0)
    path = tmp_path / "rt.fap"
    path.write_text(fap_text(papa_plan, "rt", fapu=fapu, lower_lip=lower_lip))
    back = read_fap_trajectory(path, fapu, lower_lip)
    sent = resample(papa_plan, 25)
    assert back.channels == sent.channels == papa_plan.channels
    np.testing.assert_allclose(back.times, sent.times)
    unit = {"ULO": 25.0, "LLO": 25.0, "ULP": 25.0, "LLP": 25.0, "JO": 25.0, "LW": 48.0}
    for c, ch in enumerate(CHANNELS):
        expected = np.maximum(sent.values[:, c], 0) if ch == "JO" else sent.values[:, c]
        # Half a unit of rounding; LW is twice a corner's value (each corner within half a unit);
        # the relative lower lip adds the jaw's rounding to its own.
        err = np.abs(back.values[:, c] - expected).max() / (unit[ch] / 1024)
        assert err <= (1.0 if ch == "LW" or (ch == "LLO" and lower_lip == "jaw") else 0.5) + 1e-9, ch


def test_the_readme_example_is_what_plan_writes(tmp_path):
    readme = (ROOT / "docs" / "fap.md").read_text()   # the README's FAP walk-through moved there
    block = re.search(r"```\n(2\.1 papa 25 \d+\n.*?)```", readme, re.S)
    assert block, "docs/fap.md: the FAP excerpt (a block starting '2.1 papa 25') is missing"
    out = tmp_path / "papa.fap"
    assert main(["plan", str(PAPA), "--fap", str(out)]) == 0
    written = out.read_text().split("\n")
    shown = [line for line in block.group(1).split("\n") if line and line != "..."]
    assert shown[0] == written[0]
    position = 0
    for line in shown[1:]:           # every other line is one of the file's, in the file's order
        assert line in written[position + 1:], line
        position = written.index(line, position + 1)
