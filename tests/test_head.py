"""The public `Head` API on the simulator: queue order, barge-in, faults and reset, the safe end.

What the servos received is read from the simulator's own record (`sim.trace_rows()`), and checked
against the robot file: every goal within the limits, every step between goals within the speed
limit, and the last goal of every servo at neutral.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from animatronic import Head
from animatronic.errors import ConfigError, FaultError, TimingError
from headevents import Events
from simtrace import goal_jumps

SENTENCE = "Il papà mangia una mela buona, e la mamma mangia una pera matura."


def open_head(events=None, **kw) -> Head:
    return Head.open(port="sim", audio=False, on_event=events, log=lambda s: None, **kw)


def goal_rows(sim, ids):
    """{servo id: [goal values in the order received]}."""
    goals = {i: [] for i in ids}
    for _, servo, command, value in sim.trace_rows():
        if command == "goal" and servo in goals:
            goals[servo].append(int(value))
    return goals


def assert_safe_trace(head, sim, skip=()):
    session_stage = head_stage(head)
    lo, hi, step = session_stage
    neutral = {s.id: s.neutral for s in head.robot.servos.values()}
    rows = sim.trace_rows()
    for k, (i, values) in enumerate(goal_rows(sim, list(neutral)).items()):
        v = np.asarray(values)
        assert len(v), f"servo {i} received no goal"
        assert v.min() >= lo[k] and v.max() <= hi[k], f"servo {i}: a goal outside its limits"
        if np.isfinite(step[k]):
            jumps = goal_jumps(rows, i, step[k], head.robot.rate_hz)
            assert not jumps, f"servo {i}: a jump: {jumps}"
        if i not in skip:
            assert v[-1] == neutral[i], f"servo {i} did not end at neutral"


_stages: dict[int, tuple] = {}


def head_stage(head):
    return _stages[id(head)]


def remember(head) -> object:
    """The simulator and the safety stage of the open head (kept to check them after it closes)."""
    stage = head._session.stage
    _stages[id(head)] = (stage.lo, stage.hi, stage.max_step)
    return head._session.sim


def test_say_blocks_queue_keeps_order_and_the_head_ends_at_neutral(syllable):
    events = Events()
    with open_head(events) as head:
        sim = remember(head)
        assert head.status["state"] == "idle"
        first = head.say("Ciao!")
        assert first.result.state == "finished" and first.result.frames > 20
        handles = [head.play(syllable, wait=False, id="p0"), head.play(syllable, wait=False, id="p1"),
                   head.say("Ciao!", wait=False, id="s"), head.play(syllable, wait=False, id="p2"),
                   head.play(syllable, wait=False, id="p3")]
        for h in handles:
            assert h.wait(timeout=30).state == "finished"
        assert head.status["spoken"] == 6
    order = [u for u, n, _ in events.rows if n == "started"]
    assert order == [first.id, "p0", "p1", "s", "p2", "p3"]
    for u in order:
        assert events.of(u) == ["queued", "started", "finished"]
    starts = [events.field(u, "finished", "first_frame_at") for u in order]
    assert starts == sorted(starts)
    assert_safe_trace(head, sim)


def test_cancel_mid_utterance_goes_to_neutral_within_the_speed_limits(syllable):
    events = Events()
    with open_head(events) as head:
        sim = remember(head)
        long = head.say(SENTENCE, wait=False, id="long")
        after = head.play(syllable, wait=False, id="after")
        while long.first_frame_at is None:
            time.sleep(0.01)
        time.sleep(0.6)                      # mid-sentence: lips and jaw away from neutral
        long.cancel()
        assert long.wait(timeout=10).state == "stopped"
        assert after.wait(timeout=10).state == "finished"   # what was queued stays queued
        assert 0 < long.result.frames < 300
    assert_safe_trace(head, sim)
    assert events.of("long") == ["queued", "started", "stopped"]


def test_stop_with_flush_drops_the_queue(syllable):
    events = Events()
    with open_head(events) as head:
        first = head.play(syllable, wait=False, id="a")
        queued = [head.play(syllable, wait=False, id=n) for n in "bcd"]
        while first.first_frame_at is None:
            time.sleep(0.005)
        assert head.stop(flush=True) is first
        assert [q.wait(timeout=5).state for q in queued] == ["stopped"] * 3
        assert first.wait(timeout=5).state == "stopped"
        assert head.wait_idle(timeout=5)
        assert head.status["queued"] == [] and head.status["spoken"] == 0
    for n in "bcd":
        assert events.of(n) == ["queued", "stopped"]


def test_bad_requests_raise_and_the_head_carries_on(tmp_path, syllable):
    with open_head() as head:
        with pytest.raises(ConfigError, match="nothing to say"):
            head.say("   ")
        with pytest.raises(TimingError):
            head.play(str(tmp_path / "missing.lab"))
        broken = tmp_path / "broken.wav"
        broken.write_bytes(b"RIFF....WAVEfmt ")
        with pytest.raises(ConfigError, match="not a readable wav"):
            head.play(syllable, str(broken))
        with pytest.raises(ConfigError, match="lang"):
            head.say("Ciao", lang="fr")
        assert head.play(syllable).result.state == "finished"


def test_servo_unplugged_mid_utterance_faults_until_reset(syllable):
    events = Events()
    head = open_head(events, sim_faults="seed=1,unplug=3@1.0")
    try:
        sim = remember(head)
        say = head.say(SENTENCE, wait=False, id="u")
        queued = head.play(syllable, wait=False, id="q")
        assert say.wait(timeout=30).state == "fault"
        assert queued.wait(timeout=5).state == "stopped"
        assert events.field("u", "fault", "servo") == "lower_lip"
        assert "lower_lip" in events.field("u", "fault", "message")
        assert head.status["state"] == "fault"
        with pytest.raises(FaultError, match="reset"):
            head.say("Ciao")
        with pytest.raises(FaultError, match="reset"):
            head.play(syllable)
        # Every other servo was brought to neutral (through the limits and the speed limit).
        assert_safe_trace(head, sim, skip={3})
        head.reset()
        assert head.status["state"] == "idle" and head.status["fault"] is None
        fresh = head._session.sim
        for servo in head.robot.servos.values():
            assert abs(fresh.servo(servo.id).present_position - servo.neutral) <= 25
    finally:
        head.close()
    assert head.status["state"] == "closed"
    with pytest.raises(ConfigError, match="closed"):
        head.say("Ciao")


def test_wait_raises_the_fault(syllable):
    with open_head(sim_faults="seed=1,unplug=2@0.9") as head:
        with pytest.raises(FaultError, match="jaw|upper_lip|id 2"):
            head.say(SENTENCE)


def test_the_head_streams_the_pipelines_shaped_motion_through_the_safety_stage(syllable):
    """What the servos received for a `play` is the motion `say`/`stream` would stream
    (pipeline.plan_utterance, shaping on), each frame through the SafetyStage from the last goal."""
    from animatronic.pipeline import plan_utterance
    from animatronic.resolver import Request, resolve
    with open_head() as head:
        sim = remember(head)
        stage = head._session.stage
        params, cal = head.planner.for_lang("it")
        result = head.play(syllable).result
        rest = head._session.neutral.copy()
    motion = plan_utterance(resolve(Request(syllable), params=params).segments, params, head.robot, cal).motion
    expected, previous = [], rest
    for k in result.sent_frames:
        previous = stage.apply(motion.goals[k], previous)
        expected.append(previous)
    rows = sim.trace_rows()
    t_voice = next(t for t, servo, command, _ in rows if command == "voice_start")
    ids = list(cal.ids)
    frames: dict[int, list[int]] = {i: [] for i in ids}
    for t, servo, command, value in rows:
        if command == "goal" and t >= t_voice and servo in frames:
            frames[servo].append(int(value))
    got = np.array([frames[i][:len(expected)] for i in ids]).T
    assert len(expected) == result.frames == len(motion.goals) - result.skipped
    np.testing.assert_array_equal(got, np.array(expected))


def test_a_fault_at_rest_is_found_without_speaking_and_told_with_no_utterance():
    events = Events()
    with open_head(events, sim_faults="overload=1@1.0") as head:
        sim = remember(head)
        deadline = time.monotonic() + 15
        while not head.faulted and time.monotonic() < deadline:
            time.sleep(0.05)
        assert head.status["state"] == "fault" and "jaw" in head.status["fault"]
        assert events.of(None) == ["fault"]
        assert events.field(None, "fault", "servo") == "jaw"
        with pytest.raises(FaultError, match="reset"):
            head.say("Ciao!")
    assert_safe_trace(head, sim, skip={1})
