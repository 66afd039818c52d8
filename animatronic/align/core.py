"""What `align` does with each kind of input: audio + text, a word timing file (+ audio), audio alone.

    align_audio(path, text, lang)          forced alignment (English: english.py; others: synthesis.py)
    align_word_file(path, lang, audio=)    words from a timing file, each word's phones spread over
                                           its span (spread.py), or with the audio aligned to it as
                                           a text is, the file's times checking them (spans.py)
    recognize_audio(path, lang)            no text: English phone recognition

Every result is one timeline from 0: phones touching end to end, silence (the parameter set's
own label) wherever no phone is, so it plans as it is.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from animatronic.errors import ConfigError, TimingError, TTSError
from animatronic.segments import Segment

#: Each language's silence label in its shipped parameter set (config/params/<lang>.yaml).
SILENCE = {"en": "pau", "it": "#"}
Progress = Callable[[float], None]
MIN_PHONE = 0.001     # shorter than a millisecond is rounding, not a phone
#: Audio at least this long reports its progress (shorter takes well under a second).
LONG_AUDIO = 20.0
#: A bracketed annotation in a transcript: `[laughs]`, `[Music]` (not nested).
ANNOTATION = re.compile(r"\[[^\[\]]*\]")
#: No speech says more letters (digits included) a second than this: fast speech is about 25
#: (300 words a minute), an auctioneer's 35; digits and abbreviations expand to more sounds, not fewer.
MAX_LETTERS_PER_S = 50


@dataclass
class Alignment:
    """Phone segments (the parameter set's labels, silence included, one timeline from 0) and the
    words `(start, end, text)` they belong to."""

    phones: list[Segment]
    words: list[tuple[float, float, str]]


def progress_lines(name: str, write: Callable[[str], object]) -> Progress:
    """A progress callback that writes `align: NAME 40 %` lines, at most one per 10 % (only audio
    of LONG_AUDIO or more reports progress at all)."""
    last = [-1]

    def report(fraction: float) -> None:
        step = int(min(max(fraction, 0.0), 1.0) * 10)
        if step > last[0]:
            last[0] = step
            write(f"align: {name} {step * 10} %")
    return report


def read_text_file(path: str, option: str) -> str:
    """The words of a recording from a UTF-8 file (`-`: stdin); ConfigError naming `option`."""
    from animatronic.inputs import read_bytes
    limit = 16 * 2**20
    try:
        data = read_bytes(path, limit)
    except TimingError as e:
        raise ConfigError(f"{option} {e}") from None
    if len(data) > limit:
        raise ConfigError(f"{option} {path}: larger than {limit // 2**20} MB: not a text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ConfigError(f"{option} {path}: not UTF-8 text") from None


def check_lang(lang: str) -> str:
    from animatronic.languages import check_language
    return check_language(lang)


def align_audio(audio: str | os.PathLike[str], text: str, lang: str = "en", *,
                progress: Progress | None = None, check: bool = True, **options: object) -> Alignment:
    """Forced alignment of the recording at `audio` to `text`. Not `check`: the scores that say
    the text is not what the recording says are not looked at (docs/align.md: a recording the
    models misjudge); an alignment that cannot be made at all is still an error."""
    from animatronic.align.audio import load_audio
    check_lang(lang)
    name = os.fspath(audio)
    samples, rate = load_audio(name)
    return align_samples(samples, rate, text, lang, name, progress=progress, check=check, **options)


def align_samples(samples: np.ndarray, rate: int, text: str, lang: str, name: str, *,
                  progress: Progress | None = None, check: bool = True, **options: object) -> Alignment:
    # A [bracketed] annotation ("[laughs]", "[Music]") is not said: a pause may be there (a comma
    # lets the alignment put one), its letters are not (wordfiles.without_annotations).
    text = ANNOTATION.sub(", ", text) if isinstance(text, str) else text
    if not text or not any(c.isalnum() for c in text):
        raise TimingError(f"{name}: the text to align has no words")
    letters = sum(c.isalnum() for c in text)
    seconds = len(samples) / rate
    if letters > MAX_LETTERS_PER_S * (seconds + 1.0):
        # Said before the front end reads it: a book's text on a short reply cost a minute of
        # Festival, to end in its timeout.
        raise TimingError(f"{name}: the text is far too long for the audio ({letters} letters for "
                          f"{seconds:.1f} s; speech says at most about {MAX_LETTERS_PER_S} a second): "
                          "the text does not match the audio")
    if len(samples) < LONG_AUDIO * rate:
        progress = None
    with naming_text_errors(name):
        if lang == "en":
            from animatronic.align.english import align_english
            return align_english(samples, rate, text, name, progress=progress, check=check, **options)
        return by_synthesis(samples, rate, text, lang, name, progress, check)


@contextlib.contextmanager
def naming_text_errors(name: str) -> Iterator[None]:
    """The front end's errors about a text (Festival cannot say a letter, it failed or timed out)
    said of the input they are about: they name `TEXT`, the argument of `say`, and suggest
    `--tts espeak`, which aligning has no use for."""
    try:
        yield
    except TTSError as e:
        message = str(e)
        if message.startswith(name + ":"):
            raise
        message = message.replace("TEXT: ", "the text: ", 1).replace("; remove them or use --tts espeak",
                                                                     ": remove them")
        raise TTSError(f"{name}: {message}") from None


def by_synthesis(samples: np.ndarray, rate: int, text: str, lang: str, name: str,
                  progress: Progress | None, check: bool = True) -> Alignment:
    try:
        from animatronic.align.synthesis import align_by_synthesis
    except ImportError:
        raise TimingError(f"{name}: aligning {lang!r} audio needs animatronic.align.synthesis, "
                          "which this installation lacks") from None
    try:
        phones, words = align_by_synthesis(samples, rate, text, lang, progress=progress, check=check)
    except TimingError as e:          # its messages say what is wrong; the file is named here
        message = str(e)
        raise TimingError(message if message.startswith(name) else f"{name}: {message}") from None
    duration = len(samples) / rate
    return assemble([(s.label, s.start, s.end) for s in phones], list(words), SILENCE[lang], duration, name)


def embedded_recording(path: str | os.PathLike[str], folder: str | os.PathLike[str]) -> str | None:
    """The audio an ElevenLabs reply carries (wordfiles.embedded_audio) written into `folder`, when
    there is some and it decodes; else None (raw PCM has no header to tell its format by)."""
    from animatronic.align.audio import load_audio
    from animatronic.align.wordfiles import embedded_audio
    raw = embedded_audio(path)
    if raw is None:
        return None
    out = os.path.join(os.fspath(folder), "embedded-audio")
    with open(out, "wb") as f:
        f.write(raw)
    try:
        load_audio(out)
    except TimingError:
        return None
    return out


def embedded_name(path: str | os.PathLike[str]) -> str:
    """How messages name the audio a word file carries (not the scratch file it was written to)."""
    return f"{os.fspath(path)} (its audio)"


def align_word_file(path: str | os.PathLike[str], lang: str = "en", *,
                    audio: str | os.PathLike[str] | None = None,
                    progress: Progress | None = None, check: bool = True,
                    audio_name: str | None = None) -> Alignment:
    """Phones for the words of a timing file (wordfiles.py reads it): spread over each word's span
    in the synthesiser's proportions; with `audio`, aligned to the recording (spans.py;
    `audio_name`: how messages name it, default its path)."""
    from animatronic.align.wordfiles import read_words
    check_lang(lang)
    words = read_words(path)
    return align_words(words, lang, os.fspath(path), audio=audio, progress=progress, check=check,
                       audio_name=audio_name)


def align_words(words: list[tuple[float, float, str]], lang: str, name: str, *,
                audio: str | os.PathLike[str] | None = None,
                progress: Progress | None = None, check: bool = True,
                audio_name: str | None = None) -> Alignment:
    from animatronic.align.frontend import pronounce
    from animatronic.align.spread import spread, word_phones
    if audio is None:
        with naming_text_errors(name):
            per_word = word_phones(words, pronounce(" ".join(w for _, _, w in words), lang), lang)
        phones = spread(words, per_word)
        end = max(e for _, e, _ in words)
        return assemble(phones, [(s, e, w) for s, e, w in words], SILENCE[lang], end, name)
    from animatronic.align.audio import load_audio
    return _in_spans(words, lang, lambda: load_audio(audio), audio_name or os.fspath(audio), progress, check,
                     name)


def align_words_samples(path: str | os.PathLike[str], lang: str, samples: np.ndarray, rate: int,
                        name: str, *, progress: Progress | None = None, check: bool = True) -> Alignment:
    """`align_word_file` with the recording already decoded (`name`: where it came from)."""
    from animatronic.align.wordfiles import read_words
    check_lang(lang)
    words = read_words(path)
    return _in_spans(words, lang, lambda: (samples, rate), name, progress, check, os.fspath(path))


def _in_spans(words: list[tuple[float, float, str]], lang: str,
              load: Callable[[], tuple[np.ndarray, int]], name: str, progress: Progress | None,
              check: bool, words_name: str) -> Alignment:
    """The words aligned to the recording `load()` gives (spans.py); the front end reads the
    words while the recording is decoded and the acoustic model loads."""
    from animatronic.align.frontend import start_pronounce
    from animatronic.align.spans import align_in_spans
    from animatronic.align.spread import word_phones
    with naming_text_errors(words_name):
        pending = start_pronounce(" ".join(w for _, _, w in words), lang)
    try:
        dec = None
        if lang == "en":
            from animatronic.align.sphinx import decoder
            dec = decoder()
        samples, rate = load()
    except BaseException:
        with contextlib.suppress(Exception):   # Festival's process waited for, its files removed
            pending.result()
        raise
    with naming_text_errors(words_name):
        per_word = word_phones(words, pending.result(), lang)
    if len(samples) < LONG_AUDIO * rate:
        progress = None
    with naming_text_errors(words_name):
        return align_in_spans(samples, rate, words, per_word, lang, name, progress=progress, check=check,
                              words_name=words_name, dec=dec)


def recognize_audio(audio: str | os.PathLike[str], lang: str = "en", *,
                    progress: Progress | None = None) -> Alignment:
    """Phones of a recording with no text: English only (pocketsphinx's phone model)."""
    check_lang(lang)
    name = os.fspath(audio)
    _check_recognizer(lang, name, "give the words with --text or --text-file")
    from animatronic.align.audio import load_audio
    samples, rate = load_audio(name)
    return recognize_samples(samples, rate, lang, name, progress=progress)


def _check_recognizer(lang: str, name: str, hint: str) -> None:
    if lang != "en":
        raise ConfigError(f"{name}: there is no {lang!r} phone recogniser (English only): {hint}")


def recognize_samples(samples: np.ndarray, rate: int, lang: str, name: str, *,
                      progress: Progress | None = None,
                      hint: str = "give the words with --text or --text-file") -> Alignment:
    _check_recognizer(lang, name, hint)
    from animatronic.align.audio import resampled
    from animatronic.align.sphinx import RATE, recognize_phones
    from animatronic.align.english import FRAME_CENTRE
    x = resampled(samples, rate, RATE)
    phones = recognize_phones(x, name, progress=progress if len(x) >= LONG_AUDIO * RATE else None)
    # the frame-centre correction of the aligner's boundaries (english.py) holds for these too
    phones = [(label, s + FRAME_CENTRE if s > 0 else 0.0, e + FRAME_CENTRE) for label, s, e in phones]
    if not any(label != SILENCE[lang] for label, _, _ in phones):
        # pauses alone (a click, a tone, noise): a timeline of silence is no phone timing
        raise TimingError(f"{name}: no phones were recognised in the audio (no speech in it?)")
    return assemble(phones, [], SILENCE[lang], len(x) / RATE, name)


def assemble(phones: list[tuple[str, float, float]], words: list[tuple[float, float, str]],
             silence: str, duration: float | None = None, name: str | None = None) -> Alignment:
    """One timeline from 0: `phones` in time order (one that overlaps the previous starts where that one ends),
    gaps (and the stretch before the first phone and after the last, up to `duration`) silence,
    neighbouring silences merged."""
    out: list[Segment] = []

    def add(label: str, start: float, end: float) -> None:
        # times to the tenth of a millisecond: finer than any aligner's precision, short to print
        start, end = round(max(start, out[-1].end if out else 0.0), 4), round(end, 4)
        if end - start < MIN_PHONE:
            return
        if out and out[-1].end < start:
            add(silence, out[-1].end, start)
        elif not out and start > 0.0:
            out.append(Segment(silence, 0.0, start))
        if out and label == silence and out[-1].label == silence:
            out[-1] = Segment(silence, out[-1].start, end)
        else:
            out.append(Segment(label, start, end))

    for label, start, end in sorted(phones, key=lambda p: p[1]):
        add(label, float(start), float(end))
    if duration is not None and out and duration - out[-1].end >= MIN_PHONE:
        add(silence, out[-1].end, duration)
    if not any(s.label != silence for s in out):
        raise TimingError(f"{name}: the alignment produced no phones" if name else "the alignment produced no phones")
    return Alignment(out, [(round(float(s), 4), round(float(e), 4), w) for s, e, w in words])
