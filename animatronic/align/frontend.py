"""The words of a text and each word's phones, as the project's own TTS front end says them.

One Festival run (the voice of the language, the same text preparation as `say`) synthesises
the text and prints, for every token of the text (what lies between spaces: "23", "Dr.",
"Smith's"), the words it expands into ("twenty three", "doctor") and each word's phones with
the durations the synthesiser gave them. So numbers and abbreviations are expanded exactly as
`say` expands them, any word has a pronunciation (the lexicon, else the letter-to-sound rules:
never an unknown word), and the labels are the parameter set's phones (Festival's phone sets are
the labels of config/params/*.yaml).
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from animatronic.errors import TTSError
from animatronic.tts.festival import checked_request, festival_binary, festival_command, scheme_string

TIMEOUT = 60.0

#: Prints one `T` line per token, one `W` line per word of it, one `S label duration` per phone.
_DUMP = r"""
(set! tok (utt.relation.first utt 'Token))
(while tok
  (format t "T\t%s\n" (item.name tok))
  (mapcar
    (lambda (w)
      (format t "W\t%s\n" (item.name w))
      (mapcar
        (lambda (syl)
          (mapcar
            (lambda (seg) (format t "S\t%s\t%f\n" (item.name seg) (item.feat seg 'segment_duration)))
            (item.daughters syl)))
        (item.daughters (item.relation w 'SylStructure))))
    (item.daughters tok))
  (set! tok (item.next tok)))
"""


@dataclass(frozen=True)
class Word:
    """One spoken word: its index among the text's tokens, its name, and its phones with the
    durations (seconds) the synthesiser gives them."""

    token: int
    name: str
    phones: tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class Pronounced:
    tokens: tuple[str, ...]          # the tokens as Festival read them (punctuation removed)
    words: tuple[Word, ...]


def pronounce(text: str, lang: str) -> Pronounced:
    """The tokens and words of `text` with their phones (TTSError if Festival fails, or the text
    has nothing to say)."""
    return start_pronounce(text, lang).result()


class Pending:
    """A front-end run under way (Festival is its own process): `result()` waits for it, so the
    caller can load its acoustic model meanwhile."""

    def __init__(self, text: str, lang: str) -> None:
        try:
            latin1, self.voice, _ = checked_request(text, lang, None, 1.0)
        except TTSError as e:   # the front end is Festival's; there is no --tts to switch here
            raise TTSError(str(e).replace("; remove them or use --tts espeak", ": remove them")) from None
        script = (f"(voice_{self.voice})\n"
                  f"(set! utt (utt.synth (Utterance Text {scheme_string(latin1)})))\n" + _DUMP)
        binary = festival_binary()
        self._tmp = tempfile.TemporaryDirectory(prefix="animatronic-frontend-", ignore_cleanup_errors=True)
        path = Path(self._tmp.name, "words.scm")
        path.write_bytes(script.encode("latin-1"))
        try:
            self._proc = subprocess.Popen(festival_command(binary, "-b", str(path)), cwd=self._tmp.name,
                                          stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                          stderr=subprocess.PIPE)
        except OSError as e:
            self._tmp.cleanup()
            raise TTSError(f"Festival could not be started ({binary}): {e.strerror or e}") from None

    def result(self) -> Pronounced:
        try:
            stdout, stderr = self._proc.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.communicate()
            raise TTSError(f"Festival did not finish within {TIMEOUT:g} s (voice {self.voice})") from None
        finally:
            if self._proc.poll() is None:      # interrupted (Ctrl-C): do not leave it running
                self._proc.kill()
                self._proc.wait()
            self._tmp.cleanup()
        out = stdout.decode("latin-1", errors="replace")
        result = _parse(out)
        if self._proc.returncode != 0 or "SIOD ERROR" in out or not result.words:
            detail = (stderr.decode("latin-1", errors="replace").strip().splitlines() or [""])[-1]
            raise TTSError(f"Festival could not read the text (voice {self.voice}, exit "
                           f"{self._proc.returncode}){': ' + detail if detail else ''}")
        return result


def start_pronounce(text: str, lang: str) -> Pending:
    """`pronounce`, started: Festival runs while the caller does something else."""
    return Pending(text, lang)


def _parse(out: str) -> Pronounced:
    tokens: list[str] = []
    words: list[Word] = []
    name: str | None = None
    phones: list[tuple[str, float]] = []

    def flush() -> None:
        nonlocal name, phones
        if name is not None and phones:
            words.append(Word(len(tokens) - 1, name, tuple(phones)))
        name, phones = None, []

    for line in out.splitlines():
        kind, _, rest = line.partition("\t")
        if kind == "T":
            flush()
            tokens.append(rest)
        elif kind == "W" and tokens:
            flush()
            name = rest
        elif kind == "S" and name is not None:
            label, _, duration = rest.partition("\t")
            try:
                phones.append((label, max(float(duration), 0.0)))
            except ValueError:
                continue
    flush()
    return Pronounced(tuple(tokens), tuple(words))
