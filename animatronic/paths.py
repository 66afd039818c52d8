"""Where the shipped `config/` tree (parameter sets, example robots, phone-set maps) is found.

In a checkout or an editable install it is `config/` beside the packages; a wheel install puts a
copy under `<prefix>/share/animatronic/config` (pyproject's data-files).
"""

from __future__ import annotations

import sys
from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=1)
def config_dir() -> Path:
    here = Path(__file__).resolve().parent.parent / "config"
    if here.is_dir():
        return here
    installed = Path(sys.prefix) / "share" / "animatronic" / "config"
    if installed.is_dir():
        return installed
    raise FileNotFoundError("the shipped config/ directory is missing from this installation")


def shipped(*parts: str) -> Path:
    """A path inside the shipped config tree, e.g. `shipped("params", "it.yaml")`."""
    return config_dir().joinpath(*parts)


def default_robot() -> Path:
    """The robot file used when none is given: the shipped five-servo Dynamixel head."""
    return shipped("robots", "dynamixel-head.yaml")
