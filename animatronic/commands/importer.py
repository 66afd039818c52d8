"""`animatronic import mocha|xrmb|haskins SRC -o CORPUS_DIR`: articulography recordings -> a fitting corpus.

SRC is one recording (`.ema` for MOCHA-TIMIT, `.txy` for the X-ray microbeam database, each with its
`.lab` beside it; `.mat` for the Haskins IEEE rate-comparison database, labels inside), or a folder of them. Each recording becomes one token (`NAME.csv` + `NAME.lab`),
or one token per repetition with `--split-at LABEL`: a new token starts at every segment with
that (original) label, e.g. `--split-at s` for a /sa sa sa/ series. Channels ULO LLO ULP LLP JO in
mm; labels mapped to the shipped English phone set (see animatronic/importers/common.py).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "turn articulography recordings into a fitting corpus"
EXTENSIONS = {"mocha": ".ema", "xrmb": ".txy", "haskins": ".mat"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("kind", choices=sorted(EXTENSIONS), help="mocha (EMA .ema), xrmb (X-ray microbeam .txy) or haskins (MVIEW .mat)")
    parser.add_argument("src", metavar="SRC", help="a recording file, or a folder of them")
    parser.add_argument("-o", "--output", metavar="CORPUS_DIR", required=True, help="corpus folder to write")
    parser.add_argument("--labels", metavar="LAB", help="label file (default: SRC with .lab; haskins: the phones inside the .mat)")
    parser.add_argument("--split-at", metavar="LABEL",
                        help="start a new token at every segment with this original label")
    parser.add_argument("--rate", type=float, default=100.0, help="frames per second (default 100)")
    parser.add_argument("--lowpass", type=float, default=15.0, metavar="HZ",
                        help="zero-phase low-pass cut-off before resampling; 0 = none (default 15)")
    parser.add_argument("--closure-mm", type=float, metavar="MM",
                        help="coil-to-coil lip aperture at closure (default: the smallest during speech)")


def run(args: argparse.Namespace) -> int:
    from animatronic.errors import ConfigError
    from animatronic.importers.common import write_tokens
    from animatronic.importers.haskins import load_haskins
    from animatronic.importers.mocha import load_mocha
    from animatronic.importers.xrmb import load_xrmb

    load = {"mocha": load_mocha, "xrmb": load_xrmb, "haskins": load_haskins}[args.kind]
    src = Path(args.src)
    if src.is_dir():
        files = sorted(src.glob(f"*{EXTENSIONS[args.kind]}"))
        if not files:
            raise ConfigError(f"{src}: no {EXTENSIONS[args.kind]} files")
        if args.labels:
            raise ConfigError("--labels: only with a single recording, not a folder")
    elif src.is_file():
        files = [src]
    else:
        raise ConfigError(f"{src}: no such file or folder")
    _check_options(args)
    lowpass = args.lowpass if args.lowpass > 0 else None
    # Every recording is read and cut before the first token is written: bad input writes nothing.
    per_file = []
    for f in files:
        per_file.append((f, load(f, rate=args.rate, lowpass_hz=lowpass, closure_mm=args.closure_mm,
                                 split_at=args.split_at, labels=args.labels)))
    write_tokens(args.output, [t for _, tokens in per_file for t in tokens])
    for f, tokens in per_file:
        sys.stderr.write(f"{f.name}: {len(tokens)} token{'s' if len(tokens) != 1 else ''}\n")
    sys.stderr.write(f"wrote {sum(len(t) for _, t in per_file)} tokens to {args.output}\n")
    return 0


#: Frame rates the importer resamples to (the model's default is 100 Hz).
MAX_RATE_HZ = 1000.0


def _check_options(args: argparse.Namespace) -> None:
    import math

    from animatronic.errors import ConfigError

    if not (math.isfinite(args.rate) and 0 < args.rate <= MAX_RATE_HZ):
        raise ConfigError(f"--rate: {args.rate:g} is not a frame rate in (0, {MAX_RATE_HZ:g}] Hz")
    if not (math.isfinite(args.lowpass) and args.lowpass >= 0):
        raise ConfigError(f"--lowpass: {args.lowpass:g} is not a cut-off in Hz (0 = no filter)")
    if args.closure_mm is not None and not (math.isfinite(args.closure_mm) and args.closure_mm >= 0):
        raise ConfigError(f"--closure-mm: {args.closure_mm:g} is not a lip aperture in mm (0 or more)")
