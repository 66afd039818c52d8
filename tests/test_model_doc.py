"""docs/model.md's worked example is what the engine computes: its parameter file, extents, frame
values and silence pieces are read from the page itself and checked, so the page cannot go stale."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from animatronic.engine.model import channel_terms, plan, resolve
from animatronic.engine.params import parse_params
from animatronic.engine.resistance import lookahead_extents, resistance_extents
from animatronic.segments import Segment

PAGE = Path(__file__).resolve().parents[1] / "docs" / "model.md"
SEGMENTS = [Segment("a", 0.0, 0.2), Segment("p", 0.2, 0.3), Segment("a", 0.3, 0.5)]


def section(name: str) -> str:
    """The block after `<!-- worked-example: NAME -->` (a fenced block or a table)."""
    text = PAGE.read_text(encoding="utf-8")
    marker = f"<!-- worked-example: {name} -->"
    assert text.count(marker) == 1, f"{PAGE.name}: marker {marker!r} missing or repeated"
    block = text.split(marker, 1)[1].lstrip("\n")
    if block.startswith("```"):
        return block.split("\n", 1)[1].split("```", 1)[0]
    return block.split("\n\n", 1)[0]


def table(name: str) -> list[list[str]]:
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in section(name).splitlines() if line.startswith("|")]
    assert len(rows) > 2 and set(rows[1][0]) <= set("-:")
    return rows[2:]


def number(cell: str) -> float:
    return math.inf if cell == "∞" else float(cell)


def example_params():
    return parse_params(yaml.safe_load(section("params")), "docs/model.md")


def test_the_page_states_the_segments_the_test_uses():
    text = PAGE.read_text(encoding="utf-8")
    assert "/a/ 0–0.2 s, /p/ 0.2–0.3 s, /a/ 0.3–0.5 s" in text
    assert "`0,0.2,a`, `0.2,0.3,p`, `0.3,0.5,a`" in text


def test_extents_are_the_engines():
    ps = example_params()
    rows = table("extents")
    terms = channel_terms(resolve(SEGMENTS, ps), ps, 0)
    t = np.array([number(r[1]) for r in rows])
    np.testing.assert_allclose(terms.t, t, atol=1e-12)
    k = ps.coefficient("resistance")[[ps.phoneme_index(s.label) for s in SEGMENTS], 0]
    h_bw, h_fw = resistance_extents(t, k)
    g_bw, g_fw = lookahead_extents(t, np.array([s.start for s in SEGMENTS]), np.array([s.end for s in SEGMENTS]))
    for col, got in ((2, h_bw), (3, h_fw), (4, g_bw), (5, g_fw)):
        np.testing.assert_allclose(got, [number(r[col]) for r in rows], atol=1e-12)


@pytest.mark.parametrize("model", ["cosi", "cohen-massaro"])
def test_frame_values_are_the_engines(model):
    ps = example_params().with_model(model)
    traj = plan(SEGMENTS, ps, rate=100)
    rows = [r for r in table("frames") if r[0] == model]
    assert rows
    for _, t, f in rows:
        n = round(float(t) * 100)
        assert traj.times[n] == pytest.approx(float(t))
        # The page prints 4 decimals: the engine's value rounds to it.
        assert abs(traj.values[n, 0] - float(f)) <= 0.5e-4 + 1e-12, (model, t, traj.values[n, 0])


def test_hand_arithmetic_on_the_page_is_the_formula():
    # The page's step-by-step numbers at t = 0.25 and 0.10, recomputed from the equations alone.
    w_a = math.exp(-1.5) * math.exp(-6.0)
    assert (20 * w_a - 2) / (1 + 2 * w_a) == pytest.approx(-1.9867, abs=0.5e-4)
    assert (10 - 2 * 1.5 * math.exp(-1.5)) / (1 + math.exp(-1.5)) == pytest.approx(7.6285, abs=0.5e-4)


def test_silence_pieces_are_the_engines():
    doc = yaml.safe_load(section("params"))
    doc["silence"], doc["silence_max"] = "pau", 0.3
    doc["phonemes"]["pau"] = {"LLO": 0.0}
    ps = parse_params(doc, "docs/model.md")
    timeline = resolve([Segment("a", 0.0, 0.2), Segment("a", 1.1, 1.3)], ps)
    got = [(ps.phonemes[p], s, e) for p, s, e in zip(timeline.phoneme, timeline.start, timeline.end)]
    want = [(r[0], float(r[1]), float(r[2])) for r in table("silence")]
    assert [g[0] for g in got] == [w[0] for w in want]
    np.testing.assert_allclose([g[1:] for g in got], [w[1:] for w in want], atol=1e-12)
    assert (1.1 - 0.2) / 0.3 > 3 and math.ceil((1.1 - 0.2) / 0.3) == 4   # the rounding the page shows
