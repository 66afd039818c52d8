"""`animatronic plan TIMINGS`: timings to articulatory trajectories (docs/cli.md, plan), CSV and plot.

With `--robot R.yaml` the output is the robot's predicted motion instead: the plan shaped for the
robot's servos (`--shaping on|off`), mapped back to the channels in mm as the servos are predicted
to move them; the plot shows plan, goals and prediction with the closure phones marked.
"""

from __future__ import annotations

import argparse

HELP = "timings to articulatory trajectories (CSV, plot)"
KINDS = ("audio", "words", "timings")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from animatronic import options
    p.add_argument("timings", metavar="TIMINGS", help="a timing/label file (format auto-detected), a word timing file "
                   "(ElevenLabs, Whisper, CSV words) or a recording with --text")
    options.add_input_arguments(p, KINDS, skip=("wav",))
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="frames per second (default 100)")
    p.add_argument("--model", choices=("cosi", "cohen-massaro"), help="override the parameter file's model")
    p.add_argument("-o", "--output", metavar="OUT.csv", help="CSV output (default: stdout, unless --fap)")
    p.add_argument("--plot", metavar="OUT.png", help="draw the channels and the lip aperture")
    p.add_argument("--compare", choices=("cosi", "cohen-massaro"), metavar="MODEL",
                   help="with --plot: overlay the same file run as MODEL, dashed")
    options.add_fap_arguments(p)
    p.add_argument("--robot", metavar="ROBOT.yaml",
                   help="write and plot the motion this robot's servos are predicted to make (mm)")
    p.add_argument("--shaping", choices=("on", "off"), default="on",
                   help="with --robot: servo-aware goals (default) or the calibrated plan as is")


def run(args: argparse.Namespace) -> int:
    from animatronic.engine.model import plan
    import contextlib
    import sys

    from animatronic import options
    from animatronic.fileio import atomic_path, atomic_write, check_writable, plot_format
    from animatronic.resolver import Request, resolve
    from animatronic.trajectory import format_csv

    for option, path in (("-o", args.output), ("--plot", args.plot)):
        if path and path != "-":
            check_writable(path, option)
    if args.plot:
        plot_format(args.plot)               # refused before any work, not after it
    elif args.compare:
        from animatronic.errors import ConfigError
        raise ConfigError(f"--compare {args.compare}: only with --plot (it draws that model dashed "
                          "beside the plan)")
    options.check_fap(args)
    got = resolve(Request.from_args(args, args.timings, KINDS))
    params, segments = got.params, got.segments
    traj = plan(segments, params, rate=args.rate, fallback=args.fallback)
    if args.robot:
        for option, value in (("--compare", args.compare), ("--fap", args.fap)):
            if value:
                from animatronic.errors import ConfigError
                raise ConfigError(f"{option}: works on the plan, not with --robot")
        return _on_robot(args, params, segments, traj)
    text = format_csv(traj)  # formatted before anything is written: no partial output on error
    fap = options.fap_text(args, traj, params) if args.fap else None
    with contextlib.ExitStack() as outputs:
        # Both outputs are written to temporary files and renamed only when both succeeded.
        if args.plot:
            from animatronic.engine.plot import plot_trajectory
            others = {}
            if args.compare:
                others[args.compare] = plan(segments, params.with_model(args.compare), rate=args.rate,
                                            fallback=args.fallback)
            title = f"{args.timings}: {params.model}" + (f" (dashed: {args.compare})" if args.compare else "")
            plot_trajectory(traj, segments, outputs.enter_context(atomic_path(args.plot)), title=title,
                            others=others, image_format=plot_format(args.plot))
        if fap is not None:
            outputs.enter_context(atomic_write(args.fap)).write(fap)
        if args.output and args.output != "-":
            outputs.enter_context(atomic_write(args.output)).write(text)
        elif args.output == "-" or not args.fap:
            sys.stdout.write(text)
    return 0


def _on_robot(args: argparse.Namespace, params, segments, traj) -> int:
    """The predicted motion of `args.robot` for the plan: CSV (mm) and the plot of plan, goals and
    prediction."""
    import contextlib
    import sys

    from animatronic.fileio import atomic_path, atomic_write, plot_format
    from animatronic.pipeline import shape_plan
    from animatronic.shaping.achieved import units_to_mm
    from animatronic.trajectory import format_csv
    from calib.robot import load_robot
    from calib.transmission import Calibration

    robot = load_robot(args.robot, channels=params.channels)
    cal = Calibration(robot, channels=params.channels)
    motion = shape_plan(traj, segments, params, robot, cal, args.shaping == "on").motion
    predicted = motion.predicted_mm()
    text = format_csv(predicted)
    with contextlib.ExitStack() as outputs:
        if args.plot:
            from animatronic.shaping.plot import plot_motion
            goals = units_to_mm(cal, motion.times, motion.goals.astype(float))
            plot_motion(outputs.enter_context(atomic_path(args.plot)), motion.planned_mm(), segments, params,
                        goals=goals, predicted=predicted,
                        title=f"{args.timings} on {robot.name}, shaping {args.shaping}",
                        image_format=plot_format(args.plot))
        if args.output and args.output != "-":
            outputs.enter_context(atomic_write(args.output)).write(text)
        else:
            sys.stdout.write(text)
    return 0
