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
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from animatronic.stream.scheduler import StreamStats, wait_until
from animatronic.stream.session import send_frames

if TYPE_CHECKING:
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

    @property
    def period(self) -> float:
        return 1.0 / self.session.rate_hz

    def speak(self, prepared: "Prepared", cancel: threading.Event, audio: bool,
              on_first_frame: Callable[[float], None]) -> tuple[StreamStats, bool]:
        """Stream one utterance; (stats, cut). `on_first_frame(monotonic)` after frame 0 is sent."""
        session = self.session
        bus = session.bus
        assert bus is not None and session.pose is not None, "speak() on a closed session"
        goals = prepared.goals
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
            send_frames(session, goals, t0, stats, before=before, sent=sent)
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
        self.next_deadline = t0 + len(goals) * self.period
        # The audio plays out on its own; it is reaped when the next one starts, or at rest.
        self._tail, prepared.player = player, None
        return stats, False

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
