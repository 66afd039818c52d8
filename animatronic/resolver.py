"""The input resolver: whatever a command or the head is given to speak, turned into what the
pipeline plans. `plan`, `say`, `stream`, `preview`, `serve` and `Head` all go through `resolve`.

    from animatronic.resolver import Request, resolve
    got = resolve(Request("docs/papa.segs", kinds=("timings",), lang="it"))
    got.segments, got.params, got.plan, got.audio      # -> pipeline.plan_input(got, robot, cal)

Interface
---------
`Request(source, kinds=..., **options)`: `source` is the TEXT or the path (`-`: stdin); `kinds`
the input kinds the caller accepts (the first of them, in `KINDS` order, whose `claims(source)`
holds is used); every other field is an option, named as on the command line without `--`
(`lang`, `params`, `model`, `format`, `phoneset`, `fallback`, `tts`, `voice`, `speed`, `wav`,
`no_check`, `fapu`, `fap_lower_lip`), plus `robot` (a robot file to load against the channels the input
drives; None: no robot) and `named` ("option": messages name `--speed`; "field": they name
`speed`, the protocol's field, as `serve` and `Head` need). `Request.from_args(args, source,
kinds, **overrides)` reads the options from argparse.

`check_request(request) -> Request`: the options checked (and normalised) for the kind the source
is, before anything is read, synthesised or moves: an option the kind does not take, a speed out
of the synthesiser's range, an unknown language, voice or format, an empty TEXT.

`resolve(request, params=None, synthesize=None, audio_path=None, note=None) -> Resolved`:
- `params`: the parameter set, when the caller holds it already (the head keeps one per
  language); otherwise `load_params(request)` loads it (the one way parameters load: `params`,
  else the shipped set of `lang`; `model` overrides its model) when the kind needs it;
- `synthesize`: the TTS function for TEXT (default `tts.synthesizer(request.tts)`; the head passes
  its long-running Festival session's);
- `audio_path`: where synthesised audio is written (the caller owns and removes it);
- `note(line)`: where `note:` lines go (default stderr; the head silences them).

`Resolved`: `kind`, `segments` (phone segments labelled in the parameter set's phones; for a FAP
file its lip closures as closure phones; none for a trajectory CSV), `params` (the set those labels
are of; None for a trajectory CSV, and for TEXT unless it was given), `plan` (the trajectory in mm
when the input already is one, FAP or trajectory CSV; None: plan the segments), `audio` (the wav to
play in step: synthesised, `wav`, or None for the clock alone), `robot` (loaded when the request
named one), `fallback`, `title`, and `channels` (what a robot file is loaded against).
`pipeline.plan_input(got, robot, cal, ...)` turns it into the shaped motion to stream.

`load_params(request)`, `load_robot(path, channels)` (None: the shipped head), `is_recording(path)`
(the audio kind would claim it: the head's `play` refuses one given as timings), `OPTIONS`,
`add_arguments(parser, kinds)` (what `animatronic.options.add_input_arguments` declares).

Adding an input kind
--------------------
One entry in `KINDS`: `InputKind(name, what, options, claims, read, check=None)`.
- `options`: the names in `OPTIONS` it takes; a new option is declared once in `OPTIONS` and gets
  a `Request` field of the same name. Every command that accepts the kind then declares exactly
  these, with the same help, and refuses them given with a kind that does not take them.
- `claims(source) -> bool`: whether a source is of this kind. Kinds are tried in `KINDS` order, so
  one that recognises content (a header, a file extension) goes before those that take anything
  (timings: any file; text: anything).
- `read(request, context) -> Resolved`: reads it; `context.params()` is the parameter set (given or
  loaded once), `context.note` the note sink, `context.synthesize` / `context.audio_path` the TTS.
  Segments it returns are in the parameter set's labels (relabel with
  `timings.phonesets.map_labels`), on the audio's timeline; `audio` is the wav to play.
- `check(request) -> Request` (optional): the kind's option checks, run before anything is read.
A command then accepts it by naming it in its `KINDS` tuple (`say`: text; `stream`: fap,
trajectory, audio, words, timings; `preview`: audio, words, timings, text; `plan`: audio, words,
timings), and the head by a `Planner` method.

`audio` (a recording, with `transcript`: `--text`) and `words` (an ElevenLabs / Whisper /
WhisperX / CSV word timing file, with an optional `audio` recording) are aligned by
animatronic.align; what plays in step is the recording (decoded into a WAV when it is not one).
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from animatronic.errors import ConfigError
from animatronic.languages import DEFAULT_LANGUAGE, LANGUAGES, check_language
from animatronic.segments import Segment

if TYPE_CHECKING:
    import argparse

    from animatronic.align.core import Alignment
    from animatronic.engine.params import ParamSet
    from animatronic.trajectory import Trajectory
    from calib.robot import Robot

Note = Callable[[str], None]
Synthesize = Callable[..., list]


# ---- the options inputs take ---------------------------------------------------------------
@dataclass(frozen=True)
class Option:
    """One option an input takes: its `Request` field, its flag and how argparse declares it."""

    dest: str
    flag: str
    help: str | Callable[[], str]      # a callable is asked only when the option is declared
    metavar: str | None = None
    choices: tuple[str, ...] | Callable[[], tuple[str, ...]] | None = None
    type: Callable[[str], Any] | None = None
    default: Any = None
    action: str | None = None          # "store_true": a flag

    def add_to(self, parser: "argparse.ArgumentParser") -> None:
        extra: dict[str, Any] = {"default": self.default, "dest": self.dest,
                                 "help": self.help() if callable(self.help) else self.help}
        if self.action is not None:
            extra["action"] = self.action
        for key in ("metavar", "choices", "type"):
            value = getattr(self, key)
            if value is not None:
                extra[key] = value() if key == "choices" and callable(value) else value
        parser.add_argument(self.flag, **extra)


def _timing_formats() -> tuple[str, ...]:
    from animatronic.timings import FORMATS
    return FORMATS


def _lower_lip_modes() -> tuple[str, ...]:
    from animatronic.fap.mapping import LOWER_LIP_MODES
    return LOWER_LIP_MODES


def _format_help() -> str:
    return f"timing format: {', '.join(_timing_formats())} (default: auto, from the content)"


OPTIONS: dict[str, Option] = {o.dest: o for o in (
    Option("lang", "--lang", f"language: the shipped parameter set (and the voice of TEXT; default "
           f"{DEFAULT_LANGUAGE})", choices=LANGUAGES, default=DEFAULT_LANGUAGE),
    Option("params", "--params", "parameter file (default: the shipped set for --lang)",
           metavar="PARAMS.yaml"),
    Option("fallback", "--fallback", "use this phoneme for labels the parameter set lacks",
           metavar="PHONEME"),
    Option("tts", "--tts", "speech synthesiser for TEXT (default festival)",
           choices=("festival", "espeak"), default="festival"),
    Option("voice", "--voice", "TTS voice (Festival: pc_diphone, lp_diphone, kal_diphone)"),
    Option("speed", "--speed", "speech rate factor for TEXT (1.5 = 1.5x faster; Festival "
           "0.25..4, espeak-ng 0.46..2.57)", metavar="FACTOR", type=float, default=1.0),
    Option("format", "--format", _format_help, metavar="FORMAT", default="auto"),
    Option("phoneset", "--phoneset", "relabel the timings from this phone set first (e.g. "
           "espeak-it, mocha); see config/phonesets/", metavar="NAME"),
    Option("wav", "--wav", "the speech to play in step with a file input (preview: to embed)",
           metavar="AUDIO.wav"),
    Option("transcript", "--text", "what AUDIO says, to align it (English without it: its phones "
           "are recognised)", metavar="TEXT"),
    Option("transcript_file", "--text-file", "what AUDIO says, from a UTF-8 file", metavar="FILE"),
    Option("audio", "--audio", "the recording of a word timing file: aligned inside its words' "
           "spans and played in step", metavar="AUDIO"),
    Option("no_check", "--no-check", "take AUDIO's text (or WORDS' words with their recording) even "
           "where the scores say the recording does not say it (docs/align.md)", action="store_true",
           default=False),
    Option("fapu", "--fapu", "the face's FAP units in mm (default: the robot file's, the "
           "parameter file's, else adult averages MNS0=22.3,MW0=52.3)", metavar="MNS0=MM,MW0=MM"),
    Option("fap_lower_lip", "--fap-lower-lip", "lower-lip FAPs from the neutral face (absolute, "
           "default) or relative to the jaw", choices=_lower_lip_modes, default="absolute"),
)}


#: Options whose protocol field (serve, Head) is not the option's dest: an audio input's words
#: are `text` there (as `--text` on the command line).
FIELD_NAMES = {"transcript": "text", "transcript_file": "text_file"}


# ---- a request and what it resolves to ---------------------------------------------------
@dataclass(frozen=True)
class Request:
    """What to speak and how to read it. Fields after `kinds` are the options (see OPTIONS)."""

    source: str
    kinds: tuple[str, ...] = ("timings",)
    lang: str = DEFAULT_LANGUAGE
    params: str | None = None
    model: str | None = None
    format: str = "auto"
    phoneset: str | None = None
    fallback: str | None = None
    tts: str = "festival"
    voice: str | None = None
    speed: float = 1.0
    wav: str | None = None
    fapu: str | None = None
    fap_lower_lip: str = "absolute"
    transcript: str | None = None   # --text: the words of an audio source
    transcript_file: str | None = None
    audio: str | None = None        # --audio: the recording of a word timing file
    no_check: bool = False          # --no-check: an aligned text's scores not looked at
    robot: str | None = None        # a robot file to load against the input's channels (None: none)
    named: str = "option"           # messages name "option"s (--speed) or protocol "field"s (speed)

    def name(self, dest: str) -> str:
        """How a message names option `dest`: its flag on the command line, else the field."""
        if self.named == "field":
            return FIELD_NAMES.get(dest, dest)
        return OPTIONS[dest].flag if dest in OPTIONS else "--" + dest.replace("_", "-")

    @classmethod
    def from_args(cls, args: "argparse.Namespace", source: str, kinds: Sequence[str],
                  **overrides: Any) -> "Request":
        """A request from a command's parsed arguments (options it does not declare keep their
        defaults). `robot` is the caller's to give (an override): a command's `--robot` may mean
        "no robot" (plan, preview) or "the shipped head" (stream) when absent."""
        values = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls)
                  if f.name not in ("source", "kinds", "named", "robot") and hasattr(args, f.name)}
        values.update(overrides)
        return cls(source, tuple(kinds), **values)


@dataclass
class Resolved:
    """What the pipeline plans (see the module docstring)."""

    kind: str
    source: str
    title: str
    segments: list[Segment]
    params: "ParamSet | None" = None
    plan: "Trajectory | None" = None
    audio: str | None = None
    robot: "Robot | None" = None
    fallback: str | None = None     # the phoneme for labels the parameter set lacks (planning)
    alignment: "Alignment | None" = None   # an aligned input's phones and words (`align` writes it)

    @property
    def channels(self) -> tuple[str, ...]:
        """The channels the input drives: a robot file is loaded against these."""
        if self.plan is not None:
            return tuple(self.plan.channels)
        assert self.params is not None, "a phone input without its parameter set"
        return tuple(self.params.channels)


@dataclass
class Context:
    """What a kind's `read` may use besides the request."""

    request: Request
    given_params: "ParamSet | None" = None
    synthesize: Synthesize | None = None
    audio_path: str | None = None
    note: Note = field(default=lambda line: sys.stderr.write(line + "\n"))
    playable: bool = True           # an aligned recording decoded for the player (`align`: no)

    def params(self) -> "ParamSet":
        """The parameter set: the one given, else loaded from the request (once)."""
        if self.given_params is None:
            self.given_params = load_params(self.request)
        return self.given_params


# ---- the kinds ----------------------------------------------------------------------------
@dataclass(frozen=True)
class InputKind:
    name: str                                    # "text", "timings", ...
    what: str                                    # how usage and messages call it: "TEXT"
    options: tuple[str, ...]                     # the OPTIONS it takes
    claims: Callable[[str], bool]                # is `source` of this kind?
    read: Callable[[Request, Context], Resolved]
    check: Callable[[Request], Request] | None = None   # options checked before anything is read


def load_params(request: Request) -> "ParamSet":
    """The parameter set of a request: `params` (a file), else the shipped set for `lang`; `model`
    overrides its model."""
    from animatronic.engine.params import default_params_path
    from animatronic.engine.params import load_params as load
    path = request.params if request.params else default_params_path(check_language(request.lang, request.name("lang")))
    params = load(path)
    return params.with_model(request.model) if request.model else params


def load_robot(path: str | None, channels: Sequence[str]) -> "Robot":
    """A robot file (None: the shipped five-servo Dynamixel head), its drive channels checked
    against `channels`."""
    from animatronic.paths import default_robot
    from calib.robot import load_robot as load
    return load(path or default_robot(), channels=list(channels))


def _is_file(source: str) -> bool:
    """A regular file, or `-` / a pipe / a device given as an input (read once, animatronic.inputs)."""
    if source == "-":
        return True
    try:
        return os.path.isfile(source) or (os.path.exists(source) and not os.path.isdir(source))
    except (OSError, ValueError):
        return False


def _claims_fap(source: str) -> bool:
    if not _is_file(source) and not source.lower().endswith(".fap"):
        return False
    from animatronic.fap.convert import looks_like_fap
    return looks_like_fap(source)


def is_trajectory_csv(source: str) -> bool:
    """A trajectory CSV (as `plan` writes it): its first line's first column is `time_s`."""
    if not _is_file(source):
        return False
    from animatronic.errors import TimingError
    from animatronic.inputs import read_bytes   # a pipe is read once and kept for the reader
    try:
        head = read_bytes(source, 4096)[:4096]
    except TimingError:
        return False
    first = head.decode("utf-8", errors="replace").split("\n", 1)[0]
    return first.split(",")[0].strip().lstrip("\ufeff") == "time_s"


def _check_text(request: Request) -> Request:
    """Speed (one range per synthesiser, one message), language, voice, something to say."""
    from animatronic.tts import check_speed, check_tts
    check_tts(request.tts, request.name("tts"))
    speed = check_speed(request.speed, request.tts, request.name("speed"))
    if not isinstance(request.source, str) or not request.source.strip():
        raise ConfigError(("text" if request.named == "field" else "TEXT") + ": nothing to say")
    check_language(request.lang, request.name("lang"))
    if request.tts == "festival" and request.voice is not None:
        from animatronic.tts.festival import check_voice
        check_voice(request.lang, request.voice, request.name)
    return dataclasses.replace(request, speed=speed)


def _read_text(request: Request, ctx: Context) -> Resolved:
    from animatronic.tts import synthesizer
    synthesize = ctx.synthesize or synthesizer(request.tts)
    kwargs: dict[str, Any] = {"voice": request.voice} if request.voice else {}
    if request.tts == "espeak" and request.fallback is not None:
        # espeak-ng's phonemes are mapped by a phone set, whose error suggests a fallback.
        kwargs["fallback"] = request.fallback
    segments = synthesize(request.source, lang=request.lang, speed=request.speed,
                          wav_path=ctx.audio_path, timeout=30.0, **kwargs)
    return Resolved("text", request.source, request.source.strip(), list(segments),
                    params=ctx.given_params, audio=ctx.audio_path)


def _read_timings(request: Request, ctx: Context) -> Resolved:
    """A timing file, relabelled from a foreign phone set: the one asked for, or, when some labels
    are not the parameter set's and exactly one shipped reading of them fits, that one."""
    from animatronic.timings import detect_format, read_timings
    params = ctx.params()
    check_fallback(request, params)
    audio = _audio(request, ctx)
    segments = read_timings(request.source, fmt=request.format)
    phoneset = request.phoneset
    if not phoneset:
        labels = {s.label for s in segments}
        if any(params.resolve_label(label) is None for label in labels):
            from animatronic.timings.phonesets import guess_phoneset
            fmt = request.format if request.format != "auto" else detect_format(request.source)
            phoneset = guess_phoneset(labels, request.lang, fmt)
            if phoneset:
                ctx.note(f"note: {request.source}: labels read as phone set {phoneset} "
                         f"({request.name('phoneset')} to choose)")
    if phoneset:
        from animatronic.timings.phonesets import map_labels
        segments = map_labels(segments, phoneset=phoneset, fallback=request.fallback)
    return Resolved("timings", request.source, os.path.basename(request.source), segments,
                    params=params, audio=audio)


def _audio(request: Request, ctx: Context) -> str | None:
    """The `wav` to play in step, checked: a broken one is refused before anything moves. Audio
    the player cannot play as it is (MP3, FLAC, OGG: what another TTS sends; a float or
    multichannel WAV) is decoded into a 16-bit mono WAV first, as a recording to align is."""
    if request.wav is None:
        return None
    from animatronic.align.audio import is_wav_container, looks_like_audio
    from animatronic.tts.wav import wav_info
    refused: ConfigError | None = None
    if is_wav_container(request.wav) or not looks_like_audio(request.wav):
        try:
            info = wav_info(request.wav, request.name("wav"))
        except ConfigError as e:
            if not is_wav_container(request.wav):
                raise                                   # not audio at all: wav_info says why
            # a WAV `wave` does not read (float, EXTENSIBLE): decoded below, as a recording to
            # align is; if that fails too, wav_info's reason is the one said
            info, refused = None, e
        if info is not None and info.sample_width in (1, 2, 3, 4) and info.channels in (1, 2):
            return request.wav                          # integer PCM the player plays as it is
    from animatronic.align.audio import decode_audio, playable_wav
    from animatronic.errors import TimingError
    try:      # only played, not aligned: silence is no error here
        samples, rate = decode_audio(request.wav)
    except TimingError as e:
        if refused is not None and "not a readable audio file" in str(e):
            raise refused from None
        raise TimingError(f"{request.name('wav')} {e}") from None
    return playable_wav(request.wav, samples, rate, ctx.audio_path or _scratch_file())


def _read_fap(request: Request, ctx: Context) -> Resolved:
    """A FAP file as the six channels in mm, in the robot file's units (unless `fapu`); its lip
    closures are named after the first bilabial closure phone of the parameter set, so shaping holds
    them shut; a set that declares none leaves them to the file's own motion."""
    from animatronic.fap.convert import closure_segments, read_fap_trajectory
    from animatronic.fap.fapu import FAPU, parse_fapu_option
    from animatronic.fap.mapping import CHANNELS
    robot = load_robot(request.robot, CHANNELS) if request.robot else None
    units = FAPU()
    if robot is not None and robot.fapu:
        units = units.updated(robot.fapu)
    if request.fapu:
        units = units.updated(parse_fapu_option(request.fapu))
    traj = read_fap_trajectory(request.source, units, request.fap_lower_lip)
    params = ctx.params()
    label = next((ph for ph, kind in params.closures.items() if kind == "bilabial"), None)
    segments = closure_segments(traj, label) if label else []
    return Resolved("fap", request.source, os.path.basename(request.source), segments,
                    params=params if segments else None, plan=traj, robot=robot,
                    audio=_audio(request, ctx))


def _read_trajectory(request: Request, ctx: Context) -> Resolved:
    from animatronic.trajectory import read_csv
    traj = read_csv(request.source)
    return Resolved("trajectory", request.source, os.path.basename(request.source), [],
                    plan=traj, audio=_audio(request, ctx))


def _claims_audio(source: str) -> bool:
    if not _is_file(source):
        return False
    from animatronic.align.audio import looks_like_audio, named_audio
    return looks_like_audio(source) or named_audio(source)


def is_recording(source: str) -> bool:
    """Whether `source` is a file the audio kind claims (its content, or its name's extension)."""
    return _claims_audio(source)


def _claims_words(source: str) -> bool:
    if not _is_file(source):
        return False
    from animatronic.align.wordfiles import looks_like_words
    return looks_like_words(source)


def _transcript(request: Request) -> str | None:
    """`transcript`, or the text of `transcript_file` (both: refused)."""
    if request.transcript is not None and not isinstance(request.transcript, str):
        raise ConfigError(f"{request.name('transcript')}: {request.transcript!r} is not a text")
    if request.transcript_file is None:
        return request.transcript
    if request.transcript is not None:
        raise ConfigError(f"{request.name('transcript')} and {request.name('transcript_file')}: one or the other")
    from animatronic.align.core import read_text_file
    return read_text_file(request.transcript_file, request.name("transcript_file"))


def _aligned(request: Request, ctx: Context, kind: str, result, samples, rate, recording: str) -> Resolved:
    """An alignment as the pipeline takes it, with the recording to play (decoded into a 16-bit WAV
    when the player cannot play the file itself)."""
    from animatronic.align.audio import playable_wav
    params = ctx.params()
    # a name of its own: a fixed one would be overwritten by the next recording this process resolves
    wav = playable_wav(recording, samples, rate, ctx.audio_path or _scratch_file()) if ctx.playable else None
    return Resolved(kind, request.source, os.path.basename(request.source), list(result.phones),
                    params=params, audio=wav, alignment=result)


_SCRATCH: list[str] = []


def _scratch_file() -> str:
    """A new file name in the scratch folder (one process may decode several recordings)."""
    import tempfile
    fd, path = tempfile.mkstemp(suffix=".wav", dir=_scratch())
    os.close(fd)
    return path


def _scratch_folder() -> str:
    """A new folder in the scratch folder."""
    import tempfile
    return tempfile.mkdtemp(dir=_scratch())


def _scratch() -> str:
    """A private folder for decoded audio, removed when the process exits."""
    if not _SCRATCH:
        import atexit
        import shutil
        import tempfile
        _SCRATCH.append(tempfile.mkdtemp(prefix="animatronic-audio-"))
        atexit.register(shutil.rmtree, _SCRATCH[0], True)
    return _SCRATCH[0]


def _progress(name: str, note: Note) -> Callable[[float], None]:
    """Long audio's alignment progress as lines through `note` (stderr; the head drops them)."""
    from animatronic.align.core import progress_lines
    return progress_lines(name, note)


def _read_audio(request: Request, ctx: Context) -> Resolved:
    """A recording and its words (`transcript`): force-aligned (animatronic.align); with no words,
    English phones are recognised, other languages refused."""
    from animatronic.align.audio import load_audio
    from animatronic.align.core import align_samples, recognize_samples
    text = _transcript(request)
    if text is None and request.no_check:
        words = request.name("transcript") + ("" if request.named == "field"    # the protocol has no file
                                              else f" or {request.name('transcript_file')}")
        raise ConfigError(f"{request.name('no_check')}: only with {words} (recognised phones have no "
                          "text to check)")
    _checked_params(request, ctx)      # a bad parameter file or --fallback: refused before aligning
    samples, rate = load_audio(request.source)
    progress = _progress(request.source, ctx.note)
    if text is None:
        result = recognize_samples(samples, rate, request.lang, request.source, progress=progress,
                                   hint=f"give the words with {request.name('transcript')}")
        # exit 0 with far rougher phones: say so, for whoever forgot the text (docs/performance.md:
        # 57 % of boundaries within 20 ms, against 89 % aligned to the words)
        ctx.note(f"note: {request.source}: no words given, so its phones were recognised from the "
                 f"sound alone, far rougher than aligned to its words ({request.name('transcript')})")
    else:
        result = align_samples(samples, rate, text, request.lang, request.source, progress=progress,
                               check=not request.no_check)
    return _aligned(request, ctx, "audio", result, samples, rate, request.source)


def _read_words(request: Request, ctx: Context) -> Resolved:
    """A word timing file (ElevenLabs, Whisper, WhisperX, CSV start,end,word): each word's phones
    spread over its span, or aligned to `audio` inside the spans (`wav` is taken as that audio;
    without either, the audio an ElevenLabs reply carries in itself, if any)."""
    from animatronic.align.core import align_word_file
    if request.audio is not None and request.wav is not None:
        raise ConfigError(f"{request.name('audio')} and {request.name('wav')}: one recording, not two")
    recording = request.audio or request.wav
    shown = recording
    params = _checked_params(request, ctx)
    if recording is None:       # an ElevenLabs reply may carry its audio: aligned to and played
        from animatronic.align.core import embedded_name, embedded_recording
        # a folder of its own: the embedded audio, when it is a WAV, is what plays (see _aligned)
        folder = os.path.dirname(ctx.audio_path) if ctx.audio_path else _scratch_folder()
        recording = embedded_recording(request.source, folder)
        shown = embedded_name(request.source)     # messages name the reply, not the scratch file
    if recording is None:
        if request.no_check:
            raise ConfigError(f"{request.name('no_check')}: only with a recording ({request.source}'s words "
                              f"are spread over their spans, with no scores to check): give it with "
                              f"{request.name('wav' if request.named == 'field' else 'audio')}")
        result = align_word_file(request.source, request.lang)
        return Resolved("words", request.source, os.path.basename(request.source), list(result.phones),
                        params=params, alignment=result)
    from animatronic.align.audio import load_audio
    from animatronic.align.core import align_words_samples
    samples, rate = load_audio(recording)
    result = align_words_samples(request.source, request.lang, samples, rate, shown,
                                 progress=_progress(shown, ctx.note), check=not request.no_check)
    return _aligned(request, ctx, "words", result, samples, rate, recording)


def _checked_params(request: Request, ctx: Context) -> "ParamSet":
    """The parameter set, and `fallback` checked against it."""
    params = ctx.params()
    check_fallback(request, params)
    return params


#: Every input kind, in the order a source is matched against them (content first, text last).
KINDS: tuple[InputKind, ...] = (
    InputKind("fap", "FILE.fap", ("lang", "params", "fapu", "fap_lower_lip", "wav"), _claims_fap,
              _read_fap),
    InputKind("trajectory", "TRAJ.csv", ("wav",), is_trajectory_csv, _read_trajectory),
    InputKind("audio", "AUDIO", ("lang", "params", "fallback", "transcript", "transcript_file", "no_check"),
              _claims_audio, _read_audio),
    InputKind("words", "WORDS", ("lang", "params", "fallback", "audio", "wav", "no_check"), _claims_words,
              _read_words),
    InputKind("timings", "TIMINGS", ("lang", "params", "format", "phoneset", "fallback", "wav"),
              _is_file, _read_timings),
    InputKind("text", "TEXT", ("lang", "params", "fallback", "tts", "voice", "speed"),
              lambda source: True, _read_text, _check_text),
)
BY_NAME = {k.name: k for k in KINDS}

#: A word with a timing file's suffix or a folder in it is a mistyped path, not a sentence.
TIMING_SUFFIXES = (".lab", ".segs", ".seg", ".pho", ".textgrid", ".csv", ".json", ".marks", ".txt",
                   ".htk", ".rec", ".fap")


def kinds(names: Sequence[str]) -> list[InputKind]:
    """The kinds named, in matching order."""
    unknown = [n for n in names if n not in BY_NAME]
    assert not unknown, f"no input kind {unknown}"
    return [k for k in KINDS if k.name in names]


def options_of(names: Sequence[str]) -> list[Option]:
    """The options the kinds `names` take, each once, in the order of OPTIONS."""
    wanted = {o for k in kinds(names) for o in k.options}
    return [o for dest, o in OPTIONS.items() if dest in wanted]


def add_arguments(parser: "argparse.ArgumentParser", names: Sequence[str],
                  skip: Sequence[str] = ()) -> None:
    """Declare on `parser` every option the input kinds `names` take (`skip`: those the command
    declares itself, e.g. `say`'s `--wav OUT.wav`)."""
    for option in options_of(names):
        if option.dest not in skip:
            option.add_to(parser)


def detect(request: Request) -> InputKind:
    """The kind `request.source` is, among `request.kinds`."""
    if not isinstance(request.source, str):
        raise ConfigError(f"{request.source!r}: not a file name or a text")
    accepted = kinds(request.kinds)
    for kind in accepted:
        if kind.claims(request.source):
            if kind.name == "text" and len(accepted) > 1:
                if os.path.isdir(request.source):
                    break       # a folder where a file (or a text) goes: said as one below
                if _looks_like_path(request.source):
                    raise ConfigError(f"{request.source}: no such file (a path, not a sentence to say)")
            return kind
    if not _is_file(request.source):
        # A missing file, a folder, one not readable: said now, before the options are checked
        # against a kind it was never going to be (`--text: only with AUDIO, not with TIMINGS`
        # about `missing.wav`).
        from animatronic.inputs import read_bytes
        read_bytes(request.source, 0)
    return accepted[-1]     # a file kind that recognises nothing: its reader names what is wrong


def _looks_like_path(source: str) -> bool:
    from animatronic.align.audio import AUDIO_SUFFIXES   # a recording's name is no sentence either
    return " " not in source.strip() and (os.sep in source or source.lower().endswith(TIMING_SUFFIXES)
                                          or source.lower().endswith(AUDIO_SUFFIXES))


def check_options(request: Request, kind: InputKind) -> None:
    """Refuse an option given (not at its default) that `kind` does not take, though the command
    declares it for another kind it accepts."""
    declared = {o.dest for o in options_of(request.kinds)}
    defaults = {f.name: f.default for f in dataclasses.fields(Request)}
    for dest in sorted(declared - set(kind.options), key=list(OPTIONS).index):
        if getattr(request, dest) != defaults[dest]:
            takers = " or ".join(k.what for k in kinds(request.kinds) if dest in k.options)
            raise ConfigError(f"{request.name(dest)}: only with {takers}, not with {kind.what}")


def check_request(request: Request) -> Request:
    """The request with its options checked (and normalised) for the kind its source is, before
    anything is read, synthesised or moves; ConfigError naming the option (or field) otherwise."""
    return _checked(request)[0]


def _checked(request: Request) -> tuple[Request, InputKind]:
    if request.format != "auto" and request.format not in _timing_formats():
        # Refused whatever the input, not only when a timing file is read.
        raise ConfigError(f"{request.name('format')}: {request.format!r} is not one of "
                          f"{', '.join(_timing_formats())}")
    from animatronic.inputs import check_one_stdin
    check_one_stdin({"TIMINGS" if request.named == "option" else "timings": request.source,
                     **{request.name(d): getattr(request, d) for d in ("transcript_file", "audio", "wav")}})
    kind = detect(request)
    check_options(request, kind)
    if kind.check is not None:
        request = kind.check(request)
    return request, kind


def check_fallback(request: Request, params: "ParamSet") -> None:
    """`fallback`, if given, is a phoneme (or alias) of `params`: refused before anything moves."""
    if request.fallback is not None and params.resolve_label(request.fallback) is None:
        raise ConfigError(f"{request.name('fallback')}: {request.fallback!r} is not a phoneme or "
                          f"alias of {params.path}")


def resolve(request: Request, *, params: "ParamSet | None" = None,
            synthesize: Synthesize | None = None, audio_path: str | None = None,
            note: Note | None = None, playable: bool = True) -> Resolved:
    """Read `request.source` as the first of `request.kinds` that claims it (see the module docstring).
    Not `playable`: an aligned recording is not decoded for the player (nothing will play it)."""
    request, kind = _checked(request)
    ctx = Context(request, params, synthesize, audio_path, playable=playable)
    if note is not None:
        ctx.note = note
    got = kind.read(request, ctx)
    got.fallback = request.fallback
    if request.robot is not None and got.robot is None:
        got.robot = load_robot(request.robot, got.channels)
    return got


__all__ = ["KINDS", "OPTIONS", "InputKind", "Option", "Request", "Resolved", "add_arguments",
           "check_fallback", "check_request", "detect", "is_recording", "load_params", "load_robot", "resolve"]
