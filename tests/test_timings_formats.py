"""Every timing format reads the same segments back: one segment list, every format, one result."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import articulatory
from animatronic.segments import Segment
from animatronic.timings import FORMATS, detect_format, read_timings
from animatronic.timings import csvfmt, htk, pho, polly, rhubarb, textgrid, xlabel
from animatronic.timings.polly import LAST_VISEME_S

SHAPES = list(rhubarb.SHAPES)

# (file name, writer, format read_timings must detect). Every writer takes contiguous segments
# from 0, the layout all formats can hold.
WRITERS = [
    ("x.segs", xlabel.write, "xlabel"),
    ("x.lab", xlabel.write, "xlabel"),
    ("h.lab", htk.write, "htk"),
    ("m.lab", htk.write_seconds, "htk"),
    ("t.phn", htk.write_phn, "phn"),  # TIMIT samples at 16 kHz: 1 ms = 16 samples, exact
    ("p.pho", pho.write, "pho"),
    ("long.TextGrid", textgrid.write, "textgrid"),
    ("short.TextGrid", lambda s, f: textgrid.write(s, f, short=True), "textgrid"),
    ("t.csv", csvfmt.write, "csv"),
    ("marks.json", polly.write, "polly"),
    ("r.tsv", rhubarb.write, "rhubarb"),
    ("r.json", rhubarb.write_json, "rhubarb"),
]


@st.composite
def contiguous_segments(draw, labels=SHAPES):
    """1..30 contiguous segments from 0 on a 1 ms grid (what pho and Polly can hold exactly)."""
    durations = draw(st.lists(st.integers(1, 800), min_size=1, max_size=30))
    chosen = draw(st.lists(st.sampled_from(labels), min_size=len(durations), max_size=len(durations)))
    out, t = [], 0
    for d, label in zip(durations, chosen):
        out.append(Segment(label, t / 1000, (t + d) / 1000))
        t += d
    return out


def key(segments):
    return [(s.label, s.start, s.end) for s in segments]


def assert_same(got, want):
    assert [s.label for s in got] == [s.label for s in want]
    for g, w in zip(got, want):
        assert g.start == pytest.approx(w.start, abs=1e-9)
        assert g.end == pytest.approx(w.end, abs=1e-9)


def write_file(directory: Path, name, writer, segments) -> Path:
    path = directory / name
    buf = io.StringIO()
    writer(segments, buf)
    path.write_text(buf.getvalue(), encoding="utf-8")
    return path


def expected_for(fmt, segments):
    # Polly has no end marks: the writer closes the last viseme with a `sil` mark, which then
    # lasts LAST_VISEME_S (polly.py documents the rule).
    if fmt == "polly":
        end = segments[-1].end
        return segments + [Segment("sil", end, end + LAST_VISEME_S)]
    return segments


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(segments=contiguous_segments())
def test_every_format_reads_back_the_same_segments(tmp_path, segments):
    for name, writer, fmt in WRITERS:
        path = write_file(tmp_path, name, writer, segments)
        assert detect_format(path) == fmt, name
        got = read_timings(path)
        assert_same(got, expected_for(fmt, segments))
        assert all(s.source == str(path) and s.line for s in got)
        assert_same(read_timings(path, fmt=fmt), got)


PHONES = ["a", "a1", "#", "tS", "pau", "@", "ii", "dZ", "O1", "sil"]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(segments=contiguous_segments(labels=PHONES))
def test_phone_labels_survive_every_format_but_rhubarb(tmp_path, segments):
    for name, writer, fmt in WRITERS:
        if fmt == "rhubarb":
            continue
        path = write_file(tmp_path, name, writer, segments)
        assert_same(read_timings(path), expected_for(fmt, segments))


@st.composite
def segments_with_gaps(draw):
    steps = draw(st.lists(st.tuples(st.integers(0, 300), st.integers(1, 500)), min_size=1, max_size=20))
    out, t = [], 0
    for gap, d in steps:
        t += gap
        out.append(Segment(draw(st.sampled_from(PHONES)), t / 1000, (t + d) / 1000))
        t += d
    return out


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(segments=segments_with_gaps())
def test_formats_with_explicit_times_keep_gaps(tmp_path, segments):
    for name, writer in [("h.lab", htk.write), ("m.lab", htk.write_seconds), ("t.csv", csvfmt.write),
                         ("t.phn", htk.write_phn),
                         ("g.TextGrid", textgrid.write),
                         ("s.TextGrid", lambda s, f: textgrid.write(s, f, short=True))]:
        assert_same(read_timings(write_file(tmp_path, name, writer, segments)), segments)


def test_same_segments_give_identical_trajectories(tmp_path):
    """The end-to-end claim: identical segments from every format plan to identical frames."""
    from animatronic.engine import model
    from animatronic.engine import params as params_mod
    params = params_mod.load_default_params("it")
    segments = [Segment(l, a, b) for l, a, b in [("#", 0, .3), ("m", .3, .37), ("a1", .37, .5),
                                                 ("p", .5, .58), ("a", .58, .7), ("#", .7, .9)]]
    reference = None
    for name, writer, fmt in WRITERS:
        if fmt in ("polly", "rhubarb"):  # viseme sets, mapped separately (test_timings_phonesets)
            continue
        traj = model.plan(read_timings(write_file(tmp_path, name, writer, segments)), params)
        if reference is None:
            reference = traj
        assert traj.values.shape == reference.values.shape
        assert abs(traj.values - reference.values).max() < 1e-9, name


def test_festival_sample(tmp_path):
    segs = read_timings(Path(__file__).parent / "data" / "timings" / "good" / "festival_it_pc.segs")
    assert segs[0].start == 0 and segs[0].label == "#"
    assert all(a.end == b.start for a, b in zip(segs, segs[1:]))


@articulatory.needs("mocha/fsew0_001.lab")
def test_mocha_lab_seconds():
    # Research data, outside the repository (never copied in): skipped with where to get it.
    m = read_timings(articulatory.sample("mocha/fsew0_001.lab"))
    assert [s.label for s in m[:4]] == ["sil", "breath", "sil", "dh"]
    assert m[1].start == 0.25 and m[1].end == 0.28 and m[-1].end == 2.2


def test_htk_unit_choice():
    assert key(htk.parse("0 2500000 sil\n2500000 4000000 a -123.4 extra\n", "f")) == \
        [("sil", 0.0, 0.25), ("a", 0.25, 0.4)]
    assert key(htk.parse("0 0.25 sil\n0.25 0.4 a\n", "f")) == [("sil", 0.0, 0.25), ("a", 0.25, 0.4)]
    # Integers, but a file lasting 0.2 us as HTK is no speech: seconds.
    assert key(htk.parse("0 1 sil\n1 2 a\n", "f")) == [("sil", 0.0, 1.0), ("a", 1.0, 2.0)]
    # Float-printed HTK units are recognised by magnitude.
    assert key(htk.parse("0.0 2500000.0 sil\n2500000.0 4000000.0 a\n", "f"))[1][2] == pytest.approx(0.4)
    # Zero-length optional pause between words is dropped, not an error.
    assert [s.label for s in htk.parse("0 100000 a\n100000 100000 sp\n100000 200000 b\n", "f")] == ["a", "b"]


def test_textgrid_picks_the_phone_tier_and_reads_utf16(tmp_path):
    text = '''File type = "ooTextFile"
Object class = "TextGrid"
0
1
<exists>
4
"IntervalTier"
"words"
0
1
1
0
1
"pàpà ""quoted"""
"TextTier"
"events"
0
1
1
0.5
"click"
"IntervalTier"
"Phones"
0
1
3
0
0.2
""
0.2
0.6
"p"
0.6
1
"à"
"IntervalTier"
"last"
0
1
1
0
1
"x"
'''
    path = tmp_path / "utf16.TextGrid"
    path.write_bytes(text.encode("utf-16"))  # with BOM, as Praat writes non-ASCII files
    assert key(read_timings(path)) == [("p", 0.2, 0.6), ("à", 0.6, 1.0)]
    # Without a tier of a phone name, the last interval tier.
    path.write_text(text.replace('"Phones"', '"tones"'), encoding="utf-8")
    assert key(read_timings(path)) == [("x", 0.0, 1.0)]


def test_polly_real_shape_and_last_viseme():
    marks = "\n".join([
        '{"time":0,"type":"sentence","start":0,"end":23,"value":"Mary had a little lamb."}',
        '{"time":6,"type":"word","start":0,"end":4,"value":"Mary"}',
        '{"time":6,"type":"viseme","value":"p"}',
        '{"time":73,"type":"viseme","value":"E"}',
        '{"time":180,"type":"viseme","value":"r"}',
        '{"time":400,"type":"word","start":5,"end":8,"value":"had"}',
    ])
    assert key(polly.parse(marks, "m")) == [("p", .006, .073), ("E", .073, .18), ("r", .18, .4)]
    assert key(polly.parse(marks.rsplit("\n", 1)[0], "m"))[-1] == ("r", .18, .18 + LAST_VISEME_S)


def test_pho_comments_pitch_and_flush():
    text = "; a comment\n_ 50\n#\np 80 0 110 100 120 ; trailing\na 120.5\n# 30\n"
    assert key(pho.parse(text, "f")) == [("_", 0, .05), ("p", .05, .13), ("a", .13, .2505),
                                         ("#", .2505, pytest.approx(.2805))]


def test_formats_tuple_is_the_contract():
    assert FORMATS == ("auto", "xlabel", "htk", "pho", "textgrid", "polly", "csv", "rhubarb")


def test_esps_header_xlabel_is_detected(tmp_path):
    path = tmp_path / "fsew0_001.lab"
    path.write_text("signal fsew0_001\ntype 0\ncolor 121\ncomment created by hand\n"
                    "font -misc-*-bold-*-*-*-15-*-*-*-*-*-*-*\nseparator ;\nnfields 1\n#\n"
                    "    0.000000  121 \n    0.250000  121 sil\n    0.280000  121 breath ; extra field\n"
                    "    0.350000  121 sil\n")
    assert detect_format(path) == "xlabel"
    assert key(read_timings(path)) == [("sil", 0, .25), ("breath", .25, .28), ("sil", .28, .35)]


def test_xlabel_leading_zero_row_is_dropped():
    assert key(xlabel.parse("#\n0.0 121 h#\n0.2 121 a\n", "f")) == [("a", 0.0, 0.2)]


def test_csv_column_order_quotes_and_extra_columns():
    text = 'label,end,start,score\n"a,b",0.25,0,0.9\nsil,0.5,0.25,0.1\n'
    assert key(csvfmt.parse(text, "f")) == [("a,b", 0, .25), ("sil", .25, .5)]


def test_rhubarb_json_as_rhubarb_writes_it(tmp_path):
    path = tmp_path / "cues.json"
    path.write_text('{\n  "metadata": {\n    "soundFile": "a.wav",\n    "duration": 0.47\n  },\n'
                    '  "mouthCues": [\n    { "start": 0.00, "end": 0.05, "value": "X" },\n'
                    '    { "start": 0.05, "end": 0.27, "value": "D" },\n'
                    '    { "start": 0.27, "end": 0.47, "value": "X" }\n  ]\n}\n')
    assert detect_format(path) == "rhubarb"
    segments = read_timings(path)
    assert key(segments) == [("X", 0, .05), ("D", .05, .27), ("X", .27, .47)]
    assert [s.line for s in segments] == [7, 8, 9]


def test_textgrid_long_form_as_praat_writes_it(tmp_path):
    path = tmp_path / "praat.TextGrid"
    path.write_text('File type = "ooTextFile"\nObject class = "TextGrid"\n\nxmin = 0 \nxmax = 0.6 \n'
                    'tiers? <exists> \nsize = 2 \nitem []: \n    item [1]:\n        class = "IntervalTier" \n'
                    '        name = "words" \n        xmin = 0 \n        xmax = 0.6 \n'
                    '        intervals: size = 1 \n        intervals [1]:\n            xmin = 0 \n'
                    '            xmax = 0.6 \n            text = "ciao" \n    item [2]:\n'
                    '        class = "IntervalTier" \n        name = "phones" \n        xmin = 0 \n'
                    '        xmax = 0.6 \n        intervals: size = 4 \n'
                    '        intervals [1]:\n            xmin = 0 \n            xmax = 0.1 \n            text = "" \n'
                    '        intervals [2]:\n            xmin = 0.1 \n            xmax = 0.25 \n            text = "tS" \n'
                    '        intervals [3]:\n            xmin = 0.25 \n            xmax = 0.45 \n            text = "a1" \n'
                    '        intervals [4]:\n            xmin = 0.45 \n            xmax = 0.6 \n            text = "o" \n')
    segments = read_timings(path)
    assert key(segments) == [("tS", .1, .25), ("a1", .25, .45), ("o", .45, .6)]  # the blank one is a gap
    assert segments[0].line == 30  # the line of its xmin


def test_pho_with_a_flush_line_first_is_detected(tmp_path):
    path = tmp_path / "flush.txt"
    path.write_text("; mbrola\n#\n_ 50\na 100 50 120\n")
    assert detect_format(path) == "pho"


GOOD = Path(__file__).parent / "data" / "timings" / "good"


@pytest.mark.parametrize("name,fmt", [
    ("festival_it_pc.htk.lab", "htk"), ("festival_it_pc.seconds.lab", "htk"),
    ("festival_it_pc.pho", "pho"), ("festival_it_pc.TextGrid", "textgrid"),
    ("festival_it_pc.short.TextGrid", "textgrid"), ("festival_it_pc.csv", "csv")])
def test_stored_samples_of_one_festival_utterance_agree(name, fmt):
    """Fixed files (not regenerated by the writers) of one real Festival utterance, every format."""
    reference = read_timings(GOOD / "festival_it_pc.segs")
    assert detect_format(GOOD / name) == fmt
    assert_same(read_timings(GOOD / name), reference)
    assert len(reference) == 25 and reference[-1].end == 2.2813


def test_stored_viseme_samples():
    marks = read_timings(GOOD / "polly_mary.marks")
    assert [s.label for s in marks[:4]] == ["p", "E", "r", "i"]
    assert marks[0].start == 0.006 and marks[-1].label == "sil" and marks[-1].end == pytest.approx(1.33)
    tsv, cues = read_timings(GOOD / "rhubarb_cues.tsv"), read_timings(GOOD / "rhubarb_cues.json")
    assert key(tsv) == key(cues) and tsv[-1].end == 0.8 and [s.label for s in tsv] == list("XDCBAFX")


def test_stored_english_festival_sample_is_in_the_shipped_english_set():
    from animatronic.engine.params import load_default_params

    params = load_default_params("en")
    segments = read_timings(GOOD / "festival_en_kal.segs")
    assert segments[0].label == "pau" and segments[-1].end == pytest.approx(2.6869)
    assert all(params.resolve_label(s.label) is not None for s in segments)


def test_plan_cli_gives_byte_identical_output_for_every_format(tmp_path):
    import subprocess
    import sys

    outputs = {}
    for path in sorted(GOOD.glob("festival_it_pc.*")):
        out = tmp_path / f"{path.name}.csv"
        subprocess.run([sys.executable, "-m", "animatronic", "plan", str(path), "-o", str(out)],
                       check=True, capture_output=True)
        outputs[path.name] = out.read_bytes()
    assert len(outputs) == 7
    assert len(set(outputs.values())) == 1
    assert outputs["festival_it_pc.segs"].startswith(b"time_s,ULO,LLO,ULP,LLP,LW,JO\n")


def test_xlabel_writer_turns_gaps_into_silence():
    buf = io.StringIO()
    xlabel.write([Segment("a", 0.1, 0.2), Segment("b", 0.3, 0.4)], buf)
    assert key(xlabel.parse(buf.getvalue(), "f")) == [("#", 0, .1), ("a", .1, .2), ("#", .2, .3), ("b", .3, .4)]


@pytest.mark.parametrize("name", sorted(p.name for p in GOOD.iterdir()))
def test_content_alone_names_the_format(tmp_path, name):
    """Auto-detection by content: the same bytes under a name that says nothing read the same."""
    original = GOOD / name
    for neutral in ("timings.dat", "timings"):
        copy = tmp_path / neutral
        copy.write_bytes(original.read_bytes())
        assert detect_format(copy) == detect_format(original)
        assert key(read_timings(copy)) == key(read_timings(original))


@pytest.mark.parametrize("name", ["festival_it_pc.segs", "festival_it_pc.htk.lab", "festival_it_pc.pho",
                                  "festival_it_pc.TextGrid", "festival_it_pc.short.TextGrid",
                                  "festival_it_pc.csv", "polly_mary.marks", "rhubarb_cues.tsv"])
@pytest.mark.parametrize("dress", ["crlf", "utf8_bom", "utf16_bom", "trailing_blank_lines"])
def test_line_endings_and_encodings_do_not_change_the_segments(tmp_path, name, dress):
    import codecs

    text = (GOOD / name).read_text(encoding="utf-8")
    data = {"crlf": text.replace("\n", "\r\n").encode("utf-8"),
            "utf8_bom": codecs.BOM_UTF8 + text.encode("utf-8"),
            "utf16_bom": text.encode("utf-16"),
            "trailing_blank_lines": (text + "\n\n  \n").encode("utf-8")}[dress]
    copy = tmp_path / name
    copy.write_bytes(data)
    assert detect_format(copy) == detect_format(GOOD / name)
    assert key(read_timings(copy)) == key(read_timings(GOOD / name))


def test_old_praat_short_header_reads_like_the_new_one(tmp_path):
    new = (GOOD / "festival_it_pc.short.TextGrid").read_text(encoding="utf-8")
    assert new.startswith('File type = "ooTextFile"\n')
    old = tmp_path / "old.TextGrid"
    old.write_text(new.replace('"ooTextFile"', '"ooTextFile short"', 1), encoding="utf-8")
    assert key(read_timings(old)) == key(read_timings(GOOD / "festival_it_pc.segs"))


def _plan_bytes(tmp_path, path, *options) -> bytes:
    import subprocess
    import sys

    out = tmp_path / f"{Path(path).name}.out.csv"
    subprocess.run([sys.executable, "-m", "animatronic", "plan", str(path), "-o", str(out), *options],
                   check=True, capture_output=True)
    return out.read_bytes()


@pytest.mark.parametrize("name,phoneset,lang", [("polly_mary.marks", "polly-en", "en"),
                                                ("rhubarb_cues.tsv", "rhubarb-en", "en"),
                                                ("rhubarb_cues.json", "rhubarb-it", "it")])
def test_viseme_files_plan_like_the_same_segments_as_csv(tmp_path, name, phoneset, lang):
    """Viseme formats through `plan --phoneset`: the same trajectory as their segments in CSV."""
    segments = read_timings(GOOD / name)
    as_csv = write_file(tmp_path, "same.csv", csvfmt.write, segments)
    native = _plan_bytes(tmp_path, GOOD / name, "--phoneset", phoneset, "--lang", lang)
    assert native == _plan_bytes(tmp_path, as_csv, "--phoneset", phoneset, "--lang", lang)
    assert native.count(b"\n") == int(segments[-1].end * 100 + 1e-9) + 2  # header + frames 0..N


def test_timit_phn_is_read_in_samples_not_htk_units(tmp_path):
    """The same rows mean 16 kHz samples in a .phn and 100 ns units in a .lab."""
    rows = "0 3050 h#\n3050 4559 sh\n4559 5723 ix\n5723 8000 h#\n"
    (tmp_path / "sa1.phn").write_text(rows)
    (tmp_path / "sa1.lab").write_text(rows)
    assert key(read_timings(tmp_path / "sa1.phn"))[:2] == [("h#", 0, 3050 / 16000), ("sh", 3050 / 16000, 4559 / 16000)]
    assert read_timings(tmp_path / "sa1.phn")[-1].end == 0.5
    assert read_timings(tmp_path / "sa1.lab")[-1].end == pytest.approx(0.0008)


def test_textgrid_blank_intervals_are_silence_and_the_trailing_one_ends_the_plan_at_rest(tmp_path):
    # A regression: a trailing `text = ""` was dropped, so the plan ended on the last phone with
    # the jaw open (JO 8.37 mm). Blank intervals inside are gaps the engine fills with silence.
    from animatronic.engine.model import plan
    from animatronic.engine.params import load_default_params
    rows = [("", 0.0, 0.1), ("p", 0.1, 0.2), ("a", 0.2, 0.35), ("", 0.35, 0.45), ("p", 0.45, 0.55),
            ("a", 0.55, 0.8), ("", 0.8, 1.3)]
    intervals = "".join(f'{a}\n{b}\n"{lab}"\n' for lab, a, b in rows)
    path = tmp_path / "blank.TextGrid"
    path.write_text(f'File type = "ooTextFile"\nObject class = "TextGrid"\n0\n1.3\n<exists>\n1\n'
                    f'"IntervalTier"\n"phones"\n0\n1.3\n{len(rows)}\n{intervals}', encoding="utf-8")
    segments = read_timings(path)
    assert key(segments) == [("p", 0.1, 0.2), ("a", 0.2, 0.35), ("p", 0.45, 0.55), ("a", 0.55, 0.8),
                             ("sil", 0.8, 1.3)]
    for lang in ("it", "en"):       # every shipped set reads the label as its silence
        shipped = load_default_params(lang)
        assert shipped.resolve_label("sil") == shipped.silence
    params = load_default_params("it")
    traj = plan(segments, params, rate=100.0)
    assert traj.times[-1] == pytest.approx(1.3)
    open_end = plan(segments[:-1], params, rate=100.0).channel("JO")[-1]   # the old reading
    # Closing towards rest (silence targets 0 mm): the jaw ends far less open than on the 'a'.
    assert 0 <= traj.channel("JO")[-1] < 0.5 * open_end
