"""A recording on the robot: `stream REC.wav --text ...` aligns it and closes the lips at its /p b m/
on the simulated servos (judged on the trace's present positions, as tests/test_closure_targets.py
judges `say`); `Head.play(wav="reply.mp3", text=...)` and serve's play take recordings too.
The stream runs in real time: a run the machine disturbed (frames late or skipped) that misses is
reported as an xfail with what it measured, never passed (as tests/test_closure_targets.py does)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from animatronic.cli import main

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("pocketsphinx")
soundfile = pytest.importorskip("soundfile")
pytestmark = pytest.mark.skipif(shutil.which("festival") is None, reason="festival not installed")

TEXT = "Maybe Bob may bump my blue map, but the puppy sleeps."


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A Festival English utterance as an MP3 (what ElevenLabs sends), and its true phones."""
    from animatronic.tts.festival import synthesize
    tmp = tmp_path_factory.mktemp("rec")
    truth = synthesize(TEXT, lang="en", wav_path=tmp / "rec.wav")
    x, rate = soundfile.read(tmp / "rec.wav", dtype="float32")
    soundfile.write(tmp / "rec.mp3", x, rate, subtype="MPEG_LAYER_III")
    return tmp / "rec.mp3", truth


def test_stream_a_recording_closes_the_lips_at_every_bilabial(recording, tmp_path, capsys):
    from animatronic.align import align_audio
    from animatronic.engine.params import load_default_params
    from animatronic.shaping.achieved import achieved_motion, closure_report
    from animatronic.tracefile import read_trace_csv
    from calib.robot import load_robot
    from calib.transmission import Calibration

    mp3, truth = recording
    trace = tmp_path / "trace.csv"
    robot_path = ROOT / "config" / "robots" / "dynamixel-head.yaml"
    code = main(["stream", str(mp3), "--text", TEXT, "--lang", "en", "--robot", str(robot_path),
                 "--port", "sim", "--no-audio", "--trace", str(trace)])
    err = capsys.readouterr().err
    assert code == 0, err
    params = load_default_params("en")
    cal = Calibration(load_robot(robot_path, channels=params.channels), channels=params.channels)
    achieved = achieved_motion(read_trace_csv(trace), cal)
    aligned = align_audio(mp3, TEXT, "en").phones        # what stream planned (the same alignment)
    for name, segments in (("aligned", aligned), ("true", truth)):
        made, total = closure_report(segments, params, achieved=achieved).count("achieved")
        if made < total and ("late" in err and " 0 late" not in err):
            pytest.xfail(f"machine too loaded to judge: {err.strip()}; {name} bilabials {made}/{total}")
        assert made == total > 10, (name, made, total)


def test_head_plays_a_recording_with_its_text_and_a_word_file(recording, tmp_path):
    import json

    from animatronic import Head
    mp3, truth = recording
    with Head.open(port="sim", audio=False, log=lambda s: None, lang="en") as head:
        done = head.play(wav=str(mp3), text=TEXT)
        assert done.result.state == "finished"
        # the utterance lasts as long as the recording (100 frames a second)
        assert abs(done.result.frames - truth[-1].end * head.robot.rate_hz) < 0.1 * head.robot.rate_hz
        # a Whisper JSON of the same recording (its words' spans from Festival's timing), with it
        import sys
        sys.path.insert(0, str(ROOT / "benchmarks"))
        import bench_align
        _, _, spans = bench_align._festival_words(TEXT, tmp_path)
        words = bench_align.word_files(spans, tmp_path)["Whisper JSON"]
        assert json.loads(words.read_text())["segments"][0]["words"][0]["word"] == " Maybe"
        assert head.play(str(words), wav=str(mp3)).result.state == "finished"
        from animatronic.errors import ConfigError
        with pytest.raises(ConfigError, match="text"):
            head.play(str(ROOT / "docs" / "papa.segs"), text="papa")


def test_serve_plays_a_recording_with_its_text(recording, tmp_path):
    """`{"op": "play", "wav": "reply.mp3", "text": "..."}` to a running `serve`: aligned, played
    (here on the clock alone), finished; a text the recording does not say is an error event."""
    from test_serve import Serve
    mp3, truth = recording
    serve = Serve(tmp_path, "--lang", "en")
    try:
        serve.send({"id": 1, "op": "play", "wav": str(mp3), "text": TEXT})
        events = serve.until(1, "finished", timeout=60)
        assert [e["event"] for e in events if e["id"] == 1] == ["queued", "started", "finished"]
        serve.send({"id": 2, "op": "play", "wav": str(mp3), "text": "Good morning everybody, how are you?"})
        bad = serve.until(2, "error", timeout=60)[-1]
        assert "does not match the audio" in bad["message"] and str(mp3) in bad["message"]
    finally:
        assert serve.finish() == 0


def test_serve_protocol_takes_a_recording_with_its_text():
    from animatronic.serve.protocol import ProtocolError, parse
    r = parse('{"id": 1, "op": "play", "wav": "reply.mp3", "text": "Hello there."}')
    assert r.op == "play" and r.fields == {"wav": "reply.mp3", "text": "Hello there."}
    with pytest.raises(ProtocolError):
        parse('{"id": 1, "op": "play", "wav": "reply.mp3", "text": 3}')
