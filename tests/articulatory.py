"""Where tests find the real-speech recordings (MOCHA-TIMIT, X-ray microbeam, Haskins), which never live here.

Their licences do not allow copying them into this repository, so they are looked up outside it:
`$ANIMATRONIC_ARTICULATORY` when set, else `../shared/data/articulatory` beside the repository
(the developers' checkout; for a `git worktree`, beside its main checkout), laid out as `mocha/fsew0_001.{ema,lab}`,
`xrmb/jw11_tp005.{txy,lab}` and `haskins/F01_B01_S01_R01_N.mat`.
Every test that reads them is decorated `@needs(...)` and finds them with `sample(...)`, and skips with a message that says where
to get them when they are absent; `test_standalone.py` fails any test that names such a path itself.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import pytest

REPO = Path(__file__).resolve().parents[1]
ENV = "ANIMATRONIC_ARTICULATORY"
F = TypeVar("F", bound=Callable[..., object])

WHERE_TO_GET = (
    "MOCHA-TIMIT (speaker fsew0) from the Centre for Speech Technology Research, Edinburgh "
    "(https://www.cstr.ed.ac.uk/research/projects/artic/mocha.html); the X-ray microbeam database "
    "(speaker jw11, task tp005) from the University of Wisconsin X-ray Microbeam project "
    "(https://ubeam.engr.wisc.edu/ubeam.html); the Haskins IEEE rate-comparison database (speaker F01, "
    "Haskins Laboratories); see docs/cli.md, 'Getting the recordings'")


def _main_checkout() -> Path:
    """The repository's main checkout: REPO itself, or for a `git worktree` the one it belongs to."""
    dot_git = REPO / ".git"
    if dot_git.is_file():          # a worktree: "gitdir: MAIN/.git/worktrees/NAME"
        gitdir = Path(dot_git.read_text(encoding="utf-8").partition("gitdir:")[2].strip())
        if gitdir.parent.name == "worktrees":
            return gitdir.parent.parent.parent
    return REPO


def root() -> Path:
    """The folder the recordings are looked up in (it may not exist)."""
    env = os.environ.get(ENV)
    if env:
        return Path(env)
    candidates = [checkout.parent / "shared" / "data" / "articulatory"
                  for checkout in dict.fromkeys((REPO, _main_checkout()))]
    return next((c for c in candidates if c.is_dir()), candidates[0])


def missing_reason(*relative: str) -> str:
    return (f"real-speech recordings not found ({', '.join(relative)} under {root()}; set ${ENV} "
            f"to their folder). They are research data not shipped with animatronic: {WHERE_TO_GET}")


def present(*relative: str) -> bool:
    return all((root() / r).is_file() for r in relative)


def needs(*relative: str) -> Callable[[F], F]:
    """Mark a test `articulatory` and skip it (saying where to get them) unless these recordings
    are present. The mark lets test_standalone.py run exactly these tests without the data."""
    def apply(test: F) -> F:
        test = pytest.mark.articulatory(test)
        return pytest.mark.skipif(not present(*relative), reason=missing_reason(*relative))(test)
    return apply


def sample(relative: str) -> Path:
    """The path of one recording; skips the calling test when it is absent."""
    if not present(relative):
        pytest.skip(missing_reason(relative))
    return root() / relative
