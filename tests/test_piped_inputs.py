"""Inputs that arrive through a pipe (`-`, `/dev/stdin`, a FIFO) are read once and then detected
from their content: the readers that sniff a file's format first and parse it second must see the
same bytes both times (a pipe cannot be read twice)."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from animatronic.resolver import is_trajectory_csv
from animatronic.fap.convert import looks_like_fap, read_fap_trajectory
from animatronic.timings import read_timings
from animatronic.trajectory import read_csv

REPO = Path(__file__).resolve().parents[1]
PAPA = REPO / "docs" / "papa.segs"
ROBOT = REPO / "config" / "robots" / "dynamixel-head.yaml"

needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")


def fifo_with(tmp_path: Path, data: bytes, name: str = "in") -> str:
    """A FIFO whose writer sends `data` once, from a thread, to whoever opens it first."""
    path = tmp_path / name
    os.mkfifo(path)

    def write() -> None:
        with open(path, "wb") as f:
            f.write(data)
        for _ in range(3):     # a reader opening it again gets EOF, as from a spent pipe, not a hang
            with open(path, "wb"):
                pass

    threading.Thread(target=write, daemon=True).start()
    return str(path)


def cli(*args: str, stdin: bytes) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "animatronic", *args], input=stdin,
                          capture_output=True, cwd=REPO, timeout=300)


@needs_fifo
def test_a_planned_csv_from_a_fifo_is_detected_then_read_whole(tmp_path):
    planned = cli("plan", str(PAPA), stdin=b"").stdout
    source = fifo_with(tmp_path, planned)
    assert is_trajectory_csv(source)          # reads the header...
    traj = read_csv(source)                   # ...and the reader still gets every line
    assert traj.values.shape == read_csv(_file(tmp_path, planned)).values.shape
    assert traj.channels[0] == "ULO" and len(traj.times) > 200


@needs_fifo
def test_timings_from_a_fifo_survive_the_trajectory_and_fap_sniffs(tmp_path):
    source = fifo_with(tmp_path, PAPA.read_bytes())
    assert not looks_like_fap(source) and not is_trajectory_csv(source)
    assert _phones(read_timings(source)) == _phones(read_timings(PAPA))


@needs_fifo
def test_a_fap_file_from_a_fifo_is_recognised_by_content_and_decoded(tmp_path):
    fap = tmp_path / "papa.fap"
    assert cli("plan", str(PAPA), "--fap", str(fap), stdin=b"").returncode == 0
    source = fifo_with(tmp_path, fap.read_bytes())
    assert looks_like_fap(source)
    np.testing.assert_array_equal(read_fap_trajectory(source).values, read_fap_trajectory(fap).values)


def test_plan_dash_reads_the_timings_on_stdin():
    expected = cli("plan", str(PAPA), stdin=b"")
    piped = cli("plan", "-", stdin=PAPA.read_bytes())
    assert piped.returncode == 0, piped.stderr.decode()
    assert piped.stdout == expected.stdout


@pytest.mark.parametrize("planned", [True, False], ids=["planned-csv", "timings"])
def test_stream_reads_a_pipe_on_dev_stdin(planned):
    data = cli("plan", str(PAPA), stdin=b"").stdout if planned else PAPA.read_bytes()
    r = cli("stream", "/dev/stdin", "--robot", str(ROBOT), "--port", "sim", "--no-audio", stdin=data)
    assert r.returncode == 0, r.stderr.decode()
    assert b"error" not in r.stderr


def _file(tmp_path: Path, data: bytes, name: str = "copy.csv") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _phones(segments) -> list[tuple[str, float, float]]:
    return [(s.label, s.start, s.end) for s in segments]
