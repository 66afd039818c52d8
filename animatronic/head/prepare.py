"""Getting an utterance ready to stream: text (or timings + wav) -> segments -> plan -> device goals.

The steps are those of `say` and `stream` (Festival, kept open as one process for every reply,
or espeak-ng; the shipped or given parameter set, then `pipeline.plan_utterance`: the engine at
the robot's rate, the robot's calibration and the shaping stage), run ahead of time in the head's
preparing thread so that an utterance is ready while the one before it still plays. The result is a `Prepared`: the goal of every frame (before the SafetyStage, which the streaming
thread applies last), the wav, and how long each step took (the `started` event reports them).
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from animatronic.errors import ConfigError
from animatronic.head.aligner import WORKER_KINDS, Aligner
from animatronic.languages import DEFAULT_LANGUAGE

if TYPE_CHECKING:
    from animatronic.engine.params import ParamSet
    from animatronic.head.chain import Reply
    from animatronic.resolver import Request, Resolved
    from animatronic.stream.audio import AudioPlayer
    from calib.robot import Robot
    from calib.transmission import Calibration


@dataclass
class Prepared:
    """One utterance, planned: `goals[k]` is the device goal of frame k (voice time k / rate)."""

    goals: np.ndarray                     # int64 [frames, servos], before the SafetyStage
    wav: str | None                       # the audio to play in step (None: the clock alone)
    steps_s: dict[str, float] = field(default_factory=dict)   # "tts", "plan": seconds each
    tmpdir: str | None = None             # removed by `discard`
    player: "AudioPlayer | None" = None   # opened ahead, so the sound device is ready in time
    resolved_in: int | None = None        # the pid of the process that read (aligned) the input

    def open_player(self, enabled: bool) -> None:
        """Start the audio player now (aplay opens the device while the previous one speaks)."""
        from animatronic.stream.audio import AudioPlayer
        if self.player is None:
            self.player = AudioPlayer(self.wav, enabled=enabled)

    def discard(self) -> None:
        """Stop its player (if it never played) and remove its temporary files."""
        release(self)


def release(item: "Prepared | Reply") -> None:
    """Stop an item's player (if it never played) and remove its temporary folder: the end of
    `Prepared.discard` and of a long reply's (`head.chain.Reply.discard`)."""
    if item.player is not None:
        item.player.stop()
        item.player = None
    if item.tmpdir is not None:
        shutil.rmtree(item.tmpdir, ignore_errors=True)
        item.tmpdir = None


class Planner:
    """Plans for one robot; the parameter set and calibration of each language are loaded once."""

    def __init__(self, robot: "Robot", params: "ParamSet", params_path: str | None = None,
                 lang: str = DEFAULT_LANGUAGE, shaping: bool = True,
                 note: Callable[[str], object] = sys.stderr.write) -> None:
        from calib.transmission import Calibration
        self.robot = robot
        self.shaping = shaping
        self.note = note
        self.params_path = params_path
        self.default_lang = lang
        key = lang if params_path is None else "--params"
        self._by_lang = {key: (params, Calibration(robot, channels=params.channels))}
        self._festival = None     # a FestivalSession, started by the first Festival request
        self._closed = False
        # Recordings are aligned in a child process, started by the first (head/aligner.py: the
        # alignment holds the GIL, which the streaming thread needs every frame).
        self.aligner = Aligner()

    def close(self) -> None:
        """End the alignment worker and the Festival process, if started (a request either is
        running fails: "the head is closed")."""
        self._closed = True
        self.aligner.close()
        festival, self._festival = self._festival, None
        if festival is not None:
            festival.close()

    def warm_up(self) -> None:
        """Import and run once what the first request would (timing readers, the engine, the
        shaping stage with its solver and closure rows): done at open, so that the first reply
        starts as quickly as the tenth (a plan of silence alone never reaches the solver, and
        its first set-up cost the first reply ~0.4 s)."""
        import animatronic.timings  # noqa: F401 - imported for its side effect: loaded modules
        from animatronic.segments import Segment
        params, _ = self.for_lang(None)
        silence = params.silence or params.phonemes[0]
        closing = [ph for ph in params.phonemes if ph in params.closures]
        if not closing:
            self.goals([Segment(silence, 0.0, 0.1), Segment(silence, 0.1, 0.2)], None)
            return
        # /a m a m a/-like: the most open phoneme between closures, at a normal syllable rate.
        jaw = params.channels.index("JO") if "JO" in params.channels else 0
        opening = params.phonemes[int(np.argmax(params.coefficient("target")[:, jaw]))]
        labels = [silence] + [opening, closing[0]] * 3 + [opening, silence]
        self.goals([Segment(label, 0.1 * k, 0.1 * (k + 1)) for k, label in enumerate(labels)], None)

    def warm_up_festival(self) -> None:
        """Start Festival with the default language's voice loaded (~0.2 s, once), so that no
        reply waits for it. Without Festival (a head that only plays) nothing happens: the first
        `say` reports it."""
        from animatronic.errors import TTSError
        try:
            self._festival_session().preload(self.default_lang)
        except (TTSError, ConfigError):      # (a language Festival does not speak: the same)
            pass

    def _festival_session(self):
        from animatronic.errors import TTSError
        from animatronic.tts.festival_session import FestivalSession
        if self._closed:
            raise TTSError("Festival was closed with the head")
        if self._festival is None:
            self._festival = FestivalSession()
        return self._festival

    def for_lang(self, lang: str | None) -> tuple["ParamSet", "Calibration"]:
        from animatronic.languages import check_language
        from animatronic.resolver import Request, load_params
        from calib.transmission import Calibration
        lang = check_language(lang or self.default_lang, "lang")
        key = lang if self.params_path is None else "--params"
        if key not in self._by_lang:
            params = load_params(Request("", lang=lang, params=self.params_path, named="field"))
            self._by_lang[key] = (params, Calibration(self.robot, channels=params.channels))
        return self._by_lang[key]

    def goals(self, segments, lang: str | None) -> np.ndarray:
        """Segments -> plan at the robot's rate -> shaped motion (as `say` and `stream` have it:
        pipeline.plan_utterance) -> the device goal of every frame."""
        from animatronic.resolver import Resolved
        return self.plan(Resolved("segments", "", "", list(segments)), lang)

    def plan(self, got: "Resolved", lang: str | None) -> np.ndarray:
        """A resolved input -> plan at the robot's rate -> shaped motion (pipeline.plan_input, as
        `say` and `stream` have it) -> the device goal of every frame."""
        from animatronic.pipeline import plan_input
        params, cal = self.for_lang(lang)
        utterance = plan_input(got, self.robot, cal, shaping=self.shaping,
                               note=lambda line: self.note(line + "\n"), params=params)
        return np.asarray(utterance.motion.goals, dtype=np.int64)

    def request(self, source: str, kinds: tuple[str, ...], lang: str | None, **options) -> "Request":
        """A resolver request in the head's defaults; messages name the protocol's fields."""
        from animatronic.resolver import Request
        return Request(source, kinds, lang=lang or self.default_lang, params=self.params_path,
                       named="field", **options)

    def say(self, text: str, lang: str | None = None, voice: str | None = None, speed: float = 1.0,
            tts: str = "festival") -> Prepared:
        """Synthesise `text` into a private temporary wav and plan it."""
        from animatronic.resolver import check_request, resolve
        request = check_request(self.request(text, ("text",), lang, voice=voice, speed=speed, tts=tts))
        if tts == "espeak":
            from animatronic.tts.espeak import synthesize
        else:
            synthesize = self._festival_session().synthesize   # one process for every reply
        params, _ = self.for_lang(lang)
        tmp = tempfile.mkdtemp(prefix="animatronic-head-")
        try:
            wav = os.path.join(tmp, "say.wav")
            t0 = time.monotonic()
            got = resolve(request, params=params, synthesize=synthesize, audio_path=wav)
            t1 = time.monotonic()
            goals = self.plan(got, lang)
            t2 = time.monotonic()
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return Prepared(goals, wav, {"tts_s": t1 - t0, "plan_s": t2 - t1}, tmpdir=tmp)

    def reply(self, texts: list[str], lang: str | None = None, voice: str | None = None,
              speed: float = 1.0, tts: str = "festival") -> "Reply":
        """A reply of several parts (head/phrases.py), its first part synthesised, planned and
        shaped now; the head's preparing thread prepares the rest (`Reply.prepare_next`) while it
        speaks (head/chain.py)."""
        from animatronic.head.chain import Reply
        from animatronic.resolver import check_request, resolve
        if tts == "espeak":
            from animatronic.tts.espeak import synthesize
        else:
            synthesize = self._festival_session().synthesize
        params, cal = self.for_lang(lang)

        def synthesise(text: str, wav: str):
            request = check_request(self.request(text, ("text",), lang, voice=voice, speed=speed, tts=tts))
            got = resolve(request, params=params, synthesize=synthesize, audio_path=wav)
            return list(got.segments), got.fallback

        reply = Reply(texts, synthesise, params, self.robot, cal, shaping=self.shaping, note=self.note)
        try:
            reply.prepare_first()
        except BaseException:
            reply.discard()
            raise
        return reply

    def play(self, timings: str | None, wav: str | None, lang: str | None = None,
             fmt: str = "auto", text: str | None = None, no_check: bool = False) -> Prepared:
        """Speech made elsewhere: a timing file (any format `plan` reads, or a word timing file:
        ElevenLabs, Whisper, CSV words) and its audio; or the audio alone with its `text`, aligned
        (animatronic.align) in the head's alignment worker, a child process (head/aligner.py).
        Audio that is not a WAV the player plays is decoded into one."""
        from animatronic.resolver import Resolved, check_request, detect, resolve
        if timings is None and wav is None:
            raise ConfigError("play: give timings, or wav (with its text)")
        timings, wav = (None if v is None else _file_name(v, name) for v, name in ((timings, "timings"), (wav, "wav")))
        if timings is not None and text is not None:
            raise ConfigError("text: only with a wav alone (a recording to align), not with timings")
        t0 = time.monotonic()
        params, _ = self.for_lang(lang)
        if timings is None:
            request = self.request(wav, ("audio",), lang, transcript=text, no_check=no_check)
        else:
            from animatronic.resolver import is_recording
            if is_recording(timings):
                # (it was "binary data (NUL byte), not a timing file")
                raise ConfigError(f"timings: {timings} is a recording: give it as wav, with its text")
            request = self.request(timings, ("words", "timings"), lang, format=fmt, wav=wav, no_check=no_check)
        tmp = tempfile.mkdtemp(prefix="animatronic-head-")
        try:
            audio_path = os.path.join(tmp, "play.wav")
            request = check_request(request)      # options refused here, before the worker starts
            if detect(request).name in WORKER_KINDS:
                aligned = self.aligner.resolve(request, audio_path)
                got = Resolved(aligned.kind, aligned.source, aligned.title, aligned.segments,
                               params=params, audio=aligned.audio, fallback=request.fallback)
                pid = aligned.pid
            else:
                got = resolve(request, params=params, note=lambda message: None, audio_path=audio_path)
                pid = os.getpid()
            t1 = time.monotonic()
            goals = self.plan(got, lang)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return Prepared(goals, got.audio, {"read_s": t1 - t0, "plan_s": time.monotonic() - t1},
                        tmpdir=tmp, resolved_in=pid)


def _file_name(value: object, field: str) -> str:
    """A file `play` is given: a str or a path (pathlib), named in the message otherwise."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        raise ConfigError(f"{field}: {value!r} is not a file name")
    from animatronic.inputs import STDIN_NAMES
    if value in STDIN_NAMES:
        # A head's stdin is its process's (serve's: the request stream), not a recording.
        raise ConfigError(f"{field}: {value!r} is stdin, not a file: give the file's name")
    return value
