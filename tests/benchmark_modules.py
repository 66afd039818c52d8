"""Tests that use a benchmark's own pieces (its cases, its scoring) load them from benchmarks/
here, and ask here whether espeak-ng's library is installed.

The benchmarks are scripts, not a package: each is loaded from its file, under its own name in
sys.modules (a dataclass it defines looks its module up there)."""

from __future__ import annotations

import ctypes
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def load_benchmark(name: str) -> ModuleType:
    """benchmarks/NAME.py, loaded afresh (a test may change a benchmark's settings)."""
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[spec.name]
        raise
    return module


def have_espeak() -> bool:
    """Whether espeak-ng's shared library loads (the tests that speak through it skip if not)."""
    from animatronic.tts import espeak
    try:
        ctypes.CDLL(espeak.LIBRARY)
        return True
    except OSError:
        return False
