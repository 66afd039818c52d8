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


#: The template pauses where the text's punctuation is, and only there: the recording's pauses
#: are fitted to the template's (synth_pauses), and a speaker or a TTS pauses at a full stop or
#: a comma. Festival's Italian voices phrase by punctuation already; its English voice
#: (kal_diphone) predicts its breaks by a probabilistic model, which put the pause of "planks.
#: Glue the sheet" after "Glue": the recording's pause then fell inside a word of the template
#: and the right text was refused (docs/align.md). So a voice that does not phrase by a CART
#: tree is given Festival's own punctuation tree (simple_phrase_cart_tree, phrase.scm).
PHRASING_BY_PUNCTUATION = ("(if (not (eq? (Parameter.get 'Phrase_Method) 'cart_tree))\n"
                           "  (begin (set! phrase_cart_tree simple_phrase_cart_tree)\n"
                           "         (Parameter.set 'Phrase_Method 'cart_tree)))\n")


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
    return start_template(text, lang, voice, timeout).result()


class PendingTemplate:
    """A Festival run under way (`start_template`): `result()` waits for it and reads what it
    wrote. Started first, it runs on the other core while the caller imports its libraries and
    frames the recording (0.1-0.25 s of Festival, about as long as those imports)."""

    def __init__(self, text: str, lang: str, voice: str | None, timeout: float) -> None:
        latin1, self.voice, speed = checked_request(text, lang, voice, 1.0)
        self.lang, self.timeout = lang, timeout
        binary = festival_binary()
        self._tmp = tempfile.TemporaryDirectory(prefix="animatronic-align-", ignore_cleanup_errors=True)
        tmp = self._tmp.name
        self._segs, self._wav, self._words = Path(tmp, "t.segs"), Path(tmp, "t.wav"), Path(tmp, "t.words")
        voice_line, rest = build_script(latin1, self.voice, speed, self._segs, self._wav).split("\n", 1)
        script = (voice_line + "\n" + PHRASING_BY_PUNCTUATION + rest
                  + f"(utt.save.words utt {scheme_string(str(self._words))})\n")
        Path(tmp, "t.scm").write_bytes(script.encode("latin-1"))
        try:
            self._proc = subprocess.Popen(festival_command(binary, "-b", "t.scm"), cwd=tmp,
                                          stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        except OSError as e:
            self._tmp.cleanup()
            raise TTSError(f"Festival could not be started ({binary}): {e.strerror or e}") from None

    def result(self) -> Template:
        import soundfile

        try:
            try:
                out, err = self._proc.communicate(timeout=self.timeout)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.communicate()
                raise TTSError(f"Festival did not finish within {self.timeout:g} s (voice {self.voice})") from None
            output = (out + b"\n" + err).decode("latin-1", errors="replace")
            segments = read_result(self._proc.returncode, output, self.voice, self._segs, self._wav, None)
            samples, rate = soundfile.read(str(self._wav), dtype="float32", always_2d=True)
            words = _word_spans(segments, self._words)
        finally:
            self._tmp.cleanup()
        return Template(samples.mean(axis=1), int(rate), segments, words, self.voice, self.lang)

    def cancel(self) -> None:
        """End the run (the caller failed before it needed the template)."""
        if self._proc.poll() is None:
            self._proc.kill()
        self._proc.communicate()
        self._tmp.cleanup()


def start_template(text: str, lang: str, voice: str | None = None,
                   timeout: float = 30.0) -> PendingTemplate:
    """Start Festival on `text` (the checks of `synthesize` first: a text it cannot say is a
    TTSError now); `.result()` is the Template."""
    return PendingTemplate(text, lang, voice, timeout)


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
