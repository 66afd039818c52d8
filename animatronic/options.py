"""The command-line pieces several commands share (`commands/` holds only the commands):

- `add_input_arguments`: the options of the inputs a command takes, as the resolver declares them
  (animatronic.resolver), so an input takes the same options on every command;
- `add_robot_argument`, `add_shaping_argument`: `--robot` (default the shipped head) and `--shaping`;
- `check_outputs`: every output path checked writable before anything is read, synthesised or moves;
- the FAP output options `plan` and `say` share: declaring them, checking them, the FAPU in force
  and the FAP text.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from typing import Any

FPS_HELP = "FAP frame rate, a whole number (default 25, what every FAP player assumes)"
ROBOT_HELP = "robot file (default: the shipped five-servo Dynamixel head)"


def add_input_arguments(p: argparse.ArgumentParser, kinds: Sequence[str], skip: Sequence[str] = ()) -> None:
    """Every option the input kinds `kinds` take (animatronic.resolver.OPTIONS), except `skip`."""
    from animatronic.resolver import add_arguments
    add_arguments(p, kinds, skip)


def add_robot_argument(p: argparse.ArgumentParser, help: str = ROBOT_HELP) -> None:
    p.add_argument("--robot", metavar="ROBOT.yaml", help=help)


def add_shaping_argument(p: argparse.ArgumentParser) -> None:
    from animatronic.pipeline import SHAPING_CHOICES
    p.add_argument("--shaping", choices=SHAPING_CHOICES, default="on",
                   help="on: servo-aware goals, so the lips close on the robot (default); "
                        "off: stream the calibrated plan as it is")


def check_outputs(args: argparse.Namespace, options: Sequence[str]) -> None:
    """Refuse an output path that cannot be written before anything is synthesised or moves.

    Outputs are written atomically beside their target (animatronic.fileio), so what matters is a
    writable directory and a target that is not a directory. `options` are argparse dests
    (`trace`, `plot`, ...; the flag is `--` + the dest).
    """
    from animatronic.errors import ConfigError
    from animatronic.fileio import plot_format, probe, writes_in_place
    if "plot" in options and getattr(args, "plot", None):
        plot_format(args.plot)
    for option in options:
        path = getattr(args, option, None)
        if not path or writes_in_place(path):     # `-`, a device, a FIFO: written into as it is
            continue
        target = os.path.realpath(path)            # a symlink: the file it points to is replaced
        flag = "--" + option.replace("_", "-")
        directory = os.path.dirname(target)
        if os.path.isdir(target):
            raise ConfigError(f"{flag} {path}: is a directory")
        if not os.path.isdir(directory) or not os.access(directory, os.W_OK | os.X_OK):
            raise ConfigError(f"{flag} {path}: no writable directory {directory}")
        probe(path, flag)


# ---- FAP output ---------------------------------------------------------------------------
def add_fap_arguments(p: argparse.ArgumentParser) -> None:
    """`--fap OUT.fap --fps N`, and the face's units and lower-lip mode it is written in."""
    from animatronic.resolver import OPTIONS
    p.add_argument("--fap", metavar="OUT.fap", help="also write the plan as an MPEG-4 FAP file")
    p.add_argument("--fps", type=int, default=None, metavar="N", help=FPS_HELP)
    OPTIONS["fapu"].add_to(p)
    OPTIONS["fap_lower_lip"].add_to(p)


def check_fap(args: argparse.Namespace, wav_beside: bool = False) -> None:
    """Refuse bad FAP options before any work (the --fapu text, --fps, the output path, and with
    `wav_beside` the OUT.wav that `say` writes next to OUT.fap)."""
    from animatronic.errors import ConfigError
    from animatronic.fileio import check_writable
    if getattr(args, "fps", None) is not None:
        if not getattr(args, "fap", None):
            raise ConfigError("--fps: only with --fap")
        # Imported only here: the converter pulls in scipy.signal (seconds before say's first frame).
        from animatronic.fap.convert import MAX_FPS
        if not 1 <= args.fps <= MAX_FPS:
            raise ConfigError(f"--fps: {args.fps} must be a whole number from 1 to {MAX_FPS}")
    if getattr(args, "fapu", None):
        from animatronic.fap.fapu import parse_fapu_option
        parse_fapu_option(args.fapu)
    if getattr(args, "fap", None):
        if args.fap == "-" and (wav_beside or getattr(args, "output", None) == "-"):
            raise ConfigError("--fap -: " + ("say writes OUT.wav beside the FAP file: give it a file name"
                                             if wav_beside else "-o - already writes the CSV to stdout"))
        check_writable(args.fap, "--fap")
        if wav_beside:
            from animatronic.fap.convert import wav_beside as beside
            check_writable(beside(args.fap), "--fap (its audio)")


def fapu(args: argparse.Namespace, *sources: Any):
    """The FAPU in force: defaults, then each source's `fapu` (params, robot) in order, then --fapu."""
    from animatronic.fap.fapu import FAPU, parse_fapu_option
    units = FAPU()
    for source in sources:
        if source is not None and getattr(source, "fapu", None):
            units = units.updated(source.fapu)
    return units.updated(parse_fapu_option(args.fapu)) if args.fapu else units


def fap_text(args: argparse.Namespace, traj, *sources: Any) -> str:
    """The --fap file's text (formatted before anything is written: no partial output on error)."""
    import sys
    from animatronic.fap.convert import DEFAULT_FPS, fap_text as make, name_for
    fps = args.fps or DEFAULT_FPS
    if fps != DEFAULT_FPS:
        sys.stderr.write(f"note: --fap at {fps} fps: GRETA (Java) plays every FAP file at 25 fps\n")
    return make(traj, name_for(args.fap), fps, fapu(args, *sources), args.fap_lower_lip)
