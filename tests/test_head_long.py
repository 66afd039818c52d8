"""A long reply spoken while the rest is prepared (head/chain.py): its cuts, the joined plan
against the one-piece plan, continuous frames across the joins on the simulator, a stop
mid-reply, and one utterance's events for the whole reply.

The plan bound: the reply's parts are planned apart (each over its neighbours' phones, head/
chain.py); planning every part's phones, on the reply's one timeline, in one piece with the
engine is the reference. "Away from the joins" is chosen as farther than `NEAR_S` from a join:
the look-ahead and resistance extents of the phones around a join (docs/model.md) are the
distances between target instants, and the pause Festival puts at each end of a part keeps them
under 0.4 s; the bound is checked both there and near the joins.
"""

from __future__ import annotations

import shutil
import time

import numpy as np
import pytest

from animatronic.errors import TTSError
from animatronic.head import chain, phrases
from animatronic.head.phrases import split_reply
from animatronic.stream.audio import ChainedPlayer
from animatronic.tts.festival_session import FestivalSession
from animatronic.tts.wav import WavInfo
from headevents import Events

needs_festival = pytest.mark.skipif(shutil.which("festival") is None, reason="Festival is not installed")

SENTENCES = ["Il papà mangia una mela buona.", "Oggi il mare è calmo e il cielo è sereno.",
             "Domani andiamo al mercato, a comprare le arance.", "Mi piace molto la musica."]
NEAR_S = 0.4


def test_a_reply_is_cut_at_sentences_and_a_long_first_sentence_at_its_first_clause():
    assert split_reply("Ciao, come stai?") == ["Ciao, come stai?"]
    assert split_reply("Va bene, grazie mille. A domani!") == ["Va bene, grazie mille.", "A domani!"]
    # Short opening sentences are joined to the next: a first part of a few words at least.
    assert split_reply("Sì. Certo. Oggi il mare è calmo. A domani!") == [
        "Sì. Certo. Oggi il mare è calmo.", "A domani!"]
    assert split_reply("Va bene. A domani!") == ["Va bene. A domani!"]
    long_first = ("Il papà mangia una mela buona con la mamma, e poi tutti insieme andiamo al mare "
                  "a vedere le barche. Ciao.")
    parts = split_reply(long_first)
    assert parts[0] == "Il papà mangia una mela buona con la mamma,"
    assert parts[1:] == ["e poi tutti insieme andiamo al mare a vedere le barche. Ciao."]
    # No cut at an abbreviation's full stop before a lower-case word; later sentences gathered.
    assert split_reply("Frutta, verdura ecc. e pane.") == ["Frutta, verdura ecc. e pane."]
    many = " ".join(["Oggi il mare è calmo e il cielo è sereno."] * 12)
    parts = split_reply(many)
    assert parts[0] == "Oggi il mare è calmo e il cielo è sereno."
    assert all(len(p.split()) <= phrases.PART_WORDS for p in parts)
    assert " ".join(parts) == many


def test_the_chained_player_plays_every_part_back_to_back_through_one_pipe(tmp_path):
    out = tmp_path / "played.raw"
    info = WavInfo(rate=16000, channels=1, sample_width=2, frames=0)
    player = ChainedPlayer(info, command=["sh", "-c", f"cat > {out}"])
    pieces = [bytes([k]) * (320 * (k + 1)) for k in range(3)]
    player.append(pieces[0])
    player.start()
    for p in pieces[1:]:
        player.append(p)
    player.finish()
    player.wait(timeout=5.0)
    assert out.read_bytes() == b"".join(pieces)
    # Cut while it still waits for a piece: it ends at once, no piece after the cut is played.
    cut = ChainedPlayer(info, command=["sh", "-c", f"cat > {tmp_path / 'cut.raw'}"])
    cut.append(b"\1\1")
    cut.start()
    cut.stop()
    cut.append(b"\2\2")
    assert not cut.playing


def open_head(events=None, **kw):
    from animatronic import Head
    return Head.open(port="sim", audio=False, on_event=events, log=lambda s: None, **kw)


def wait_for_parts(utterance, n: int, timeout: float = 30.0) -> chain.Reply:
    deadline = time.monotonic() + timeout
    while not isinstance(utterance.prepared, chain.Reply) or len(utterance.prepared.parts) < n:
        assert time.monotonic() < deadline, "the reply's parts were not prepared"
        time.sleep(0.01)
    return utterance.prepared


@needs_festival
def test_a_long_reply_is_one_plan_across_its_joins_streamed_without_a_gap(monkeypatch):
    from animatronic.engine.model import plan
    from test_head import assert_safe_trace, remember
    monkeypatch.setattr(phrases, "PART_WORDS", 8)     # every sentence a part: three joins
    text = " ".join(SENTENCES)
    assert len(split_reply(text)) == 4
    events = Events()
    with open_head(events) as head:
        sim = remember(head)
        reply = head.say(text, wait=False, id="long")
        assert head.status["queued"].count("long") + (head.status["current"] == "long") == 1
        prepared = wait_for_parts(reply, 1)
        assert reply.wait(timeout=120).state == "finished"
        assert head.status["spoken"] == 1
        params, _ = head.planner.for_lang(None)
        rate = head.robot.rate_hz
    # One utterance for the client: one queued, started, finished, with the reply's frames.
    assert events.of("long") == ["queued", "started", "finished"]
    parts = prepared.parts
    assert len(parts) == 4 and events.field("long", "finished", "parts") == 4
    total = sum(p.count for p in parts)
    assert reply.result.frames + reply.result.skipped == total
    # Every part was planned again with its successor's phones before its last frame was sent.
    assert all(p.with_next for p in parts)
    assert all(p.swapped_at is not None and p.swapped_at < p.count for p in parts[:-1])
    # ... and what it changed was not sent yet: the frames sent before the swap are the same
    # in both plans, so no seam there.
    for p in parts[:-1]:
        assert p.changed_from is not None and p.swapped_at <= p.changed_from, (p.swapped_at, p.changed_from)

    # The joined plan against the one-piece plan of the same phones on the same timeline.
    one = plan(prepared.segments(), params, rate=rate).values
    joined = prepared.plan_mm()
    assert joined.shape == one.shape
    diff = np.abs(joined - one).max(axis=1)
    t = np.arange(len(diff)) / rate
    near = np.zeros(len(diff), bool)
    for j in prepared.joins():
        near |= np.abs(t - j / rate) <= NEAR_S
    assert diff[~near].max() < 0.1
    assert diff[near].max() < 0.1
    assert np.abs(one).max() > 3.0                  # (the mouth did move: a real comparison)

    # On the simulator: every goal within the limits and the speed limit, at neutral at the
    # end; across each join the frames followed each other on one clock (no skipped frame
    # there means the join frame was sent one period after the frame before it).
    assert_safe_trace(head, sim)
    sent = np.asarray(reply.result.sent_frames)
    assert len(np.unique(sent)) == len(sent) and sent[-1] == total - 1
    for j in prepared.joins():
        assert j in sent or reply.result.skipped, f"join frame {j} not sent"


@needs_festival
def test_stop_mid_reply_cuts_it_drops_its_remaining_parts_and_ends_at_neutral(monkeypatch):
    from test_head import assert_safe_trace, remember
    monkeypatch.setattr(phrases, "PART_WORDS", 8)
    events = Events()
    calls = []
    real = chain.Reply.prepare_next

    def slow_next(self):
        calls.append(len(self.parts))
        if len(self.parts) >= 2:
            time.sleep(0.5)                   # the rest still being prepared when the stop comes
        return real(self)

    monkeypatch.setattr(chain.Reply, "prepare_next", slow_next)
    text = " ".join(SENTENCES * 3)
    with open_head(events) as head:
        sim = remember(head)
        reply = head.say(text, wait=False, id="long")
        after = head.say("Ciao!", wait=False, id="after")
        prepared = wait_for_parts(reply, 1)
        while reply.first_frame_at is None:
            time.sleep(0.01)
        time.sleep(0.8)
        head.stop()
        assert reply.wait(timeout=10).state == "stopped"
        assert after.wait(timeout=30).state == "finished"    # what was queued after it stays
        n_parts = len(prepared.parts)
        time.sleep(0.6)
        assert len(prepared.parts) == n_parts < len(split_reply(text))   # the rest was dropped
        assert prepared.tmpdir is None
    assert events.of("long") == ["queued", "started", "stopped"]
    assert 0 < reply.result.frames < sum(p.count for p in prepared.parts)
    assert_safe_trace(head, sim)


@needs_festival
def test_a_part_not_ready_at_its_join_holds_the_pose_then_goes_on_on_a_new_clock(monkeypatch):
    from test_head import assert_safe_trace, remember
    monkeypatch.setattr(phrases, "PART_WORDS", 8)
    real = chain.Reply.prepare_next

    def late_next(self):
        time.sleep(self.parts[0].count / self.rate + 0.5)   # past the first part's end
        return real(self)

    monkeypatch.setattr(chain.Reply, "prepare_next", late_next)
    events = Events()
    with open_head(events) as head:
        sim = remember(head)
        reply = head.say(" ".join(SENTENCES[:2]), wait=False, id="long")
        assert reply.wait(timeout=60).state == "finished"
        prepared = reply.prepared
    parts = prepared.parts
    assert len(parts) == 2
    # The first part's frames, some held frames (at least the half second it was late), then
    # every frame of the second part.
    held = reply.result.frames + reply.result.skipped - sum(p.count for p in parts)
    assert held >= 0.4 * head.robot.rate_hz
    assert events.of("long") == ["queued", "started", "finished"]
    assert_safe_trace(head, sim)


@needs_festival
def test_a_part_that_cannot_be_prepared_ends_the_reply_as_an_error_after_what_was_spoken(monkeypatch):
    monkeypatch.setattr(phrases, "PART_WORDS", 8)
    events = Events()
    real = chain.Reply._synthesise

    def failing(self, k):
        if k == 2:
            raise TTSError("part 3: synthesis failed")
        return real(self, k)

    monkeypatch.setattr(chain.Reply, "_synthesise", failing)
    with open_head(events) as head:
        reply = head.say(" ".join(SENTENCES), wait=False, id="long")
        result = reply.wait(timeout=60)
        assert result.state == "error" and "part 3" in result.message
        prepared_frames = result.frames
        assert head.say("Ciao!").result.state == "finished"       # the head goes on
    assert events.of("long") == ["queued", "started", "error"]
    assert prepared_frames > 0


@needs_festival
def test_the_reply_timeline_pads_each_part_to_whole_frames():
    from animatronic.head.prepare import Planner
    from animatronic.resolver import Request, load_params, load_robot
    params = load_params(Request("", lang="it", named="field"))
    robot = load_robot(None, params.channels)
    planner = Planner(robot, params, None, "it", note=lambda s: None)
    try:
        reply = planner.reply(SENTENCES[:2])
        assert reply.prepare_next() is False and reply.complete
        a, b = reply.parts
        assert b.first == a.count
        per_frame = reply.info.rate / robot.rate_hz * reply.info.sample_width
        assert len(a.samples) == round(a.count * per_frame)
        assert all(s.end <= a.count / robot.rate_hz + 1e-9 for s in a.segments)
        # The second part's opening pause is left out: the join's pause is the first part's
        # closing one, as between the two sentences synthesised in one piece (to the 20 ms
        # Festival's wav runs past its last phone and the padding to a whole frame: with the
        # opening pause kept it would be 0.3 s longer).
        assert b.segments[0].label != "#" and b.segments[0].start == pytest.approx(0.0, abs=1e-9)
        whole = FestivalSession()
        try:
            one_piece = whole.synthesize(" ".join(SENTENCES[:2]), "it")
        finally:
            whole.close()
        joined = reply.segments()
        assert [s.label for s in joined] == [s.label for s in one_piece]
        assert abs(joined[-1].end - one_piece[-1].end) < 0.1
        reply.discard()
    finally:
        planner.close()


@needs_festival
def test_serve_speaks_a_long_reply_as_one_utterance(tmp_path):
    from test_serve import Serve
    text = " ".join(SENTENCES)
    assert len(split_reply(text)) == 2
    serve = Serve(tmp_path)
    serve.send({"id": "long", "op": "say", "text": text})
    seen = serve.until("long", "started", 60)
    serve.send({"id": "st", "op": "status"})
    seen += serve.until("st", "status")
    status = seen[-1]
    assert status["current"] == "long" and status["queued"] == []
    seen += serve.until("long", "finished", 60)
    assert [e["event"] for e in seen if e["id"] == "long"] == ["queued", "started", "finished"]
    assert seen[-1]["parts"] == 2 and seen[-1]["frames"] > 0
    assert serve.finish() == 0
