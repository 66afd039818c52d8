"""One list of supported servo models (calib.models), used by robot files, `sim --help`, the README
and the simulator alike (a regression: XM430-W210-T was simulated and documented but refused)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from calib import models
from calib.robot import load_robot
from firmware_sim.control_tables import MODELS as SIM_DYNAMIXEL
from firmware_sim.hobby import HOBBY_MODELS as SIM_HOBBY

ROOT = Path(__file__).resolve().parents[1]


def test_the_simulator_simulates_exactly_the_supported_models() -> None:
    assert set(models.models_for("dynamixel")) == set(SIM_DYNAMIXEL)
    assert set(models.models_for("maestro")) == set(models.models_for("ssc32")) == set(SIM_HOBBY)


def test_model_numbers_agree_with_the_simulated_control_tables() -> None:
    from firmware_sim.control_tables import items
    for name in models.models_for("dynamixel"):
        number = models.lookup("dynamixel", name).model_number
        assert items(name)["Model Number"].default == number
        assert models.by_model_number(number) == name


@pytest.mark.parametrize("name", models.models_for("dynamixel"))
def test_every_dynamixel_model_is_accepted_in_a_robot_file(tmp_path: Path, name: str) -> None:
    protocol = models.lookup("dynamixel", name).protocols[0]
    top = 1023 if protocol == 1 else 4095
    path = tmp_path / "r.yaml"
    path.write_text(f"bus: {{kind: dynamixel, protocol: {protocol}}}\nservos:\n  jaw:\n    id: 1\n"
                    f"    model: {name}\n    drive: {{JO: 1.0}}\n    calibration: [[0, 500], [10, 700]]\n"
                    f"    limits: [0, {top}]\n")
    assert load_robot(path).servos["jaw"].model == name


def _listed(text: str) -> set[str]:
    return set(re.findall(r"\b(?:XL|XM|AX)[0-9A-Z-]*[0-9A-Z]\b", text))


def test_sim_help_and_readme_list_exactly_the_supported_models() -> None:
    supported = set(models.models_for("dynamixel"))
    helptext = subprocess.run([sys.executable, "-m", "animatronic", "sim", "--help"], capture_output=True,
                              text=True, check=True).stdout
    helptext = re.sub(r"-\n\s+", "-", helptext)          # argparse wraps at hyphens
    assert _listed(" ".join(helptext.split())) == supported
    for name in models.models_for("maestro"):
        assert name in helptext
    readme = (ROOT / "README.md").read_text()
    sim_paragraph = readme[readme.index("serves Dynamixel Protocol"):][:400]
    assert _listed(sim_paragraph) == supported
    for name in models.models_for("maestro"):
        assert f"`{name}`" in sim_paragraph
