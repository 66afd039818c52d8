"""A long reply spoken while the rest of it is still being prepared: its parts, one plan.

A reply of several phrases (head/phrases.py) is prepared part by part: the first part is
synthesised, planned and shaped at once and starts speaking; each next part is prepared while the
ones before it play. The head streams the parts back to back as ONE utterance: one audio stream
(`stream.audio.ChainedPlayer`: the parts' samples through one pipe), frames on one clock (part k's
frame 0 is the frame slot right after part k-1's last), every frame through the session's
SafetyStage as any other.

No seam at a join. Each part's samples are padded with silence to a whole number of frames, so
the reply is one timeline: part k's phones at `first_k / rate` on (a later part without the pause
Festival opens every utterance with: the part before ends with one). The plan of part k is the
engine's F(t) (docs/model.md) evaluated at part k's frames over the phones of part k-1, part k
and, once it is synthesised, part k+1: every phone whose dominance reaches part k's frames
across a join. A part is planned first without the next part (it must start before that one
is synthesised) and planned again when the next part's phones are known, its goals swapped for
the frames not yet sent, so the coarticulation across the join is the one plan's (measured in
tests/test_head_long.py and docs/performance.md). Each part is shaped (the servo-aware QP) from
where the one before it leaves the servos: the predicted position and the last goal.

A join whose part is not ready in time (a machine far too loaded) holds the last goal, one frame
per period, until it is: the clock then restarts at that part, and so does its audio.
"""

from __future__ import annotations

import os
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from animatronic.head.prepare import release
from animatronic.segments import Segment

if TYPE_CHECKING:
    from animatronic.engine.params import ParamSet
    from animatronic.stream.audio import ChainedPlayer
    from animatronic.tts.wav import WavInfo
    from calib.robot import Robot
    from calib.transmission import Calibration

#: (text, wav path) -> (segments on the part's own clock, the fallback phoneme the request named).
Synthesise = Callable[[str, str], tuple[list[Segment], "str | None"]]


@dataclass
class Part:
    """One part of a reply: frames [first, first + count) of the reply's one timeline."""

    text: str
    segments: list[Segment]          # on the part's own clock (0 = its first sample)
    first: int                       # the reply's frame index of this part's frame 0
    count: int
    samples: bytes = field(repr=False)   # its audio, padded with silence to exactly `count` frames
    plan: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))   # mm
    goals: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0), np.int64))
    predicted_end: np.ndarray | None = field(repr=False, default=None)   # servos at the last frame
    goal_end: np.ndarray | None = field(repr=False, default=None)        # the last goal
    with_next: bool = False          # planned with the next part's phones (or it is the last)
    swapped_at: int | None = None    # frames of it already sent when the replanned goals came
    changed_from: int | None = None  # the first frame the replanned goals changed (None: none)
    reader: "PartFrames | None" = field(default=None, repr=False, compare=False)


class PartFrames:
    """The goals of a part as the frame loop reads them, frame by frame: the part's goals may be
    swapped for replanned ones while it streams (same length), and frames not yet sent get them."""

    def __init__(self, part: Part) -> None:
        self.part = part
        self.next = 0                    # the frame about to be read

    def __len__(self) -> int:
        return self.part.count

    def __getitem__(self, k: int) -> np.ndarray:
        self.next = k + 1
        return self.part.goals[k]


class Reply:
    """A long reply being prepared part by part (a `Prepared` for the head's runner). The head's
    preparing thread calls `prepare_next` until it returns False; the streaming thread reads the
    parts with `wait_part`."""

    def __init__(self, texts: list[str], synthesise: Synthesise, params: "ParamSet",
                 robot: "Robot", cal: "Calibration", shaping: bool = True,
                 note: Callable[[str], object] = lambda line: None) -> None:
        assert texts, "a reply of no parts"
        self.texts = list(texts)
        self.synthesise = synthesise
        self.params, self.robot, self.cal, self.shaping = params, robot, cal, shaping
        self.rate = float(robot.rate_hz)
        self.note = note
        self.parts: list[Part] = []
        self.info: "WavInfo | None" = None
        self.fallback: str | None = None
        self.error: BaseException | None = None
        self.steps_s: dict[str, float] = {}
        self.tmpdir: str | None = tempfile.mkdtemp(prefix="animatronic-reply-")
        self.player: "ChainedPlayer | None" = None
        self._audio: "ChainedPlayer | None" = None     # kept to append to after the runner took it
        self._cv = threading.Condition()
        self._closed = False
        # Set at the reply's first frame: the rest is prepared from then on, so that its first
        # frame does not share the CPU (and the GIL) with the next part's synthesis and QP.
        self.started = threading.Event()
        self._noted: set[str] = set()
        self.wav = None                                 # (Prepared's field: the audio is the player's)

    # ---- the preparing thread --------------------------------------------------------------
    @property
    def complete(self) -> bool:
        return len(self.parts) == len(self.texts) or self.error is not None

    def prepare_first(self) -> None:
        """Synthesise, plan and shape the first part (raises what that raised)."""
        t0 = time.monotonic()
        part = self._synthesise(0)
        t1 = time.monotonic()
        self._plan(part, 0, with_next=None)
        self.steps_s = {"tts_s": t1 - t0, "plan_s": time.monotonic() - t1}
        self._publish(part)

    def prepare_next(self) -> bool:
        """Prepare the next part (and plan the one before it again with its phones); False when
        there is nothing left to prepare. An error ends the reply after the parts already ready
        (`error`); it is not raised."""
        if self.complete or self._closed:
            return False
        k = len(self.parts)
        try:
            part = self._synthesise(k)
            if self._closed:                 # cut or dropped meanwhile: no planning for nothing
                return False
            previous = self.parts[k - 1]
            self._plan(previous, k - 1, with_next=part)      # the join, as in one plan
            self._plan(part, k, with_next=None)
        except Exception as e:  # noqa: BLE001 - reported as the utterance's error, the head goes on
            self.fail(e)
            return False
        self._publish(part)
        return not self.complete

    def fail(self, error: BaseException) -> None:
        with self._cv:
            if self.error is None:
                self.error = error
            self._cv.notify_all()
        if self._audio is not None:
            self._audio.finish()

    def _synthesise(self, k: int) -> Part:
        from animatronic.tts.wav import wav_samples
        if self._closed or self.tmpdir is None:
            raise RuntimeError("the reply was discarded")
        wav = os.path.join(self.tmpdir, f"part{k}.wav")
        segments, fallback = self.synthesise(self.texts[k], wav)
        if k == 0:
            self.fallback = fallback
        info, samples = wav_samples(wav)
        os.unlink(wav)
        width = info.sample_width * info.channels
        if k > 0 and len(segments) > 1 and self._is_silence(segments[0].label):
            # Festival opens every utterance with a pause (0.3 s) and ends one with a pause: the
            # part before ends with its own, as long as Festival's pause between two sentences
            # of one text. The opening pause is left out (its phones and its samples), so the
            # reply keeps the rhythm of the text synthesised in one piece.
            lead = segments[0].end
            segments = [replace(s, start=s.start - lead, end=s.end - lead) for s in segments[1:]]
            samples = samples[round(lead * info.rate) * width:]
        duration = len(samples) / width / info.rate
        if self.info is None:
            self.info = info
        elif (info.rate, info.channels, info.sample_width) != (self.info.rate, self.info.channels,
                                                               self.info.sample_width):
            raise ValueError(f"part {k + 1} of the reply is {info.rate} Hz x {info.channels}, "
                             f"the first {self.info.rate} Hz x {self.info.channels}")
        first = 0 if k == 0 else self.parts[k - 1].first + self.parts[k - 1].count
        last = k == len(self.texts) - 1
        end = max(segments[-1].end if segments else 0.0, duration)
        if last:
            # The one plan's frames: 0 .. floor(end * rate) of the reply's timeline (engine.timeline).
            total = int(np.floor((first / self.rate + (segments[-1].end if segments else end)) * self.rate + 1e-9)) + 1
            count = max(1, total - first)
        else:
            count = max(1, int(np.ceil(end * self.rate - 1e-9)))
        # Samples up to the next part's first frame: whole samples on the reply's clock, so the
        # rounding never adds up over many parts.
        if last:
            wanted = len(samples) // width
        else:
            wanted = (round((first + count) * info.rate / self.rate)
                      - round(first * info.rate / self.rate))
        pad = b"\x80" if info.sample_width == 1 else b"\x00"     # silence (U8 is offset binary)
        samples = samples[:wanted * width] + pad * (wanted * width - min(len(samples), wanted * width))
        return Part(self.texts[k], segments, first, count, samples)

    def _is_silence(self, label: str) -> bool:
        return self.params.silence is not None and self.params.resolve_label(label) == self.params.silence

    def _plan(self, part: Part, k: int, with_next: Part | None) -> None:
        """Part k's plan (mm) at its frames over its neighbours' phones, then its shaped goals from
        where part k-1 leaves the servos."""
        from animatronic.engine.model import evaluate
        from animatronic.engine.timeline import resolve
        from animatronic.shaping import shape
        from animatronic.trajectory import Trajectory
        around = ([self.parts[k - 1]] if k > 0 else []) + [part] + ([with_next] if with_next is not None else [])
        zero = around[0].first
        segments = [replace(s, start=s.start + (p.first - zero) / self.rate, end=s.end + (p.first - zero) / self.rate)
                    for p in around for s in p.segments]
        frames = part.first + np.arange(part.count)
        plan = evaluate(resolve(segments, self.params, self.fallback), self.params, (frames - zero) / self.rate)
        times = frames / self.rate
        own = [replace(s, start=s.start + part.first / self.rate, end=s.end + part.first / self.rate)
               for s in part.segments]
        start = None
        if k > 0:
            prev = self.parts[k - 1]
            start = (prev.predicted_end, prev.goal_end)
        motion = shape(Trajectory(times, plan, self.params.channels), own, self.params, self.robot,
                       self.cal, enabled=self.shaping, start=start)
        for warning in motion.warnings:
            if warning not in self._noted:
                self._noted.add(warning)
                self.note(f"warning: {warning}\n")
        goals = np.asarray(motion.goals, dtype=np.int64)
        if len(part.goals) == len(goals) and part.goals.size:
            part.swapped_at = 0 if part.reader is None else part.reader.next
            changed = np.flatnonzero(np.any(goals != part.goals, axis=1))
            part.changed_from = int(changed[0]) if len(changed) else None
        part.plan, part.goals = plan, goals            # one assignment each: the loop reads either
        part.predicted_end = np.asarray(motion.predicted[-1], float)
        part.goal_end = goals[-1].astype(float)
        part.with_next = with_next is not None or k == len(self.texts) - 1

    def _publish(self, part: Part) -> None:
        with self._cv:
            self.parts.append(part)
            self._cv.notify_all()
        if self._audio is not None:
            self._audio.append(part.samples)
            if self.complete:
                self._audio.finish()

    # ---- the streaming thread --------------------------------------------------------------
    def open_player(self, enabled: bool) -> None:
        """One player for the whole reply, with every part ready so far queued in it."""
        from animatronic.stream.audio import ChainedPlayer
        if self.player is None:
            with self._cv:
                player = ChainedPlayer(self.info, enabled=enabled)
                for part in self.parts:
                    player.append(part.samples)
                self.player = self._audio = player
                if self.complete:
                    player.finish()

    def wait_part(self, k: int, timeout: float) -> PartFrames | None | bool:
        """Part k's frames when it is ready; None when the reply has no part k (it ended, or
        failed before it); False if it is not ready within `timeout` seconds."""
        with self._cv:
            self._cv.wait_for(lambda: len(self.parts) > k or self.complete or self._closed, timeout)
            if len(self.parts) > k:
                frames = self.parts[k].reader = PartFrames(self.parts[k])
                return frames
            return None if (self.complete or self._closed) else False

    def plan_mm(self) -> np.ndarray:
        """The joined plan (mm, the reply's frames x channels) of the parts ready so far."""
        return np.concatenate([p.plan for p in self.parts]) if self.parts else np.zeros((0, 0))

    def segments(self) -> list[Segment]:
        """Every part's phones on the reply's one timeline (what the one-piece plan plans)."""
        return [replace(s, start=s.start + p.first / self.rate, end=s.end + p.first / self.rate)
                for p in self.parts for s in p.segments]

    def joins(self) -> list[int]:
        """The reply's frame index of each join (a part's first frame, from the second part on)."""
        return [p.first for p in self.parts[1:]]

    def discard(self) -> None:
        """Stop preparing, stop the player (if it never played), remove the temporary files."""
        with self._cv:
            self._closed = True
            self._cv.notify_all()
        self.started.set()
        release(self)
