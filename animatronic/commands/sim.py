"""`animatronic sim` — the simulated servo bus as a real serial device (docs/cli.md, sim).

Prints exactly one line `port: /dev/pts/N` (flushed), serves until SIGINT, SIGTERM or SIGHUP, exits 0.
Then writes `--trace` (atomically) and `--plot` (commanded vs simulated position per servo).
"""

from __future__ import annotations

import argparse

HELP = "the simulated servo bus on a pseudo-terminal"


def _grouped(families: tuple, text) -> dict[str, list[str]]:
    """{text(family): the names of the families that give it}: help lines name families with the
    same default together ("1000000 for dynamixel, 115200 for maestro/ssc32")."""
    groups: dict[str, list[str]] = {}
    for f in families:
        groups.setdefault(text(f), []).append(f.name)
    return groups


def _model_help(families: tuple) -> str:
    def models(f) -> str:
        protocols = sorted({p for m in f.models for p in m.protocols})
        default = f.sim_model(None)
        others = "".join(f"; {f.sim_model(p)} with --protocol {p}" for p in protocols if f.sim_model(p) != default)
        return f"{', '.join(m.name for m in f.models)} on {{kinds}} (default {default}{others})"
    return "; ".join(t.format(kinds="/".join(k)) for t, k in _grouped(families, models).items())


def add_arguments(parser: argparse.ArgumentParser) -> None:
    import animatronic.families as families
    every = families.all_families()
    parser.add_argument("kind", nargs="?", choices=families.names(),
                        help="which firmware to simulate (default: the robot file's bus kind)")
    parser.add_argument("--robot", metavar="ROBOT.yaml", help="simulate the servos this robot file lists")
    parser.add_argument("--ids", metavar="1,2,3", help="servo ids (Maestro/SSC-32: channels)")
    # The one list of supported models (the families' records), as robot files accept them.
    parser.add_argument("--model", help=f"servo model: {_model_help(every)}")
    # Protocols are numbers (Dynamixel 1, 2) or names (Feetech sts, scs): a number stays a number.
    parser.add_argument("--protocol", type=_protocol,
                        choices=sorted({p for f in every for m in f.models for p in m.protocols}, key=str),
                        help="Dynamixel protocol 1 or 2, Feetech sts or scs (default: the model's)")
    bauds = ", ".join(f"{b} for {'/'.join(k)}" for b, k in _grouped(every, lambda f: str(f.sim_baud)).items())
    parser.add_argument("--baud", type=int, help=f"line rate for byte timing (default: {bauds})")
    parser.add_argument("--position", type=int, help="start position of every servo, device units")
    parser.add_argument("--trace", metavar="TRACE.csv", help="write everything the servos received")
    parser.add_argument("--faults", metavar="SPEC", help="e.g. seed=1,drop=0.05,unplug=2@3.5 (docs/cli.md)")
    parser.add_argument("--scenario", metavar="SCENARIO.yaml", help="servos, hard stops, hand pushes, faults")
    parser.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                        help="how often the trace samples present positions (default 100)")
    parser.add_argument("--plot", metavar="OUT.png", help="plot commanded vs simulated position per servo on exit")


def _protocol(text: str) -> int | str:
    return int(text) if text.strip().isdigit() else text.strip().lower()


def _parse_ids(text: str) -> list[int]:
    from animatronic.errors import ConfigError
    try:
        ids = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise ConfigError(f"--ids {text}: expected comma-separated integers, e.g. 1,2,3") from None
    if not ids:
        raise ConfigError(f"--ids {text!r}: no ids given, e.g. 1,2,3")
    return ids


def _specs(args: argparse.Namespace):
    """(kind, protocol, baud, specs, events, faults) from the robot file, scenario and options."""
    import animatronic.families as families
    from animatronic.errors import ConfigError
    from firmware_sim import SimServoSpec

    kind, protocol, baud, faults = args.kind, args.protocol, args.baud, args.faults
    specs: list[SimServoSpec] = []
    scenario = None
    if args.robot:
        from calib.robot import load_robot
        robot = load_robot(args.robot)
        if kind is not None and kind != robot.bus.kind:
            raise ConfigError(f"--robot {args.robot}: the robot's bus is {robot.bus.kind}, not {kind}")
        kind = robot.bus.kind
        protocol = protocol or robot.bus.protocol
        baud = (robot.bus.baud or None) if baud is None else baud   # 0: a bus with no line rate
        specs = [SimServoSpec(id=s.id, model=s.model, position=s.neutral) for s in robot.servos.values()]
    if args.scenario:
        from firmware_sim.scenario import load_scenario
        scenario = load_scenario(args.scenario, kind=kind)
        if kind is None:
            kind = scenario.kind
        elif scenario.kind is not None and scenario.kind != kind:
            raise ConfigError(f"{args.scenario}: kind: {scenario.kind} does not match the {kind} bus asked for")
        protocol = protocol or scenario.protocol
        baud = scenario.baud if baud is None else baud
        faults = faults if faults is not None else scenario.faults
        if scenario.servos:
            specs = scenario.servos
    if kind is None:
        names = families.names()
        raise ConfigError(f"sim: say which bus to simulate: {', '.join(names[:-1])} or {names[-1]} "
                          "(or give --robot)")
    family = families.get(kind)
    if args.protocol is not None and not any(m.protocols for m in family.models):
        # Said, not ignored: a user who typed it believes the bus is another one.
        raise ConfigError(f"--protocol {args.protocol}: a {kind} bus has no protocol "
                          "(only dynamixel and feetech have one)")
    if args.ids is not None or not specs:
        model = args.model or family.sim_model(protocol)
        specs = [SimServoSpec(id=i, model=model, position=args.position)
                 for i in (_parse_ids(args.ids) if args.ids is not None else [family.sim_id])]
    elif args.model or args.position is not None:
        specs = [SimServoSpec(id=s.id, model=args.model or s.model,
                              position=s.position if args.position is None else args.position,
                              hard_stops=s.hard_stops) for s in specs]
    events = []
    if scenario is not None:
        scenario.check_ids({s.id for s in specs}, args.scenario)
        events = scenario.timed_actions()
    return kind, protocol, baud, specs, events, faults


def run(args: argparse.Namespace) -> int:
    import signal
    import sys
    import threading

    from animatronic.errors import ConfigError, FaultError
    from animatronic.signals import STOP_SIGNALS
    from firmware_sim import start_sim
    from firmware_sim.trace import plot_trace

    if not (args.rate > 0 and args.rate != float("inf")):
        raise ConfigError(f"--rate {args.rate}: must be a finite number > 0")
    if args.plot:
        from animatronic.calibrate.plot import check_plot_path
        check_plot_path(args.plot)
    kind, protocol, baud, specs, events, faults = _specs(args)
    stop = threading.Event()
    # Every stop signal ends serving the same way: the trace and the plot are written, exit 0.
    # (A signal the parent ignores, SIGHUP under `nohup`, stays ignored.)
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in STOP_SIGNALS
                if signal.getsignal(sig) is not signal.SIG_IGN}
    try:
        try:
            sim = start_sim(kind=kind, servos=specs, protocol=protocol, baud=baud, faults=faults,
                            trace_path=args.trace, stream_rate_hz=args.rate, events=events,
                            infer_voice=True)
        except OSError as e:
            raise ConfigError(f"sim: cannot open a pseudo-terminal: {e.strerror}") from None
        try:
            sys.stdout.write(f"port: {sim.port}\n")
            sys.stdout.flush()
            while not stop.wait(0.2):
                if sim.error is not None:
                    break
        finally:
            sim.stop()
    finally:
        # Restored however serving ended (a kind refused at start too): a caller that runs the
        # command in its own process keeps its own handlers.
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if sim.error is not None:
        raise FaultError(f"sim: the simulator stopped: {sim.error}")
    if args.plot:
        plot_trace(sim.trace_rows(), args.plot, title=f"animatronic sim {kind}: commanded vs simulated")
    return 0
