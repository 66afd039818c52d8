"""`python -m animatronic` runs the same CLI as the `animatronic` console script."""

from animatronic.cli import run_module

raise SystemExit(run_module())
