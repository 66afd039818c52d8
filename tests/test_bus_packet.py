"""The shared half of packet-bus drivers (animatronic.bus.packet_bus), on a protocol of its own.

A second packet protocol reuses `PacketBus` by supplying how it reads: here a protocol whose
"reads" answer from a script, so the schedule, the silence counting and the held goals are
exercised without any particular wire format.
"""

from __future__ import annotations

import time

import pytest

from animatronic.bus.base import BusFault
from animatronic.bus.packet_bus import MAX_TELEMETRY_GAP_S, SILENT_MIN_S, PacketBus


class ScriptedBus(PacketBus):
    """Each telemetry read answers from the ids in `answering`, at once."""

    def __init__(self, ids, *, read_s=0.001, telemetry_hz=10.0):
        super().__init__({i: f"s{i}" for i in ids}, telemetry_hz=telemetry_hz, silent_limit=3)
        self.answering = set(ids)
        self.read_s = read_s
        self.reads = 0

    def read_estimate_s(self, n, size):
        return self.read_s * n

    def request_telemetry(self):
        self.reads += 1
        self.counters["telemetry_reads"] += 1
        positions = {}
        for i in self.streaming_ids:
            if i in self.answering:
                self.answered(i)
                positions[i] = 100 + i
            else:
                self.missed(i)
        return positions or None

    # the rest of the Bus interface does nothing here
    def close(self): pass
    def ping(self, ids): return {i: 0 for i in ids}
    def write_goals(self, goals): pass
    def read_positions(self, ids): return {}
    def set_torque(self, ids, on): pass
    def set_speed(self, ids, units_per_s): pass


def test_reads_every_rate_over_telemetry_hz_frames():
    bus = ScriptedBus([1, 2])
    bus.start_streaming([1, 2], 100.0)
    got = [bus.service(frame) for frame in range(30)]
    assert bus.reads == 3                                   # frames 0, 10, 20
    assert got[0] == got[10] == {1: 101, 2: 102} and got[1] is None


def test_a_frame_without_time_skips_the_read_until_overdue():
    bus = ScriptedBus([1, 2], read_s=0.01)
    bus.start_streaming([1, 2], 100.0)
    assert bus.service(0, budget_s=0.005) is None and bus.reads == 0
    bus.service(0, budget_s=0.05)
    assert bus.reads == 1
    time.sleep(MAX_TELEMETRY_GAP_S + 0.05)
    bus.service(10, budget_s=0.005)                        # no time, but overdue: read anyway
    assert bus.reads == 2


def test_a_silent_servo_is_gone_after_the_limit_and_the_time():
    bus = ScriptedBus([1, 2])
    bus.start_streaming([1, 2], 100.0)
    bus.answering = {1}
    t0 = time.monotonic()
    with pytest.raises(BusFault) as e:
        for frame in range(10_000):
            bus.service(frame)                            # suspect: a read every frame
            time.sleep(0.01)
    assert time.monotonic() - t0 >= SILENT_MIN_S
    assert e.value.servo_id == 2 and not e.value.answering
    assert "servo 's2' (id 2): stopped answering" in str(e.value)


def test_an_answer_ends_the_silence():
    bus = ScriptedBus([1])
    bus.start_streaming([1], 100.0)
    bus.answering = set()
    bus.service(0)
    bus.service(1)
    bus.answering = {1}
    bus.service(2)
    bus.answering = set()
    time.sleep(SILENT_MIN_S)
    bus.service(3)                 # not suspect any more: no read until the next slot
    bus.service(10)
    bus.service(11)                # two misses since the answer: below the limit of 3
    assert bus.reads == 5


def test_held_goals_are_reported_once():
    bus = ScriptedBus([1])
    bus.hold_at(1, 1234)
    assert bus.held_goals() == {1: 1234}
    assert bus.held_goals() == {}
    assert bus.telemetry_stats() == {"telemetry_reads": 0, "missing_replies": 0, "corrupt_replies": 0}
