"""The robot-file loader: the shipped examples load, and every invalid file is refused with an error
that names the file, the line, the servo and the key (docs/cli.md, Robot file)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from animatronic.errors import ConfigError
from animatronic.paths import shipped
from calib.robot import DEFAULT_CHANNELS, load_robot

CHANNELS = ("ULO", "LLO", "ULP", "LLP", "LW", "JO")

BASE = """\
name: t-head
bus:
  kind: dynamixel
  port: sim
  baud: 1000000
  protocol: 2
rate_hz: 100
lead_s: 0.06
servos:
  jaw:
    id: 1
    model: XL330-M288-T
    drive: {JO: 1.0}
    calibration:
      - [0.0, 2048]
      - [8.0, 2300]
      - [16.0, 2560]
    limits: [1990, 2600]
    neutral: 2048
    max_speed: 3000
  lower_lip:
    id: 3
    model: XL330-M288-T
    drive: {LLO: 1.0, JO: -1.0}
    calibration:
      - [-4.0, 1800]
      - [6.0, 2420]
    limits: [1760, 2460]
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "robot.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("name", ["dynamixel-head", "maestro-head", "ssc32-head"])
def test_shipped_examples_load(name: str) -> None:
    robot = load_robot(shipped("robots", f"{name}.yaml"), channels=CHANNELS)
    assert robot.bus.port == "sim"
    assert robot.bus.kind == name.split("-")[0]
    assert robot.channels == CHANNELS
    for s in robot.servos.values():
        assert s.limits[0] <= s.neutral <= s.limits[1]
        assert all(s.limits[0] <= u <= s.limits[1] for _, u in s.calibration)


def test_dynamixel_example_is_the_five_servo_head() -> None:
    robot = load_robot(shipped("robots", "dynamixel-head.yaml"))
    assert list(robot.servos) == ["jaw", "upper_lip", "lower_lip", "lip_corners", "protrusion"]
    # rides on the jaw: lower lip minus the jaw's share at the lip (half of JO, measured at the chin)
    assert robot.servos["lower_lip"].drive == {"LLO": 1.0, "JO": -0.5}
    assert not robot.servos["upper_lip"].increasing          # reversed servo: a decreasing curve
    assert robot.servos["jaw"].increasing


def test_fields_and_defaults(tmp_path: Path) -> None:
    robot = load_robot(write(tmp_path, BASE), channels=CHANNELS)
    assert robot.name == "t-head" and robot.rate_hz == 100.0 and robot.lead_s == 0.06
    assert robot.on_exit == "hold" and robot.neutral_speed == 400.0
    jaw = robot.servos["jaw"]
    assert (jaw.id, jaw.model, jaw.limits, jaw.neutral, jaw.max_speed) == (1, "XL330-M288-T", (1990, 2600), 2048, 3000.0)
    assert jaw.calibration == [(0.0, 2048), (8.0, 2300), (16.0, 2560)]
    # neutral defaults to the curve at 0 mm: 1800 + 4/10 * 620 = 2048
    assert robot.servos["lower_lip"].neutral == 2048
    assert robot.servos["lower_lip"].max_speed is None
    assert robot.path == tmp_path / "robot.yaml"
    # Without channels: docs/model.md's six
    assert load_robot(write(tmp_path, BASE)).channels == DEFAULT_CHANNELS


def test_bus_defaults(tmp_path: Path) -> None:
    text = BASE.replace("  port: sim\n  baud: 1000000\n  protocol: 2\n", "")
    robot = load_robot(write(tmp_path, text))
    assert (robot.bus.port, robot.bus.baud, robot.bus.protocol) == ("sim", 57600, 2)


# (what to replace, with what, substrings the one-line error must contain)
BAD = [
    ("      - [8.0, 2300]\n", "      - [8.0, 2000]\n", ["robot.yaml:17:", "servo 'jaw'", "calibration", "not strictly monotone at point 3 ([16, 2560])"]),
    ("      - [16.0, 2560]\n", "      - [8.0, 2560]\n", ["robot.yaml:17:", "servo 'jaw'", "calibration", "not strictly monotone at point 3 ([8, 2560])"]),
    ("    neutral: 2048\n", "    neutral: 2700\n", ["robot.yaml:19:", "servo 'jaw'", "neutral", "outside the limits"]),
    ("    limits: [1990, 2600]\n", "    limits: [1990, 4200]\n", ["servo 'jaw'", "limits", "XL330-M288-T can reach", "0..4095"]),
    ("    limits: [1990, 2600]\n", "    limits: [2600, 1990]\n", ["servo 'jaw'", "limits", "lo < hi"]),
    ("    id: 3\n", "    id: 1\n", ["servo 'lower_lip'", "id", "ID 1 is already used by servo 'jaw'"]),
    ("    drive: {JO: 1.0}\n", "    drive: {JAW: 1.0}\n", ["servo 'jaw'", "drive", "channel 'JAW' is not in the parameter set"]),
    ("  kind: dynamixel\n", "  kind: canbus\n", ["robot.yaml:3:", "bus: kind", "unknown bus kind 'canbus'"]),
    # A missing key is named on the line of the mapping that lacks it (it was the line of whichever
    # key came first in that mapping, `port:`), or on none at the top level (line 1 is `name:`).
    ("  kind: dynamixel\n", "", ["(one of: dynamixel", "robot.yaml:2: bus: missing key 'kind'"]),
    ("bus:\n  kind: dynamixel\n  port: sim\n  baud: 1000000\n  protocol: 2\n", "",
     ["robot.yaml: missing key 'bus'"]),
    (BASE[BASE.index("servos:"):], "", ["robot.yaml: missing key 'servos'"]),
    ("rate_hz: 100\n", "rate_hz: 0\n", ["robot.yaml:7:", "rate_hz", "positive"]),
    ("rate_hz: 100\n", "rate_hz: -5\n", ["rate_hz", "positive"]),
    # A rate no bus can stream (1e9 Hz made `plan --robot` and `say` hang, planning 10^9 frames a second).
    ("rate_hz: 100\n", "rate_hz: 1.0e+9\n", ["robot.yaml:7:", "rate_hz", "at most 1000"]),
    ("    neutral: 2048\n", "    neutal: 2048\n", ["robot.yaml:19:", "servo 'jaw'", "unknown key 'neutal'"]),
    ("lead_s: 0.06\n", "lead_s: 0.06\nrate: 5\n", ["unknown key 'rate'"]),
    ("  port: sim\n", "  port: sim\n  parity: N\n", ["unknown key 'parity'"]),
    ("    model: XL330-M288-T\n    drive: {JO", "    model: MG996R\n    drive: {JO", ["servo 'jaw'", "model", "unknown dynamixel servo model 'MG996R'"]),
    ("  protocol: 2\n", "  protocol: 1\n", ["servo 'jaw'", "model", "protocol 2"]),
    ("  protocol: 2\n", "  protocol: 3\n", ["bus: protocol", "1 or 2"]),
    ("  baud: 1000000\n", "  baud: 1234\n", ["bus: baud", "not a dynamixel baud rate"]),
    ("    id: 1\n", "    id: 300\n", ["servo 'jaw'", "id", "0..252"]),
    ("    calibration:\n      - [0.0, 2048]\n      - [8.0, 2300]\n      - [16.0, 2560]\n",
     "    calibration:\n      - [0.0, 2048]\n", ["servo 'jaw'", "calibration", "at least two"]),
    ("      - [8.0, 2300]\n", "      - [8.0, 2300.5]\n", ["servo 'jaw'", "calibration", "point 2 must be [mm, integer units]"]),
    ("      - [8.0, 2300]\n", "      - [.nan, 2300]\n", ["servo 'jaw'", "calibration", "point 2"]),
    ("    drive: {JO: 1.0}\n", "    drive: {JO: 0.0}\n", ["servo 'jaw'", "drive", "every weight is 0"]),
    ("    drive: {JO: 1.0}\n", "    drive: {JO: .inf}\n", ["servo 'jaw'", "drive", "finite"]),
    ("    max_speed: 3000\n", "    max_speed: -1\n", ["servo 'jaw'", "max_speed"]),
    ("    limits: [1760, 2460]\n", "", ["servo 'lower_lip'", "missing key 'limits'"]),
    ("lead_s: 0.06\n", "lead_s: 0.06\non_exit: drop\n", ["on_exit", "hold, release"]),
    ("  jaw:\n    id: 1\n", "  lower_lip:\n    id: 1\n", ["robot.yaml:", "duplicate key"]),
    ("  kind: dynamixel\n", "  kind: [dynamixel\n", ["robot.yaml:", "invalid YAML"]),
    # Values that would make the curve's slope or the drive mix overflow are typos, not faces.
    ("      - [8.0, 2300]\n", "      - [1.0e-320, 2300]\n", ["robot.yaml:16:", "servo 'jaw'", "calibration",
                                                            "points 1 and 2 are closer than"]),
    ("      - [16.0, 2560]\n", "      - [1.0e+308, 2560]\n", ["robot.yaml:17:", "servo 'jaw'", "calibration",
                                                             "point 3", "beyond +-1000 mm"]),
    ("    drive: {JO: 1.0}\n", "    drive: {JO: 1.0e+300}\n", ["servo 'jaw'", "drive", "within +-1000"]),
]


def test_limits_tighter_than_the_curve_are_accepted(tmp_path: Path) -> None:
    """The whole travel measured once, the limits narrowed later; the curve maps, the
    limits clamp, last. (Refused before: "point 2 ([8, 2300]) is outside the limits [2000, 2200]".)"""
    import numpy as np
    from calib.transmission import Calibration
    robot = load_robot(write(tmp_path, BASE.replace("limits: [1990, 2600]", "limits: [2000, 2200]")), channels=CHANNELS)
    assert robot.servos["jaw"].limits == (2000, 2200)
    assert robot.servos["jaw"].calibration == [(0.0, 2048), (8.0, 2300), (16.0, 2560)]
    cal = Calibration(robot)
    jo = np.array([0.0, 4.0, 6.0, 8.0, 16.0, 40.0])
    values = np.zeros((len(jo), len(CHANNELS)))
    values[:, CHANNELS.index("JO")] = jo
    # 4 mm is halfway up the first segment (2174); 6 mm would be 2237, clamped to 2200.
    assert cal.to_device(values)[:, 0].tolist() == [2048, 2174, 2200, 2200, 2200, 2200]


@pytest.mark.parametrize("old,new,expected", BAD, ids=[b[2][-1] for b in BAD])
def test_invalid_files_are_refused_naming_servo_and_key(tmp_path: Path, old: str, new: str,
                                                        expected: list[str]) -> None:
    assert old in BASE
    path = write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(ConfigError) as info:
        load_robot(path, channels=CHANNELS)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    for part in expected:
        assert part in message, (part, message)


def test_hobby_channels_and_units(tmp_path: Path) -> None:
    text = Path(shipped("robots", "maestro-head.yaml")).read_text()
    bad = text.replace("    limits: [5800, 7800]\n", "    limits: [1000, 7800]\n")
    with pytest.raises(ConfigError, match=r"servo 'jaw': limits: .*2000\.\.10000 quarter-µs"):
        load_robot(write(tmp_path, bad))
    bad = text.replace("    id: 3\n", "    id: 2\n")
    with pytest.raises(ConfigError, match=r"servo 'lip_corners': id: channel 2 is already used by servo 'lower_lip'"):
        load_robot(write(tmp_path, bad))
    bad = text.replace("  baud: 115200 ", "  protocol: 2\n  baud: 115200 ")
    with pytest.raises(ConfigError, match="only Dynamixel and Feetech buses have a protocol"):
        load_robot(write(tmp_path, bad))


def test_missing_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read robot file"):
        load_robot(tmp_path / "nope.yaml")


def test_cli_check_reports_one_line_and_exit_2(tmp_path: Path) -> None:
    path = write(tmp_path, BASE.replace("    neutral: 2048\n", "    neutral: 9999\n"))
    proc = subprocess.run([sys.executable, "-m", "animatronic", "check", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1
    assert "servo 'jaw': neutral" in proc.stderr and "Traceback" not in proc.stderr


PCA_HEAD = """\
name: pca
bus: {kind: pca9685, port: sim, pwm_hz: PWM}
servos:
  jaw:
    id: 0
    model: hobby
    drive: {JO: 1.0}
    calibration: [[0, 1000], [10, 2000]]
    limits: [1000, HI]
"""


def test_pca9685_limits_must_fit_in_the_pwm_period(tmp_path: Path) -> None:
    """A pulse longer than the PWM period cannot be generated: 1500 Hz is a 667 µs period (PRE_SCALE
    3 at 25 MHz: 4 x 4096 / 25 MHz = 655.36 µs, one count short of it 655.2 µs), so 1950 µs limits
    are refused on the limits' line, with the largest there is."""
    ok = load_robot(write(tmp_path, PCA_HEAD.replace("PWM", "50").replace("HI", "2000")))
    assert ok.servos["jaw"].limits == (1000, 2000)
    with pytest.raises(ConfigError) as e:
        load_robot(write(tmp_path, PCA_HEAD.replace("PWM", "1500").replace("HI", "1950")))
    assert ":9: servo 'jaw': limits:" in str(e.value) and "at most 655 µs" in str(e.value)
    lo = load_robot(write(tmp_path, PCA_HEAD.replace("PWM", "1500").replace("HI", "600").replace("[0, 1000]", "[0, 500]").replace("[1000, 600]", "[500, 600]")))
    assert lo.servos["jaw"].limits == (500, 600)


def test_pca9685_pwm_the_oscillator_cannot_give_is_refused_on_its_line(tmp_path: Path) -> None:
    text = PCA_HEAD.replace("pwm_hz: PWM", "pwm_hz: 1500, oscillator_hz: 5000000").replace("HI", "2000")
    with pytest.raises(ConfigError) as e:
        load_robot(write(tmp_path, text))
    assert ":2: bus: pwm_hz: 1500 Hz is outside what a PCA9685 at 5 MHz can generate (5-349 Hz)" in str(e.value)
