"""`animatronic fit CORPUS_DIR --params INIT.yaml -o FITTED.yaml`: least-squares model coefficients.

docs/cli.md, "Fit corpus": a corpus is a folder of `NAME.csv` recordings beside timing files of the same NAME;
FITTED.yaml is a complete parameter file that `plan` accepts. Progress goes to stderr, one line
per trust-region iteration.
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
from pathlib import Path

HELP = "estimate model coefficients from recordings"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("corpus", metavar="CORPUS_DIR", help="folder of NAME.csv + NAME.lab tokens")
    parser.add_argument("--params", metavar="INIT.yaml", help="initial parameter file (default: shipped --lang set)")
    from animatronic.languages import DEFAULT_LANGUAGE, LANGUAGES
    parser.add_argument("--lang", default=DEFAULT_LANGUAGE, choices=LANGUAGES,
                        help="shipped set when --params is absent")
    parser.add_argument("-o", "--output", metavar="FITTED.yaml", required=True, help="fitted parameter file")
    parser.add_argument("--free", metavar="NAME,...",
                        help="coefficients that move (default target,theta_bw,theta_fw,c_bw,c_fw)")
    parser.add_argument("--phonemes", metavar="PH,...", help="phonemes to fit (default: every one the corpus uses)")
    parser.add_argument("--channels", metavar="CH,...", help="channels to fit (default: every one the corpus records)")
    parser.add_argument("--tie", action="append", default=[], metavar="COEF[,COEF]=PH,PH,...",
                        help="share coefficients among phonemes, e.g. theta_fw=a,e,i,o,u (repeatable)")
    parser.add_argument("--bound", action="append", default=[], metavar="COEF=LO:HI",
                        help="box for a free coefficient, e.g. c_bw=0.2:3 (repeatable)")
    parser.add_argument("--holdout", type=int, default=0, metavar="K",
                        help="hold out K repetitions of every item and score on them (default 0)")
    parser.add_argument("--max-evaluations", type=int, default=100, metavar="N",
                        help="stop after N model evaluations (default 100)")
    parser.add_argument("--ftol", type=float, default=1e-4, metavar="F",
                        help="stop when an iteration lowers the cost by less than this fraction (default 1e-4)")
    parser.add_argument("--sharpness", type=float, default=3.0, metavar="K",
                        help="no dominance falls below e^-K of its peak within 50 ms of its target "
                             "(keeps fits free of spikes; 0 = no limit; default 3)")
    parser.add_argument("--normalise", action="store_true",
                        help="fit an offset and a gain per speaker and channel with the model "
                             "(speaker: a token's name before its first _)")
    parser.add_argument("--prior", type=float, default=0.0, metavar="W",
                        help="with --normalise: pull every free coefficient towards its initial value "
                             "with weight W (mm^2 of mean squared error per frame and channel, per unit "
                             "of prior scale; default 0)")
    parser.add_argument("--tie-classes", action="store_true",
                        help="phonemes the initial file gives identical coefficients are fitted as one")
    parser.add_argument("--keep-closures", action="store_true",
                        help="the file's closure phones keep their dominance, resistance and lip targets "
                             "(only their other channels' targets move)")
    parser.add_argument("--speech-only", action="store_true",
                        help="fit and score the frames inside speech only (not pauses)")
    parser.add_argument("--lead", type=float, metavar="S",
                        help="the fitted file's lead: the movement runs S seconds ahead of the phone timings "
                             "(docs/model.md; default: INIT's)")
    parser.add_argument("--leave-out", action="store_true",
                        help="also fit once per recording, on all the others, and score r on the one left out")
    parser.add_argument("--report", metavar="REPORT.md", help="write a Markdown report with plots")
    parser.add_argument("--plots", type=int, default=6, metavar="N",
                        help="with --report: plot at most N tokens, held-out ones first (default 6)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def _single_threaded_blas() -> None:
    """The solver's linear algebra is vector-sized (lsmr on a tall, thin sparse Jacobian): OpenBLAS
    threads cost more than they give there, 30x on a busy 2-core machine. Only takes effect when
    numpy is not imported yet (a fresh `animatronic fit` process) and the user set nothing."""
    if "numpy" not in sys.modules:
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(var, "1")


def run(args: argparse.Namespace) -> int:
    _single_threaded_blas()
    from animatronic.errors import ConfigError
    from animatronic.fit.pipeline import Options, fit_corpus, stderr_progress, write_fitted
    from animatronic.engine.params import load_default_params, load_params

    if args.max_evaluations < 1:
        raise ConfigError(f"--max-evaluations: must be at least 1, got {args.max_evaluations}")
    if not 0 < args.ftol < 1:
        raise ConfigError(f"--ftol: must be between 0 and 1, got {args.ftol}")
    if not (math.isfinite(args.sharpness) and args.sharpness >= 0):
        raise ConfigError(f"--sharpness: must be 0 (no limit) or a positive number, got {args.sharpness}")
    if not (math.isfinite(args.prior) and args.prior >= 0):
        raise ConfigError(f"--prior: must be 0 or a positive number, got {args.prior}")
    if args.prior and not args.normalise:
        raise ConfigError("--prior: only with --normalise")
    if args.plots < 0:
        raise ConfigError(f"--plots: must be 0 or more, got {args.plots}")
    _check_outputs(args)
    init = load_params(args.params) if args.params else load_default_params(args.lang)
    options = Options(free=args.free, phonemes=args.phonemes, channels=args.channels, ties=args.tie,
                      bounds=args.bound, holdout=args.holdout, max_evaluations=args.max_evaluations,
                      ftol=args.ftol, sharpness=args.sharpness or None, normalise=args.normalise,
                      prior=args.prior, tie_classes=args.tie_classes, keep_closures=args.keep_closures,
                      speech_only=args.speech_only, leave_out=args.leave_out, lead=args.lead)
    outcome = fit_corpus(args.corpus, init, options, progress=None if args.quiet else stderr_progress)
    for note in outcome.notes:
        sys.stderr.write(f"note: {note}\n")
    if outcome.left_out:
        from animatronic.fit.pipeline import correlations
        for fold in outcome.left_out:
            r = correlations(fold.tokens, fold.outcome.solution.params)
            sys.stderr.write(f"left out {fold.recording}: r " + ", ".join(f"{k} {v:.3f}" for k, v in r.items()) + "\n")
    _write_outputs(args, outcome)
    line = f"RMSE {outcome.after.rmse:.4f} mm on {len(outcome.fit_tokens)} fitted tokens"
    if outcome.held_after is not None:
        line += f", {outcome.held_after.rmse:.4f} mm on {len(outcome.held_tokens)} held out"
    sys.stderr.write(f"{line}; {outcome.solution.iterations} iterations, {outcome.solution.seconds:.2f} s\n")
    return 0


def _check_outputs(args: argparse.Namespace) -> None:
    """Before the fit runs: every output can be written where the options say."""
    from animatronic.errors import ConfigError

    for option, path in (("-o", args.output), ("--report", args.report)):
        if path is None:
            continue
        if Path(path).is_dir():
            raise ConfigError(f"{option}: {path} is a folder, not a file name")
        if not Path(path).resolve().parent.is_dir():
            raise ConfigError(f"{option}: the folder of {path} does not exist")
    if args.report is not None and Path(args.report).resolve() == Path(args.output).resolve():
        raise ConfigError(f"--report: {args.report} is also the -o file")


def _write_outputs(args: argparse.Namespace, outcome) -> None:
    """The report (with its PNGs) first, FITTED.yaml last; if any of them fails, what this run
    wrote is removed again, so an error never leaves a partial set of outputs."""
    from animatronic.errors import ConfigError
    from animatronic.fit.pipeline import write_fitted

    written: list[Path] = []
    option = "--report"
    try:
        if args.report:
            from animatronic.fit.report import write_report
            command = ("animatronic fit " + " ".join(shlex.quote(a) for a in sys.argv[2:])
                       if sys.argv[1:2] == ["fit"] else "")
            pngs = write_report(outcome, args.report, args.corpus, command=command, max_plots=args.plots)
            written += [Path(args.report), *pngs]
        option = "-o"
        write_fitted(outcome, args.output, args.corpus)
    except BaseException as e:
        for path in written:
            path.unlink(missing_ok=True)
        if isinstance(e, OSError):
            raise ConfigError(f"{option}: cannot write {e.filename or ''}: {e.strerror or e}") from None
        raise
