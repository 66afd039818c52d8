"""The template of alignment by synthesis: Festival speaking the text, with its phones and words.

One `festival -b` run, the same script as `animatronic.tts.festival.synthesize` (same text
preparation, voice, checks and error messages) plus `utt.save.words`, so the template's words
come from the very utterance whose phones and audio it returns: numbers and abbreviations are
expanded by Festival's own front end, and each word's phones are the segments up to the word's
end time.
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from animatronic.errors import TTSError
from animatronic.segments import Segment
from animatronic.timings import xlabel
from animatronic.tts.festival import (DEFAULT_VOICES, build_script, checked_request, festival_binary,
                                      festival_command, read_result, scheme_string)


@dataclass(frozen=True)
class Template:
    """The synthesised text: samples (float32 mono), rate, phone segments, and for each word its
    text and the index range [first, last] of its phones in `segments`."""

    samples: np.ndarray
    rate: int
    segments: list[Segment]
    words: list[tuple[str, int, int]]
    voice: str
    lang: str


def voices_for(lang: str) -> list[str]:
    """The Festival voices a template for `lang` can be made with (TTSError if none)."""
    if lang not in DEFAULT_VOICES:
        raise TTSError(f"no Festival voice speaks {lang!r}: alignment by synthesis knows "
                       f"{', '.join(sorted(DEFAULT_VOICES))}")
    return [DEFAULT_VOICES[lang]]


def synthesize_template(text: str, lang: str, voice: str | None = None,
                        timeout: float = 30.0) -> Template:
    """Festival's rendering of `text` in `lang` (its default voice unless `voice`)."""
    import soundfile

    latin1, voice, speed = checked_request(text, lang, voice, 1.0)
    binary = festival_binary()
    with tempfile.TemporaryDirectory(prefix="animatronic-align-", ignore_cleanup_errors=True) as tmp:
        segs_path, wav_path, words_path = Path(tmp, "t.segs"), Path(tmp, "t.wav"), Path(tmp, "t.words")
        script = (build_script(latin1, voice, speed, segs_path, wav_path)
                  + f"(utt.save.words utt {scheme_string(str(words_path))})\n")
        Path(tmp, "t.scm").write_bytes(script.encode("latin-1"))
        try:
            run = subprocess.run(festival_command(binary, "-b", "t.scm"), cwd=tmp, capture_output=True,
                                 timeout=timeout)
        except subprocess.TimeoutExpired:
            raise TTSError(f"Festival did not finish within {timeout:g} s (voice {voice})") from None
        except OSError as e:
            raise TTSError(f"Festival could not be started ({binary}): {e.strerror or e}") from None
        output = (run.stdout + b"\n" + run.stderr).decode("latin-1", errors="replace")
        segments = read_result(run.returncode, output, voice, segs_path, wav_path, None)
        samples, rate = soundfile.read(str(wav_path), dtype="float32", always_2d=True)
        words = _word_spans(segments, words_path)
    return Template(samples.mean(axis=1), int(rate), segments, words, voice, lang)


def _word_spans(segments: list[Segment], words_path: Path) -> list[tuple[str, int, int]]:
    """Each word's phones: from the first non-silence segment after the previous word to the
    segment that ends where Festival says the word ends."""
    text = words_path.read_text(encoding="latin-1")
    words = xlabel.parse(text, "festival words")
    ends = np.array([s.end for s in segments])
    spans, first = [], 0
    for w in words:
        last = int(np.argmin(np.abs(ends - w.end)))
        start = first
        # skip the pauses between words (the silence label of the voice's phone set)
        while start < last and segments[start].label in ("#", "pau", "sil"):
            start += 1
        if last >= start:
            spans.append((w.label, start, last))
        first = last + 1
    return spans
