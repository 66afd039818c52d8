"""`animatronic stream TRAJ.csv|FILE.fap|TIMINGS [--robot ROBOT.yaml]`: play a plan, FAP file or timings.

A trajectory CSV (header `time_s,...`, as `animatronic plan` writes it) is streamed as it is; its
channels must include every channel the robot's servos are driven by. A FAP file (`.fap`, or a
first line `2.1 NAME FPS NFRAMES`) becomes the six channels in mm by the inverse of the export's
mapping (animatronic.fap), in the robot file's FAPU unless `--fapu`. Any other file is read as a
timing file and planned first (with `--params` or the shipped set for `--lang`), at the robot's rate.
Inputs are read by animatronic.resolver (the options each kind takes are declared there); without
`--robot` the shipped five-servo Dynamixel head is used, as by `say` and `serve`.
"""

from __future__ import annotations

import argparse
import sys
import time

HELP = "play a planned trajectory, a timing file or a recording on a robot"
KINDS = ("fap", "trajectory", "audio", "words", "timings")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from animatronic import options
    p.add_argument("input", metavar="TRAJ.csv|FILE.fap|TIMINGS", help="trajectory CSV, FAP file, timing file, word timing file, or a recording "
                   "with --text (aligned, then played)")
    options.add_input_arguments(p, KINDS)
    options.add_robot_argument(p)
    p.add_argument("--port", metavar="PORT|sim", help="serial port, or 'sim' (default: the robot file's)")
    p.add_argument("--trace", metavar="TRACE.csv", help="record every value the servos received")
    p.add_argument("--sim-faults", metavar="SPEC", help="faults to inject with --port sim (docs/cli.md)")
    p.add_argument("--no-audio", action="store_true", help="do not play the wav (same clock)")
    p.add_argument("--plot", metavar="OUT.png", help="plot plan, goals, predicted and (on sim) achieved motion, closures marked")
    options.add_shaping_argument(p)


def run(args: argparse.Namespace) -> int:
    started = time.monotonic()
    from animatronic import options
    from animatronic.paths import default_robot
    from animatronic.pipeline import plan_input
    from animatronic.resolver import Request, resolve
    from animatronic.stream.report import report, write_plot
    from animatronic.stream.session import RobotSession
    from animatronic.simbus import open_robot_bus
    from calib.transmission import Calibration

    options.check_outputs(args, ("trace", "plot"))
    options.check_fap(args)
    # The robot is loaded against the channels the input drives: the parameter set's for timings,
    # the FAP channels (and its face units decode the file), a trajectory CSV's own.
    got = resolve(Request.from_args(args, args.input, KINDS, robot=args.robot or str(default_robot())))
    robot = got.robot
    assert robot is not None
    cal = Calibration(robot, channels=got.channels)
    # A planned CSV carries no phones: shaped for the servos' dynamics, with no closures.
    utterance = plan_input(got, robot, cal, args.shaping == "on")
    with RobotSession(robot, cal, opener=open_robot_bus, port=args.port, trace_path=args.trace,
                      sim_faults=args.sim_faults) as session:
        sim = session.sim      # on --port sim: its trace shows what the servos achieved (--plot)
        result = session.stream(utterance.motion, wav=got.audio, audio=not args.no_audio)
    report(result, started, sys.stderr.write)
    if args.plot:
        write_plot(args.plot, utterance, cal, robot, got.params, result,
                   sim.trace_rows() if sim is not None else None)
    return 0
