"""Phone-set maps: every foreign label lands on a label the shipped parameter sets know."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import articulatory
from animatronic.errors import ConfigError, TimingError
from animatronic.paths import shipped
from animatronic.segments import Segment
from animatronic.timings import read_timings
from animatronic.timings.phonesets import PHONESETS, load_phoneset, map_labels
from animatronic.tts import phontab

MOCHA_LAB = "mocha/fsew0_001.lab"   # research data outside the repository (tests/articulatory.py)


def test_every_shipped_phoneset_file_is_listed():
    files = sorted(p.stem for p in shipped("phonesets").glob("*.yaml"))
    assert files == sorted(PHONESETS)


@pytest.mark.parametrize("name", PHONESETS)
def test_every_value_is_a_label_of_the_target_parameter_set(name):
    from animatronic.engine.params import load_default_params

    ps = load_phoneset(name)
    params = load_default_params(ps.target)
    values = ({v for labels in ps.mapping.values() for v in labels} | set(ps.stressed.values())
              | set(ps.by_type.values()))
    unresolved = sorted(v for v in values if params.resolve_label(v) is None)
    assert unresolved == [], f"{name} -> {ps.target}: {unresolved}"
    assert set(ps.stressed) <= values  # a stressed form only for labels the map produces


def test_festival_sets_are_the_identity_on_the_shipped_phonemes():
    from animatronic.engine.params import load_default_params

    for name, lang in (("festival-it", "it"), ("festival-en", "en")):
        ps = load_phoneset(name)
        for phoneme in load_default_params(lang).phonemes:
            assert ps.labels_for(phoneme) == (phoneme,)


@pytest.mark.skipif(phontab.find_phontab() is None, reason="espeak-ng-data not installed")
@pytest.mark.parametrize("table,name", [("it", "espeak-it"), ("en", "espeak-en"), ("en-us", "espeak-en")])
def test_espeak_maps_cover_the_installed_phoneme_table(table, name):
    ps = load_phoneset(name)
    inventory = phontab.inventory(table)
    assert len(inventory) > 80  # the reader really parsed the table
    needed = {m for m, kind in inventory.items()
              if kind not in ("stress", "virtual") and m.isprintable()}
    missing = sorted(m for m in needed if ps.labels_for(m) is None)
    assert missing == []


@articulatory.needs(MOCHA_LAB)
def test_mocha_lab_maps_completely():
    segments = map_labels(read_timings(articulatory.sample(MOCHA_LAB)), phoneset="mocha")
    assert [s.label for s in segments[:5]] == ["pau", "pau", "pau", "dh", "ih"]
    assert segments[-1].end == 2.2


def seg(label, a, b, line=None):
    return Segment(label, a, b, "f.lab", line)


def test_diphthong_split_stress_and_absorption():
    out = map_labels([seg("_:", 0, .1), seg("'aU", .1, .3), seg("@-", .3, .32), seg("*", .32, .4),
                      seg("h", .4, .45), seg("'a", .45, .6)], phoneset="espeak-it")
    assert [(s.label, round(s.start, 6), round(s.end, 6)) for s in out] == [
        ("#", 0, .1), ("a1", .1, .2), ("u", .2, .3), ("r", .3, .4), ("a1", .4, .6)]


def test_absorbed_last_segment_extends_the_previous_and_a_lone_one_becomes_a_gap():
    out = map_labels([seg("t", 0, .1), seg("q", .1, .15)], phoneset="timit")
    assert [(s.label, s.start, s.end) for s in out] == [("t", 0, .15)]
    out = map_labels([seg("t", 0, .1), seg("q", .2, .25), seg("d", .3, .4)], phoneset="timit")
    assert [(s.label, s.start, s.end) for s in out] == [("t", 0, .1), ("d", .3, .4)]


def test_unknown_labels_are_listed_with_where_they_first_occur():
    segments = [seg("sil", 0, .1, 1), seg("zz", .1, .2, 2), seg("ii", .2, .3, 3), seg("zz", .3, .4, 4),
                seg("yy", .4, .5, 5)]
    with pytest.raises(TimingError) as info:
        map_labels(segments, phoneset="mocha")
    message = str(info.value)
    assert message.startswith("f.lab:2: ")
    assert "'zz' (f.lab:2)" in message and "'yy' (f.lab:5)" in message and "'ii'" not in message
    out = map_labels(segments, phoneset="mocha", fallback="pau")
    assert [s.label for s in out] == ["pau", "pau", "iy", "pau", "pau"]


def test_unknown_phoneset_and_bad_file(tmp_path):
    with pytest.raises(ConfigError, match="--phoneset"):
        map_labels([seg("a", 0, 1)], phoneset="klingon")
    bad = tmp_path / "bad.yaml"
    bad.write_text("map:\n  a: [1, 2]\n")
    with pytest.raises(ConfigError, match="bad.yaml"):
        map_labels([seg("a", 0, 1)], phoneset=bad)
    # Each was a traceback: RecursionError from the YAML composer; TypeError from
    # str.startswith(5) at the first label outside the map.
    for name, text, words in [("deep.yaml", "map: " + "[" * 1500, "nested too deeply"),
                              ("prefix.yaml", "stress_prefix: 5\nmap:\n  a: a\n", "stress_prefix")]:
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(ConfigError, match=words):
            map_labels([seg("a", 0, 1), seg("b", 1, 2)], phoneset=path)
    good = tmp_path / "mine.yaml"
    good.write_text("name: mine\ntarget: it\nmap:\n  A: a\n")
    assert map_labels([seg("A", 0, 1)], phoneset=good)[0].label == "a"


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(sorted(load_phoneset("espeak-en").mapping)),
                          st.integers(1, 300), st.integers(0, 2)), min_size=1, max_size=25))
def test_mapping_keeps_a_valid_timeline(items):
    """Whatever is split or absorbed, the result is sorted, non-overlapping, inside the input span."""
    t, segments = 0, []
    for label, d, gap in items:
        t += gap * 10
        segments.append(Segment(label, t / 1000, (t + d) / 1000))
        t += d
    out = map_labels(segments, phoneset="espeak-en")
    for a in out:
        assert a.start < a.end
    for a, b in zip(out, out[1:]):
        assert a.end <= b.start + 1e-12
    if out:
        assert out[0].start >= segments[0].start and out[-1].end <= segments[-1].end
    # Total labelled time never grows, and only shrinks by absorbed phones left alone between gaps.
    assert sum(s.end - s.start for s in out) <= sum(s.end - s.start for s in segments) + 1e-9


@pytest.mark.parametrize("name", ["polly-it", "polly-en", "rhubarb-it", "rhubarb-en"])
def test_viseme_files_plan_after_mapping(tmp_path, name):
    from animatronic.engine.model import plan
    from animatronic.engine.params import load_default_params

    if name.startswith("polly"):
        path = tmp_path / "m.json"
        path.write_text('{"time":0,"type":"viseme","value":"sil"}\n{"time":100,"type":"viseme","value":"p"}\n'
                        '{"time":180,"type":"viseme","value":"a"}\n{"time":330,"type":"viseme","value":"sil"}\n')
    else:
        path = tmp_path / "r.tsv"
        path.write_text("0.00\tX\n0.10\tA\n0.18\tD\n0.33\tX\n0.50\tX\n")
    segments = map_labels(read_timings(path), phoneset=name)
    traj = plan(segments, load_default_params(load_phoneset(name).target))
    la = traj.channel("ULO") + traj.channel("LLO")
    t = traj.times
    # The lips close for the bilabial (p / shape A) and open for the vowel that follows.
    closed = la[(t > 0.12) & (t < 0.16)].min()
    opened = la[(t > 0.22) & (t < 0.28)].max()
    assert closed < 1.0 < opened


def test_guess_phoneset():
    from animatronic.timings.phonesets import guess_phoneset

    assert guess_phoneset({"#", "a1", "tS"}, "it") == "festival-it"
    assert guess_phoneset({"sil", "breath", "@", "ii", "uh"}, "en") == "mocha"
    assert guess_phoneset({"h#", "pcl", "p", "ix"}, "en") == "timit"
    assert guess_phoneset({"n^", "'a", "_:"}, "it") == "espeak-it"
    assert guess_phoneset({"qqq"}, "it") is None
    # Sets that agree on every label: the first (Festival's own) is as good as any.
    assert guess_phoneset({"a", "i", "p", "t"}, "it") == "festival-it"
    # Labels two sets read differently are not guessed: espeak J is a stop, Festival J the
    # nasal of "gn"; Rhubarb X is a rest shape, espeak X a velar fricative.
    assert guess_phoneset({"_", "a", "J"}, "it") is None
    assert guess_phoneset({"X", "B", "C", "D"}, "en") is None
    # The detected format settles viseme files.
    assert guess_phoneset({"X", "B", "C", "D"}, "en", fmt="rhubarb") == "rhubarb-en"
    assert guess_phoneset({"p", "sil"}, "it", fmt="polly") == "polly-it"


def test_guess_phoneset_on_real_utterances():
    from animatronic.timings.phonesets import guess_phoneset

    good = Path(__file__).parent / "data" / "timings" / "good"
    for name, lang, fmt, want in [("festival_it_pc.segs", "it", None, "festival-it"),
                                  ("festival_en_kal.segs", "en", None, "festival-en"),
                                  ("polly_mary.marks", "en", "polly", "polly-en"),
                                  ("rhubarb_cues.tsv", "it", "rhubarb", "rhubarb-it")]:
        assert guess_phoneset({s.label for s in read_timings(good / name)}, lang, fmt) == want, name


@articulatory.needs(MOCHA_LAB)
def test_guess_reads_a_mocha_lab_as_mocha():
    from animatronic.timings.phonesets import guess_phoneset

    labels = {s.label for s in read_timings(articulatory.sample(MOCHA_LAB))}
    assert guess_phoneset(labels, "en") == "mocha"


MFA_TEXTGRID = '''File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 0.9
tiers? <exists>
size = 2
item []:
    item [1]:
        class = "IntervalTier"
        name = "words"
        xmin = 0
        xmax = 0.9
        intervals: size = 2
        intervals [1]:
            xmin = 0
            xmax = 0.1
            text = ""
        intervals [2]:
            xmin = 0.1
            xmax = 0.9
            text = "upper"
    item [2]:
        class = "IntervalTier"
        name = "phones"
        xmin = 0
        xmax = 0.9
        intervals: size = 6
        intervals [1]:
            xmin = 0
            xmax = 0.1
            text = "sil"
        intervals [2]:
            xmin = 0.1
            xmax = 0.3
            text = "AH1"
        intervals [3]:
            xmin = 0.3
            xmax = 0.4
            text = "P"
        intervals [4]:
            xmin = 0.4
            xmax = 0.6
            text = "ER0"
        intervals [5]:
            xmin = 0.6
            xmax = 0.8
            text = "AH0"
        intervals [6]:
            xmin = 0.8
            xmax = 0.9
            text = "sp"
'''


def test_arpabet_stress_digits_map_onto_the_english_set():
    out = map_labels([seg("sp", 0, .1), seg("AH0", .1, .2), seg("AH1", .2, .3), seg("ER0", .3, .4),
                      seg("ER1", .4, .5), seg("IY2", .5, .6), seg("B", .6, .7), seg("spn", .7, .8)],
                     phoneset="arpabet")
    assert [s.label for s in out] == ["pau", "ax", "ah", "axr", "er", "iy", "b", "pau"]


def test_aligner_textgrid_plans_directly(tmp_path):
    """An ARPAbet TextGrid as the Montreal Forced Aligner writes it plans with the English set:
    read as the arpabet phone set unasked (no other shipped set maps AH1, ER0)."""
    from animatronic.cli import main
    from animatronic.timings.phonesets import guess_phoneset
    from animatronic.trajectory import read_csv

    assert guess_phoneset({"sil", "AH1", "P", "ER0", "AH0", "sp"}, "en") == "arpabet"
    path = tmp_path / "upper.TextGrid"
    path.write_text(MFA_TEXTGRID, encoding="utf-8")
    out = tmp_path / "plan.csv"
    assert main(["plan", str(path), "--lang", "en", "-o", str(out)]) == 0
    traj = read_csv(out)
    la = traj.channel("ULO") + traj.channel("LLO")
    t = traj.times
    assert la[(t >= 0.3) & (t <= 0.4)].min() <= 0.0 < la[(t > 0.15) & (t < 0.25)].max()
