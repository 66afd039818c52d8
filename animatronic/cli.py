"""The command line: `animatronic SUBCOMMAND ...`. The only place errors become `error: ` lines.

Each subcommand lives in `animatronic/commands/<name>.py` and exposes `HELP`, `add_arguments(parser)`
and `run(args) -> int`. Modules are imported only when their command runs, so start-up stays fast.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import os
import signal
import sys
from collections.abc import Sequence

# One BLAS thread, set before anything imports numpy: the commands' matrices are small, and
# OpenBLAS's idle threads spin on the core that pocketsphinx, the shaping and the stream loop
# need (measured, docs/performance.md "Speed": `align` on 11 s of speech 1.2 -> 0.8 s of CPU).
# A value the user set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from animatronic import signals
from animatronic.errors import AnimatronicError

# name -> (module, one-line help). Order is the order of `animatronic --help`.
COMMANDS: dict[str, tuple[str, str]] = {
    "plan": ("animatronic.commands.plan", "timings to articulatory trajectories (CSV, plot)"),
    "say": ("animatronic.commands.say", "text to speech to moving lips"),
    "stream": ("animatronic.commands.stream", "play a planned trajectory, a timing file or a recording on a robot"),
    "preview": ("animatronic.commands.preview", "watch the mouth speak: an HTML page (and an MP4 with --video)"),
    "align": ("animatronic.commands.align", "phone timings from audio + text, or from word timings"),
    "serve": ("animatronic.commands.serve", "a head that stays on: speak requests from stdin, a port or a socket"),
    "sim": ("animatronic.commands.sim", "the simulated servo bus on a pseudo-terminal"),
    "calibrate": ("animatronic.commands.calibrate", "find and save servo ranges interactively"),
    "check": ("animatronic.commands.check", "validate a robot file (and ping its servos)"),
    "fit": ("animatronic.commands.fit", "estimate model coefficients from recordings"),
    "import": ("animatronic.commands.importer", "turn articulography recordings into a fitting corpus"),
}


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one `error: ` line, exit 2 (docs/cli.md: every command)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"error: {self.prog}: {message}\n")
        raise SystemExit(2)


def _available() -> dict[str, tuple[str, str]]:
    return {name: spec for name, spec in COMMANDS.items() if importlib.util.find_spec(spec[0]) is not None}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    parser = _Parser(prog="animatronic", description="Human-like lip sync for animatronic faces.")
    from animatronic import __version__
    parser.add_argument("--version", action="version", version=f"animatronic {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, (module_name, help_text) in _available().items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module_name)
        if only is None or only == name:
            # Arguments are declared by the module; only the command being run is imported.
            importlib.import_module(module_name).add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    # SIGTERM and SIGHUP stop safely, as Ctrl-C does: from the very start, before anything moves
    # (restored on return, for callers that run main() in their own process, like the tests).
    previous = signals.install()
    try:
        return _main(argv)
    finally:
        signals.restore(previous)


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        # Bare `animatronic`: what it can do (the commands, one line each), not a usage error.
        build_parser().print_help()
        return 0
    try:
        # Build only the requested subcommand's parser when we can: imports stay lazy.
        only = argv[0] if argv and argv[0] in COMMANDS else None
        parser = build_parser(only)
        args = parser.parse_args(argv)
        module = importlib.import_module(args._module)
        return int(module.run(args) or 0)
    except AnimatronicError as e:
        _error_line(str(e))
        return e.exit_code
    except BrokenPipeError:
        # `animatronic plan x.lab | head`: not an error of ours.
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
        return 0
    except OSError as e:
        # A file or device the user named could not be used: bad input, one line (docs/cli.md, exit 2).
        where = f"{e.filename}: " if e.filename else ""
        _error_line(f"{where}{e.strerror or e}")
        return 2
    except KeyboardInterrupt as e:
        # Ctrl-C, SIGTERM or SIGHUP (animatronic.signals): the servos are at rest by now.
        _error_line(signals.describe(e))
        return signals.exit_status(e)
    except Exception as e:
        # A stop signal can surface wrapped: arriving while a C extension imports (numpy's
        # PyCapsule_Import: an ImportError) or while a class body is built (dataclasses'
        # __set_name__: a RuntimeError), see signals.interrupt_behind. Anything else is a bug.
        interrupt = signals.interrupt_behind(e)
        if interrupt is None:
            raise
        _error_line(signals.describe(interrupt))
        return signals.exit_status(interrupt)


#: Whether this process printed its `error:` line (an interrupt escaping `main` after it did is
#: not reported twice: see `run_module`).
reported = False


def _error_line(message: str) -> None:
    global reported
    reported = True
    # After SIGHUP the terminal may be gone (EIO): the exit status still says what happened.
    with contextlib.suppress(OSError):
        sys.stderr.write(f"error: {message}\n")
        sys.stderr.flush()


def run_module() -> int:
    """`python -m animatronic`: `main`, and a stop signal that escapes it (one arriving as `main`
    returns and restores the handlers, after it reported the first) ends with its exit status and
    one `error:` line, never a traceback or death by the signal."""
    try:
        return main()
    except KeyboardInterrupt as e:
        if not reported:
            _error_line(signals.describe(e))
        return signals.exit_status(e)


if __name__ == "__main__":
    raise SystemExit(run_module())
