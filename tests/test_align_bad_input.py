"""Adversarial inputs to `align` and the input resolver (plan, stream, preview, Head.play, serve's
play): each bad one is one `error: ` line naming the file and what is wrong, exit 2, nothing
written, no timings made up; the judgement calls (Whisper's untimed words, words with no time)
as docs/cli.md ("Word timing files") says."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from animatronic.cli import main
from animatronic.errors import TimingError

needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def words_of(tmp_path, content, name="w.json"):
    from animatronic.align.wordfiles import read_words
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return read_words(path)


def rest(chars, starts, ends):
    return {"alignment": {"characters": chars, "character_start_times_seconds": starts,
                          "character_end_times_seconds": ends}}


# ---- word timing files: what is refused ------------------------------------------------------
@pytest.mark.parametrize("content, why", [
    # a null character was read as the word "None"
    (rest([None, "i"], [0.0, 0.1], [0.1, 0.2]), "character 1 is null, not a string"),
    (rest(["h", 7], [0.0, 0.1], [0.1, 0.2]), "character 2 is 7, not a string"),
    # JSON true/false were taken as the times 1 and 0
    (rest(["h", "i"], [False, True], [0.1, 0.2]), "false is not a number"),
    ([{"word": "hi", "start": 0.0, "end": True}], "true is not a number"),
    # a million seconds was written out (and `plan` said "<segments>: ... beyond 1e+06 s")
    (rest(["h", "i"], [1e6, 1e6 + 0.1], [1e6 + 0.1, 1e6 + 0.2]), "beyond 24 hours"),
    ("start,end,word\n0,200000,hi\n", "beyond 24 hours"),
    # characters going back in time were grouped into squeezed words, reordered
    (rest(list("hi bob"), [0.5, 0.4, 0.3, 0.2, 0.1, 0.0], [0.6, 0.5, 0.4, 0.3, 0.2, 0.1]),
     "character 2 ('i') starts at 0.4 s, before the one before it (0.5 s): the times go backwards"),
    ("\n".join(json.dumps({"alignment": {"chars": list(c), "charStartTimesMs": t, "charDurationsMs": [100] * 3}})
               for c, t in (("hi ", [0, 100, 200]), ("bob", [200, 100, 0]))), "the times go backwards"),
    # words out of time order were sorted: another sentence than the file's
    ({"segments": [{"words": [{"word": "Bob", "start": 0.5, "end": 0.8},
                              {"word": "hi", "start": 0.0, "end": 0.3}]}]},
     "word 2 ('hi') starts at 0 s, before word 1 ('Bob', 0.5 s): the words must be in time order"),
    ("start,end,word\n0.5,0.8,bob\n0.0,0.3,hi\n", "must be in time order"),
    # only punctuation: the front end's "nothing to say" named no file
    ({"segments": [{"words": [{"word": " ?", "start": 0.0, "end": 0.2},
                              {"word": " ...", "start": 0.2, "end": 0.5}]}]}, "only punctuation"),
    (rest(list("?! ..."), [0, .1, .2, .3, .4, .5], [.1, .2, .3, .4, .5, .6]), "only punctuation"),
    ({"segments": [{"words": [{"word": "hi", "start": 0.5, "end": 0.5}]}]}, "no duration"),
])
def test_bad_word_files_are_refused_naming_the_file(tmp_path, content, why):
    with pytest.raises(TimingError) as e:
        words_of(tmp_path, content, "bad.csv" if isinstance(content, str) and content.startswith("start") else "bad.json")
    assert str(e.value).startswith(str(tmp_path / "bad.")) and why in str(e.value), str(e.value)


def test_bad_word_file_is_one_error_line_from_plan_and_align(tmp_path, capsys):
    path = tmp_path / "punct.json"
    path.write_text(json.dumps(rest(list("?!"), [0.0, 0.1], [0.1, 0.2])))
    for command in (["align", str(path)], ["plan", str(path), "-o", str(tmp_path / "p.csv")]):
        code, out, err = run_cli(capsys, *command, "--lang", "en")
        assert code == 2 and out == "" and err == f"error: {path}: its words are only punctuation: nothing to say\n"
    assert not (tmp_path / "p.csv").exists()


# ---- word timing files: the judgement calls ---------------------------------------------------
def test_untimed_whisper_words_take_the_gap_their_neighbours_leave(tmp_path):
    """WhisperX's untimed words (numbers) were squeezed into the previous word's span, the gap
    where they were said left silent; they take that gap now, shared by letters."""
    got = words_of(tmp_path, {"word_segments": [{"word": "I", "start": 0.0, "end": 0.1}, {"word": "paid"},
                                                {"word": "23", "start": 0.5, "end": 0.9}]})
    assert got == [(0.0, 0.1, "I"), (0.1, 0.5, "paid"), (0.5, 0.9, "23")]
    got = words_of(tmp_path, {"word_segments": [{"word": "Hi", "start": 0.0, "end": 0.2}, {"word": "1999"},
                                                {"word": "$5"}, {"word": "Bob", "start": 0.8, "end": 1.1}]})
    assert [w for _, _, w in got] == ["Hi", "1999", "$5", "Bob"]
    assert got[1][0] == 0.2 and got[1][1] == pytest.approx(0.2 + 0.6 * 4 / 5) and got[2][1] == 0.8
    # no gap: said with the word before (at the start: the word after)
    got = words_of(tmp_path, {"word_segments": [{"word": "Hi", "start": 0.0, "end": 0.4}, {"word": "2"},
                                                {"word": "Bob", "start": 0.4, "end": 0.8}]})
    assert got == [(0.0, 0.4, "Hi 2"), (0.4, 0.8, "Bob")]
    got = words_of(tmp_path, {"word_segments": [{"word": "2"}, {"word": "Bob", "start": 0.0, "end": 0.4}]})
    assert got == [(0.0, 0.4, "2 Bob")]
    # before the first timed word: the file's typical word length, within the lead-in
    got = words_of(tmp_path, {"word_segments": [{"word": "42"}, {"word": "Hi", "start": 2.0, "end": 2.3},
                                                {"word": "Bob", "start": 2.3, "end": 2.6}]})
    assert got[0][2] == "42" and got[0][0] == pytest.approx(1.7) and got[0][1] == 2.0
    # a word with its start only: from that start to the next word
    got = words_of(tmp_path, {"word_segments": [{"word": "Hi", "start": 0.1}, {"word": "Bob", "start": 0.5, "end": 0.7}]})
    assert got == [(0.1, 0.5, "Hi"), (0.5, 0.7, "Bob")]


def test_words_with_no_time_are_said_with_the_next_word(tmp_path):
    """A zero-length word, or one the next word's overlap cut to nothing, was dropped (its /m/
    never closed the lips); it shares the next word's span now (the last: the previous one's)."""
    assert words_of(tmp_path, {"segments": [{"words": [{"word": "a", "start": 0.5, "end": 0.5},
                                                       {"word": "map", "start": 0.5, "end": 0.9}]}]}) \
        == [(0.5, 0.9, "a map")]
    assert words_of(tmp_path, "start,end,word\n0.5,0.7,hi\n0.5,0.9,mom\n", "w.csv") == [(0.5, 0.9, "hi mom")]
    assert words_of(tmp_path, "start,end,word\n0.0,0.4,hi\n0.4,0.4,mom\n", "w.csv") == [(0.0, 0.4, "hi mom")]
    # a few ms of overlap (Whisper's) is trimmed, both words kept
    assert words_of(tmp_path, "start,end,word\n0.0,0.43,hi\n0.4,0.9,mom\n", "w.csv") == \
        [(0.0, 0.4, "hi"), (0.4, 0.9, "mom")]


@needs_festival
def test_a_zero_length_word_still_closes_the_lips(tmp_path, capsys):
    path = tmp_path / "w.json"
    path.write_text(json.dumps({"segments": [{"words": [{"word": "hello", "start": 0.0, "end": 0.4},
                                                        {"word": "mom", "start": 0.4, "end": 0.4}]}]}))
    code, out, err = run_cli(capsys, "align", str(path), "--lang", "en")
    assert code == 0, err
    labels = [row.split(",")[2] for row in out.strip().splitlines()[1:]]
    assert labels.count("m") == 2
