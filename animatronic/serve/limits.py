"""What one client may ask of a head, so that no client can stall or exhaust it for the others.

Each limit has a command-line option and a name that the refusal's `error` event carries (the
protocol's own word, e.g. `max_text`), so a client's log says which limit it met. The defaults
are sized for a real head: a reply of several paragraphs, a few minutes of inline audio, a handful
of robots' brains connected at once.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, fields

from animatronic.errors import ConfigError


@dataclass(frozen=True)
class Limits:
    #: bytes in one request line (inline audio is base64 in a line: ~4/3 of the audio's bytes)
    max_line: int = 16 << 20
    #: characters of text in one `say` or `play`
    max_text: int = 20_000
    #: bytes of audio (decoded from base64) in one `play`
    max_audio: int = 10 << 20
    #: utterances one connection may have waiting (queued, not yet speaking; stdin, the
    #: operator's own pipe, is not limited)
    max_queued: int = 16
    #: connections at once (stdin is not counted)
    max_clients: int = 8
    #: seconds a connection may stay silent before it is closed (0: never)
    idle_timeout: float = 300.0
    #: seconds a connection has to say `hello` when a token is required
    hello_timeout: float = 10.0


#: option -> (field, help)
OPTIONS = {
    "--max-line": ("max_line", "longest request line in bytes"),
    "--max-text": ("max_text", "longest text of one request in characters"),
    "--max-audio": ("max_audio", "largest inline audio (audio_base64) in bytes, decoded"),
    "--max-queued": ("max_queued", "utterances one client may have queued"),
    "--max-clients": ("max_clients", "connections served at once"),
    "--idle-timeout": ("idle_timeout", "close a connection silent this many seconds (0: never)"),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    defaults = Limits()
    group = p.add_argument_group("limits (per client; each refusal is an error event naming it)")
    for option, (name, text) in OPTIONS.items():
        value = getattr(defaults, name)
        group.add_argument(option, dest=f"limit_{name}", metavar="N", default=None,
                           type=type(value), help=f"{text} (default {shown(value)})")


def shown(value: float) -> str:
    """A default as a user would type it: 16777216, not %g's 1.67772e+07 (which argparse's own
    int() refuses); whole numbers of MiB say so beside it."""
    if isinstance(value, int) and value >= 1 << 20 and value % (1 << 20) == 0:
        return f"{value}: {value >> 20} MiB"
    return f"{value:g}"


def from_args(args: argparse.Namespace) -> Limits:
    chosen = {}
    for option, (name, _) in OPTIONS.items():
        value = getattr(args, f"limit_{name}", None)
        if value is None:
            continue
        if not value >= (0 if name == "idle_timeout" else 1) or value != value:
            raise ConfigError(f"{option}: {value:g} is not a valid limit "
                              f"({'0 or more' if name == 'idle_timeout' else '1 or more'})")
        chosen[name] = value
    return Limits(**chosen)


def names() -> tuple[str, ...]:
    return tuple(f.name for f in fields(Limits))
