"""docs/hardware.md says what the Dynamixel driver sets on the servos and how fast the wire is: the
numbers are read from the page and checked against a real run on the simulator and the driver's
own arithmetic, so the page cannot drift from the code."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from simtrace import stream_trace

from animatronic.bus import dynamixel

REPO = Path(__file__).resolve().parents[1]
PAGE = (REPO / "docs" / "hardware.md").read_text(encoding="utf-8")
WORDS = {"three": 3, "four": 4, "five": 5, "six": 6}


def found(pattern: str) -> re.Match[str]:
    m = re.search(pattern, " ".join(PAGE.split()))   # the page's line breaks do not matter
    assert m, f"docs/hardware.md no longer says {pattern!r}"
    return m


@pytest.fixture(scope="module")
def trace(tmp_path_factory) -> list[tuple[float, int, str, float]]:
    return stream_trace("dynamixel-head.yaml", tmp_path_factory.mktemp("hw") / "trace.csv")


def test_return_delay_is_set_to_what_the_page_says(trace):
    value = int(found(r"Return Delay Time \(address 9\) is set to (\d+)").group(1))
    rows = [r for r in trace if r[2] == "return_delay_time"]
    assert {r[1] for r in rows} == {1, 2, 3, 4, 5}
    assert {r[3] for r in rows} == {value}


def test_bus_watchdog_armed_cleared_and_disarmed_as_the_page_says(trace):
    ms = int(found(r"The driver arms it at (\d+) ms").group(1))
    for servo in (1, 2, 3, 4, 5):
        writes = [r[3] for r in trace if r[1] == servo and r[2] == "bus_watchdog"]
        # "writing 0 first, which also clears an earlier watchdog error", then armed; "disarms it
        # when the frames end".
        assert writes[:2] == [0, ms / 20] and writes[-1] == 0, (servo, writes)
    goals = [r[0] for r in trace if r[1] == 1 and r[2] == "goal"]
    armed = next(r[0] for r in trace if r[1] == 1 and r[2] == "bus_watchdog" and r[3] > 0)
    disarmed = [r[0] for r in trace if r[1] == 1 and r[2] == "bus_watchdog" and r[3] == 0][-1]
    assert armed < disarmed and any(armed < t < disarmed for t in goals)


def test_silence_rule_is_the_drivers():
    m = found(r"misses (\w+) telemetry reads in a row over at least ([\d.]+) s")
    assert WORDS[m.group(1)] == 5 == dynamixel.DynamixelBus.__init__.__kwdefaults__["silent_limit"]
    assert float(m.group(2)) == dynamixel.SILENT_MIN_S
    assert float(found(r"at least every ([\d.]+) s").group(1)) == dynamixel.MAX_TELEMETRY_GAP_S


def test_wire_times_are_the_byte_counts_at_ten_bits_per_byte():
    m = found(r"at 57 600 one frame of six goals takes about (\d+) ms on the wire and reading six "
              r"positions back about (\d+) ms.*?at 1 Mbaud the same take about ([\d.]+) ms and ([\d.]+) ms")
    write_bytes = 14 + 6 * (1 + 4)                 # sync write: header, address, length; id + 4 bytes each
    read_bytes = 14 + 6 + 6 * (11 + 4)             # the driver's own estimate of a sync read of 6 positions
    assert f"≈ {write_bytes} bytes" in PAGE and f"≈ {read_bytes} bytes" in PAGE
    for nbytes, baud, stated in ((write_bytes, 57600, m.group(1)), (read_bytes, 57600, m.group(2)),
                                 (write_bytes, 1e6, m.group(3)), (read_bytes, 1e6, m.group(4))):
        ms = nbytes * 10 / baud * 1000
        assert abs(ms - float(stated)) <= 0.5 * 10 ** -len(stated.partition(".")[2]) + 0.05 * ms, (nbytes, baud)
