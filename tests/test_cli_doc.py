"""docs/cli.md's example files are files the commands accept, and its command list is the CLI's:
the examples are cut out of the page and loaded by the same loaders the commands use."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from animatronic.cli import COMMANDS
from animatronic.engine.params import load_params
from calib.robot import load_robot
from firmware_sim.scenario import load_scenario

PAGE = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"```yaml\n(.*?)```", PAGE, flags=re.S)


def example(first_line: str) -> str:
    hits = [b for b in BLOCKS if b.lstrip().startswith(first_line)]
    assert len(hits) == 1, f"docs/cli.md: one YAML example starting {first_line!r}, found {len(hits)}"
    return hits[0]


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_every_command_has_its_section_and_row():
    for name in COMMANDS:
        assert re.search(rf"^## {re.escape(name)}$", PAGE, flags=re.M), f"no '## {name}' section"
        assert f"| [`{name}`](#{name}) |" in PAGE, f"no row for {name} in the command table"


def test_parameter_file_example_loads(tmp_path):
    ps = load_params(write(tmp_path, "params.yaml", example("# A two-phone excerpt")))
    assert ps.phonemes == ("#", "a", "p") and ps.silence == "#"
    assert ps.resolve_label("pau") == "#" and ps.closure_kind("p") == "bilabial"


def test_robot_file_example_loads(tmp_path):
    robot = load_robot(write(tmp_path, "robot.yaml", example("name:")))
    jaw = robot.servos["jaw"]
    assert jaw.limits == (1990, 2600) and jaw.neutral == 2048 and jaw.dynamics.lag_s == pytest.approx(0.015)


def test_scenario_example_loads(tmp_path):
    scenario = load_scenario(write(tmp_path, "scenario.yaml", example("kind:")))
    assert len(scenario.servos) == 2 and len(scenario.events) == 4


def section(command: str) -> str:
    """docs/cli.md's `## command` section, up to the next `## `."""
    match = re.search(rf"^## {command}\n(.*?)(?=^## )", PAGE, flags=re.S | re.M)
    assert match, f"docs/cli.md has no section '## {command}'"
    return match.group(1)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_option_of_a_command_is_in_its_section(command):
    """Each option `--help` lists appears in the command's section of docs/cli.md (serve's
    --shaping was missing there)."""
    import argparse

    from animatronic.cli import build_parser
    parser = build_parser(command)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    text = section(command)
    named = lambda o: re.search(re.escape(o) + r"(?![\w-])", text)  # noqa: E731
    missing = [a.option_strings[-1] for a in sub._actions
               if a.option_strings and "--help" not in a.option_strings
               and not any(named(o) for o in a.option_strings)]
    assert not missing, f"docs/cli.md ## {command} does not mention {missing}"
