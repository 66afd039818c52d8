"""docs/fit/make_figures.py without the real-speech recordings: one `error:` line saying where to
get them, exit 2, no traceback, and the committed figures left as they are."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from articulatory import ENV

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "docs" / "fit" / "make_figures.py"
FIGURES = [REPO / "docs" / "fit" / name for name in ("xrmb-sa-series.png", "mocha-fsew0_001.png")]


def _run(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          env=env, timeout=300)


@pytest.mark.parametrize("how", ["env", "--data"])
def test_missing_recordings_is_one_error_line(tmp_path: Path, how: str) -> None:
    empty = tmp_path / "no-recordings"
    empty.mkdir()
    env = dict(os.environ, **{ENV: str(empty)}) if how == "env" else {k: v for k, v in os.environ.items() if k != ENV}
    args = [] if how == "env" else ["--data", str(empty)]
    before = {f: f.stat().st_mtime_ns for f in FIGURES if f.exists()}
    proc = _run(args, env)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert str(empty) in lines[0] and "mocha" in lines[0] and "Getting the recordings" in lines[0]
    assert proc.stdout == ""
    assert {f: f.stat().st_mtime_ns for f in FIGURES if f.exists()} == before


@pytest.mark.parametrize("script, output", [("make_lips_figure.py", "haskins-F01-held-out.png"),
                                            ("make_params_en.py", None)])
def test_other_scripts_without_recordings(tmp_path: Path, script: str, output: str | None) -> None:
    """The held-out figure and the English parameter writer: one error line, nothing rewritten."""
    empty = tmp_path / "no-recordings"
    empty.mkdir()
    target = REPO / "docs" / "fit" / output if output else REPO / "config" / "params" / "en.yaml"
    before = target.stat().st_mtime_ns if target.exists() else None
    proc = subprocess.run([sys.executable, str(REPO / "docs" / "fit" / script), "--data", str(empty)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and str(empty) in lines[0]
    assert "Traceback" not in proc.stderr
    assert (target.stat().st_mtime_ns if target.exists() else None) == before
