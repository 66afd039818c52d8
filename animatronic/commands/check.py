"""`animatronic check ROBOT.yaml`: validate a robot file, print its servo table, optionally ping the bus.

    animatronic check ROBOT.yaml [--params P.yaml | --lang it|en] [--port PORT|sim [--scan]]

The drive channels are checked against the parameter set's channels (the shipped set for `--lang`
unless `--params` is given). With `--port`, every servo is pinged and its model number (and, on a
Dynamixel X-series bus, the position limits in its control table) compared with the file; any
mismatch is an error (exit 2) after the whole report is printed. `--scan` also lists every id of
the bus that answers, and its model (bus servos; a hobby controller answers for every channel).
Below the table: the mm each servo's limits leave, the smallest lip aperture, the largest jaw
opening and whether the lips can close; `warning:` lines (stderr, exit 0) only where something is
wrong or surprising.
"""

from __future__ import annotations

import argparse

HELP = "validate a robot file (and ping its servos)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", metavar="ROBOT.yaml", help="the robot file to check")
    p.add_argument("--params", metavar="PARAMS.yaml", help="parameter file whose channels the servos are driven by")
    from animatronic.languages import DEFAULT_LANGUAGE, LANGUAGES
    p.add_argument("--lang", default=DEFAULT_LANGUAGE, choices=LANGUAGES,
                   help=f"shipped parameter set (default {DEFAULT_LANGUAGE})")
    p.add_argument("--port", metavar="PORT|sim", help="also ping every servo on this port ('sim': the simulator)")
    p.add_argument("--scan", action="store_true",
                   help="with --port: also list every id on the bus that answers, and its model")


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from animatronic.errors import BusError, ConfigError
    from animatronic.engine.params import load_default_params, load_params
    import sys

    from calib.check import compare_with_bus, reach_report, robot_summary, servo_table
    from calib.robot import load_robot
    from calib.transmission import Calibration

    params = load_params(args.params) if args.params else load_default_params(args.lang)
    robot = load_robot(args.robot, channels=params.channels)
    cal = Calibration(robot)
    print(robot_summary(robot, args.port))
    print(servo_table(robot, cal))
    lines, warnings = reach_report(robot, cal)
    print("\n".join(lines))
    for text in warnings:
        print(f"warning: {text}", file=sys.stderr)
    if not args.port:
        if args.scan:
            raise ConfigError("--scan: needs --port (the bus to scan)")
        return 0
    import animatronic.families as families
    family = families.get(robot.bus.kind)

    from animatronic.bus import silence_hint
    from animatronic.calibrate.busio import open_robot_bus, read_position_limits
    bus_cfg = dataclasses.replace(robot.bus, port=args.port, port_from="--port")
    with open_robot_bus(robot, bus_cfg) as bus:
        ids = [s.id for s in robot.servos.values()]
        pings = bus.ping(ids)
        limits = read_position_limits(bus, robot, [i for i in ids if pings.get(i) is not None])
        # A hobby controller answers for every channel, servo or not: nothing to scan there.
        scannable = args.scan and any(m.model_number for m in family.models)
        scanned = bus.scan(range(family.ids.lo, family.ids.hi + 1)) if scannable else None
    if args.scan and scanned is None:
        print(f"\nscan: a {family.title} controller answers for every channel; it cannot tell "
              "which have a servo")
    if scanned is not None:
        named = ", ".join(f"{i} ({family.by_model_number(m) or (f'model number {m}' if m else 'answers')})"
                          for i, m in sorted(scanned.items()))
        print(f"\nscan of ids {family.ids.lo}-{family.ids.hi} on {args.port}: "
              + (f"{len(scanned)} answer: {named}" if scanned else "none answers"))
    findings = compare_with_bus(robot, pings, limits)
    print(f"\nbus {robot.bus.kind} on {args.port}:")
    for f in findings:
        print(f"  {'ok  ' if f.ok else 'FAIL'}  {f.servo}: {f.text}")
    bad = [f for f in findings if not f.ok]
    if bad:
        raise BusError(f"{args.robot}: servo '{bad[0].servo}': {bad[0].text}"
                       + (f" (and {len(bad) - 1} more)" if len(bad) > 1 else "")
                       + (silence_hint(bus_cfg) if all(pings.get(i) is None for i in ids) else ""))
    return 0
