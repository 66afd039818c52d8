"""`animatronic say TEXT`: the whole path, text -> speech -> plan -> calibration -> moving lips.

Festival (or espeak-ng) synthesises the text while the bus is opened and the servos move gently to
neutral, and a worker process imports the shaping stage's solver (shaping/worker.py), so the first
frame follows the request by little more than the synthesis itself. Then the plan is computed,
shaped for the robot's servos and streamed in time with the audio.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:
    from animatronic.resolver import Request
    from animatronic.shaping.worker import ShapingWorker

HELP = "text to speech to moving lips"


KINDS = ("text",)


def add_arguments(p: argparse.ArgumentParser) -> None:
    from animatronic import options
    p.add_argument("text", metavar="TEXT", help="what the robot says")
    options.add_input_arguments(p, KINDS)
    options.add_robot_argument(p)
    p.add_argument("--port", metavar="PORT|sim", help="serial port, or 'sim' (default: the robot file's)")
    p.add_argument("--wav", metavar="OUT.wav", help="also keep the synthesised audio here")
    p.add_argument("--timings", metavar="OUT.segs", help="also write the phone timings (xlabel)")
    p.add_argument("--trace", metavar="TRACE.csv", help="record every value the servos received")
    p.add_argument("--no-audio", action="store_true", help="do not play the audio (same clock)")
    p.add_argument("--sim-faults", metavar="SPEC", help="faults to inject with --port sim (docs/cli.md)")
    p.add_argument("--plot", metavar="OUT.png", help="plot plan, goals, predicted and (on sim) achieved motion, closures marked")
    options.add_shaping_argument(p)
    options.add_fap_arguments(p)   # --fap OUT.fap also writes OUT.wav beside it


def run(args: argparse.Namespace) -> int:
    started = time.monotonic()
    from animatronic import options
    from animatronic.resolver import Request, check_request, resolve

    # The request is checked whole (--lang, --speed, --voice, TEXT) before anything starts.
    request = check_request(Request.from_args(args, args.text, KINDS))
    options.check_outputs(args, ("wav", "timings", "trace", "plot", "fap"))
    options.check_fap(args, wav_beside=True)
    from animatronic.tts import synthesizer
    synthesize = synthesizer(request.tts)   # imported here, before any thread competes for the GIL
    tmp = tempfile.mkdtemp(prefix="animatronic-say-")
    wav_path = os.path.join(tmp, "say.wav")
    # Synthesis (a Festival subprocess, ~0.3 s) starts first and runs while the heavy imports,
    # the robot file, the bus and the approach to neutral happen: the first frame then follows
    # the request by little more than the synthesis itself. Its module is imported above, so the
    # thread reaches the subprocess within a few ms instead of competing with numpy's import.
    outcome: dict[str, object] = {}
    # The synthesis is waited for on an Event, never with Thread.join: a Ctrl-C or SIGTERM that
    # interrupts a join marks the thread finished while it still runs (CPython gh-90882, before
    # 3.13), and the next join returns at once: the interpreter then exited under a running
    # Festival, whose temporary directory was removed beneath it (a traceback after the error line).
    synthesised = threading.Event()

    def synth() -> None:
        try:
            outcome["input"] = resolve(request, synthesize=synthesize, audio_path=wav_path)
        except BaseException as e:  # re-raised in the main thread
            outcome["error"] = e
        finally:
            synthesised.set()

    # The shaping stage's solver takes longer to import than anything else before the first frame:
    # a worker process forked now (before any thread starts) imports it on the other core.
    from animatronic.shaping.worker import ShapingWorker
    worker = ShapingWorker() if args.shaping == "on" else None
    try:
        threading.Thread(target=synth, name="tts", daemon=True).start()
        try:
            return _speak(args, request, started, synthesised, outcome, wav_path, worker)
        finally:
            try:
                synthesised.wait()  # never leave the synthesiser running behind us
            finally:                # (even when a second Ctrl-C cuts that wait short)
                shutil.rmtree(tmp, ignore_errors=True)
    finally:
        if worker is not None:
            worker.close()


def _speak(args: argparse.Namespace, request: "Request", started: float, synthesised: threading.Event,
           outcome: dict[str, object], wav_path: str, worker: "ShapingWorker | None") -> int:
    from animatronic.pipeline import plan_input
    from animatronic.resolver import check_fallback, load_params, load_robot
    from animatronic.stream.audio import AudioPlayer
    from animatronic.stream.report import report, write_plot
    from animatronic.stream.session import RobotSession
    from animatronic.simbus import open_robot_bus
    from calib.transmission import Calibration

    params = load_params(request)
    check_fallback(request, params)
    robot = load_robot(args.robot, params.channels)
    cal = Calibration(robot, channels=params.channels)
    with RobotSession(robot, cal, opener=open_robot_bus, port=args.port, trace_path=args.trace,
                      sim_faults=args.sim_faults) as session:
        sim = session.sim      # on --port sim: its trace shows what the servos achieved (--plot)
        synthesised.wait()     # connected, servos at neutral: now the speech
        if "error" in outcome:
            raise outcome["error"]  # type: ignore[misc]
        got = outcome["input"]
        segments = got.segments
        # The player (aplay) starts opening the sound device while the plan is computed.
        player = AudioPlayer(got.audio, enabled=not args.no_audio)
        try:
            utterance = plan_input(got, robot, cal, shaping=args.shaping == "on",
                                   shaper=None if worker is None else worker.shape, params=params)
            write_outputs(args, utterance, params, robot, segments, wav_path)   # before anything moves
            result = session.stream(utterance.motion, player=player)
        finally:
            player.stop()
    report(result, started, sys.stderr.write)
    if args.plot:
        write_plot(args.plot, utterance, cal, robot, params, result,
                   sim.trace_rows() if sim is not None else None)
    return 0


def write_outputs(args: argparse.Namespace, utterance, params, robot, segments, wav_path: str) -> None:
    """--fap (and OUT.wav beside it), --wav and --timings, all or none: each is a temporary file
    until every one is written (one ExitStack of `fileio` atomic outputs), so an error writing
    any of them leaves what every output path points at as it was."""
    from animatronic.timings import xlabel
    with open(wav_path, "rb") as f:
        speech = f.read()
    with contextlib.ExitStack() as outputs:
        if args.fap:
            from animatronic import options
            from animatronic.fap.convert import wav_beside
            fap = options.fap_text(args, utterance.plan, params, robot)
            outputs.enter_context(_output(args.fap, "--fap")).write(fap)
            outputs.enter_context(_output(wav_beside(args.fap), "--fap (its audio)", "wb")).write(speech)
        if args.wav:
            outputs.enter_context(_output(args.wav, "--wav", "wb")).write(speech)
        if args.timings:
            xlabel.write(list(segments), outputs.enter_context(_output(args.timings, "--timings")))


@contextlib.contextmanager
def _output(path: str, option: str, mode: str = "w") -> Iterator[IO]:
    """`fileio.atomic_write`, with a failure (a full disk, a device that refuses) named by its option.

    Each output is written as soon as it is entered, so the failing write is the innermost
    context's: it names itself, and the outer ones see a ConfigError and discard their files."""
    from animatronic.errors import ConfigError
    from animatronic.fileio import atomic_write
    try:
        with atomic_write(path, mode) as f:
            yield f
    except OSError as e:
        raise ConfigError(f"{option} {path}: cannot write: {e.strerror or e}") from None
