"""`animatronic check`: the servo table (drive, limits, mm at the limits) and the bus comparison."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from animatronic.paths import shipped
from calib.check import compare_with_bus, format_drive, servo_table
from calib.reach import head_reach
from calib.robot import load_robot
from calib.transmission import Calibration


def test_format_drive() -> None:
    assert format_drive({"JO": 1.0}) == "JO"
    assert format_drive({"LLO": 1.0, "JO": -1.0}) == "LLO-JO"
    assert format_drive({"ULP": 0.5, "LLP": 0.5}) == "0.5*ULP+0.5*LLP"
    assert format_drive({"LW": -2.0}) == "-2*LW"


def test_table_rows_give_mm_at_the_limits() -> None:
    robot = load_robot(shipped("robots", "dynamixel-head.yaml"))
    rows = {line.split()[0]: line.split() for line in servo_table(robot).splitlines()[2:7]}
    # jaw: limits 1990..2600 lie beyond the curve 2048..2560 (0..16 mm): clamped to the curve's ends
    assert rows["jaw"] == ["jaw", "1", "XL330-M288-T", "JO", "1990..2600", "+0.00", "+16.00", "2048", "+0.00"]
    assert rows["lower_lip"][3] == "LLO-0.5*JO"
    # upper lip is reversed: the low limit is the most open
    assert rows["upper_lip"][5:7] == ["+6.00", "-2.00"]


def test_table_inside_the_curve(tmp_path) -> None:
    text = (shipped("robots", "ssc32-head.yaml")).read_text().replace("limits: [1450, 1950]", "limits: [1500, 1900]")
    p = tmp_path / "r.yaml"
    p.write_text(text)
    rows = {line.split()[0]: line.split() for line in servo_table(load_robot(p)).splitlines()[2:5]}
    assert rows["jaw"][4:7] == ["1500..1900", "+0.00", "+15.00"]


def test_compare_with_bus() -> None:
    robot = load_robot(shipped("robots", "dynamixel-head.yaml"))
    pings = {1: 1200, 2: 1060, 3: 1200, 4: None, 5: 1200}
    found = {f.servo: f for f in compare_with_bus(robot, pings, {1: (0, 4095), 3: (2000, 2400), 5: (0, 4095)})}
    assert found["jaw"].ok and "control-table limits 0..4095" in found["jaw"].text
    assert not found["upper_lip"].ok and "is a XL430-W250-T" in found["upper_lip"].text
    assert not found["lower_lip"].ok and "2000..2400" in found["lower_lip"].text
    assert not found["lip_corners"].ok and "does not answer" in found["lip_corners"].text
    assert found["protrusion"].ok
    # Limits that could not be read are a failure, not silence (a lost reply on a busy bus).
    unread = {f.servo: f for f in compare_with_bus(robot, pings, {1: (0, 4095), 3: (0, 4095)})}["protrusion"]
    assert not unread.ok and "control-table position limits cannot be read" in unread.text
    hobby = load_robot(shipped("robots", "maestro-head.yaml"))
    assert all(f.ok for f in compare_with_bus(hobby, {0: 0, 1: 0, 2: 0, 3: 0}))


def test_cli_prints_the_table_for_each_shipped_robot() -> None:
    for name in ("dynamixel-head", "maestro-head", "ssc32-head"):
        proc = subprocess.run([sys.executable, "-m", "animatronic", "check", str(shipped("robots", f"{name}.yaml"))],
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        assert f"robot '{name}'" in proc.stdout and "neutral mm" in proc.stdout


def test_cli_refuses_a_channel_the_parameter_set_lacks(tmp_path) -> None:
    params = tmp_path / "p.yaml"
    params.write_text("model: cosi\nchannels: [JO]\nphonemes:\n  a: {JO: 8.0}\n")
    proc = subprocess.run([sys.executable, "-m", "animatronic", "check", str(shipped("robots", "dynamixel-head.yaml")),
                           "--params", str(params)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "servo 'upper_lip': drive: channel 'ULO' is not in the parameter set's channels (JO)" in proc.stderr


def _run_check(robot_path, port: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "animatronic", "check", str(robot_path), "--port", port],
                          capture_output=True, text=True, timeout=60)


def test_check_port_sim_pings_every_servo() -> None:
    proc = _run_check(shipped("robots", "dynamixel-head.yaml"), "sim")
    assert proc.returncode == 0, proc.stderr
    for name in ("jaw", "upper_lip", "lower_lip", "lip_corners", "protrusion"):
        assert f"ok    {name}: id " in proc.stdout
    assert "control-table limits 0..4095" in proc.stdout
    proc = _run_check(shipped("robots", "maestro-head.yaml"), "sim")
    assert proc.returncode == 0 and "channel 3: the controller answers" in proc.stdout


def test_check_port_reports_wrong_model_missing_servo_and_tight_control_table_limits() -> None:
    import dynamixel_sdk as sdk
    from firmware_sim import SimServoSpec, start_sim

    specs = [SimServoSpec(id=1, model="XL330-M288-T", position=2048), SimServoSpec(id=2, model="XL430-W250-T"),
             SimServoSpec(id=3, model="XL330-M288-T"), SimServoSpec(id=5, model="XL330-M288-T")]
    with start_sim("dynamixel", specs, protocol=2, baud=1_000_000) as sim:
        # Max Position Limit (48) of id 1 lowered to 2500 through the real SDK, as a user might have.
        port = sdk.PortHandler(sim.port)
        assert port.openPort() and port.setBaudRate(1_000_000)
        result, error = sdk.PacketHandler(2.0).write4ByteTxRx(port, 1, 48, 2500)
        port.closePort()
        assert result == sdk.COMM_SUCCESS and error == 0
        proc = _run_check(shipped("robots", "dynamixel-head.yaml"), sim.port)
    assert proc.returncode == 2
    assert "FAIL  jaw: id 1 answers, model XL330-M288-T, but its control-table position limits 0..2500 do not contain" in proc.stdout
    assert "FAIL  upper_lip: id 2 is a XL430-W250-T, the file says XL330-M288-T" in proc.stdout
    assert "FAIL  lip_corners: id 4 does not answer" in proc.stdout
    assert "ok    protrusion" in proc.stdout
    assert proc.stderr.startswith("error: ") and "servo 'jaw'" in proc.stderr and "(and 2 more)" in proc.stderr


def test_check_port_on_a_bus_of_the_other_protocol_says_what_was_tried() -> None:
    """`check --port` with a protocol-1 bus and a protocol-2 robot file: not just 'does not answer'
    but the protocol and baud tried, and that the other protocol or another baud may be why."""
    from firmware_sim import SimServoSpec, start_sim

    specs = [SimServoSpec(id=i, model="AX-12A") for i in (1, 2, 3, 4, 5)]
    with start_sim("dynamixel", specs, protocol=1, baud=1_000_000) as sim:
        proc = _run_check(shipped("robots", "dynamixel-head.yaml"), sim.port)
    assert proc.returncode == 2
    assert "FAIL  jaw: id 1 does not answer" in proc.stdout
    error = proc.stderr.strip()
    assert error.startswith("error: ") and "\n" not in error
    assert error.endswith("tried Dynamixel protocol 2 at 1000000 baud: servos set to protocol 1 (bus.protocol) "
                          "or to a different baud (bus.baud) do not answer")


def test_check_port_that_cannot_be_opened_names_the_option() -> None:
    proc = _run_check(shipped("robots", "dynamixel-head.yaml"), "/dev/does-not-exist")
    assert proc.returncode == 2 and proc.stderr.startswith("error: --port: cannot open /dev/does-not-exist")


# ------------------------------------------------------------------ what the head can do (reach)

def _check(path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "animatronic", "check", str(path)], capture_output=True,
                          text=True, timeout=60)


def _edited(tmp_path, head: str, *edits: tuple[str, str]):
    text = shipped("robots", head).read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    p = tmp_path / head
    p.write_text(text)
    return p


@pytest.mark.parametrize("head,aperture,jaw,closing_jaw", [
    # dynamixel: ULO -2 (upper_lip's curve end) + LLO (lower_lip -5 mm + half of JO 0) = -7; the lips
    # still close while -2 + (-5 + 0.5 * JO) <= 0, i.e. up to JO = 14 mm.
    ("dynamixel-head.yaml", -7.0, 16.0, 14.0),
    ("maestro-head.yaml", -7.0, 15.0, 14.0),
    # ssc32: no upper-lip servo (ULO stays 0): -5 + 0.5 * JO <= 0 up to JO = 10 mm.
    ("ssc32-head.yaml", -5.0, 15.0, 10.0),
])
def test_reach_of_the_shipped_heads(head, aperture, jaw, closing_jaw) -> None:
    reach = head_reach(Calibration(load_robot(shipped("robots", head))))
    assert reach.min_aperture == pytest.approx(aperture, abs=1e-6)
    assert reach.max_jaw == pytest.approx(jaw, abs=1e-6)
    assert reach.closure_max_jaw == pytest.approx(closing_jaw, abs=1e-6)
    assert reach.can_close


def test_shipped_files_check_without_a_single_warning() -> None:
    """A regression: a file nobody touched gets no warning (every servo used to be starred)."""
    for head in ("dynamixel-head.yaml", "maestro-head.yaml", "ssc32-head.yaml"):
        proc = _check(shipped("robots", head))
        assert proc.returncode == 0, proc.stderr
        assert proc.stderr == ""
        assert not re.search(r"\d\*(\s|$)", proc.stdout) and "beyond" not in proc.stdout
        assert "they can close" in proc.stdout and "jaw: opens up to 1" in proc.stdout


def test_check_shows_the_mm_that_narrowed_limits_leave(tmp_path) -> None:
    # jaw limits 2000..2200 inside the curve 2048 (0 mm) .. 2300 (8 mm): 2200 is 8 * 152/252 = 4.83 mm
    p = _edited(tmp_path, "dynamixel-head.yaml", ("limits: [1990, 2600]", "limits: [2000, 2200]"))
    proc = _check(p)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert "jaw:         0 .. 4.83 mm of JO within limits (the curve spans 0 .. 16 mm; the limits narrow it)" in proc.stdout
    assert "upper_lip:   -2 .. 6 mm of ULO within limits\n" in proc.stdout
    assert "jaw: opens up to 4.83 mm of JO" in proc.stdout


def test_a_head_that_cannot_close_is_warned_about_naming_the_lip_servos(tmp_path) -> None:
    # The upper lip cannot come down past its rest pose, the lower lip's limits stop it 1 mm open.
    p = _edited(tmp_path, "dynamixel-head.yaml", ("limits: [1650, 2250]", "limits: [1650, 2048]"),
                ("limits: [1700, 2460]\n    neutral: 2048", "limits: [2110, 2460]\n    neutral: 2110"))
    proc = _check(p)
    assert proc.returncode == 0, proc.stderr
    # 2110 on the lower lip's 0 mm = 2048 .. 6 mm = 2420 segment: 62 * 6 / 372 = 1 mm
    assert "lips: the smallest aperture ULO+LLO is 1 mm: they cannot close" in proc.stdout
    warnings = proc.stderr.splitlines()
    assert warnings == ["warning: servo 'lower_lip': the rest pose (0 mm) is out of reach: within the limits it "
                        "moves through 1 .. 6 mm of LLO-0.5*JO, so at rest it stays at 1 mm",
                        "warning: the lips cannot close within the limits: the smallest aperture ULO+LLO is 1 mm "
                        "('upper_lip' reaches 0 .. 6 mm of ULO; 'lower_lip' reaches 1 .. 6 mm of LLO-0.5*JO)"]


def test_limits_that_miss_the_curve_or_the_rest_pose_are_warned_about(tmp_path) -> None:
    # protrusion's curve is 1950..2450; limits 2460..2500 (neutral 2480) leave nothing of it.
    p = _edited(tmp_path, "dynamixel-head.yaml", ("limits: [1900, 2500]\n    neutral: 2048",
                                                  "limits: [2460, 2500]\n    neutral: 2480"),
                ("limits: [1560, 2420]\n    neutral: 2048", "limits: [2100, 2420]\n    neutral: 2100"))
    proc = _check(p)
    assert proc.returncode == 0, proc.stderr
    assert ("warning: servo 'protrusion': the limits 2460..2500 leave nothing of its calibration curve "
            "(1950..2450): it never moves from 8 mm") in proc.stderr
    # lip_corners: 2100 is 52 ticks into the 0 mm = 2048 .. 6 mm = 2380 segment: 0.94 mm
    assert ("warning: servo 'lip_corners': the rest pose (0 mm) is out of reach: within the limits it moves "
            "through 0.94 .. 6 mm of LW, so at rest it stays at 0.94 mm") in proc.stderr
    assert len(proc.stderr.splitlines()) == 2
