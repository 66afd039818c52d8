"""docs/calibrate.md's screenshot of `animatronic calibrate`: a real session on a pseudo-terminal, keys typed
as a user would (arrow keys as escape sequences), the screen kept by a minimal terminal model, then
saved as text and drawn as a PNG (matplotlib, monospace).

    python -m animatronic.calibrate.termshot docs/calibrate-screenshot      # writes .txt and .png

The terminal model understands what the tool writes: printable text, CR, LF, backspace and
`ESC [ K` (erase to end of line); other escape sequences are dropped. (tmux capture-pane would do
the same job where tmux can start; this keeps the screenshot reproducible where it cannot.)
"""

from __future__ import annotations

import os
import pty
import re
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_CSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def render(raw: str, width: int = 120) -> list[str]:
    """The screen lines a terminal shows after `raw` (scrollback included)."""
    lines: list[list[str]] = [[]]
    col = 0
    i = 0
    while i < len(raw):
        ch = raw[i]
        if ch == "\x1b":
            m = _CSI.match(raw, i)
            if m:
                if m.group().endswith("K"):
                    del lines[-1][col:]
                i = m.end()
                continue
            i += 1
            continue
        if ch == "\r":
            col = 0
        elif ch == "\n":
            lines.append([])
            col = 0
        elif ch == "\b":
            col = max(0, col - 1)
        elif ch.isprintable():
            if col >= width:                    # wrap like a terminal
                lines.append([])
                col = 0
            line = lines[-1]
            if col < len(line):
                line[col] = ch
            else:
                line.extend(" " * (col - len(line)))
                line.append(ch)
            col += 1
        i += 1
    return ["".join(line).rstrip() for line in lines]


def to_png(lines: list[str], path: str | os.PathLike[str], title: str = "") -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from animatronic.fileio import atomic_path

    cols = max(80, max((len(ln) for ln in lines), default=0))
    char_w, line_h = 0.0835, 0.175                   # inches per character / line at 10 pt
    fig = plt.figure(figsize=(cols * char_w + 0.4, len(lines) * line_h + 0.5), facecolor="#1e1e1e")
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    top = 1 - 0.25 / (len(lines) * line_h + 0.5)
    step = line_h / (len(lines) * line_h + 0.5)
    for k, line in enumerate(lines):
        colour = "#9cdcfe" if line.startswith("==") else "#ffd580" if "refused" in line else "#d4d4d4"
        if line.lstrip().startswith(("$ ",)):
            colour = "#b5cea8"
        ax.text(0.2 / (cols * char_w + 0.4), top - k * step, line, family="monospace", fontsize=10,
                color=colour, va="top", ha="left")
    if title:
        fig.suptitle(title, color="#888888", fontsize=8, y=0.999)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, facecolor=fig.get_facecolor(), format="png")
    plt.close(fig)


class _Pty:
    def __init__(self, argv: list[str], cwd: str, cols: int = 120, rows: int = 50) -> None:
        import fcntl
        import struct
        import termios
        self.master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
        self.proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, cwd=cwd, close_fds=True)
        os.close(slave)
        self.raw = ""

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            ready, _, _ = select.select([self.master], [], [], left)
            if ready:
                try:
                    self.raw += os.read(self.master, 4096).decode("utf-8", "replace")
                except OSError:
                    return

    def wait_for(self, text: str, timeout: float = 30.0) -> None:
        end = time.monotonic() + timeout
        while text not in self.raw and time.monotonic() < end:
            self.pump(0.05)

    def keys(self, *seqs: str, gap: float = 0.12) -> None:
        for s in seqs:
            os.write(self.master, s.encode())
            self.pump(gap)


UP, DOWN, RIGHT, LEFT, ENTER = "\x1b[A", "\x1b[B", "\x1b[C", "\x1b[D", "\r"


def record_calibrate_demo() -> list[str]:
    """Run `animatronic calibrate --port sim --servo jaw` on a copy of the shipped head and type."""
    from animatronic.paths import shipped
    work = tempfile.mkdtemp(prefix="calshot-")
    try:
        shutil.copy(shipped("robots", "dynamixel-head.yaml"), Path(work) / "my-head.yaml")
        cmd = "animatronic calibrate --robot my-head.yaml --port sim --servo jaw --plot jaw.png"
        term = _Pty([sys.executable, "-m", "animatronic", *cmd.split()[1:]], cwd=work)
        term.raw = f"$ {cmd}\r\n"
        term.wait_for("Move the jaw by hand")
        term.pump(4.0)                                    # the simulated hand sweeps the jaw
        term.keys(ENTER, gap=0.6)                         # travel recorded
        term.keys(ENTER, gap=0.6)                         # proposed limits accepted
        term.keys(RIGHT, RIGHT, ENTER)                    # rest pose
        term.keys(*[UP] * 6, ENTER, "8", ENTER)           # 8 mm, typed
        term.keys(*[UP] * 5, "1", "2", ".", "5", ENTER)   # a number key starts the entry directly
        term.keys(*[UP] * 2, ENTER, "9", ENTER)           # a mistake: the curve would turn back
        term.keys(*[UP] * 3, ENTER, "1", "8", ENTER)
        term.keys("d", gap=0.5)
        term.wait_for("Enter: measure")
        term.keys(ENTER, gap=0.5)                         # the jaw steps by itself: dynamics
        term.wait_for("Enter: save them", timeout=30)
        term.keys(ENTER, gap=0.5)
        term.wait_for("plot: jaw.png", timeout=30)
        term.pump(0.5)
        term.proc.wait(timeout=30)
        os.close(term.master)
        return render(term.raw)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    stem = Path((argv or sys.argv[1:] or ["docs/calibrate-screenshot"])[0])
    lines = record_calibrate_demo()
    while lines and not lines[-1]:
        lines.pop()
    stem.parent.mkdir(parents=True, exist_ok=True)
    from animatronic.fileio import atomic_write
    with atomic_write(stem.with_suffix(".txt")) as f:
        f.write("\n".join(lines) + "\n")
    to_png(lines, stem.with_suffix(".png"))
    print(f"{stem.with_suffix('.txt')}\n{stem.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
