"""Adversarial inputs to `align` and the input resolver (plan, stream, preview, Head.play, serve's
play): each bad one is one `error: ` line naming the file and what is wrong, exit 2, nothing
written, no timings made up; the judgement calls (Whisper's untimed words, words with no time)
as docs/cli.md ("Word timing files") says."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from animatronic.errors import TimingError
from cli_support import run_cli

needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")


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
    # align's own phone CSV read as words: "pau" was said as "p ow"
    ("start,end,label\n0.0,0.2,pau\n0.2,0.3,hh\n", "a phone timing CSV (start,end,label), not words"),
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
        assert code == 2 and out == "" and err == f"error: {path}: its words are only punctuation or [bracketed] annotations: nothing to say\n"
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
    # NaN (a pandas frame's missing time, which json writes as NaN) is no time too; it was refused
    got = words_of(tmp_path, '{"word_segments": [{"word": "I", "start": 0.0, "end": 0.1}, '
                             '{"word": "paid", "start": NaN, "end": NaN}, {"word": "23", "start": 0.5, "end": 0.9}]}')
    assert got == [(0.0, 0.1, "I"), (0.1, 0.5, "paid"), (0.5, 0.9, "23")]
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


# ---- the input resolver: which input it is ---------------------------------------------------
@pytest.mark.parametrize("argv", [
    ["preview", "missing.wav", "-o", "{tmp}/out.html"],          # was spoken as the text "missing.wav"
    ["preview", "missing.MP3", "--lang", "en", "-o", "{tmp}/out.html"],
    ["plan", "missing.wav", "--text", "hello", "-o", "{tmp}/out.csv"],   # was "--text: only with AUDIO"
    ["stream", "missing.wav", "--text", "hello", "--port", "sim", "--no-audio"],
    ["plan", "{tmp}", "--text", "hello", "-o", "{tmp}/out.csv"],
    ["preview", "{tmp}", "--text", "hello", "-o", "{tmp}/out.html"],     # a folder, not a sentence
    ["plan", "words.json", "--audio", "hello.wav", "-o", "{tmp}/out.csv"],
])
def test_a_missing_input_or_a_folder_is_said_to_be_one(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code, out, err = run_cli(capsys, *argv)
    source = argv[1]
    assert code == 2 and out == "" and err.count("\n") == 1, err
    why = "Is a directory" if source == str(tmp_path) else "no such file"
    assert err.startswith(f"error: {source}: ") and why in err.lower().replace("is a d", "Is a d"), err
    assert not (tmp_path / "out.html").exists() and not (tmp_path / "out.csv").exists()


WAV_HEAD = b"RIFF....WAVEfmt "
WORDS = b'{"word_segments": [{"word": "hi", "start": 0, "end": 0.3}]}'


@pytest.mark.parametrize("argv, stdin, both", [
    (["align", "-", "--text-file", "-", "--lang", "en"], WAV_HEAD, "INPUT and --text-file"),
    (["align", "-", "--audio", "-", "--lang", "en"], WORDS, "INPUT and --audio"),
    (["plan", "-", "--text-file", "/dev/stdin", "--lang", "en"], WAV_HEAD, "TIMINGS and --text-file"),
    (["plan", "-", "--audio", "-", "--lang", "en"], WORDS, "TIMINGS and --audio"),
])
def test_two_inputs_from_stdin_are_refused(capsys, monkeypatch, argv, stdin, both):
    """The second read of stdin saw the first's bytes: a recording read as its text was "not UTF-8"."""
    import io
    import sys
    import animatronic.inputs
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(stdin)))
    monkeypatch.setattr(animatronic.inputs, "_buffered", {})     # a pipe is read once per process
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == "" and err == f"error: {both}: both read stdin, which is one stream: " \
                                               "give all but one of them as files\n"


# ---- audio ------------------------------------------------------------------------------------
def _voice_like(rate=16000, seconds=1.0):
    """A buzz with a syllable envelope: not speech, but loud, varied and not silent."""
    t = np.arange(int(rate * seconds)) / rate
    return (0.3 * np.sin(2 * np.pi * 140 * t) * (0.5 + 0.5 * np.sin(2 * np.pi * 4 * t))).astype(np.float32)


def test_channels_that_cancel_are_not_silence(tmp_path):
    """A stereo file with one channel's polarity reversed averaged to silence ("the audio is
    silent"); its loudest channel is the voice."""
    soundfile = pytest.importorskip("soundfile")
    from animatronic.align.audio import load_audio
    x = _voice_like()
    soundfile.write(tmp_path / "a.wav", np.stack([x, -x], axis=1), 16000, subtype="FLOAT")
    got, rate = load_audio(tmp_path / "a.wav")
    assert rate == 16000 and np.allclose(got, x, atol=1e-6)
    # channels that do not cancel are still averaged
    soundfile.write(tmp_path / "b.wav", np.stack([x, 0.5 * x], axis=1), 16000, subtype="FLOAT")
    got, _ = load_audio(tmp_path / "b.wav")
    assert np.allclose(got, 0.75 * x, atol=1e-6)


def test_an_offset_alone_is_silent(tmp_path, capsys):
    """Audio that is a constant offset (DC) was "the text could not be aligned"; it is silent."""
    soundfile = pytest.importorskip("soundfile")
    soundfile.write(tmp_path / "dc.wav", np.full(32000, 0.5), 16000)
    code, out, err = run_cli(capsys, "align", str(tmp_path / "dc.wav"), "--text", "hello", "--lang", "en")
    assert code == 2 and out == "" and err.startswith(f"error: {tmp_path / 'dc.wav'}: the audio is silent")
    from animatronic.align.audio import load_audio
    soundfile.write(tmp_path / "v.wav", _voice_like() + 0.4, 16000, subtype="FLOAT")
    got, _ = load_audio(tmp_path / "v.wav")          # with a voice on it: read as it is
    assert np.allclose(got, _voice_like() + 0.4, atol=1e-6)


def test_a_text_far_too_long_for_the_audio_is_refused_at_once(tmp_path, capsys):
    """A book's text on a short recording ran Festival for a minute, to end in its timeout."""
    soundfile = pytest.importorskip("soundfile")
    soundfile.write(tmp_path / "a.wav", _voice_like(seconds=2.0), 16000)
    (tmp_path / "book.txt").write_text("Hello there, my name is Bob and I build puppets. " * 200)
    code, out, err = run_cli(capsys, "align", str(tmp_path / "a.wav"), "--text-file", str(tmp_path / "book.txt"),
                             "--lang", "en")
    assert code == 2 and out == ""
    assert err.startswith(f"error: {tmp_path / 'a.wav'}: the text is far too long for the audio (7400 letters for 2.0 s")


@needs_festival
@pytest.mark.parametrize("input_kind", ["audio", "words"])
def test_letters_festival_cannot_say_are_said_of_the_input(tmp_path, capsys, input_kind):
    """The front end's message named TEXT (say's argument) and suggested --tts espeak."""
    soundfile = pytest.importorskip("soundfile")
    if input_kind == "audio":
        source = tmp_path / "a.wav"
        soundfile.write(source, _voice_like(), 16000)
        argv = [str(source), "--text", "你好 hello"]
    else:
        source = tmp_path / "w.csv"
        source.write_text("start,end,word\n0,0.3,你好\n0.3,0.6,hello\n")
        argv = [str(source)]
    for lang in ("en", "it"):
        code, out, err = run_cli(capsys, "align", *argv, "--lang", lang)
        assert code == 2 and out == "" and err.count("\n") == 1
        assert err.startswith(f"error: {source}: the text: Festival's voices read ISO-8859-1") and "'你'" in err
        assert "TEXT" not in err and "--tts" not in err


# ---- outputs ----------------------------------------------------------------------------------
@needs_festival
def test_a_device_with_no_extension_is_written_as_stdout_is(tmp_path, capsys):
    """`-o /dev/null` (to check a file aligns) was refused: "the extension picks the format (not 'none')"."""
    path = tmp_path / "w.csv"
    path.write_text("start,end,word\n0.0,0.4,hello\n")
    code, out, err = run_cli(capsys, "align", str(path), "--lang", "en", "-o", "/dev/null")
    assert code == 0 and out == "" and err == ""
    import os
    import stat
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


# ---- Head.play: its own errors, then at rest and usable --------------------------------------
@needs_festival
def test_head_play_refuses_bad_input_and_stays_usable(tmp_path):
    from animatronic import Head
    from animatronic.errors import AnimatronicError, ConfigError
    words = tmp_path / "w.csv"
    words.write_text("start,end,word\n0.0,0.4,hello\n0.4,0.8,mom\n")
    bad = tmp_path / "bad.csv"
    bad.write_text("start,end,word\n0.5,0.8,mom\n0.0,0.3,hello\n")
    rec = tmp_path / "rec.wav"
    pytest.importorskip("soundfile").write(rec, _voice_like(), 16000)
    with Head.open(port="sim", lang="en", audio=False, log=lambda s: None) as head:
        neutral = {name: s.neutral for name, s in head.robot.servos.items()}
        cases = [({"wav": 123, "text": "hi"}, ConfigError, "wav: 123 is not a file name"),     # TypeError
                 ({"wav": str(words), "text": 5}, ConfigError, "text: 5 is not a text"),      # TypeError
                 ({"wav": "-", "text": "hi"}, ConfigError, "wav: '-' is stdin, not a file"),  # read stdin
                 ({"timings": str(bad)}, TimingError, "must be in time order"),
                 ({"timings": str(tmp_path / "missing.wav")}, TimingError, "No such file"),
                 ({"timings": str(rec)}, ConfigError, f"timings: {rec} is a recording: give it as wav")]
        for kwargs, error, why in cases:
            with pytest.raises(error) as e:
                head.play(**kwargs)
            assert isinstance(e.value, AnimatronicError) and why in str(e.value), str(e.value)
            assert head.status["state"] == "idle" and not head.faulted
        assert head.play(timings=words).result.state == "finished"
        assert head.status["state"] == "idle"
        assert neutral            # the head's own exit brings every servo to neutral (tests/test_head.py)


# ---- ElevenLabs WebSocket chunks of one MP3 stream ---------------------------------------------
@pytest.mark.skipif(shutil.which("ffprobe") is None, reason="ffprobe (ffmpeg) not installed")
def test_websocket_chunks_begin_where_their_audio_does(tmp_path):
    """The chunks of a streamed MP3 are slices of one stream, cut anywhere: alone, one does not
    decode (and the first tells the whole stream's length), so each chunk was taken to end at its
    last character, its trailing pause lost: every later word came early."""
    import base64
    import io
    soundfile = pytest.importorskip("soundfile")
    rate = 16000
    soundfile.write(tmp_path / "s.mp3", _voice_like(rate, 6.0), rate, format="MP3")
    stream = (tmp_path / "s.mp3").read_bytes()
    cuts = [0, len(stream) // 3 + 17, 2 * len(stream) // 3 + 5, len(stream)]
    chunks = [stream[a:b] for a, b in zip(cuts, cuts[1:])]
    # where each chunk's audio begins: the decoded length of the stream before it
    begins = [len(soundfile.read(io.BytesIO(b"".join(chunks[:k])))[0]) / rate if k else 0.0
              for k in range(len(chunks))]
    messages, truth = [], []
    for k, (chunk, begin) in enumerate(zip(chunks, begins)):
        word = ["mama", "papa", "bobo"][k]
        truth.append((begin + 0.2, begin + 0.2 + 0.08 * len(word), word))     # a long pause after it
        messages.append({"audio": base64.b64encode(chunk).decode(), "alignment": {
            "chars": list(word) + [" "], "charStartTimesMs": [200 + 80 * i for i in range(len(word) + 1)],
            "charDurationsMs": [80] * (len(word) + 1)}})
    got = words_of(tmp_path, "\n".join(json.dumps(m) for m in messages), "ws.jsonl")
    assert [w for _, _, w in got] == [w for _, _, w in truth]
    for (s, e, _), (ts, te, _) in zip(got, truth):
        assert abs(s - ts) < 0.04 and abs(e - te) < 0.04, (got, truth)    # within an MP3 frame


def test_an_mp3_cut_short_is_one_error_line(tmp_path):
    """libmpg123 (inside libsndfile) printed "Warning: Xing stream size off by more than 1%..." on
    the process's stderr beside the error line; libsndfile's own reason was "File does not exist"."""
    import subprocess
    import sys
    soundfile = pytest.importorskip("soundfile")
    soundfile.write(tmp_path / "s.mp3", _voice_like(16000, 3.0), 16000, format="MP3")
    for n in (300, 3000):
        cut = tmp_path / f"cut{n}.mp3"
        cut.write_bytes((tmp_path / "s.mp3").read_bytes()[:n])
        run = subprocess.run([sys.executable, "-m", "animatronic", "align", str(cut), "--text", "hello",
                              "--lang", "en"], capture_output=True, text=True, timeout=120)
        assert run.returncode == 2 and run.stdout == "", run.stderr
        assert run.stderr.startswith(f"error: {cut}: ") and run.stderr.count("\n") == 1, run.stderr
        assert "does not exist" not in run.stderr


def test_the_output_is_never_the_input(tmp_path, capsys):
    """`align words.csv -o words.csv` replaced the word file with the phones made from it."""
    import os
    words = tmp_path / "words.csv"
    content = "start,end,word\n0.0,0.4,hello\n"
    words.write_text(content)
    os.symlink(words, tmp_path / "link.csv")
    for out in (words, tmp_path / "link.csv"):
        code, stdout, err = run_cli(capsys, "align", str(words), "--lang", "en", "-o", str(out))
        assert code == 2 and stdout == "" and err == f"error: -o {out}: is INPUT: writing it would replace the input\n"
        assert words.read_text() == content


@pytest.mark.parametrize("name", ["r.wav", "r.json", "r.lab"])
def test_an_unreadable_input_is_said_to_be(tmp_path, capsys, name):
    import os
    path = tmp_path / name
    path.write_bytes(b"RIFF")
    os.chmod(path, 0)
    try:
        open(path, "rb").close()
        pytest.skip("this user reads any file (root)")
    except PermissionError:
        pass
    for argv in (["align", str(path), "--text", "hi"], ["plan", str(path), "-o", str(tmp_path / "o.csv")]):
        if name != "r.wav" and argv[0] == "align":
            argv = argv[:2]
        code, out, err = run_cli(capsys, *argv, "--lang", "en")
        assert code == 2 and out == "" and err == f"error: {path}: cannot read: Permission denied\n", err


@pytest.mark.parametrize("what", ["click", "tone"])
def test_audio_with_no_phones_in_it_is_one_error_naming_it(tmp_path, capsys, what):
    """With no text, a 25 ms click ended in a traceback (the decoder's segments were None) and a
    tone in "error: the alignment produced no phones", naming no file."""
    pytest.importorskip("pocketsphinx")
    soundfile = pytest.importorskip("soundfile")
    rate = 16000
    if what == "click":
        x = np.zeros(int(0.025 * rate))
        x[10:50] = 0.8
    else:
        x = 0.5 * np.sin(2 * np.pi * 440 * np.arange(2 * rate) / rate)
    path = tmp_path / f"{what}.wav"
    soundfile.write(path, x, rate)
    code, out, err = run_cli(capsys, "align", str(path), "--lang", "en")
    assert code == 2 and out == "" and err.startswith(f"error: {path}: no phones were recognised")
    assert err.count("\n") == 1


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-be-bom"])
def test_a_word_file_in_utf16_is_read(tmp_path, capsys, encoding):
    """Windows PowerShell's `whisper ... > words.json` writes UTF-16 with a byte-order mark: its
    FF FE was taken for an MPEG frame sync, the file for "not a readable audio file"."""
    from animatronic.resolver import Request, detect
    doc = json.dumps({"segments": [{"words": [{"word": " Hello", "start": 0.1, "end": 0.4},
                                              {"word": " world", "start": 0.45, "end": 0.9}]}]})
    data = doc.encode("utf-16") if encoding == "utf-16" else b"\xfe\xff" + doc.encode("utf-16-be")
    path = tmp_path / "w.json"
    path.write_bytes(data)
    from animatronic.align.wordfiles import read_words
    assert read_words(path) == [(0.1, 0.4, "Hello"), (0.45, 0.9, "world")]
    assert detect(Request(str(path), kinds=("audio", "words", "timings"))).name == "words"


def test_bracketed_annotations_are_not_said(tmp_path):
    """Whisper's `[Music]` was spelled out over the music ("left bracket music right bracket")."""
    got = words_of(tmp_path, {"segments": [{"words": [
        {"word": " [Music]", "start": 0.0, "end": 2.0}, {"word": " Hello", "start": 2.0, "end": 2.4},
        {"word": " [upbeat", "start": 2.5, "end": 2.8}, {"word": " music].", "start": 2.8, "end": 3.5},
        {"word": " Bob", "start": 3.5, "end": 3.9}, {"word": " [sic", "start": 3.9, "end": 4.2}]}]})
    assert got == [(2.0, 2.4, "Hello"), (3.5, 3.9, "Bob"), (3.9, 4.2, "[sic")]    # an unclosed [ is kept
    chars = list("[laughs] hi")
    got = words_of(tmp_path, rest(chars, [0.1 * i for i in range(len(chars))], [0.1 * i + 0.1 for i in range(len(chars))]))
    assert [w for _, _, w in got] == ["hi"]
    with pytest.raises(TimingError, match="only punctuation or \\[bracketed\\] annotations"):
        words_of(tmp_path, {"word_segments": [{"word": "[BLANK_AUDIO]", "start": 0.0, "end": 3.0}]})


@needs_festival
def test_bracketed_annotations_in_a_text_are_not_said(tmp_path, capsys):
    from animatronic.align.core import ANNOTATION
    assert ANNOTATION.sub(", ", "[laughs] Hi [coughs] there.") == ",  Hi ,  there."
    soundfile = pytest.importorskip("soundfile")
    soundfile.write(tmp_path / "a.wav", _voice_like(), 16000)
    code, out, err = run_cli(capsys, "align", str(tmp_path / "a.wav"), "--text", "[laughs] [Music]", "--lang", "en")
    assert code == 2 and err == f"error: {tmp_path / 'a.wav'}: the text to align has no words\n"


def test_whisper_s_default_json_is_said_to_lack_word_times_by_plan_too(tmp_path, capsys):
    """Whisper's default output (segments, no word times) was "unknown timing format ... name it
    with --format" to plan/stream/preview; align said what to do."""
    path = tmp_path / "t.json"
    path.write_text(json.dumps({"text": " Hello.", "segments": [{"id": 0, "start": 0.0, "end": 1.0,
                                                                 "text": " Hello."}], "language": "en"}))
    for argv in (["align", str(path)], ["plan", str(path), "-o", str(tmp_path / "o.csv")]):
        code, out, err = run_cli(capsys, *argv, "--lang", "en")
        assert code == 2 and err == f"error: {path}: a Whisper JSON without word timestamps " \
                                    "(transcribe with word_timestamps=True)\n", err


def test_a_six_channel_wav_to_play_is_decoded_to_mono(tmp_path):
    """A 6-channel WAV --wav was handed to the player as it was (aplay on a stereo device refuses
    six channels); a float one was refused though the same file aligns as a recording."""
    soundfile = pytest.importorskip("soundfile")
    from animatronic.resolver import Request, resolve
    from animatronic.tts.wav import wav_info
    x = _voice_like()
    (tmp_path / "a.csv").write_text("start,end,label\n0.0,0.5,pau\n0.5,1.0,a\n")
    for name, data, subtype in (("six.wav", np.stack([x] * 6, axis=1) / 6, "PCM_16"), ("f.wav", x, "FLOAT")):
        soundfile.write(tmp_path / name, data, 16000, subtype=subtype)
        got = resolve(Request(str(tmp_path / "a.csv"), kinds=("timings",), lang="it", wav=str(tmp_path / name)),
                      audio_path=str(tmp_path / f"play-{name}"))
        info = wav_info(got.audio)
        assert got.audio == str(tmp_path / f"play-{name}") and info.channels == 1 and info.sample_width == 2
        assert info.frames == len(x)


def test_a_wav_written_to_a_pipe_is_as_long_as_its_samples(tmp_path):
    """A WAV written to a pipe (ffmpeg -f wav -, a TTS API's streamed reply) says 0xFFFFFFFF bytes
    of data: its length was read as 37 hours (a page that long, a video of 3.3 million frames)."""
    import struct
    from animatronic.tts.wav import wav_info, wav_samples
    pcm = (np.round(_voice_like() * 32767)).astype("<i2").tobytes()
    fmt = struct.pack("<HHIIHH", 1, 1, 16000, 32000, 2, 16)
    data = b"RIFF" + struct.pack("<I", 0xFFFFFFFF) + b"WAVEfmt " + struct.pack("<I", 16) + fmt \
        + b"data" + struct.pack("<I", 0xFFFFFFFF) + pcm
    path = tmp_path / "piped.wav"
    path.write_bytes(data)
    assert wav_info(path).frames == 16000 and wav_info(path).duration == 1.0
    info, samples = wav_samples(path)
    assert info.frames == 16000 and samples == pcm


def test_word_times_in_milliseconds_are_refused(tmp_path):
    """A CSV of word marks in milliseconds (Polly's, Azure's) read as seconds: "hi" lasted 200 s."""
    with pytest.raises(TimingError, match="median.*are the times milliseconds"):
        words_of(tmp_path, "start,end,word\n0,200,hi\n300,600,bob\n900,1300,builds\n", "ms.csv")
    # one long word among ordinary ones (Whisper stretches a last word over a pause) is kept
    assert words_of(tmp_path, "start,end,word\n0,0.3,hi\n0.3,0.6,bob\n0.6,12.0,builds\n", "s.csv")[-1] == \
        (0.6, 12.0, "builds")


def test_audio_larger_than_the_read_limit_is_refused_not_cut(tmp_path, monkeypatch):
    """The first PIPE_LIMIT bytes of a larger recording were decoded as if they were all of it."""
    soundfile = pytest.importorskip("soundfile")
    import animatronic.align.audio as audio
    soundfile.write(tmp_path / "a.wav", _voice_like(), 16000)
    monkeypatch.setattr(audio, "PIPE_LIMIT", 20000)
    with pytest.raises(TimingError, match="larger than 0 MB: cut it into parts"):
        audio.load_audio(tmp_path / "a.wav")
