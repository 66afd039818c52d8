"""`animatronic preview TEXT|TIMINGS -o preview.html`: a face to watch instead of CSV columns.

The page (and with `--video` an MP4) shows the planned mouth in time with the voice; with
`--robot` a second face as the robot will move (the shaping stage's prediction), with `--trace`
the motion a run recorded instead. TEXT is synthesised like `say`; an existing file is timings.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import sys
import tempfile

HELP = "watch the mouth speak: a self-contained HTML page (and an MP4 with --video)"
KINDS = ("audio", "words", "timings", "text")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from animatronic import options
    p.add_argument("source", metavar="TEXT|TIMINGS",
                   help="a sentence to synthesise, or a timing file (an existing path is read as timings)")
    p.add_argument("-o", "--output", metavar="OUT.html", required=True, help="the page to write")
    p.add_argument("--robot", metavar="ROBOT.yaml", help="add a face as this robot will move (servo-aware prediction)")
    p.add_argument("--trace", metavar="TRACE.csv", help="with --robot: show the motion this trace recorded instead")
    p.add_argument("--video", metavar="OUT.mp4", help="also render the view(s) with the voice (H.264 + AAC)")
    p.add_argument("--fps", type=int, default=25, help="video frames per second (default 25)")
    options.add_input_arguments(p, KINDS)


def run(args: argparse.Namespace) -> int:
    from animatronic.errors import ConfigError
    from animatronic.fileio import check_writable
    from animatronic.resolver import Request, check_request

    check_writable(args.output, "-o")
    if args.video:
        check_writable(args.video, "--video")
        from animatronic.preview.video import ffmpeg_binary
        ffmpeg_binary()
    _refuse_outputs_over_inputs(args)
    if args.trace and not args.robot:
        raise ConfigError("--trace: needs --robot (its calibration maps servo units back to mm)")
    if not 1 <= args.fps <= 120:
        raise ConfigError(f"--fps: {args.fps} must be between 1 and 120")
    request = check_request(Request.from_args(args, args.source, KINDS))
    tmp = tempfile.mkdtemp(prefix="animatronic-preview-")
    try:
        return _preview(args, request, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _refuse_outputs_over_inputs(args: argparse.Namespace) -> None:
    """An output naming an input (or the other output) would replace what the run reads with a
    page or a video: refused before anything is read or written."""
    from animatronic.errors import ConfigError
    inputs = [("TIMINGS", args.source if os.path.isfile(args.source) else None), ("--wav", args.wav),
              ("--trace", args.trace), ("--robot", args.robot), ("--params", args.params)]
    outputs = [("-o", args.output), ("--video", args.video)]
    for k, (option, path) in enumerate(outputs):
        if path is None:
            continue
        for other, used in inputs + outputs[:k]:
            if used is not None and os.path.realpath(used) == os.path.realpath(path):
                raise ConfigError(f"{option} {path}: is also {other}: an output would replace it")


def _preview(args: argparse.Namespace, request, tmp: str) -> int:
    from animatronic.engine.model import plan
    from animatronic.errors import ConfigError
    from animatronic.fileio import atomic_path, atomic_write
    from animatronic.resolver import load_params, resolve
    from animatronic.preview.motion import closure_kinds, robot_motion, trace_motion
    from animatronic.preview.page import Face, build_page

    params = load_params(request)
    robot = cal = None
    if args.robot:
        from calib.robot import load_robot
        from calib.transmission import Calibration
        robot = load_robot(args.robot, channels=params.channels)
        cal = Calibration(robot, channels=params.channels)
    got = resolve(request, params=params, audio_path=os.path.join(tmp, "speech.wav"))
    segments, title, wav_path = got.segments, got.title, got.audio
    wav, audio_seconds = _read_wav(wav_path, "--wav" if args.wav else None) if wav_path else (None, 0.0)
    note = "" if wav is not None else "No voice: the page plays on its own clock. "
    traj = plan(segments, params, rate=robot.rate_hz if robot else 100.0, fallback=got.fallback)
    faces = [Face("plan", traj)]
    if robot is not None:
        if args.trace:
            second = Face(f"recorded ({os.path.basename(args.trace)})", trace_motion(args.trace, cal, traj))
            note += f"Right: the positions {args.trace} recorded, mapped back to mm through {args.robot}."
        else:
            second = Face("as the robot will move", robot_motion(traj, segments, params, robot, cal))
            note += (f"Right: what {robot.name} can follow (servo speed, lag and limits: the shaping "
                     "stage's prediction), mapped back to mm.")
        faces.append(second)
    closures = closure_kinds(params, {s.label for s in segments})
    html = build_page(faces, segments, closures, wav, title=title, note=note, audio_seconds=audio_seconds)
    with contextlib.ExitStack() as outputs:
        # Both outputs are renamed into place only when both are complete.
        if args.video:
            from animatronic.preview.video import FrameRenderer, ProgressBar, render_video
            renderer = FrameRenderer(faces, segments, closures, audio_seconds=audio_seconds)
            video_tmp = outputs.enter_context(atomic_path(args.video))
            render_video(renderer, wav_path, str(video_tmp), fps=args.fps,
                         progress=ProgressBar("video") if renderer.duration > 3.0 else None)
        outputs.enter_context(atomic_write(args.output)).write(html)
    return 0


def _read_wav(path: str, option: str | None) -> tuple[bytes, float]:
    """The WAV's bytes and length (s), checked to be a PCM wave the browser can play."""
    from animatronic.errors import ConfigError
    from animatronic.tts.wav import wav_info
    info = wav_info(path, option)
    where = f"{option} {path}" if option else path
    if info.frames == 0:
        raise ConfigError(f"{where}: no samples")
    try:
        with open(path, "rb") as f:
            return f.read(), info.duration
    except OSError as e:
        raise ConfigError(f"{where}: cannot read: {e.strerror or e}") from None
