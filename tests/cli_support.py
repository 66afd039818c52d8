"""Tests that run the command line in the test's own process: `main(argv)`, and what it wrote."""

from __future__ import annotations

from animatronic.cli import main


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """The exit status of `animatronic ARGV`, and its stdout and stderr (pytest's `capsys`)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err
