"""Maestro and SSC-32 drivers (pyserial) against the simulated controllers, alone and streaming."""

from __future__ import annotations

import time

import pytest

from animatronic.bus.base import BusFault
from animatronic.bus.maestro import MaestroBus
from animatronic.bus.ssc32 import SSC32Bus
from firmware_sim import SimServoSpec, start_sim
from simrun import stream_head_on_sim


def test_maestro_set_multiple_targets_reach_every_channel_and_get_position_reads_them():
    with start_sim("maestro", [SimServoSpec(id=c, model="hobby", position=6000) for c in range(3)]) as sim:
        with MaestroBus(sim.port, 115200, {0: "jaw"}, multiple_targets=True) as bus:
            before = sim.device.packets
            bus.write_goals({0: 6400, 1: 5600, 2: 7000})
            time.sleep(0.05)
            assert sim.device.packets - before == 1               # one Set Multiple Targets
            assert bus.read_positions([0, 1, 2]) == {0: 6400, 1: 5600, 2: 7000}
            bus.prepare_streaming([0, 1, 2], 50.0)
            assert bus.service(0) is None                         # Get Position, not waited for
            time.sleep(0.05)
            assert bus.service(1) == {0: 6400, 1: 5600, 2: 7000}  # collected a frame later
            bus.release([1])                                      # target 0: pulses off
            assert bus.read_positions([1]) == {1: 0}
            assert bus.ping([0, 1]) == {0: 0, 1: 0}


def test_ssc32_group_move_and_query_pulse_width():
    with start_sim("ssc32", [SimServoSpec(id=c, model="hobby", position=1500) for c in range(2)]) as sim:
        with SSC32Bus(sim.port, 115200, {0: "jaw", 1: "lip"}) as bus:
            bus.prepare_streaming([0, 1], 50.0)
            bus.begin_frames([0, 1])
            bus.write_goals({0: 1600, 1: 1400})
            end = time.monotonic() + 2.0                          # T = 20 ms (a loaded machine: longer)
            while bus.read_positions([0, 1]) != {0: 1600, 1: 1400}:
                assert time.monotonic() < end, bus.read_positions([0, 1])
                time.sleep(0.01)
            sim.trigger("brownout")
            assert bus.service(0) is None        # QP sent after the frame, not waited for
            with pytest.raises(BusFault, match=r"^servo 'jaw' \(id 0\): pulses stopped"):
                end = time.monotonic() + 2.0     # ... collected at a later one, once it has come
                for frame in range(1, 10_000):
                    bus.service(frame)
                    assert time.monotonic() < end, "no reset reported"
                    time.sleep(0.01)


def hobby_run(name: str, faults: str | None, tmp_path):
    session, _, cal, rows, error = stream_head_on_sim(name, tmp_path, faults)
    return session, cal, rows, error


@pytest.mark.parametrize("robot_file", ["maestro-head.yaml", "ssc32-head.yaml"])
def test_hobby_heads_stream_within_limits_and_end_at_neutral(robot_file, tmp_path):
    session, cal, rows, error = hobby_run(robot_file, None, tmp_path)
    assert error is None
    for j, i in enumerate(cal.ids):
        goals = [v for _, s, c, v in rows if s == i and c == "goal"]
        assert len(goals) > 50
        assert all(cal.lo[j] <= g <= cal.hi[j] for g in goals)
        assert goals[-1] == cal.neutral[j]
        assert abs(session.sim.servo(i).present_position - cal.neutral[j]) <= 25
    if robot_file.startswith("ssc32"):
        # One group move per frame, each lasting one frame period (T = 20 ms at 50 Hz).
        times = [v for _, s, c, v in rows if c == "time_ms"]
        assert times and set(times) == {20}


@pytest.mark.parametrize("robot_file", ["maestro-head.yaml", "ssc32-head.yaml"])
def test_hobby_controller_reset_mid_sentence_is_ridden_out_and_ends_at_neutral(robot_file, tmp_path):
    # A Maestro or SSC-32 that resets takes the very next frame's targets (the frame after the
    # reset restores the pulses before a query can see them off): a one-frame glitch, and the run
    # still ends in the safe pose. (Seen between runs of frames, it is a fault: see above.)
    session, cal, rows, error = hobby_run(robot_file, "brownout=0.6", tmp_path)
    assert error is None
    assert any(c == "brownout" for _, _, c, _ in rows)
    for j, i in enumerate(cal.ids):
        assert abs(session.sim.servo(i).present_position - cal.neutral[j]) <= 25


def test_a_maestro_that_loses_some_replies_is_not_silent(tmp_path):
    # Get Position of four channels is four reply packets: with 30 % of them lost most queries
    # come back incomplete, yet the controller answers. The run is ridden out, not ended.
    session, cal, rows, error = hobby_run("maestro-head.yaml", "seed=2,drop=0.3", tmp_path)
    assert error is None
    for j, i in enumerate(cal.ids):
        assert abs(session.sim.servo(i).present_position - cal.neutral[j]) <= 25


@pytest.mark.parametrize("robot_file", ["maestro-head.yaml", "ssc32-head.yaml"])
def test_hobby_controller_that_goes_silent_ends_the_run(robot_file, tmp_path):
    # Hobby controllers cannot tell a servo is unplugged; a controller whose replies are lost is
    # a fault (drop=1: every reply gone from the start, so the run is refused before it moves).
    with pytest.raises(Exception) as err:
        hobby_run(robot_file, "drop=1", tmp_path)
    assert "does not answer on sim" in str(err.value)


@pytest.mark.parametrize("cls, kind, pulse", [(MaestroBus, "maestro", 6000), (SSC32Bus, "ssc32", 1500)])
def test_a_port_that_stops_working_is_a_bus_fault_not_an_os_error(cls, kind, pulse):
    sim = start_sim(kind, [SimServoSpec(id=0, model="hobby", position=pulse)])
    bus = cls(sim.port, 115200, {0: "jaw"})
    bus.prepare_streaming([0], 50.0)
    sim.stop()                                  # the pty's other end is gone: I/O errors from now on
    try:
        for action in (lambda: bus.write_goals({0: pulse}), lambda: bus.ping([0]),
                       lambda: bus.read_positions([0]), lambda: bus.service(0)):
            with pytest.raises(BusFault, match=rf"^bus {sim.port}: input/output failed: "):
                action()
        bus.recover()                           # the shutdown's first step never raises
    finally:
        bus.close()


@pytest.mark.parametrize("cls, kind, pulse", [(MaestroBus, "maestro", 6000), (SSC32Bus, "ssc32", 1500)])
def test_a_query_right_after_a_telemetry_request_gets_its_own_reply(cls, kind, pulse):
    # The shutdown pings right after the last frame's telemetry request: the request's reply must
    # not be read as the ping's (an SSC-32 took QP's bytes for Q's and left the head off neutral).
    with start_sim(kind, [SimServoSpec(id=c, model="hobby", position=pulse) for c in range(3)]) as sim:
        with cls(sim.port, 115200, {0: "jaw"}) as bus:
            bus.prepare_streaming([0, 1, 2], 50.0)
            for frame in range(0, 50, 5):
                bus.write_goals({0: pulse, 1: pulse, 2: pulse})
                assert bus.service(frame) is None              # a query is now in flight
                assert bus.ping([0, 1, 2]) == {0: 0, 1: 0, 2: 0}
                assert bus.read_positions([0, 1, 2]) == {0: pulse, 1: pulse, 2: pulse}


@pytest.mark.parametrize("robot_file", ["maestro-head.yaml", "ssc32-head.yaml"])
def test_late_telemetry_replies_are_ridden_out(robot_file, tmp_path):
    # One reply packet in ten held back 40 ms, well past the 10 ms reply timeout: their bytes land
    # after the next query (the simulator keeps the line's order). Before the drivers guarded the
    # stream's sync this seed ended the Maestro run with "pulses stopped" (a late Get Errors 0x0000
    # read as the jaw's pulse); now the late replies are counted and dropped.
    session, cal, rows, error = hobby_run(robot_file, "seed=1,late=0.1@40", tmp_path)
    assert error is None
    assert session.sim.wire.dice.delayed > 0
    for j, i in enumerate(cal.ids):
        goals = [v for _, s, c, v in rows if s == i and c == "goal"]
        assert goals[-1] == cal.neutral[j]
        assert abs(session.sim.servo(i).present_position - cal.neutral[j]) <= 25
