"""Parameter files: the lookup chain, validation errors naming file, phoneme and key, writing back."""

from __future__ import annotations

import numpy as np
import pytest

from animatronic.errors import ConfigError, TimingError
from animatronic.engine.model import plan
from animatronic.engine.params import COEFFICIENTS, DEFAULTS, IDX, dump_params, load_params, parse_params
from animatronic.segments import Segment


def doc(**phonemes):
    return {"channels": ["X", "Y"], "phonemes": phonemes or {"a": {"X": 1.0, "Y": 2.0}}}


def test_lookup_chain_channel_phoneme_defaults_builtin():
    ps = parse_params({"channels": ["X", "Y"], "defaults": {"theta_bw": 9.0, "target": 0.5},
                       "phonemes": {"a": {"c_fw": 2.0, "X": {"target": 1.0, "c_fw": 3.0}}}})
    a = ps.phoneme_index("a")
    x, y = 0, 1
    assert ps.table[IDX["c_fw"], a, x] == 3.0      # channel level
    assert ps.table[IDX["c_fw"], a, y] == 2.0      # phoneme level
    assert ps.table[IDX["theta_bw"], a, y] == 9.0  # defaults
    assert ps.table[IDX["target"], a, y] == 0.5    # target from defaults
    assert ps.table[IDX["resistance"], a, x] == DEFAULTS["resistance"]  # docs/model.md's column
    assert ps.model == "cosi" and ps.shape == "look-ahead"


@pytest.mark.parametrize("body, words", [
    ({"a": {"X": 1.0}}, ["phoneme 'a'", "channel Y", "target"]),
    ({"a": {"X": 1.0, "Y": 1.0, "theta_bw": -1.0}}, ["phoneme 'a'", "theta_bw", "negative"]),
    ({"a": {"X": {"target": 1.0, "alpha": 0.0}, "Y": 1.0}}, ["phoneme 'a'", "channel X", "alpha", "positive"]),
    ({"a": {"X": 1.0, "Y": {"target": 1.0, "c_bw": 0}}}, ["phoneme 'a'", "channel Y", "c_bw"]),
    ({"a": {"X": 1.0, "Y": 1.0, "p_fw": -2}}, ["phoneme 'a'", "p_fw"]),
    ({"a": {"X": 1.0, "Y": 1.0, "resistance": 1.5}}, ["phoneme 'a'", "resistance", "[0, 1]"]),
    ({"a": {"X": 1.0, "Y": 1.0, "tehta_bw": 3}}, ["phoneme 'a'", "unknown key 'tehta_bw'"]),
    ({"a": {"X": 1.0, "Y": 1.0, "LW": 3}}, ["phoneme 'a'", "channel 'LW'", "not in channels"]),
    ({"a": {"X": "big", "Y": 1.0}}, ["phoneme 'a'", "channel X", "target", "not a number"]),
    ({"a": {"X": float("nan"), "Y": 1.0}}, ["phoneme 'a'", "not finite"]),
    ({True: {"X": 1.0, "Y": 1.0}}, ["phoneme True", "quote"]),
    ({"a": {"X": 1.0, "Y": 1.0, "c_fw": 25}}, ["phoneme 'a'", "c_fw", "above 20"]),
    ({"a": {"X": 1e7, "Y": 1.0}}, ["phoneme 'a'", "channel X", "target", "beyond"]),
    ({"a": {"X": 1.0, "Y": 1.0, "anchor": 1.5}}, ["phoneme 'a'", "anchor", "[0, 1]"]),
])
def test_validation_errors_name_file_phoneme_and_key(body, words):
    with pytest.raises(ConfigError) as e:
        parse_params(doc(**{}) | {"phonemes": body}, "voice.yaml")
    msg = str(e.value)
    assert msg.startswith("voice.yaml: ")
    for w in words:
        assert w in msg, msg


@pytest.mark.parametrize("top, words", [
    ({"model": "massaro"}, ["model", "massaro"]),
    ({"shape": "round"}, ["shape", "round"]),
    ({"silence": "pau"}, ["silence", "pau"]),
    ({"silence": "a", "silence_max": 0}, ["silence_max", "positive"]),
    ({"channels": ["X", "X"]}, ["channels", "twice"]),
    ({"colour": 1}, ["unknown key 'colour'"]),
    ({"aliases": {"zz": ["q"]}}, ["aliases", "zz"]),
    ({"aliases": {"a": ["a", "a"], "b": ["a"]}}, ["aliases", "itself a phoneme"]),
    ({"defaults": {"theta_fw": -3}}, ["defaults", "theta_fw"]),
])
def test_top_level_errors(top, words):
    d = {"channels": ["X"], "phonemes": {"a": {"X": 1.0}, "b": {"X": 2.0}}} | top
    with pytest.raises(ConfigError) as e:
        parse_params(d, "p.yaml")
    for w in words:
        assert w in str(e.value), str(e.value)


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_params(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("channels: [X\nphonemes: {}\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml:\d+: not valid YAML"):
        load_params(bad)
    twice = tmp_path / "twice.yaml"
    twice.write_text("channels: [X]\nphonemes:\n  a: {X: 1}\n  p: {X: 2}\n  a: {X: 5}\n")
    with pytest.raises(ConfigError, match=r"twice\.yaml:5: .*'a' is given twice"):
        load_params(twice)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_params(binary)


def test_unknown_labels_are_listed_with_where_they_first_occur():
    ps = parse_params({"channels": ["X"], "phonemes": {"a": {"X": 1.0}}, "aliases": {"a": ["A"]}})
    s = [Segment("a", 0, 0.1, "x.lab", 2), Segment("zz", 0.1, 0.2, "x.lab", 3), Segment("A", 0.2, 0.3, "x.lab", 4),
         Segment("qq", 0.3, 0.4, "x.lab", 5), Segment("zz", 0.4, 0.5, "x.lab", 6)]
    with pytest.raises(TimingError) as e:
        plan(s, ps)
    assert "'zz' (first at x.lab:3)" in str(e.value) and "'qq' (first at x.lab:5)" in str(e.value)
    tr = plan(s, ps, fallback="a")  # with a fallback every label plays
    np.testing.assert_allclose(tr.values, 1.0)


def test_dump_params_round_trips(tmp_path):
    from animatronic.engine.params import load_default_params
    ps = load_default_params("it")
    out = tmp_path / "copy.yaml"
    dump_params(ps, out, comment="fitted: RMSE 0.12 mm")
    assert out.read_text().startswith("# fitted: RMSE 0.12 mm\n")
    back = load_params(out)
    assert back.phonemes == ps.phonemes and back.channels == ps.channels
    assert back.aliases == ps.aliases and back.silence == ps.silence and back.silence_max == ps.silence_max
    np.testing.assert_array_equal(back.table, ps.table)
    assert len(COEFFICIENTS) == back.table.shape[0]


def test_labels_another_shipped_set_knows_get_a_hint_naming_it():
    """English timings with the Italian default (say/plan/stream, or fit's corpus): the error says
    which shipped set knows them all and how to choose it (docs/cli.md, Exit status and errors)."""
    from animatronic.engine.params import default_params_path, load_default_params
    from animatronic.engine.timeline import resolve
    english = [Segment("pau", 0, 0.1, "x.lab", 1), Segment("th", 0.1, 0.2, "x.lab", 2),
               Segment("ae", 0.2, 0.3, "x.lab", 3)]
    with pytest.raises(TimingError) as e:
        resolve(english, load_default_params("it"))
    message = str(e.value)
    assert "'th' (first at x.lab:2)" in message and "\n" not in message
    assert f"{default_params_path('en')} knows them all: try --lang en (or --params {default_params_path('en')})" in message
    # Labels no shipped set knows: no hint, nothing suggested that would fail too.
    with pytest.raises(TimingError) as e:
        resolve([Segment("zzz", 0, 0.1, "x.lab", 1)], load_default_params("it"))
    assert "--lang" not in str(e.value) and "knows them all" not in str(e.value)
