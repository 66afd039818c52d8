"""README.md's examples, and those of the docs pages its walk-through moved to, are runnable as
written from the repository root: every file they write goes into `out/` (as the README says), and
every robot file they use ships with the repository or is made by an earlier example line (the pages
are read in the order below, as a newcomer following the README's links would)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: The README, then the pages its examples link to (docs/cli.md, the reference, shows placeholders).
PAGES = ["README.md"] + [f"docs/{name}.md" for name in
                         ("preview", "robot", "shaping", "head", "calibrate", "fap", "fit", "tts",
                          "performance")]
OUTPUT_OPTIONS = ("-o", "--trace", "--plot", "--wav", "--timings", "--report", "--video", "--fap")
COMMAND = re.compile(r"(?:^ {4}|`)((?:\./dev|animatronic|python3?|cp) [^`\n]*?)(?:`|  #|$)", re.M)


def commands() -> list[tuple[str, list[str]]]:
    """(FILE:LINE, words) of each example command: indented code lines and inline `code`."""
    found = []
    for page in PAGES:
        text = (REPO / page).read_text(encoding="utf-8")
        for m in COMMAND.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            found.append((f"{page}:{line}", shlex.split(m.group(1).split(" # ")[0], comments=False)))
    return found


def is_placeholder(value: str) -> bool:
    """OUT.csv, PNG, T.csv, R.yaml: the README naming a kind of file, not writing one."""
    return re.fullmatch(r"[A-Z_]+(\.[a-z0-9]+)?", value) is not None


def test_the_examples_are_found() -> None:
    assert len(commands()) > 30


def test_every_output_goes_into_out() -> None:
    wrong = []
    for line, words in commands():
        for option, value in zip(words, words[1:]):
            if option in OUTPUT_OPTIONS and not (value.startswith(("out/", "/dev/", "-")) or is_placeholder(value)):
                wrong.append(f"{line}: {option} {value}")
    assert not wrong, "examples writing outside out/:\n" + "\n".join(wrong)


def test_robot_files_exist_or_are_made_first() -> None:
    made: set[str] = set()
    unknown = []
    for line, words in commands():
        if words[0] == "cp":
            made.add(words[-1])
            continue
        robots = [v for o, v in zip(words, words[1:]) if o == "--robot"]
        if words[:2] in (["animatronic", "check"], ["./dev", "check"]) and len(words) > 2:
            robots.append(words[2])
        for robot in robots:
            if not (is_placeholder(robot) or (REPO / robot).is_file() or robot in made):
                unknown.append(f"{line}: {robot}")
    assert not unknown, "robot files used before an example makes them:\n" + "\n".join(unknown)
