"""`animatronic align INPUT`: phone timings from a recording and its text, or from word timings.

INPUT is an audio file (with --text / --text-file: forced alignment; without, English phone
recognition) or a word/character timing file (ElevenLabs, Whisper, WhisperX, CSV start,end,word),
with --audio to align its words to that recording. The output (by -o's extension: .TextGrid, .lab,
.csv; CSV on stdout without -o) is labelled with the parameter set's phones for --lang.
"""

from __future__ import annotations

import argparse
import sys

HELP = "phone timings from audio + text, or from word timings (ElevenLabs, Whisper, CSV)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="INPUT", help="an audio file (WAV, FLAC, OGG, MP3) or a word timing file")
    p.add_argument("--audio", metavar="AUDIO", help="with a word timing file: its audio, to align the words to")
    text = p.add_mutually_exclusive_group()
    text.add_argument("--text", metavar="TEXT", help="what the audio says")
    text.add_argument("--text-file", metavar="FILE", help="what the audio says, from a UTF-8 file ('-': stdin)")
    from animatronic.languages import DEFAULT_LANGUAGE, LANGUAGES
    p.add_argument("--lang", default=DEFAULT_LANGUAGE, choices=LANGUAGES,
                   help=f"language: the front end's voice, the aligner, the labels (default {DEFAULT_LANGUAGE})")
    p.add_argument("--no-check", dest="check", action="store_false",
                   help="take the text even where the scores say the audio does not say it "
                        "(a recording the models misjudge); an alignment that cannot be made is "
                        "still an error")
    p.add_argument("-o", "--output", metavar="OUT", default="-",
                   help="OUT.TextGrid, OUT.lab or OUT.csv (default: CSV on stdout)")


def run(args: argparse.Namespace) -> int:
    from animatronic.align.core import SILENCE
    from animatronic.align.output import output_format, write
    from animatronic.fileio import check_not_input, check_writable

    if args.output != "-":
        check_writable(args.output, "-o")
        check_not_input(args.output, "-o", {"INPUT": args.input, "--audio": args.audio,
                                            "--text-file": args.text_file})
    output_format(args.output)              # refused before any work, not after it
    from animatronic.inputs import check_one_stdin
    check_one_stdin({"INPUT": args.input, "--text-file": args.text_file, "--audio": args.audio})
    result = resolve(args.input, audio=args.audio, text=read_text_option(args.text, args.text_file),
                     lang=args.lang, progress=stderr_progress(args.input), check=args.check)
    write(result, args.output, SILENCE[args.lang])
    return 0


def read_text_option(text: str | None, text_file: str | None) -> str | None:
    if text_file is None:
        return text
    from animatronic.align.core import read_text_file
    return read_text_file(text_file, "--text-file")


def resolve(path: str, *, audio: str | None, text: str | None, lang: str, progress=None,
            check: bool = True):
    """What INPUT is, and its alignment: a word timing file (with optional audio), or audio."""
    from animatronic.align import align_audio, align_word_file, recognize_audio
    from animatronic.align.wordfiles import file_kind
    from animatronic.errors import ConfigError
    from animatronic.align.audio import named_audio
    kind = None if named_audio(path) else file_kind(path)
    if kind == "text":
        from animatronic.align.wordfiles import read_words
        read_words(path)        # says which of the word formats it is not (or reads one after all)
    if kind is not None:
        if text is not None:
            raise ConfigError(f"{path}: a word timing file carries its words: no --text with it")
        if audio is None:           # an ElevenLabs reply may carry its own audio: align to it
            import tempfile

            from animatronic.align.core import embedded_name, embedded_recording
            with tempfile.TemporaryDirectory(prefix="animatronic-align-") as tmp:
                embedded = embedded_recording(path, tmp)
                if embedded is None and not check:
                    raise ConfigError(f"--no-check: only with a recording ({path}'s words are spread "
                                      "over their spans, with no scores to check): give it with --audio")
                return align_word_file(path, lang, audio=embedded, progress=progress, check=check,
                                       audio_name=embedded_name(path))
        return align_word_file(path, lang, audio=audio, progress=progress, check=check)
    if audio is not None:
        raise ConfigError(f"--audio {audio}: only with a word timing file ({path} is audio)")
    if text is None:
        if not check:
            raise ConfigError("--no-check: only with --text or --text-file (recognised phones have no "
                              "text to check)")
        return recognize_audio(path, lang, progress=progress)
    return align_audio(path, text, lang, progress=progress, check=check)


def stderr_progress(name: str):
    """Progress lines on stderr (`align: NAME 40 %`), at most one per 10 %."""
    from animatronic.align.core import progress_lines

    def write(line: str) -> None:
        sys.stderr.write(line + "\n")
        sys.stderr.flush()
    return progress_lines(name, write)
