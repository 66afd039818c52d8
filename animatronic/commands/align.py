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
    # the one input resolver plan, stream, preview and the head read recordings and word files by
    from animatronic import resolver
    request = resolver.Request(args.input, ("audio", "words"), lang=args.lang, transcript=args.text,
                               transcript_file=args.text_file, audio=args.audio, no_check=not args.check)
    result = resolver.resolve(request, note=_stderr, playable=False).alignment
    assert result is not None, "an audio or word input resolves to an alignment"
    write(result, args.output, SILENCE[args.lang])
    return 0


def _stderr(line: str) -> None:
    """Progress and notes on stderr, each line as it comes (stdout may be the CSV)."""
    sys.stderr.write(line + "\n")
    sys.stderr.flush()
