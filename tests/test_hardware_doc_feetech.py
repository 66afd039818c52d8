"""docs/hardware.md's Feetech section says what the driver sets on the servos and how often it
reads them: the numbers are read from the page and checked against a run of the shipped Feetech
head on the simulator (what the servos received) and the driver's own constants."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from simtrace import stream_trace

from animatronic.bus import feetech, packet_bus
from animatronic.families import get

REPO = Path(__file__).resolve().parents[1]
PAGE = (REPO / "docs" / "hardware.md").read_text(encoding="utf-8")
SECTION = " ".join(PAGE.split("## Feetech bus servos")[1].split("\n## ")[0].split())
WORDS = {"three": 3, "four": 4, "five": 5, "six": 6}


def found(pattern: str) -> re.Match[str]:
    m = re.search(pattern, SECTION)
    assert m, f"docs/hardware.md's Feetech section no longer says {pattern!r}"
    return m


@pytest.fixture(scope="module")
def trace(tmp_path_factory) -> list[tuple[float, int, str, float]]:
    return stream_trace("feetech-head.yaml", tmp_path_factory.mktemp("hw") / "trace.csv")


def test_return_delay_is_set_to_what_the_page_says(trace):
    value = int(found(r"Return_Delay_Time \(address 7\) is set to (\d+)").group(1))
    rows = [r for r in trace if r[2] == "return_delay_time"]
    assert {r[1] for r in rows} == {1, 2, 3, 4, 5} and {r[3] for r in rows} == {value}


def test_gentle_moves_set_speed_and_acceleration_as_the_page_says_and_streaming_clears_them(trace):
    ramp_s = float(found(r"to reach that speed in ([\d.]+) s").group(1))
    assert ramp_s == feetech.HOMING_RAMP_S
    neutral_speed = 400.0       # the shipped head's, the STS default
    for servo in (1, 2, 3, 4, 5):
        velocity = [r[3] for r in trace if r[1] == servo and r[2] == "velocity"]
        accel = [r[3] for r in trace if r[1] == servo and r[2] == "acceleration"]
        assert velocity[0] == neutral_speed and velocity[-1] == 0, velocity          # 1 step/s units
        assert accel[0] == round(neutral_speed / ramp_s / 100) and accel[-1] == 0, accel


def test_telemetry_rate_and_addresses_are_the_page_s(trace):
    hz = float(found(r"come back at (\d+) Hz on buses of 500 000 baud and more").group(1))
    assert int(found(r"SYNC_WRITE of Goal_Position \(address (\d+)\)").group(1)) == 42
    assert int(found(r"present positions \(address (\d+);").group(1)) == 56
    goals = [r[0] for r in trace if r[1] == 1 and r[2] == "goal"]
    reads = [r[0] for r in trace if r[1] == 1 and r[2] == "read" and goals[0] <= r[0] <= goals[-1]]
    # Sync reads of positions and, every fifth, of Torque_Enable: `hz` in all while frames stream
    # (fewer where a loaded machine leaves a frame no time for one; the slow buses' 2 Hz is below).
    rate = len(reads) / (goals[-1] - goals[0])
    assert 0.3 * hz <= rate <= 1.2 * hz, rate


def test_the_silence_rule_and_the_error_bits_are_the_driver_s():
    m = found(r"misses (\w+) telemetry reads in a row over at least ([\d.]+) s")
    assert WORDS[m.group(1)] == feetech.FeetechBus.__init__.__kwdefaults__["silent_limit"]
    assert float(m.group(2)) == packet_bus.SILENT_MIN_S
    assert float(found(r"at least every ([\d.]+) s").group(1)) == packet_bus.MAX_TELEMETRY_GAP_S
    from animatronic.bus.feetech_table import ERROR_BITS
    for bit, name in ERROR_BITS.items():
        word = {"input voltage error": "input voltage", "angle sensor error": "angle sensor"}.get(name, name)
        assert f"{word} (0x{bit:02X})" in SECTION


def test_the_baud_rates_the_page_lists_are_the_family_s():
    m = found(r"opens only ([\d ,]+) and ([\d ]+) of these")
    stated = [int(x.replace(" ", "")) for x in m.group(1).split(",")] + [int(m.group(2).replace(" ", ""))]
    assert tuple(stated) == get("feetech").bauds
