"""Streaming utterance after utterance on one open `RobotSession`, and cutting one short.

The session (opened and homed once) owns the bus, the `Pose` and the `SafetyStage`; every frame of
every utterance goes through `SafetyStage.apply` (limits, then speed, last), exactly as in
`RobotSession.stream`: both run `stream.session.send_frames`, the one frame loop. What is added
for a head that stays on:

- utterances follow each other on one clock: when the next one is ready as the last frame of the
  previous one is sent, its time zero is the previous one's next frame deadline (no added gap, the
  watchdog stays armed);
- `cancel` is looked at before every frame: a cut utterance stops its audio and the mouth goes to
  neutral through the same stage (the servos' speed limits, never a jump);
- between utterances the head rests at neutral with the watchdog disarmed, holding its pose; the
  way there is given up, frame by frame, for an utterance that has become ready meanwhile.

Faults (`BusFault`) propagate to the caller, which owns the safe shutdown.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING

import numpy as np

from animatronic.stream.scheduler import StreamStats, wait_until
from animatronic.stream.session import send_frames

if TYPE_CHECKING:
    from animatronic.head.chain import Reply
    from animatronic.head.prepare import Prepared
    from animatronic.stream.session import RobotSession


class Cut(Exception):
    """Raised inside the frame loop when the utterance is cancelled."""


class Runner:
    """Streams prepared utterances on `session` (which must stay open while the runner is used)."""

    def __init__(self, session: "RobotSession") -> None:
        self.session = session
        self.armed = False                   # frames are flowing (watchdog armed), not at rest
        self.next_deadline: float | None = None   # the frame deadline after the last one sent
        self._tail = None                    # the previous utterance's player, still playing out
        self._end_deadline = 0.0             # the frame slot after the utterance's last frame

    @property
    def period(self) -> float:
        return 1.0 / self.session.rate_hz

    def speak(self, prepared: "Prepared | Reply", cancel: threading.Event, audio: bool,
              on_first_frame: Callable[[float], None]) -> tuple[StreamStats, bool]:
        """Stream one utterance; (stats, cut). `on_first_frame(monotonic)` after frame 0 is sent.
        A long reply (head/chain.py) streams its parts back to back, on one clock, as they become
        ready: the stats are the reply's, frame indices counted from its first frame."""
        session = self.session
        bus = session.bus
        assert bus is not None and session.pose is not None, "speak() on a closed session"
        stats = StreamStats(session.rate_hz)
        if cancel.is_set():
            return stats, True
        if not self.armed:
            bus.begin_frames(session.ids)
            self.armed = True
            self.next_deadline = None
        prepared.open_player(audio)
        player = prepared.player
        assert player is not None

        def before() -> None:
            if cancel.is_set():
                raise Cut

        first: list[int] = []
        offset = [0]                       # the reply's frame index of the part's frame 0

        def sent(k: int, goal: np.ndarray) -> None:
            if not first:
                first.append(k)
                on_first_frame(time.monotonic())

        if self.next_deadline is not None:
            # Chained to the previous utterance: its next frame slot is this one's frame 0.
            wait_until(self.next_deadline)
        # The previous audio may still be playing its last buffer: it is reaped after this one
        # started (two players overlap by at most aplay's buffer), not waited for before.
        previous, self._tail = self._tail, None
        t0 = player.start()
        bus.mark_voice_start(t0)           # the trace's voice_start row of this utterance
        try:
            for goals, t_part in self._parts(prepared, t0, before, stats, offset):
                part = StreamStats(session.rate_hz)
                try:
                    send_frames(session, goals, t_part, part, before=before, sent=sent)
                finally:
                    _add(stats, part, offset[0])
                offset[0] += len(goals)
        except Cut:
            player.stop()
            self.next_deadline = None
            return stats, True
        except BaseException:
            player.stop()
            raise
        finally:
            if previous is not None:
                previous.wait(timeout=2.0)
        self.next_deadline = self._end_deadline
        # The audio plays out on its own; it is reaped when the next one starts, or at rest.
        self._tail, prepared.player = player, None
        return stats, False

    def _parts(self, prepared: "Prepared | Reply", t0: float, before: Callable[[], None],
               stats: StreamStats, offset: list[int]) -> Iterator[tuple[Sequence[np.ndarray], float]]:
        """(goals, time zero) of each part in turn: part k at the frame slot after part k-1's last.
        A part not ready at its slot: the last goal is held, a frame per period (the watchdog
        stays fed, a cut is seen), and the clock restarts when it is ready."""
        from animatronic.head.chain import Reply
        period = self.period
        if not isinstance(prepared, Reply):
            self._end_deadline = t0 + len(prepared.goals) * period
            yield prepared.goals, t0
            return
        k, t_part = 0, t0
        while True:
            frames = prepared.wait_part(k, max(0.0, t_part - time.monotonic()) if k else 30.0)
            if frames is None:
                break
            if frames is False:
                if k == 0:
                    continue
                hold = StreamStats(self.session.rate_hz)
                pose = self.session.pose
                assert pose is not None
                try:
                    send_frames(self.session, pose.goal[np.newaxis, :], max(t_part, time.monotonic()),
                                hold, before=before)
                finally:
                    _add(stats, hold, offset[0])
                offset[0] += 1
                t_part = max(t_part, time.monotonic()) + period
                continue
            yield frames, t_part
            t_part += len(frames) * period
            k += 1
        self._end_deadline = t_part

    def rest(self, interrupt: Callable[[], bool] = lambda: False) -> bool:
        """To neutral within the speed limits, one frame per period, then stop the frames (the
        pose is held). Returns False, still streaming, if `interrupt()` said before some frame
        that the next utterance is ready: it starts from where the mouth is, through the stage."""
        session = self.session
        bus, pose, stage = session.bus, session.pose, session.stage
        assert bus is not None and pose is not None
        target = stage.clamp(session.neutral)
        steps = np.where(np.isfinite(stage.max_step), stage.max_step, np.inf)

        def before() -> None:
            if interrupt():
                raise Cut

        # Frames the clock skips (a loaded machine) are steps not taken: go on until there.
        while np.any(pose.goal != target):
            n = int(np.max(np.ceil(np.abs(target - pose.goal) / steps))) + 1
            t0 = time.monotonic() if self.next_deadline is None else max(self.next_deadline, time.monotonic())
            stats = StreamStats(session.rate_hz)
            try:
                # Every frame aims at neutral; the stage's speed limit makes it a gentle way there.
                send_frames(session, np.broadcast_to(target, (n, len(target))), t0, stats, before=before)
            except Cut:
                self.next_deadline = t0 + (stats.sent_frames[-1] + 1 if stats.sent_frames else 0) * self.period
                return False
            self.next_deadline = t0 + n * self.period
        if self.armed:
            bus.end_frames(session.ids)
        self.armed = False
        self.next_deadline = None
        self._reap_tail()
        return True

    def idle_check(self) -> None:
        """At rest: one round of the driver's telemetry and fault checks (raises `BusFault`), as
        between frames; no goal is sent. The reply is collected at the next round."""
        session = self.session
        assert session.bus is not None and session.pose is not None
        session.pose.service(session.bus, 0)

    def _reap_tail(self) -> None:
        if self._tail is not None:
            tail, self._tail = self._tail, None
            tail.wait(timeout=2.0)

    def drop(self) -> None:
        """Stop any audio still playing (shutdown, fault)."""
        if self._tail is not None:
            tail, self._tail = self._tail, None
            tail.stop()


def _add(total: StreamStats, part: StreamStats, offset: int) -> None:
    """A part's frame stats into its reply's: frame indices counted from the reply's frame 0."""
    total.frames_total += part.frames_total
    total.frames_sent += part.frames_sent
    total.late += part.late
    total.skipped += part.skipped
    total.send_times += part.send_times
    total.sent_frames += [k + offset for k in part.sent_frames]
    total.cpu_s += part.cpu_s
    total.wall_s += part.wall_s
