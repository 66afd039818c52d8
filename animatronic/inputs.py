"""Input files read once: `-` (stdin), pipes, FIFOs and `/dev/stdin` as well as regular files.

Readers decide a file's format from its content (a trajectory CSV's header, a FAP header, a
timing format) and then parse it, which reads it twice; a pipe gives its bytes only once, so the
second read would see nothing (`expected a header` about a header that was there). Everything
that reads an input file therefore goes through `read_bytes`, which keeps the bytes of anything
that is not a regular file for the rest of the process, so each later read sees the same content.
Regular files are read afresh each time (they can be read again, and may change on disk).
"""

from __future__ import annotations

import os
import stat
import sys

from animatronic.errors import ConfigError, TimingError

STDIN = "-"

# Bytes of inputs that cannot be read twice, by the name they were given as.
_buffered: dict[str, bytes] = {}
PIPE_LIMIT = 2**30   # the largest input any reader accepts (a trajectory CSV)


def read_bytes(path: str | os.PathLike[str], limit: int) -> bytes:
    """Up to `limit` + 1 bytes of the input (so the caller can tell it is too large).

    A pipe is read up to `PIPE_LIMIT` + 1 bytes whatever `limit` is, so that a reader asking for
    more after one that asked for less (a header sniff, then a trajectory CSV) sees it all."""
    name = os.fspath(path)
    if name in _buffered:
        return _buffered[name]
    try:
        if name == STDIN:
            data = sys.stdin.buffer.read(max(limit, PIPE_LIMIT) + 1)
        else:
            with open(name, "rb") as f:
                if stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                    return f.read(limit + 1)
                data = f.read(max(limit, PIPE_LIMIT) + 1)
    except OSError as e:
        raise TimingError(f"{name}: cannot read: {e.strerror or e}") from None
    _buffered[name] = data
    return data


#: The names stdin goes by: each reads the same one stream.
STDIN_NAMES = (STDIN, "/dev/stdin", "/dev/fd/0", "/proc/self/fd/0")


def check_one_stdin(inputs: dict[str, str | None]) -> None:
    """Refuse two inputs read from stdin (`{"INPUT": "-", "--text-file": "-"}`): there is one
    stream, so the second would see the first's bytes (a recording read as its text: "not UTF-8")
    or nothing at all."""
    piped = [what for what, name in inputs.items() if isinstance(name, str) and name in STDIN_NAMES]
    if len(piped) > 1:
        raise ConfigError(f"{' and '.join(piped)}: both read stdin, which is one stream: give all but "
                          "one of them as files")
