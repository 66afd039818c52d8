"""Festival, the default TTS: one `festival -b` run gives the WAV and the exact segment timings.

    segments = synthesize("Il papà mangia.", lang="it", voice=None, speed=1.0, wav_path="o.wav")

The run follows docs/tts.md: select the voice, divide the voice's `Duration_Stretch` by speed, synthesise the
whole text as ONE utterance (one timeline for several sentences; `text2wave` would restart at 0
per sentence), save the segments (xlabel, parsed with timings.xlabel) and a RIFF wave into a
private temporary directory, then copy the wave into place atomically. Segment labels are the
voice's own phones, which are the labels of the shipped parameter sets (it.yaml: Festival
Italian; en.yaml: Festival English radio set), so no phone-set mapping is needed.

Text encoding: the voices read ISO-8859-1 and their letter-to-sound rules know few letters
beyond ASCII (the Italian ones: àáèéìíòóùú ç ö ü ñ, Ç and Ü not in capitals; the English kal
voice: none reliably; other Latin-1 letters make Festival fail or crash). So the text is NFC-normalised; typographic
punctuation is transliterated (’ -> ', “ -> ", – -> -, … -> ..., € -> euro, non-breaking
spaces -> space); every other non-ASCII letter (outside the Italian set, for Italian) loses
its accents (â -> a, ř -> r) or is spelt out (ß -> ss, æ -> ae, ø -> o, ł -> l); symbols and
signs the voices do not speak (©, °, emoji) become spaces; a letter with no Latin spelling
(Cyrillic, Greek, CJK...) is a TTSError that lists it (espeak-ng speaks those: --tts espeak).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import unicodedata
from pathlib import Path
from collections.abc import Callable

from animatronic.errors import ConfigError, TTSError
from animatronic.segments import Segment
from animatronic.timings import xlabel
from animatronic.tts.text import checked_text
from animatronic.tts.wav import copy_atomic

DEFAULT_VOICES = {"it": "pc_diphone", "en": "kal_diphone"}
# voice -> (language, Debian package that ships it)
KNOWN_VOICES = {
    "pc_diphone": ("it", "festvox-itapc16k"),
    "lp_diphone": ("it", "festvox-italp16k"),
    "kal_diphone": ("en", "festvox-kallpc16k"),
}
#: Festival's Lisp heap, in cells (`--heap`): its 10 million default is allocated and cleared at
#: every start, most of a short sentence's time; one million still fits any text the 30 s timeout
#: lets through, with identical output (measured: docs/performance.md, "Festival").
HEAP_CELLS = 1_000_000

_TRANSLITERATE = {
    "\u2018": "'", "\u2019": "'", "\u201a": "'", "\u201b": "'", "\u2032": "'",
    "\u201c": '"', "\u201d": '"', "\u201e": '"', "\u201f": '"', "\u2033": '"',
    "\u2013": "-", "\u2014": " - ", "\u2212": "-", "\u2010": "-", "\u2011": "-",
    "\u2026": "...", "\u20ac": " euro ", "\u00a0": " ", "\u2009": " ", "\u202f": " ",
    "\u200b": "", "\ufeff": "",
}
# Letters the Italian voices' `italian_downcase` rules accept beyond ASCII (italian_lts.scm).
ITALIAN_LETTERS = frozenset("àáèéìíòóùúÀÁÈÉÌÍÒÓÙÚçöÖüñÑ")  # measured: Ç Ü fail
# Letters with no Unicode decomposition to ASCII.
_LETTERS = {"ß": "ss", "æ": "ae", "Æ": "AE", "œ": "oe", "Œ": "OE", "ø": "o", "Ø": "O", "ð": "d",
            "Ð": "D", "þ": "th", "Þ": "Th", "ł": "l", "Ł": "L", "đ": "d", "Đ": "D", "ı": "i",
            "ħ": "h", "Ħ": "H", "ŋ": "ng", "Ŋ": "Ng", "µ": " micro "}
_VOICE_NAME = re.compile(r"[A-Za-z0-9_]+\Z")


def synthesize(text: str, lang: str = "it", voice: str | None = None, speed: float = 1.0,
               wav_path: str | os.PathLike[str] | None = None, timeout: float = 30.0,
               festival: str = "festival") -> list[Segment]:
    """Speak `text`; write the WAV to `wav_path` (if given) and return the segments, one timeline."""
    latin1, voice, speed = checked_request(text, lang, voice, speed)
    binary = festival_binary(festival)
    # ignore_cleanup_errors: after a second Ctrl-C the interpreter may exit while Festival still
    # writes here; removing what it can is all that is left to do (no traceback after the error).
    with tempfile.TemporaryDirectory(prefix="animatronic-festival-", ignore_cleanup_errors=True) as tmp:
        segs_path, wav_tmp, script = Path(tmp, "out.segs"), Path(tmp, "out.wav"), Path(tmp, "say.scm")
        script.write_bytes(build_script(latin1, voice, speed, segs_path, wav_tmp).encode("latin-1"))
        try:
            run = subprocess.run(festival_command(binary, "-b", str(script)), cwd=tmp,
                                 capture_output=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise TTSError(f"Festival did not finish within {timeout:g} s (voice {voice})") from None
        except OSError as e:
            raise TTSError(f"Festival could not be started ({binary}): {e.strerror or e}") from None
        # SIOD prints its errors on stdout, Festival its own on stderr: read both.
        stderr = (run.stdout + b"\n" + run.stderr).decode("latin-1", errors="replace")
        return read_result(run.returncode, stderr, voice, segs_path, wav_tmp, wav_path)


def checked_request(text: str, lang: str, voice: str | None, speed: float) -> tuple[str, str, float]:
    """The text as the voices read it, the voice and the speed, each checked (ConfigError, TTSError)."""
    voice = check_voice(lang, voice)
    speed = _check_speed(speed)
    latin1 = to_latin1(checked_text(text), lang)
    if not any(c.isalnum() for c in latin1):
        # Punctuation alone crashes the voices (kal_diphone: SIGSEGV).
        raise TTSError("nothing to say: the text has no letters or digits")
    return latin1, voice, speed


def festival_command(binary: str, *mode: str) -> list[str]:
    """The command line of a Festival run (`-b SCRIPT`, or `--pipe`), with its heap."""
    return [binary, "--heap", str(HEAP_CELLS), *mode]


def festival_binary(festival: str = "festival") -> str:
    binary = shutil.which(festival)
    if binary is None:
        raise TTSError(f"Festival is not installed ({festival!r} not found): "
                       "apt-get install festival")
    return binary


def read_result(returncode: int | None, output: str, voice: str, segs: Path, wav: Path,
                wav_path: str | os.PathLike[str] | None) -> list[Segment]:
    """The segments of a finished run (TTSError naming what failed); its wave copied into place.
    `returncode` None: a request to a Festival that is still running (it has no exit status)."""
    _raise_on_failure(returncode, output, voice, segs, wav)
    segments = xlabel.parse(segs.read_text(encoding="latin-1"), f"festival {voice}")
    if wav_path is not None:
        copy_atomic(wav, wav_path)
    return segments


def build_script(latin1_text: str, voice: str, speed: float, segs_path: Path, wav_path: Path) -> str:
    """The Scheme script of one run (docs/tts.md gives it)."""
    return (f"(voice_{voice})\n"
            # Relative to the voice's own stretch (kal_diphone sets 1.1), so speed 1 is its
            # natural rate.
            f"(Parameter.set 'Duration_Stretch (/ (or (Parameter.get 'Duration_Stretch) 1.0) {speed!r}))\n"
            f"(set! utt (utt.synth (Utterance Text {scheme_string(latin1_text)})))\n"
            f"(utt.save.segs utt {scheme_string(str(segs_path))})\n"
            f"(utt.save.wave utt {scheme_string(str(wav_path))} 'riff)\n")


def scheme_string(s: str) -> str:
    """A Scheme string literal: backslash and double quote escaped."""
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_latin1(text: str, lang: str = "it") -> str:
    """`text` as the voices can read it (see the module docstring), or TTSError."""
    keep = ITALIAN_LETTERS if lang == "it" else frozenset()
    out: list[str] = []
    bad: list[str] = []
    for ch in unicodedata.normalize("NFC", text):
        ch = _TRANSLITERATE.get(ch, ch)
        if len(ch) != 1 or ord(ch) < 128 or ch in keep:
            out.append(ch)
        elif ch in _LETTERS:
            out.append(_LETTERS[ch])
        elif unicodedata.category(ch).startswith("L"):
            ascii_form = "".join(c for c in unicodedata.normalize("NFKD", ch) if ord(c) < 128)
            if ascii_form:
                out.append(ascii_form)
            else:
                bad.append(ch)
        elif unicodedata.category(ch) == "Nd":
            out.append(str(unicodedata.digit(ch, "")) or " ")
        else:
            # A symbol, mark or punctuation sign the voices do not know is not spoken anyway.
            out.append(" ")
    if bad:
        listed = " ".join(f"{c!r} (U+{ord(c):04X})" for c in dict.fromkeys(bad))
        raise TTSError(f"TEXT: Festival's voices read ISO-8859-1 (Latin-1) and cannot say {listed}; "
                       "remove them or use --tts espeak")
    # The Italian number tokeniser (ora_data_tel_token) fails on a digit glued to most symbols
    # or inside a word ("100%", "+39", "(3", "!a3", "3_4"); with spaces between them the text
    # reads the same and does not fail. Separators inside numbers (3.5 3,5 12:30 25/12 06-123)
    # stay as they are. Underscores (and, in Italian, #) are never spoken: spaces.
    prepared = "".join(out).replace("_", " ")
    if lang == "it":
        prepared = prepared.replace("#", " ")  # "#a" crashes the Italian voices (SIGSEGV)
    prepared = _LETTER_DIGIT.sub(" ", prepared)
    return _DIGIT_SYMBOL.sub(_pad, prepared)


_LETTER_DIGIT = re.compile(r"(?<=[^\W\d])(?=\d)|(?<=\d)(?=[^\W\d])")
# Every maximal run of symbols; _pad leaves alone those that touch no digit. (Matching only the
# runs next to a digit with `[^\w\s]+(?=\d)` backtracked through each run from every position:
# quadratic, 41 s for 30 000 "!".)
_DIGIT_SYMBOL = re.compile(r"[^\w\s]+")
_NUMBER_SEPARATORS = frozenset(".,:/-")


def _pad(m: re.Match) -> str:
    text, symbol = m.string, m.group()
    before = text[m.start() - 1] if m.start() > 0 else ""
    after = text[m.end()] if m.end() < len(text) else ""
    if not (before.isdecimal() or after.isdecimal()):
        return symbol
    if symbol in _NUMBER_SEPARATORS and before.isdigit() and after.isdigit():
        return symbol
    return f" {symbol} "


def check_voice(lang: str, voice: str | None, field: Callable[[str], str] = "--{}".format) -> str:
    """The Festival voice to speak `lang` with (`voice`, checked, or the language's default).
    `field(name)` names an argument in a message: an option (`--voice`) or the protocol's field."""
    if lang not in DEFAULT_VOICES:
        raise ConfigError(f"{field('lang')}: Festival speaks {', '.join(DEFAULT_VOICES)}, not {lang!r}")
    if voice is None:
        return DEFAULT_VOICES[lang]
    name = voice.removeprefix("voice_")
    if not _VOICE_NAME.match(name):
        raise ConfigError(f"{field('voice')}: {voice!r} is not a Festival voice name")
    known = KNOWN_VOICES.get(name)
    if known and known[0] != lang:
        raise ConfigError(f"{field('voice')}: {name} speaks {known[0]!r}, not {field('lang')} {lang!r}")
    return name


def _check_speed(speed: float) -> float:
    from animatronic.tts import check_speed
    return check_speed(speed, "festival")


def _raise_on_failure(returncode: int | None, stderr: str, voice: str, segs: Path, wav: Path) -> None:
    if f"unbound variable : voice_{voice}" in stderr:
        package = KNOWN_VOICES.get(voice, (None, None))[1]
        hint = f"apt-get install {package}" if package else "install the festvox package that provides it"
        raise TTSError(f"Festival voice {voice} is not installed: {hint}")
    if "ran out of storage" in stderr:
        raise TTSError(f"Festival ran out of memory (its {HEAP_CELLS} cell heap) for this text: "
                       "say it in shorter parts")
    complete = segs.is_file() and segs.stat().st_size > 0 and wav.is_file() and wav.stat().st_size > 44
    if returncode not in (0, None) or "SIOD ERROR" in stderr or not complete:
        lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
        detail = next((ln for ln in lines if "error" in ln.lower() or "no rule" in ln), lines[-1] if lines else "")
        status = "" if returncode is None else f", exit {returncode}"
        raise TTSError(f"Festival failed (voice {voice}{status}): "
                       f"{detail or 'no output was written'} (for text Festival cannot read, "
                       "try --tts espeak)")
