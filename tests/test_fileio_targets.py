"""Outputs never destroy what they point at (docs/cli.md): a regular file is replaced atomically, a
symlink keeps being a link to the file that gets the output, a character device and a FIFO are
written into (not replaced by a file), and `-` is stdout. Through the CLI, as users point it."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from animatronic.fileio import atomic_path, atomic_write, check_writable

PAPA = Path(__file__).resolve().parents[1] / "docs" / "papa.segs"
HEADER = "time_s,ULO,LLO,ULP,LLP,LW,JO"


def plan(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "animatronic", "plan", str(PAPA), *args],
                          capture_output=True, text=True, timeout=120)


def test_a_character_device_stays_a_device(tmp_path):
    """The issue's reproduction: `mknod -m 666 fakenull c 1 3; plan ... -o fakenull`."""
    fake = tmp_path / "fakenull"
    try:
        os.mknod(fake, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except PermissionError:
        pytest.skip("mknod needs root (CAP_MKNOD)")
    for option in ("-o", "--plot"):
        proc = plan(option, str(fake), *(["-o", os.devnull] if option == "--plot" else []))
        assert proc.returncode == 0, proc.stderr
        assert stat.S_ISCHR(os.stat(fake).st_mode), option
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fakenull"]      # no temporary files


def test_a_fifo_stays_a_fifo_and_its_reader_gets_the_output(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    proc = plan("-o", str(fifo))
    reader.join(timeout=30)
    assert proc.returncode == 0, proc.stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert got and got[0].decode().splitlines()[0] == HEADER
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]


def test_a_symlink_stays_a_link_and_the_file_it_points_to_gets_the_output(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "papa.csv"
    target.write_text("old\n")
    link = tmp_path / "papa.csv"
    link.symlink_to(target)
    proc = plan("-o", str(link))
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text().splitlines()[0] == HEADER
    assert sorted(p.name for p in (tmp_path / "real").iterdir()) == ["papa.csv"]
    # A link to a file not made yet: made where the link points.
    dangling = tmp_path / "new.csv"
    dangling.symlink_to(tmp_path / "real" / "new.csv")
    assert plan("-o", str(dangling)).returncode == 0
    assert dangling.is_symlink() and (tmp_path / "real" / "new.csv").read_text().startswith(HEADER)


def test_a_symlink_to_a_device_writes_into_the_device(tmp_path):
    link = tmp_path / "out"
    link.symlink_to(os.devnull)              # as /dev/stdout -> /proc/self/fd/1 is
    proc = plan("-o", str(link))
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and stat.S_ISCHR(os.stat(os.devnull).st_mode)


def test_dash_is_stdout_for_name_writers_too(capfdbinary):
    with atomic_path("-") as tmp:            # matplotlib-style: a file name to write to
        tmp.write_bytes(b"\x89PNG\r\n\x1a\n...")
    with atomic_write("-") as f:
        f.write("time_s\n")
    assert capfdbinary.readouterr().out == b"\x89PNG\r\n\x1a\n...time_s\n"
    proc = subprocess.run([sys.executable, "-m", "animatronic", "plan", str(PAPA), "--plot", "-",
                           "-o", os.devnull], capture_output=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout[:8] == b"\x89PNG\r\n\x1a\n" and not Path("-").exists()


def test_a_regular_file_is_still_replaced_whole_or_not_at_all(tmp_path):
    out = tmp_path / "out.csv"
    out.write_text("old\n")
    with pytest.raises(RuntimeError):
        with atomic_write(out) as f:
            f.write("half")
            raise RuntimeError("fails half-way")
    assert out.read_text() == "old\n"
    inode = os.stat(out).st_ino
    assert plan("-o", str(out)).returncode == 0
    assert out.read_text().startswith(HEADER) and os.stat(out).st_ino != inode     # renamed in
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_check_writable_looks_where_a_link_points(tmp_path):
    from animatronic.errors import ConfigError
    link = tmp_path / "out.csv"
    link.symlink_to(tmp_path / "missing" / "out.csv")
    with pytest.raises(ConfigError, match="does not exist"):
        check_writable(link, "-o")
    check_writable(os.devnull, "-o")
    check_writable("-", "-o")


def test_say_writes_its_trace_into_a_device(tmp_path):
    """The trace of `say` (the simulator's) into /dev/null: accepted though /dev is not a folder
    one may write files into, and the device stays a device."""
    proc = subprocess.run([sys.executable, "-m", "animatronic", "say", "Ciao.", "--no-audio",
                           "--trace", os.devnull, "--timings", os.devnull], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)


@pytest.mark.parametrize("suffix, magic", [(".svg", b"<?xml"), (".pdf", b"%PDF"), (".jpg", b"\xff\xd8\xff"),
                                           (".png", b"\x89PNG")])
def test_a_plot_is_written_in_the_format_its_extension_names(tmp_path, suffix, magic):
    """A regression: `plan --plot x.svg` wrote PNG bytes under that name."""
    out = tmp_path / f"papa{suffix}"
    proc = plan("--plot", str(out), "-o", os.devnull)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:len(magic)] == magic


def test_a_plot_extension_matplotlib_cannot_write_and_compare_without_plot_are_refused(tmp_path):
    proc = plan("--plot", str(tmp_path / "papa.txt"))
    assert proc.returncode == 2 and proc.stderr.startswith(f"error: --plot {tmp_path / 'papa.txt'}: "
                                                           "matplotlib cannot write .txt")
    proc = plan("--compare", "cohen-massaro")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == "error: --compare cohen-massaro: only with --plot (it draws that model " \
                          "dashed beside the plan)\n" and proc.stdout == ""
    assert list(tmp_path.iterdir()) == []
