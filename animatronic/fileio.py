"""Output that never destroys what it points at: every output option of every command goes here.

- A regular file (or a new one) is replaced atomically: written to a temporary file beside it and
  renamed into place, so an error half-way never leaves a half-written file (docs/cli.md promises it
  for every output).
- A symlink is followed: the file it points to is replaced (atomically, beside it) and the link
  stays a link (`-o /dev/stdout` is not turned into a file).
- A character device, FIFO or socket (`/dev/null`, a named pipe) is written straight into:
  renaming a file onto it would replace the device node (as root: `/dev/null` became a file).
- `-` is stdout: the output is made in a temporary file, then copied to stdout whole.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from animatronic.errors import ConfigError

STDOUT = "-"


def _umask_mode() -> int:
    """The mode a plain open() would give a new file (mkstemp makes them 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", encoding: str | None = "utf-8",
                 newline: str | None = "") -> Iterator[IO]:
    """Open the output `path` as `atomic_path` says (a temporary file renamed onto a regular
    target on success, else deleted; a device or FIFO directly; `-`: stdout)."""
    with atomic_path(path) as tmp:
        if "b" in mode:
            f = open(tmp, mode)
        else:
            f = open(tmp, mode, encoding=encoding, newline=newline)
        with f:
            yield f


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a path to write the output to, for writers that want a file name (e.g. matplotlib).

    A regular target (through any symlinks): a temporary file beside it, renamed onto it on
    success, else deleted. A device or FIFO: the path itself. `-`: a temporary file copied to
    stdout on success.
    """
    if str(path) == STDOUT:
        fd, tmp = tempfile.mkstemp(prefix="animatronic-stdout-")
        os.close(fd)
        try:
            yield Path(tmp)
            _copy_to_stdout(tmp)
        finally:
            os.unlink(tmp)
        return
    if writes_in_place(path):
        yield Path(path)
        return
    target = Path(os.path.realpath(path))     # through symlinks: the link itself stays
    try:
        fd, tmp = _mkstemp(target, f".{target.stem}.", target.suffix or ".tmp")
    except OSError as e:
        # Named by the user's path, not the temporary name beside it that could not be made.
        raise OSError(e.errno, e.strerror, os.fspath(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        try:
            _commit(tmp, target)
        except OSError as e:
            raise OSError(e.errno, e.strerror, os.fspath(path)) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def writes_in_place(path: str | os.PathLike[str]) -> bool:
    """Whether `path` is written straight into rather than replaced: `-`, or (through symlinks)
    something that exists and is neither a regular file nor a folder (a device, a FIFO)."""
    if str(path) == STDOUT:
        return True
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _copy_to_stdout(tmp: str) -> None:
    sys.stdout.flush()
    out = getattr(sys.stdout, "buffer", None)
    with open(tmp, "rb") as src:
        if out is None:                       # a text-only stdout (an embedding program)
            sys.stdout.write(src.read().decode("utf-8"))
        else:
            shutil.copyfileobj(src, out)
            out.flush()


def check_writable(path: str | os.PathLike[str], option: str) -> None:
    """Refuse, before any work, an output path that cannot be written: a folder, or a missing one
    (where a symlink points, for a link)."""
    if writes_in_place(path):
        return
    target = Path(os.path.realpath(path))
    if target.is_dir():
        raise ConfigError(f"{option} {path}: is a folder, not a file")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"{option} {path}: folder {parent} does not exist")
    probe(path, option)


def check_not_input(path: str | os.PathLike[str], option: str, inputs: dict[str, str | None]) -> None:
    """Refuse an output that is one of the command's input files (through links too): a failed
    run leaves it as it was, a good one would replace the input with what was made from it."""
    if writes_in_place(path) or not os.path.exists(path):
        return
    for what, name in inputs.items():
        if name is None or writes_in_place(name):
            continue
        try:
            same = os.path.samefile(path, name)
        except OSError:
            continue
        if same:
            raise ConfigError(f"{option} {os.fspath(path)}: is {what}: writing it would replace the input")


def probe(path: str | os.PathLike[str], option: str) -> None:
    """Make and remove the temporary file an atomic write of `path` would make: the one check that
    holds where permission bits do not tell (root, read-only mounts, /sys, /proc). A ConfigError
    naming `option` and the user's path, never the temporary name."""
    if writes_in_place(path):
        return
    target = Path(os.path.realpath(path))
    try:
        fd, tmp = _mkstemp(target, f".{target.stem}.", target.suffix or ".tmp")
    except OSError as e:
        raise ConfigError(f"{option} {os.fspath(path)}: cannot write there: {e.strerror or e}") from None
    os.close(fd)
    os.unlink(tmp)


def plot_format(path: str | os.PathLike[str], option: str = "--plot") -> str:
    """The image format a plot path's extension names (any matplotlib writes: png, svg, pdf,
    jpg...); PNG where there is none (`-`, /dev/null); an extension matplotlib cannot write is
    refused, so `x.svg` never holds PNG bytes."""
    from matplotlib.backend_bases import FigureCanvasBase
    suffix = os.path.splitext(os.fspath(path))[1].lstrip(".").lower()
    if str(path) == STDOUT or not suffix:
        return "png"
    formats = FigureCanvasBase.get_supported_filetypes()
    if suffix not in formats:
        raise ConfigError(f"{option} {os.fspath(path)}: matplotlib cannot write .{suffix} "
                          f"(it writes {', '.join('.' + f for f in sorted(formats))})")
    return suffix


# OSError passes through: callers name the option in their message, and the CLI turns any
# OSError that still reaches it into one `error:` line.
def _mkstemp(target: Path, prefix: str, suffix: str) -> tuple[int, str]:
    directory = target.parent if str(target.parent) else Path(".")
    return tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=directory)


def _commit(tmp: str, target: Path) -> None:
    os.chmod(tmp, _umask_mode())
    os.replace(tmp, target)
