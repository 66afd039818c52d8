"""Timing formats declare themselves (base.TimingFormat in each module's FORMAT) and detection
loops over those declarations: a JSON that is neither Polly speech marks nor Rhubarb is refused
as an unknown format instead of being handed to the Polly reader."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import animatronic.timings as timings
from animatronic.errors import TimingError
from animatronic.segments import Segment
from animatronic.timings import FORMATS, read_timings
from animatronic.timings.base import HEADER, TimingFormat
from animatronic.timings.detect import guess
from animatronic.timings.registry import REGISTERED

WHISPER = '{"text": " Ciao.", "segments": [{"words": [{"word": " Ciao.", "start": 0.0, "end": 0.4}]}]}\n'


def test_a_json_that_is_not_speech_marks_is_an_unknown_format_not_a_polly_error(tmp_path):
    path = tmp_path / "words.json"
    path.write_text(WHISPER)
    with pytest.raises(TimingError) as e:
        read_timings(path)
    assert "unknown timing format" in str(e.value) and "speech mark" not in str(e.value).split("(")[0]


def test_polly_and_rhubarb_json_are_still_recognised_by_content(tmp_path):
    marks = tmp_path / "m.json"
    marks.write_text('{"time":0,"type":"viseme","value":"p"}\n{"time":90,"type":"viseme","value":"a"}\n')
    cues = tmp_path / "c.json"
    cues.write_text('{"mouthCues": [{"start": 0.0, "end": 0.2, "value": "A"}]}')
    assert guess(marks.read_text(), str(marks)) == "polly"
    assert guess(cues.read_text(), str(cues)) == "rhubarb"


def test_every_format_module_declares_itself_and_is_registered():
    registered = {f.name for f in REGISTERED}
    for info in pkgutil.iter_modules(timings.__path__):
        module = importlib.import_module(f"animatronic.timings.{info.name}")
        if not hasattr(module, "parse"):
            continue                      # base, detect, registry, phonesets: not formats
        fmt = module.FORMAT
        assert isinstance(fmt, TimingFormat) and fmt.parse is module.parse
        assert fmt.name in registered and fmt.title and fmt.extensions, info.name
    assert FORMATS == ("auto",) + tuple(f.name for f in REGISTERED if f.listed)


def test_detection_loops_over_the_declarations_a_new_format_joins_with_one_entry():
    def parse(text: str, path: str) -> list[Segment]:
        return [Segment("a", 0.0, 1.0, path, 1)]

    words = TimingFormat("words", "word JSON", parse, lambda t: HEADER if '"segments"' in t else None,
                         {".words": None})
    assert guess(WHISPER, "w.json", REGISTERED + (words,)) == "words"
    assert guess("anything", "x.words", REGISTERED + (words,)) == "words"
    with pytest.raises(TimingError, match="unknown timing format"):
        guess(WHISPER, "w.json")
