"""A fitting corpus on disk (docs/cli.md, "Fit corpus"): a folder of tokens.

Each token is `NAME.csv` (header `time_s,<channel>,...`, mm, as recorded) beside a timing file with
the same NAME in any format `animatronic.timings` reads (`NAME.lab`, `NAME.segs`, ...). The timing
file may cover more than the recording (a repetition cut from a running series keeps the whole
utterance's labels): the model runs over every label and is scored on the recorded frames only.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from animatronic.errors import ConfigError, TimingError
from animatronic.segments import Segment
from animatronic.trajectory import Trajectory, read_csv

#: Timing-file suffixes tried for a token, in this order, when several exist.
TIMING_SUFFIXES = (".lab", ".segs", ".rec", ".pho", ".TextGrid", ".textgrid", ".json", ".tsv", ".txt")


@dataclass(frozen=True)
class Token:
    """One recorded utterance (or repetition) with its phone timings."""

    name: str
    recording: Trajectory
    segments: tuple[Segment, ...]
    timing_path: Path

    @property
    def item(self) -> str:
        """The name without its trailing repetition number: `apa_3` -> `apa` (tokens of one item)."""
        return item_of(self.name)


def item_of(name: str) -> str:
    stripped = re.sub(r"[_\-.]?\d+$", "", name)
    return stripped or name


def load_corpus(directory: str | os.PathLike[str]) -> list[Token]:
    """Every token of a corpus folder, sorted by name; a ConfigError/TimingError naming the file on faults."""
    from animatronic.timings import read_timings

    root = Path(directory)
    if not root.is_dir():
        raise ConfigError(f"{root}: not a corpus folder (expected NAME.csv + NAME.lab files)")
    tokens = []
    for csv_path in sorted(root.glob("*.csv")):
        if csv_path.name.startswith("."):
            continue
        timing = _timing_file(csv_path)
        recording = read_csv(csv_path)
        segments = read_timings(timing)
        if recording.times[-1] < segments[0].start or recording.times[0] > segments[-1].end:
            raise TimingError(f"{csv_path}: the recording ({recording.times[0]:.3f}..{recording.times[-1]:.3f} s) "
                              f"lies outside its timings {timing.name}")
        tokens.append(Token(csv_path.stem, recording, tuple(segments), timing))
    if not tokens:
        raise ConfigError(f"{root}: no tokens (NAME.csv beside NAME.lab or another timing file)")
    return tokens


def _timing_file(csv_path: Path) -> Path:
    for suffix in TIMING_SUFFIXES:
        candidate = csv_path.with_suffix(suffix)
        if candidate.is_file():
            return candidate
    raise ConfigError(f"{csv_path}: no timing file beside it ({csv_path.stem}.lab, .segs, ...)")


def common_channels(tokens: Sequence[Token]) -> tuple[str, ...]:
    """Channels every token records, in the first token's order."""
    shared = set(tokens[0].recording.channels)
    for t in tokens[1:]:
        shared &= set(t.recording.channels)
    return tuple(ch for ch in tokens[0].recording.channels if ch in shared)


def holdout_split(tokens: Sequence[Token], k: int) -> tuple[list[int], list[int]]:
    """(fit, held-out) token indices: K repetitions of every item held out, evenly spread.

    An item is the set of tokens whose names differ only in a trailing repetition number. An item
    with a single token (one sentence) is never held out; every item with repetitions must keep at
    least one of them for the fit, so K >= its number of repetitions is an error, and so is a
    K > 0 that holds nothing out because no item has repetitions.
    """
    if k < 0:
        raise ConfigError(f"--holdout: must be 0 or more, got {k}")
    items: dict[str, list[int]] = {}
    for i, t in enumerate(tokens):
        items.setdefault(t.item, []).append(i)
    if k == 0:
        return list(range(len(tokens))), []
    repeated = {item: members for item, members in items.items() if len(members) > 1}
    if not repeated:
        raise ConfigError(f"--holdout: {k} repetitions asked for, but no item of the corpus has more than "
                          f"one token (repetitions are named like apa_1, apa_2, ...)")
    short = [(item, len(m)) for item, m in repeated.items() if len(m) <= k]
    if short:
        item, n = min(short, key=lambda x: x[1])
        raise ConfigError(f"--holdout: {k} repetitions held out, but item '{item}' has only {n} "
                          f"(at least one must stay in the fit: --holdout {n - 1} at most)")
    held: list[int] = []
    for members in repeated.values():
        n = len(members)
        # Positions (j + 1) * n / (k + 1): spread over the series, never the first repetition.
        held += [members[(j + 1) * n // (k + 1)] for j in range(k)]
    held_set = set(held)
    return [i for i in range(len(tokens)) if i not in held_set], sorted(held_set)
