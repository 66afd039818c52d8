"""`animatronic serve --robot R.yaml [--port P] [--listen HOST:PORT | --socket PATH]`: a head that
stays on, speaking the JSON-lines protocol (docs/cli.md) on stdin/stdout and optionally on a
loopback TCP port or a Unix socket.

The head is opened and homed once (`ready` on stderr), then serves until `quit`, the end of stdin
(when it is the only way in), SIGINT, SIGTERM or SIGHUP; it always ends at neutral with torque as
the robot file says and the bus closed. Exit 0 (quit, end of input), 1 if the head was left
faulted, 130/143/129 on SIGINT/SIGTERM/SIGHUP, 2 for bad options.
"""

from __future__ import annotations

import argparse

HELP = "a head that stays on: speak requests from stdin, a local port or a socket"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from animatronic import options
    from animatronic.resolver import OPTIONS
    options.add_robot_argument(p)
    p.add_argument("--port", metavar="PORT|sim", help="serial port, or 'sim' (default: the robot file's)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--listen", metavar="[HOST:]PORT",
                       help="also serve on this TCP address (default host 127.0.0.1; 0: any free port)")
    where.add_argument("--socket", metavar="PATH", help="also serve on this Unix socket (mode 0600)")
    p.add_argument("--allow-remote", action="store_true",
                   help="let --listen bind an address that is not loopback (a security risk)")
    for name in ("lang", "tts", "params"):     # the defaults of every request (a request's own win)
        OPTIONS[name].add_to(p)
    p.add_argument("--no-audio", action="store_true", help="never play audio (same clock)")
    options.add_shaping_argument(p)
    p.add_argument("--trace", metavar="TRACE.csv", help="record every value the servos received")
    p.add_argument("--sim-faults", metavar="SPEC", help="faults to inject with --port sim (docs/cli.md, sim)")


def run(args: argparse.Namespace) -> int:
    import asyncio
    import sys

    from animatronic import options
    from animatronic.head import Head
    from animatronic.serve.server import Server, bind, parse_listen

    options.check_outputs(args, ("trace",))
    listen = parse_listen(args.listen, args.allow_remote) if args.listen is not None else None
    # The port is bound before the head is opened: one that is taken is refused before any servo
    # moves (the server then serves on this very socket).
    sock = bind(listen) if listen is not None else None
    if args.socket is not None:
        from animatronic.serve.server import remove_stale_socket
        remove_stale_socket(args.socket)       # one another server listens on: refused now too
    try:
        head = Head.open(args.robot, args.port, lang=args.lang, params=args.params, tts=args.tts,
                         audio=not args.no_audio, shaping=args.shaping == "on", trace=args.trace,
                         sim_faults=args.sim_faults)
    except BaseException:
        if sock is not None:
            sock.close()
        raise
    try:
        async def main() -> None:
            await Server(head, asyncio.get_running_loop()).run(listen, args.socket, sock=sock)
        asyncio.run(main())
    finally:
        # Ctrl-C, SIGTERM and SIGHUP arrive here as KeyboardInterrupt (animatronic.signals):
        # neutral, torque as configured, bus closed; the CLI then exits 130/143/129.
        head.close()
    if head.faulted:
        sys.stderr.write(f"error: {head.status['fault']}\n")
        return 1
    return 0
