"""`Head`: a robot head that stays on, speaking utterance after utterance (the public API).

    with Head.open("my-head.yaml", port="/dev/ttyUSB0") as head:   # opened and homed once
        head.say("Ciao!")                                           # blocks until spoken
        reply = head.say("Come stai?", wait=False)                  # a handle: wait(), cancel()
        head.stop()                                                 # barge-in

Two threads do the work. The preparing thread synthesises and plans the queued utterances in order,
a couple ahead, so the next one is ready while the current one plays. The streaming thread alone
touches the bus: it streams each ready utterance (`Runner`: every frame through the session's
SafetyStage), rests at neutral when nothing is ready, and on a fault brings every servo that answers
to neutral (`safe_shutdown`), closes the bus and refuses further speech until `reset()`. Closing the
head (leaving the `with` block, Ctrl-C, SIGTERM) cuts the utterance, then the session's own exit
brings the head to neutral, holds or releases torque as the robot file says and closes the bus.
"""

from __future__ import annotations

import collections
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

from animatronic.bus.base import BusFault
from animatronic.errors import AnimatronicError, ConfigError, FaultError
from animatronic.languages import DEFAULT_LANGUAGE
from animatronic.head.chain import Reply
from animatronic.head.phrases import split_reply
from animatronic.head.prepare import Planner, Prepared
from animatronic.head.runner import Runner
from animatronic.head.utterance import Utterance, UtteranceResult
from animatronic.stream.safety import safe_shutdown
from animatronic.stream.session import RobotSession

#: How many queued utterances are prepared ahead of the one speaking (each holds a wav, a player).
PREPARE_AHEAD = 2
#: At rest, how often the servos are looked at (the driver's telemetry and fault checks), so a
#: servo unplugged, reset or in error while the head waits is reported now, not at the next say.
IDLE_CHECK_S = 0.2

#: on_event(utterance_id, event, fields): queued, started, finished, stopped, error, fault
#: (a fault found while the head was at rest has utterance_id None).
EventFn = Callable[[Any, str, dict], None]


def error_line(e: BaseException) -> str:
    """The message the CLI would print after `error: ` for this exception."""
    if isinstance(e, OSError) and not isinstance(e, AnimatronicError):
        return (f"{e.filename}: " if e.filename else "") + str(e.strerror or e)
    return str(e)


class Head:
    """An open, homed robot head. Make one with `Head.open(...)`; close it (or use `with`)."""

    def __init__(self, planner: Planner, session_args: dict[str, Any], *, tts: str = "festival",
                 audio: bool = True, on_event: EventFn | None = None,
                 log: Callable[[str], object] = sys.stderr.write) -> None:
        self.planner = planner
        self.robot = planner.robot
        self.tts = tts
        self.audio = audio
        self.on_event = on_event
        self.log = log
        self._session_args = session_args
        self._session: RobotSession | None = None
        self._runner: Runner | None = None
        self._cv = threading.Condition()
        self._queue: collections.deque[Utterance] = collections.deque()
        self._current: Utterance | None = None
        self._fault: str | None = None
        self._closing = False
        self._reset_wanted: threading.Event | None = None
        self._reset_error: BaseException | None = None
        self.spoken = 0                      # utterances finished
        self._threads: list[threading.Thread] = []

    # ---- opening and closing ---------------------------------------------------------------
    @classmethod
    def open(cls, robot: str | None = None, port: str | None = None, *, lang: str = DEFAULT_LANGUAGE,
             params: str | None = None, tts: str = "festival", audio: bool = True,
             shaping: bool = True, trace: str | None = None, sim_faults: str | None = None,
             on_event: EventFn | None = None,
             log: Callable[[str], object] = sys.stderr.write) -> "Head":
        """Load the robot file (default: the shipped Dynamixel head), open its bus (`port`, else
        the file's; "sim" starts the simulator), bring every servo gently to neutral. `shaping`
        False streams the calibrated plan unshaped (`--shaping off`)."""
        from animatronic.languages import check_language
        from animatronic.resolver import Request, load_params, load_robot
        from animatronic.tts import check_tts
        check_tts(tts, "tts")
        param_set = load_params(Request("", lang=check_language(lang, "lang"), params=params,
                                        named="field"))
        robot_file = load_robot(robot, param_set.channels)
        planner = Planner(robot_file, param_set, params, lang, shaping=shaping, note=log)
        head = cls(planner, {"port": port, "trace_path": trace, "sim_faults": sim_faults},
                   tts=tts, audio=audio, on_event=on_event, log=log)
        if audio:
            from animatronic.stream.audio import sound_device
            available, why = sound_device()
            if not available:
                log(f"note: no audio ({why}): every utterance streams on the same clock without it\n")
        try:
            planner.warm_up()
            if tts == "festival":
                planner.warm_up_festival()
            head._connect()
        except BaseException:
            planner.close()
            raise
        head._start_threads()
        return head

    def _connect(self) -> None:
        from animatronic.simbus import open_robot_bus
        _, cal = self.planner.for_lang(None)
        session = RobotSession(self.robot, cal, opener=open_robot_bus, log=self.log,
                               **self._session_args)
        session.__enter__()          # connected, every servo at neutral (or an exception, closed)
        self._session, self._runner = session, Runner(session)

    def _start_threads(self) -> None:
        for target, name in ((self._prepare_loop, "head-prepare"), (self._stream_loop, "head-stream")):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)

    def __enter__(self) -> "Head":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Cut what is speaking, drop the queue, go to neutral, torque as configured, close the bus.
        Idempotent. Call it from the thread that handles Ctrl-C (the main thread): stop signals
        are held until it is done, then raised."""
        from animatronic.signals import deferred
        with deferred():
            with self._cv:
                if self._closing and not self._threads:
                    return
                self._closing = True
                self._flush_locked("the head was closed")
                if self._current is not None:
                    self._current.cancelled.set()
                self._cv.notify_all()
            # An alignment running for a play is given up now (its result would be dropped):
            # the worker process ends with the head, before the mouth's way to rest.
            self.planner.aligner.close()
            for t in self._threads:
                t.join(timeout=10.0)
            self._threads = []
            session, self._session = self._session, None
            if self._runner is not None:
                self._runner.drop()
            try:
                if session is not None:
                    session.__exit__(None, None, None)   # safe_shutdown: neutral, hold/release, close
            finally:
                self.planner.close()                     # the Festival process

    # ---- requests --------------------------------------------------------------------------
    def say(self, text: str, *, lang: str | None = None, voice: str | None = None,
            speed: float = 1.0, no_audio: bool = False, wait: bool = True,
            id: Any = None) -> Utterance:
        """Speak `text` after what is queued. With `wait` (default) block until it has ended and
        raise its error or fault; otherwise return its handle at once."""
        if not isinstance(text, str) or not text.strip():
            raise ConfigError("text: nothing to say")
        self.planner.for_lang(lang)          # an unknown language is refused now, not later
        return self._enqueue(Utterance(self.cancel, "say", {"text": text, "lang": lang, "voice": voice,
                                                     "speed": speed, "no_audio": no_audio}, id), wait)

    def play(self, timings: str | None = None, wav: str | None = None, *, text: str | None = None,
             lang: str | None = None, fmt: str = "auto", no_audio: bool = False, no_check: bool = False,
             wait: bool = True, id: Any = None) -> Utterance:
        """Speak speech made elsewhere: a timing file (any format `plan` reads, or a word timing
        file: ElevenLabs, Whisper, CSV words) and its audio; or `wav` alone (WAV, MP3, FLAC, OGG)
        with its `text`, aligned to it (`head.play(wav="reply.mp3", text="...")`). The input is
        read and planned now, so a bad one raises here (`TimingError`). `no_check`: take an
        aligned text even where its scores say the recording does not say it (`--no-check`)."""
        utterance = Utterance(self.cancel, "play", {"timings": timings, "wav": wav, "text": text, "lang": lang,
                                             "no_audio": no_audio, "no_check": no_check}, id)
        self._check_open()
        utterance.prepared = self.planner.play(timings, wav, lang=lang, fmt=fmt, text=text, no_check=no_check)
        utterance.state = "ready"
        return self._enqueue(utterance, wait)

    def stop(self, flush: bool = False) -> Utterance | None:
        """Cut the utterance speaking now (the mouth goes to neutral within the speed limits);
        with `flush`, drop everything queued too. Returns the utterance that was cut, if any."""
        with self._cv:
            current = self._current
            if flush:
                self._flush_locked("flushed by stop")
            if current is not None:
                current.cancelled.set()
            self._cv.notify_all()
        return current

    def reset(self, timeout: float = 30.0) -> None:
        """Drop the queue, close the bus and open it again, homing every servo to neutral: after a
        fault, the way back to speaking. Raises what reconnecting raised (the head stays faulted)."""
        with self._cv:
            if self._closing:
                raise ConfigError("the head is closed")
            done = threading.Event()
            self._reset_wanted, self._reset_error = done, None
            self._flush_locked("dropped by reset")
            if self._current is not None:
                self._current.cancelled.set()
            self._cv.notify_all()
        if not done.wait(timeout):
            raise FaultError(f"reset did not finish within {timeout:g} s")
        if self._reset_error is not None:
            raise self._reset_error

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until nothing is queued or speaking (or the head faulted or closed); False on
        timeout."""
        with self._cv:
            return self._cv.wait_for(lambda: self._closing or self._fault is not None
                                     or (not self._queue and self._current is None), timeout)

    @property
    def faulted(self) -> bool:
        return self._fault is not None

    @property
    def status(self) -> dict[str, Any]:
        """state (idle, preparing, speaking, fault, closed), current, queued ids, spoken, fault message."""
        with self._cv:
            state = ("closed" if self._closing else "fault" if self._fault is not None
                     else "speaking" if self._current is not None
                     else "preparing" if self._queue else "idle")
            return {"state": state, "current": None if self._current is None else self._current.id,
                    "queued": [u.id for u in self._queue], "spoken": self.spoken,
                    "fault": self._fault, "robot": self.robot.name, "rate_hz": self.robot.rate_hz}

    # ---- internals: the queue --------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closing:
            raise ConfigError("the head is closed")
        if self._fault is not None:
            raise FaultError(f"the head is stopped after a fault ({self._fault}): "
                             "send reset (or restart) to speak again")

    def _enqueue(self, utterance: Utterance, wait: bool) -> Utterance:
        with self._cv:
            try:
                self._check_open()
            except AnimatronicError:
                if utterance.prepared is not None:
                    utterance.prepared.discard()
                raise
            self._queue.append(utterance)
            position = len(self._queue) + (self._current is not None)
            self._emit(utterance, "queued", {"position": position})
            self._cv.notify_all()
        if wait:
            result = utterance.wait()
            if isinstance(utterance.error, AnimatronicError):
                raise utterance.error
            if result.state in ("error", "fault"):
                raise FaultError(result.message)
        return utterance

    def cancel(self, utterance: Utterance) -> None:
        """Cut `utterance` if it is speaking, or drop it from the queue (`Utterance.cancel`)."""
        with self._cv:
            if utterance is self._current:
                utterance.cancelled.set()
            elif utterance in self._queue:
                self._queue.remove(utterance)
                utterance.cancelled.set()
                self._end(utterance, UtteranceResult("stopped"), {"queued": True})
            self._cv.notify_all()

    def _flush_locked(self, why: str) -> None:
        while self._queue:
            utterance = self._queue.popleft()
            utterance.cancelled.set()
            self._end(utterance, UtteranceResult("stopped", message=why), {"queued": True})

    def _end(self, utterance: Utterance, result: UtteranceResult, fields: dict[str, Any]) -> None:
        if result.state in ("error", "fault"):
            fields = {"message": result.message, **fields}
        utterance.end(result, lambda: self._emit(utterance, result.state, fields))

    def _emit(self, utterance: Utterance, event: str, fields: dict[str, Any]) -> None:
        if self.on_event is not None:
            try:
                self.on_event(utterance.id, event, fields)
            except Exception as e:  # noqa: BLE001 - a client's callback must not stop the head
                self.log(f"warning: event callback failed: {e!r}\n")

    # ---- the preparing thread --------------------------------------------------------------
    def _next_to_prepare(self) -> Utterance | None:
        for utterance in list(self._queue)[:PREPARE_AHEAD]:
            if utterance.state == "queued":
                return utterance
        return None

    def _prepare_loop(self) -> None:
        while True:
            with self._cv:
                while not self._closing and (utterance := self._next_to_prepare()) is None:
                    self._cv.wait()
                if self._closing:
                    return
                utterance.state = "preparing"
            prepared: Prepared | Reply | None = None
            error: BaseException | None = None
            r = utterance.request
            try:
                texts = split_reply(r["text"])
                if len(texts) > 1:       # a long reply: its first part now, the rest below
                    prepared = self.planner.reply(texts, lang=r["lang"], voice=r["voice"],
                                                  speed=r["speed"], tts=self.tts)
                else:
                    prepared = self.planner.say(r["text"], lang=r["lang"], voice=r["voice"],
                                                speed=r["speed"], tts=self.tts)
                prepared.open_player(self.audio and not r["no_audio"])
            except (AnimatronicError, OSError) as e:
                error = e
            except Exception as e:  # noqa: BLE001 - one bad request must not stop the head
                error = e
            with self._cv:
                if utterance.done or utterance.cancelled.is_set() or utterance not in self._queue:
                    if prepared is not None:
                        prepared.discard()
                    continue
                if error is not None:
                    utterance.error = error
                    self._queue.remove(utterance)
                    self._end(utterance, UtteranceResult("error", message=error_line(error)), {})
                else:
                    utterance.prepared, utterance.state = prepared, "ready"
                self._cv.notify_all()
            if isinstance(prepared, Reply) and error is None:
                self._prepare_rest(utterance, prepared)

    def _prepare_rest(self, utterance: Utterance, reply: Reply) -> None:
        """The rest of a long reply, part by part, while its first parts speak (head/chain.py);
        given up when it is cut, dropped or the head closes (its end discards the reply)."""
        while not reply.started.wait(0.05):
            if self._closing or utterance.done or utterance.cancelled.is_set():
                return
        while not (self._closing or utterance.done or utterance.cancelled.is_set()):
            if not reply.prepare_next():
                break

    # ---- the streaming thread (the only one that touches the bus) ---------------------------
    def _stream_loop(self) -> None:
        next_check = time.monotonic() + IDLE_CHECK_S
        while True:
            with self._cv:
                while True:
                    if self._reset_wanted is not None:
                        utterance, task = None, "reset"
                        break
                    if self._closing:
                        return
                    if self._queue and self._queue[0].state == "ready" and self._fault is None:
                        utterance, task = self._queue.popleft(), "speak"
                        self._current = utterance
                        utterance.state = "speaking"
                        break
                    if self._runner is not None and self._runner.armed:
                        utterance, task = None, "rest"
                        break
                    if self._runner is None or self._fault is not None:
                        self._cv.wait()
                        continue
                    wait_s = next_check - time.monotonic()
                    if wait_s <= 0:
                        utterance, task = None, "check"
                        next_check = time.monotonic() + IDLE_CHECK_S
                        break
                    self._cv.wait(wait_s)
            try:
                if task == "reset":
                    self._do_reset()
                elif task == "rest":
                    assert self._runner is not None
                    self._runner.rest(interrupt=self._next_is_ready)
                elif task == "check":
                    assert self._runner is not None
                    self._runner.idle_check()
                else:
                    self._speak(utterance)
            except BaseException as e:  # noqa: BLE001 - every fault ends in the safe pose
                self._on_fault(e, utterance)

    def _next_is_ready(self) -> bool:
        """Whether an utterance waits, ready, to be spoken (it then cuts the way to rest short)."""
        with self._cv:
            return (bool(self._queue) and self._queue[0].state == "ready" and self._fault is None
                    and self._reset_wanted is None and not self._closing)

    def _speak(self, utterance: Utterance) -> None:
        assert self._runner is not None and utterance.prepared is not None
        started: dict[str, float] = {}

        def on_first_frame(now: float) -> None:
            utterance.first_frame_at = now
            if isinstance(utterance.prepared, Reply):
                utterance.prepared.started.set()     # its next part is prepared from now on
            started["latency_s"] = now - utterance.requested_at
            self._emit(utterance, "started", {"latency_s": round(now - utterance.requested_at, 4),
                                              **{k: round(v, 4) for k, v in utterance.prepared.steps_s.items()}})

        stats, cut = self._runner.speak(utterance.prepared, utterance.cancelled,
                                        self.audio and not utterance.request.get("no_audio"),
                                        on_first_frame)
        if cut and not self._closing and self._reset_wanted is None:
            self._runner.rest()           # barge-in: to neutral within the speed limits
        failed = getattr(utterance.prepared, "error", None) if not cut else None
        state = "stopped" if cut else "error" if failed is not None else "finished"
        result = UtteranceResult(state, stats.frames_sent, stats.late, stats.skipped,
                                 started.get("latency_s"), sent_frames=list(stats.sent_frames),
                                 message="" if failed is None else error_line(failed))
        fields = {"frames": stats.frames_sent, "late": stats.late, "skipped": stats.skipped}
        if isinstance(utterance.prepared, Reply):
            fields["parts"] = len(utterance.prepared.parts)
        if utterance.first_frame_at is not None and stats.send_times:
            fields["first_frame_at"] = round(utterance.first_frame_at, 6)
            fields["last_frame_at"] = round(stats.send_times[-1], 6)
        with self._cv:
            self._current = None
            if not cut:
                self.spoken += 1
            self._end(utterance, result, fields)
            self._cv.notify_all()

    def _on_fault(self, error: BaseException, utterance: Utterance | None) -> None:
        """Safe pose, bus closed, the fault reported; further speech refused until reset."""
        session, runner = self._session, self._runner
        self._session = self._runner = None
        if runner is not None:
            runner.drop()
        fault = error if isinstance(error, BusFault) else None
        if session is not None and session.bus is not None and session.pose is not None:
            safe_shutdown(session.bus, session.pose, session.neutral, session.stage,
                          session.rate_hz, self.robot.neutral_speed, self.robot.on_exit, fault,
                          self.log)
            session.close()
        message = error_line(error) if isinstance(error, (AnimatronicError, OSError)) else \
            f"internal error: {error!r}"
        fields: dict[str, Any] = {}
        if fault is not None and fault.servo_id is not None:
            fields["servo"] = next((s.name for s in self.robot.servos.values()
                                    if s.id == fault.servo_id), None)
        with self._cv:
            self._fault = message
            self._current = None
            if utterance is not None:
                utterance.error = FaultError(message)
                self._end(utterance, UtteranceResult("fault", message=message), fields)
            elif self.on_event is not None:    # found at rest: nobody's utterance, tell everyone
                try:
                    self.on_event(None, "fault", {"message": message, **fields})
                except Exception as e:  # noqa: BLE001 - a client's callback must not stop the head
                    self.log(f"warning: event callback failed: {e!r}\n")
            self._flush_locked(f"not spoken: the head faulted ({message})")
            if self._reset_wanted is not None:
                self._reset_error = error
                self._reset_wanted.set()
                self._reset_wanted = None
            self._cv.notify_all()

    def _do_reset(self) -> None:
        session, self._session, self._runner = self._session, None, None
        if session is not None:
            session.__exit__(None, None, None)
        # Injected simulator faults describe the run they were given for: the bus opened again
        # after a reset is the repaired one (a fault that came back would fault it again).
        self._session_args = {**self._session_args, "sim_faults": None}
        self._connect()
        with self._cv:
            self._fault = None
            assert self._reset_wanted is not None
            self._reset_wanted.set()
            self._reset_wanted = None
            self._cv.notify_all()
