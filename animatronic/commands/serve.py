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
                   help="accepted for older scripts: a non-loopback --listen needs a token anyway")
    p.add_argument("--token-file", metavar="FILE",
                   help="the shared secret every connection's hello must carry (else "
                        "$ANIMATRONIC_SERVE_TOKEN); required for a non-loopback --listen")
    p.add_argument("--tls-cert", metavar="CERT.pem", help="serve --listen over TLS with this certificate")
    p.add_argument("--tls-key", metavar="KEY.pem", help="the certificate's private key")
    from animatronic.serve import limits
    limits.add_arguments(p)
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
    from animatronic import signals
    from animatronic.errors import ConfigError
    from animatronic.serve import access, limits
    from animatronic.serve.server import Server, bind, parse_listen

    options.check_outputs(args, ("trace",))
    token = access.load_token(args.token_file, warn=sys.stderr.write)
    if args.allow_remote and token is None:
        raise ConfigError("--allow-remote: a listener others can reach needs a token "
                          f"(--token-file FILE, or ${access.TOKEN_ENV})")
    tls = access.tls_context(args.tls_cert, args.tls_key)
    if tls is not None and args.listen is None:
        raise ConfigError("--tls-cert: TLS is for --listen (a --socket stays on this machine)")
    bounds = limits.from_args(args)
    listen = parse_listen(args.listen, token is not None) if args.listen is not None else None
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
    signalled: list[int] = []
    try:
        async def main() -> None:
            server = Server(head, asyncio.get_running_loop(), token=token, tls=tls, limits=bounds)
            try:
                await server.run(listen, args.socket, sock=sock)
            finally:
                if server.signalled is not None:
                    signalled.append(server.signalled)
        asyncio.run(main())
    finally:
        # Ctrl-C, SIGTERM and SIGHUP arrive here as KeyboardInterrupt (animatronic.signals):
        # neutral, torque as configured, bus closed; the CLI then exits 130/143/129.
        head.close()
    if signalled:
        # The clients were told and the head is at rest: exit as the signal says (130/143/129).
        raise signals.interrupt_for(signalled[0])
    if head.faulted:
        sys.stderr.write(f"error: {head.status['fault']}\n")
        return 1
    return 0
