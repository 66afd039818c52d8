"""Who may speak to a head over a socket: the shared token, the `hello` handshake, TLS.

A listener that other machines can reach is only as safe as its secret: the token is read from a
file or the environment (never the command line, which `ps` shows to every user), compared in
constant time, and every wrong guess from one address waits longer than the one before, so that
guessing costs hours, not seconds. TLS (the standard library's `ssl`) keeps the token and the
speech off the wire in clear.
"""

from __future__ import annotations

import hmac
import os
import ssl
import stat
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from animatronic.errors import ConfigError

#: The environment variable read when no --token-file is given.
TOKEN_ENV = "ANIMATRONIC_SERVE_TOKEN"
#: Shorter tokens can be guessed: 16 characters of a random token are ~96 bits.
MIN_TOKEN_CHARS = 16
#: The first wrong token waits this long, each further one twice as long, up to MAX_DELAY_S.
FIRST_DELAY_S = 0.25
MAX_DELAY_S = 8.0
#: A failure older than this is forgotten (the count starts again).
FORGET_AFTER_S = 600.0


def load_token(path: str | None, environ: dict[str, str] | None = None,
               warn: Callable[[str], object] | None = None) -> str | None:
    """The token from `path` (--token-file) or from $ANIMATRONIC_SERVE_TOKEN; None if neither.

    The file holds the token on its first line (surrounding whitespace ignored). A file that
    others may read is named in a warning, as ssh does for its keys."""
    environ = os.environ if environ is None else environ
    if path is None:
        token = environ.get(TOKEN_ENV)
        if token is None:
            return None
        return _checked(token.strip(), f"${TOKEN_ENV}")
    try:
        with open(path, encoding="utf-8") as f:
            mode = os.fstat(f.fileno()).st_mode
            first = f.readline()
    except (OSError, UnicodeDecodeError) as e:
        reason = e.strerror if isinstance(e, OSError) and e.strerror else "not UTF-8 text"
        raise ConfigError(f"--token-file: {path}: {reason}") from None
    token = _checked(first.strip(), f"--token-file: {path}")
    if warn is not None and mode & (stat.S_IRWXG | stat.S_IRWXO):
        warn(f"warning: --token-file: {path} can be read by other users (chmod 600 {path})\n")
    return token


def _checked(token: str, where: str) -> str:
    if not token:
        raise ConfigError(f"{where}: the token is empty")
    if len(token) < MIN_TOKEN_CHARS:
        raise ConfigError(f"{where}: the token has {len(token)} characters, fewer than "
                          f"{MIN_TOKEN_CHARS}: make a random one, e.g. "
                          "python3 -c 'import secrets; print(secrets.token_urlsafe(32))'")
    if any(ord(c) < 0x20 or ord(c) == 0x7f for c in token):
        raise ConfigError(f"{where}: the token has control characters")
    return token


def token_matches(expected: str, given: object) -> bool:
    """Constant-time comparison: how long it takes says nothing about how much was right."""
    if not isinstance(given, str):
        return False
    return hmac.compare_digest(expected.encode("utf-8"), given.encode("utf-8"))


@dataclass
class FailureLog:
    """Wrong tokens per address. Each failure pushes the next answer to that address further
    out (FIRST_DELAY_S, doubling, at most MAX_DELAY_S each), and the waits add up, so that many
    connections at once guess no faster than one."""

    clock: Callable[[], float] = time.monotonic
    _seen: dict[str, tuple[int, float]] = field(default_factory=dict)   # address -> (count, next)

    def wait(self, address: str) -> float:
        """Seconds until a connection from `address` may try a token again (0: at once)."""
        count, ready_at = self._entry(address)
        return max(0.0, ready_at - self.clock()) if count else 0.0

    def failed(self, address: str) -> int:
        """Count one more failure; returns how many in a row (the first is 1)."""
        count, ready_at = self._entry(address)
        count += 1
        now = self.clock()
        self._seen[address] = (count, max(now, ready_at) + min(MAX_DELAY_S,
                                                               FIRST_DELAY_S * 2 ** (count - 1)))
        if len(self._seen) > 4096:          # a scan from many addresses must not grow memory
            oldest = min(self._seen, key=lambda a: self._seen[a][1])
            del self._seen[oldest]
        return count

    def succeeded(self, address: str) -> None:
        self._seen.pop(address, None)

    def _entry(self, address: str) -> tuple[int, float]:
        count, ready_at = self._seen.get(address, (0, 0.0))
        if count and self.clock() - ready_at > FORGET_AFTER_S:
            del self._seen[address]
            return 0, 0.0
        return count, ready_at


def tls_context(cert: str | None, key: str | None) -> ssl.SSLContext | None:
    """A server context from a PEM certificate (chain) and its key; None when neither is given."""
    if cert is None and key is None:
        return None
    if cert is None or key is None:
        raise ConfigError("--tls-cert and --tls-key: give both (the certificate and its key)")
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.minimum_version = ssl.TLSVersion.TLSv1_2
    try:
        context.load_cert_chain(cert, key)
    except FileNotFoundError as e:
        raise ConfigError(f"--tls-{'cert' if e.filename == cert else 'key'}: {e.filename}: "
                          "no such file") from None
    except (OSError, ssl.SSLError) as e:
        raise ConfigError(f"--tls-cert/--tls-key: {cert}, {key}: not a PEM certificate and its "
                          f"key ({getattr(e, 'reason', None) or e})") from None
    return context
